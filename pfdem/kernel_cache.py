"""Numba's on-disk cache of the compiled kernels, kept in step with their sources.

Numba keys each cached function on its own source file only (its time stamp and size). A
kernel that inlines or calls functions of another file, as ``pfdem.solver.kernels`` does
with the laws of ``pfdem.laws``, is loaded from the cache unchanged after only that other
file has changed, and would run the old law. So when pfdem is imported, before any kernel
is compiled or loaded, the package's cache files (``*.nbi``, ``*.nbc`` in its
``__pycache__`` folders) are removed if the sources of the modules that use numba differ
from those the cache was built from: a digest of their text is kept next to the cache. Each
kernel is then compiled afresh at its first call (once, some tens of seconds in all).

Only the cache inside the package is handled; where the package folder is read-only, numba
keeps its cache elsewhere (``NUMBA_CACHE_DIR``), and that one must be cleared by hand
after an upgrade.
"""

from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
#: A module whose functions numba may compile and cache: one that imports numba.
USES_NUMBA = re.compile(rb"^\s*(from numba[ .]|import numba)", re.MULTILINE)


def sources_digest(root: Path) -> str:
    """sha256 over the relative path and the text of every .py file under ``root`` that
    imports numba (the modules whose functions numba compiles and caches)."""
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        text = path.read_bytes()
        if USES_NUMBA.search(text):
            h.update(path.relative_to(root).as_posix().encode() + b"\0" + text + b"\0")
    return h.hexdigest()


def drop_stale_cache(root: Path = PACKAGE) -> bool:
    """Remove numba's cache files under ``root`` unless they were built from the present
    sources (the digest in ``root/__pycache__/numba-sources.sha256``), then record the
    present digest. Returns whether it removed them. A tree it cannot write is left as it is.
    Several processes at once (MPI ranks) may each remove and record: at worst a kernel one
    of them has just cached is compiled again by the next run."""
    stamp = root / "__pycache__" / "numba-sources.sha256"
    digest = sources_digest(root)
    try:
        if stamp.is_file() and stamp.read_text().strip() == digest:
            return False
        for pattern in ("*.nbi", "*.nbc"):
            for path in root.rglob(pattern):
                path.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        partial = stamp.with_name(f"{stamp.name}.{os.getpid()}")
        partial.write_text(digest + "\n")
        os.replace(partial, stamp)
    except OSError:
        return False
    return True
