"""The contact pair kernel on its inputs saved from a run: time per pair, and the geometry of
the pairs whose boxes meet pair by pair against in blocks; or, in a run, against another
checkout's kernel.

    ./run python -m pfdem.bench.contact_kernel [--scene paper-baseline] [--steps 3000,8000,14000]
        [--set geometry.h_inner=0.12e-3 --set geometry.h_outer=0.12e-3 ...]
    ./run python -m pfdem.bench.contact_kernel --against OTHER_CHECKOUT [--from 1000] [--set ...]

Runs the scene serially (in a temporary directory) and saves the inputs of the pair kernel
(``kernels.contact.contact_forces``) at the given steps, stopping after the last. For each saved
list it prints what the kernel does with its pairs (held by a bond, waiting, boxes apart, a side
separating, overlapping), the kernel's time (fastest of 25 calls, each on fresh copies of the
clearances and forces) per tested pair, and the geometry of the pairs whose boxes meet: with
``laws.contact.pair_geometry`` pair by pair (the kernel's loop before the blocks) and with
``kernels.contact.block_geometry`` (the blocks, in SIMD lanes), in ns a pair, with whether the
two agree to the last bit.

With ``--against``, the run goes to its end and, from the given step on, calls at each step
both this checkout's kernel and the one of OTHER_CHECKOUT (its ``pfdem/solver/kernels/contact.py``,
loaded beside this one, on this checkout's laws) on the same inputs, the two in turn first (the
one called first finds the caches as the time loop left them), checks that they return the
same forces, clearances and sums to the last bit, and prints each one's mean time per call,
called first and called second, every 500 steps. On a machine whose speed drifts from run to
run (by 10-25 % here), the two kernels are compared at the same moments on the same data.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from pfdem.laws.contact import pair_geometry
from pfdem.solver.kernels.arrays import FAST

if TYPE_CHECKING:
    from collections.abc import Callable


class _Saved(Exception):
    """Raised by the wrapper once the last requested step is saved: the run stops there."""


@njit(**FAST)
def _gather(u, X, pair_a, pair_b, pair_bond, bond_active, cell_nodes, path, clearance):
    """Each pair's outcome as the kernel decides it (0 held by a bond, 1 waiting, 2 boxes apart, 3
    boxes meet), and the corners of the pairs whose boxes meet (12 rows)."""
    outcome = np.empty(len(pair_a), np.int64)
    corners = np.empty((12, len(pair_a)))
    m = 0
    for q in range(len(pair_a)):
        if pair_bond[q] >= 0 and bond_active[pair_bond[q]]:
            outcome[q] = 0
            continue
        reach = path[pair_a[q]] + path[pair_b[q]]
        if reach < clearance[q] or (reach == 0.0 and clearance[q] == 0.0):
            outcome[q] = 1
            continue
        c = np.empty(12)
        for k in range(3):
            for d in range(2):
                c[2 * k + d] = X[cell_nodes[pair_a[q], k], d] + u[cell_nodes[pair_a[q], k], d]
                c[6 + 2 * k + d] = X[cell_nodes[pair_b[q], k], d] + u[cell_nodes[pair_b[q], k], d]
        if (max(c[0], c[2], c[4]) <= min(c[6], c[8], c[10]) or max(c[6], c[8], c[10]) <= min(c[0], c[2], c[4])
                or max(c[1], c[3], c[5]) <= min(c[7], c[9], c[11])
                or max(c[7], c[9], c[11]) <= min(c[1], c[3], c[5])):
            outcome[q] = 2
            continue
        outcome[q] = 3
        corners[:, m] = c
        m += 1
    return outcome, corners[:, :m].copy()


@njit(**FAST)
def _pair_by_pair(corners, gap, area, grad):
    """pair_geometry over the pairs, one at a time (the gradient kept as the blocks keep it)."""
    g, cen, acc = np.empty((6, 2)), np.zeros(2), np.empty(3)
    for i in range(corners.shape[1]):
        c = corners[:, i]
        gap[i], area[i] = pair_geometry(c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10], c[11],
                                        g, cen, acc)
        for k in range(6):
            grad[2 * k, i] = g[k, 0]
            grad[2 * k + 1, i] = g[k, 1]


def _fresh(args: tuple) -> list:
    """The kernel's arguments with their own copies of the two it writes (the clearances, 16, and
    the forces, 18): a call on them leaves the run's arrays as they were."""
    fresh = list(args)
    fresh[16], fresh[18] = args[16].copy(), args[18].copy()
    return fresh


