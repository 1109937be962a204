"""What every compiled kernel of the time loop shares: the compile options, unsigned indexing, and
the array helpers of the active set and the contact search (selections, sorted insertions).

The passes index with unsigned integers: numba then leaves out the negative-index wrap-around
of each access. The helpers here are pure array operations, free of any law.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import llvmlite.binding as llvm
import numpy as np
from numba import njit

if TYPE_CHECKING:
    from collections.abc import Callable

#: Compiled as numpy does (no ZeroDivisionError checks): every division in these kernels is by
#: a quantity that the setup keeps nonzero (areas, lengths, strengths, masses).
FAST = dict(cache=True, error_model="numpy")

# The time loop's passes index with unsigned integers (np.uint64): numba then leaves out the
# negative-index wrap-around of every array access, about 9 % of each pass (measured). Mixed
# signed and unsigned arithmetic would turn into floats in numba, hence ``e + e`` and
# ``U1 = np.uint64(1)`` rather than ``2 * e + 1``.
U1 = np.uint64(1)
U2 = np.uint64(2)


#: LLVM's limits on the run-time checks a vectorised loop may need, raised for the kernels compiled
#: by :func:`vectorised`, and their defaults: the checks of a loop's index arithmetic (the 2 e + 1,
#: 4 e + 3 of interleaved arrays need more than 16) and the pairwise checks that its arrays do not
#: overlap (a loop over a block of many arrays needs hundreds). LLVM has had all three since 3.7.
_RAISED = {"vectorize-scev-check-threshold": (128, 16), "runtime-memory-check-threshold": (1024, 8),
           "vectorize-memory-check-threshold": (1024, 128)}


def vectorised(signature: str, many_arrays: bool = False) -> Callable:
    """``njit(signature)`` compiled now, with LLVM allowed more run-time checks of a loop's index
    arithmetic than its default (and, with ``many_arrays``, of the overlap of its arrays), and
    the defaults restored at once, so that no other loop of the process is compiled
    differently."""
    options = ["vectorize-scev-check-threshold"]
    if many_arrays:
        options += ["runtime-memory-check-threshold", "vectorize-memory-check-threshold"]

    def compile_now(fn):
        for name in options:
            llvm.set_option("", f"-{name}={_RAISED[name][0]}")
        try:
            return njit(signature, **FAST)(fn)
        finally:
            for name in options:
                llvm.set_option("", f"-{name}={_RAISED[name][1]}")
    return compile_now


@njit(**FAST)
def select(index: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """index[mask[index]] in one pass."""
    out = np.empty(len(index), index.dtype)
    k = 0
    for i in index:
        if mask[i]:
            out[k] = i
            k += 1
    return out[:k]


@njit(**FAST)
def splice(a: np.ndarray, pos: np.ndarray, values: np.ndarray) -> np.ndarray:
    """np.insert(a, pos, values) for a 1-D array and non-decreasing positions in [0, len(a)]
    (not checked; the callers' come from np.searchsorted of sorted keys): values[j] goes
    before a[pos[j]] (after the end for pos[j] = len(a)). The runs of a between the positions
    are block copies, so a long array with a few insertions costs about one memory copy."""
    out = np.empty(len(a) + len(values), a.dtype)
    i = k = 0
    for j in range(len(values)):
        p = pos[j]
        out[k:k + p - i] = a[i:p]
        k += p - i
        i = p
        out[k] = values[j]
        k += 1
    out[k:] = a[i:]
    return out


@njit(**FAST)
def merge_sorted(a: np.ndarray, a_key: np.ndarray, b: np.ndarray, b_key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge two lists ordered by their keys (a_key, b_key ascending) into one, with its keys;
    on equal keys b's entries come first. Each b entry is placed by binary search in a_key and
    the runs of a between them are block copies (b is the short list: what joins a long one)."""
    pos = np.searchsorted(a_key, b_key)  # before the first a entry with a key >= its own
    return splice(a, pos, b), splice(a_key, pos, b_key)


@njit(**FAST)
def distinct_sorted(a: np.ndarray) -> np.ndarray:
    """The distinct values of an ascending array, in order, as a new array (``np.unique`` of a
    sorted array without its sort and copies); ``a`` is overwritten, its front holding them."""
    n = 0
    for k in range(len(a)):
        if n == 0 or a[k] != a[n - 1]:
            a[n] = a[k]
            n += 1
    return a[:n].copy()


@njit(**FAST)
def corner_nodes(cells: np.ndarray) -> np.ndarray:
    """The nodes 3c, 3c + 1, 3c + 2 of the given cells (a node per cell corner)."""
    out = np.empty(3 * len(cells), cells.dtype)
    for i in range(len(cells)):
        for k in range(3):
            out[3 * i + k] = 3 * cells[i] + k
    return out

