"""The process's resident memory: its peak, the peak of the time loop alone, and giving the free
C heap back to the system once set-up is done.

``getrusage``'s ``ru_maxrss`` is the peak resident set of the whole process, meshing and set-up
included. Linux (since 4.0) lets a process start that peak over from its present resident set
(``5`` written to ``/proc/self/clear_refs``): done at the start of the time loop, the peak at
its end is the loop's own. Elsewhere that reset is not available, and the loop's peak is
reported as unknown rather than as the process's.
"""

from __future__ import annotations

import resource
import sys


def peak_memory_mb() -> float:
    """The peak resident memory of this process since it started (or since
    :func:`restart_peak_memory`), MB (``ru_maxrss`` is in kB on Linux, bytes on macOS)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024.0 * 1024.0 if sys.platform == "darwin" else 1024.0)


def restart_peak_memory() -> bool:
    """Start the peak resident memory over from the present resident set; whether it could."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
    except OSError:
        return False
    return True


def return_free_memory() -> None:
    """Give the free pages of the C heap back to the system (glibc's ``malloc_trim(0)``): the
    meshing's and set-up's temporaries, freed but still resident, would otherwise stay in the
    run's memory. Nothing is done where the C library has no such call. The call is looked up
    among the symbols the process has loaded (no ``ctypes.util.find_library``, which would start
    a subprocess from inside an MPI rank)."""
    import ctypes

    try:
        ctypes.CDLL(None).malloc_trim(0)
    except (OSError, AttributeError):
        pass