def _fastest(fn: Callable) -> float:
    """The fastest of 25 calls of fn, after a warm-up call (:func:`pfdem.bench.kernels.timed`)."""
    from pfdem.bench.kernels import timed

    return timed(fn, 25)[1]


def capture(scene: str, steps: list[int], sets: list[str]) -> dict[int, tuple]:
    """The pair kernel's arguments at the given steps (calls) of a serial run of the scene."""
    import pfdem.solver.contact as contact

    kernel, calls, saved = contact.contact_forces, [0], {}

    def saving(*args):
        calls[0] += 1
        if calls[0] in steps:
            saved[calls[0]] = tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args)
            if len(saved) == len(steps):
                raise _Saved
        return kernel(*args)

    try:
        run_with_kernel(saving, scene, sets)
    except _Saved:
        pass
    return saved


def run_with_kernel(kernel: Callable, scene: str, sets: list[str]) -> None:
    """Run the scene serially in a temporary directory with ``kernel`` called in place of the pair
    kernel (the contact phase's ``contact_forces``), then put the pair kernel back."""
    import pfdem.solver.contact as contact
    from pfdem.cli import main

    pair_kernel, contact.contact_forces = contact.contact_forces, kernel
    try:
        with tempfile.TemporaryDirectory() as out:
            argv = ["run", scene, "-o", out]
            for s in sets:
                argv += ["--set", s]
            main(argv)
    finally:
        contact.contact_forces = pair_kernel


def against(other: str, first_step: int, scene: str, sets: list[str]) -> None:
    """Run the scene serially, calling this checkout's pair kernel and OTHER's at every step from
    ``first_step`` on (the two in turn first), and print their mean times per call."""
    import importlib.util
    from pathlib import Path

    import numba

    import pfdem.solver.contact as contact

    spec = importlib.util.spec_from_file_location("other_contact_kernel",
                                                  Path(other) / "pfdem" / "solver" / "kernels" / "contact.py")
    module = importlib.util.module_from_spec(spec)
    # Its kernels cached apart, for this run only: numba's cache beside the other checkout's file
    # would record this module's name, and that checkout's own runs could not load them.
    cache = tempfile.TemporaryDirectory()
    cache_dir, numba.config.CACHE_DIR = numba.config.CACHE_DIR, cache.name
    try:
        spec.loader.exec_module(module)
    finally:
        numba.config.CACHE_DIR = cache_dir
    kernels = {"this": contact.contact_forces, "other": module.contact_forces}
    calls = [0]
    totals = {(who, rank): [0.0, 0] for who in kernels for rank in ("first", "second")}

    def both(*args):
        calls[0] += 1
        if calls[0] < first_step or len(args[3]) == 0:
            return kernels["this"](*args)
        order = ("other", "this") if calls[0] % 2 else ("this", "other")
        if not any(k for _, k in totals.values()):  # compiled (or loaded) before the first timing
            for kernel in kernels.values():
                kernel(*_fresh(args))
        spare = _fresh(args)
        t0 = time.perf_counter()
        r_first = kernels[order[0]](*(spare if order[0] == "other" else args))
        t1 = time.perf_counter()
        r_second = kernels[order[1]](*(spare if order[1] == "other" else args))
        t2 = time.perf_counter()
        if not (r_first == r_second and np.array_equal(spare[16], args[16]) and np.array_equal(spare[18], args[18])):
            raise SystemExit(f"step {calls[0]}: the two kernels differ")
        for who, rank, dt in ((order[0], "first", t1 - t0), (order[1], "second", t2 - t1)):
            totals[who, rank][0] += dt
            totals[who, rank][1] += 1
        if calls[0] % 500 == 0:
            said = ", ".join(f"{who} {rank} {1e3 * t / max(k, 1):.3f}" for (who, rank), (t, k) in totals.items())
            print(f"step {calls[0]}: ms per call: {said}", flush=True)
        return r_first if order[0] == "this" else r_second

    try:
        run_with_kernel(both, scene, sets)
    finally:
        cache.cleanup()
    said = ", ".join(f"{who} {rank} {1e3 * t / max(k, 1):.3f}" for (who, rank), (t, k) in totals.items())
    print(f"the whole run from step {first_step}: ms per call: {said}; the same results at every step")


def report(step: int, args: tuple) -> None:
    """Print the outcomes, the kernel's time and the geometry's, pair by pair and in blocks."""
    from pfdem.solver.kernels.contact import block_geometry, contact_forces

    u, X, _, pair_a, pair_b, pair_bond, bond_active, *_ = args
    cell_nodes, path, clearance = args[8], args[15], args[16]
    outcome, corners = _gather(u, X, pair_a, pair_b, pair_bond, bond_active, cell_nodes, path, clearance)
    n = corners.shape[1]
    gap, area, grad = np.empty(n), np.empty(n), np.empty((12, n))
    _pair_by_pair(corners, gap, area, grad)
    overlapping = int((gap < 0.0).sum())
    print(f"step {step}: {len(pair_a)} pairs: {int((outcome == 0).sum())} held by a bond, "
          f"{int((outcome == 1).sum())} waiting, {int((outcome == 2).sum())} boxes apart, "
          f"{n - overlapping} a side separating, {overlapping} overlapping or touching")

    def kernel():
        return contact_forces(*_fresh(args))

    tested = kernel()[3]
    t = _fastest(kernel)
    print(f"  the kernel: {1e3 * t:.3f} ms, {1e9 * t / max(tested, 1):.1f} ns per tested pair ({tested})")
    b_gap, b_area, b_grad = np.empty(n), np.empty(n), np.empty((12, n))
    b_cen, plain = np.empty((2, n)), np.empty(n, np.bool_)
    t_pairs = _fastest(lambda: _pair_by_pair(corners, gap, area, grad))
    t_block = _fastest(lambda: block_geometry(corners, n, b_gap, b_area, b_grad, b_cen, plain))
    same = (np.array_equal(gap[plain], b_gap[plain])
            and np.array_equal(area[plain & (gap < 0)], b_area[plain & (gap < 0)])
            and np.array_equal(grad[:, plain & (gap < 0)], b_grad[:, plain & (gap < 0)]))
    print(f"  the geometry of the {n} pairs whose boxes meet: pair by pair {1e9 * t_pairs / max(n, 1):.1f} ns a "
          f"pair, in blocks {1e9 * t_block / max(n, 1):.1f} ns ({int(plain.sum())} plain, "
          f"{'the same to the last bit' if same else 'DIFFERENT'})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", default="paper-baseline")
    parser.add_argument("--steps", default="3000,8000,14000", help="the steps (kernel calls) to save, comma-separated")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--against", metavar="OTHER_CHECKOUT", help="compare with another checkout's kernel in a run")
    parser.add_argument("--from", dest="first", type=int, default=1000, help="with --against: the first step compared")
    options = parser.parse_args()
    if options.against:
        against(options.against, options.first, options.scene, options.set)
        return
    steps = sorted(int(s) for s in options.steps.split(","))
    saved = capture(options.scene, steps, options.set)
    for step in steps:
        if step in saved:
            report(step, saved[step])
        else:
            print(f"step {step}: the run ended before it")


if __name__ == "__main__":
    main()
