"""Whether two runs wrote the same results: every output file compared to the last bit.

    ./run python -m pfdem.output.compare OUT_A OUT_B

The histories (``gauges.csv``, ``energy.csv``, ``load.csv``), every dataset of ``fields.h5``
and every figure of ``summary.json`` are compared exactly, except what measures the
machine rather than the physics: wall and stepping times, the phase timings, throughput,
memory and the contact search's time (:data:`MACHINE_KEYS`). Refactors of the solver are
checked with it (byte-identical outputs), and so are restarted runs against uninterrupted
ones.

``--other-ranks`` compares runs on different numbers of ranks: each rank writes its own
cells' and edges' rows, so the rows of ``fields.h5`` are compared in serial id order
(``cell_id``, ``edge_id``); totals that are sums of each rank's share (the energies, the
crack and damaged lengths, the preference measures and the zones' crack lengths, which are
ratios or sums of such sums) may differ by round-off (:data:`ROUND_OFF`, docs/index.md); and
the contact search's counters, which count each rank's own candidate lists, are not
compared (:data:`PER_RANK_KEYS`).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

#: summary.json keys (dotted) that measure the machine, not the physics.
MACHINE_KEYS = ("wall_time_s", "stepping_time_s", "cell_steps_per_s", "timing.", "peak_memory_mb", "memory.",
                "contact.search_time_s", "ranks")
#: summary.json keys that count work each rank does on its own share (its candidate lists, its
#: cells at rest), summed over the ranks: they depend on the partition.
PER_RANK_KEYS = ("active_set.skipped_cell_steps_fraction", "contact.additions", "contact.max_candidate_pairs",
                 "contact.pair_evaluations",
                 "contact.pairs_skipped_apart", "contact.rebuilds", "contact.refreshes")
#: summary.json keys that are sums of each rank's share of a total: equal to round-off only.
SUMMED_KEYS = ("energy.", "fracture.crack_length_m.", "fracture.damaged_length_m.", "fracture.intergranular_fraction",
               "fracture.intergranular_fraction_outside_crushed", "fracture.grain_boundary_debonded_fraction",
               "fracture.intragranular_broken_fraction", "fracture.gb_preference", "zones.radial_crack_length_m",
               "zones.radial_crack_path_m", "zones.max_radial_crack_m", "zones.circumferential_crack_length_m",
               "extrinsic.overshoot.mean", "extrinsic.cell_disagreement.mean")
HISTORIES = ("gauges.csv", "energy.csv", "load.csv")
#: Relative tolerance of the summed totals between rank counts.
ROUND_OFF = 1e-12
#: The balance error is a difference of nearly equal sums over the work: its round-off is larger.
BALANCE_ROUND_OFF = 1e-9


def _flatten(data: dict, prefix: str = "") -> dict:
    flat = {}
    for key, value in data.items():
        if isinstance(value, dict):
            flat.update(_flatten(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def _matches(key: str, names) -> bool:
    return any(key == m or (m.endswith(".") and key.startswith(m)) for m in names)


def _close(a, b, rtol: float) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b)) or abs(a - b) <= rtol * max(abs(a), abs(b))
    return a == b


def summary_differences(a: Path, b: Path, other_ranks: bool = False) -> list[str]:
    """The physics figures of two summary.json files that differ."""
    sa = _flatten(json.loads((a / "summary.json").read_text()))
    sb = _flatten(json.loads((b / "summary.json").read_text()))
    out = []
    for key in sorted(set(sa) | set(sb)):
        if _matches(key, MACHINE_KEYS) or (other_ranks and _matches(key, PER_RANK_KEYS)):
            continue
        rtol = ROUND_OFF if other_ranks and _matches(key, SUMMED_KEYS) else 0.0
        if other_ranks and key == "energy.max_abs_balance_error":
            rtol = BALANCE_ROUND_OFF
        if key not in sa or key not in sb or not _close(sa[key], sb[key], rtol):
            out.append(f"summary.json {key}: {sa.get(key)!r} != {sb.get(key)!r}")
    return out


def history_differences(a: Path, b: Path, other_ranks: bool = False) -> list[str]:
    """The history files that differ (energy.csv to round-off with ``other_ranks``, its balance
    error to BALANCE_ROUND_OFF, relative or absolute)."""
    out = []
    for name in HISTORIES:
        ta, tb = (a / name).read_text(), (b / name).read_text()
        if ta == tb:
            continue
        if name == "energy.csv" and other_ranks:
            ra, rb = (np.genfromtxt(p / name, delimiter=",", names=True) for p in (a, b))
            if ra.shape == rb.shape and all(np.allclose(ra[k], rb[k], rtol=ROUND_OFF, atol=0)
                                            for k in ra.dtype.names if k != "balance_error") and np.allclose(
                    ra["balance_error"], rb["balance_error"], rtol=BALANCE_ROUND_OFF, atol=BALANCE_ROUND_OFF):
                continue
        la, lb = ta.splitlines(), tb.splitlines()
        first = next((i for i, (x, y) in enumerate(zip(la, lb)) if x != y), min(len(la), len(lb)))
        out.append(f"{name}: line {first + 1} differs ({len(la)} and {len(lb)} lines)")
    return out


def _serial_order(f, grid: str, dataset: str, rows: int):
    """The permutation that puts a grid's rows (``rows`` per cell or edge) in serial id order."""
    ids = f.get(f"{grid}/{dataset}")
    if ids is None:
        return None
    order = np.argsort(ids[...], kind="stable")
    return (rows * order[:, None] + np.arange(rows)).ravel()


def field_differences(a: Path, b: Path, other_ranks: bool = False) -> list[str]:
    """Datasets of two fields.h5 files that differ (or exist in one only); with ``other_ranks``
    each grid's rows are first put in serial id order."""
    import h5py

    out = []
    with h5py.File(a / "fields.h5", "r") as fa, h5py.File(b / "fields.h5", "r") as fb:
        names_a, names_b = [], []
        fa.visititems(lambda n, d: names_a.append(n) if isinstance(d, h5py.Dataset) else None)
        fb.visititems(lambda n, d: names_b.append(n) if isinstance(d, h5py.Dataset) else None)
        for name in sorted(set(names_a) ^ set(names_b)):
            out.append(f"fields.h5 {name}: in one file only")
        orders = []
        if other_ranks:
            for f in (fa, fb):
                cells, edges = f["bulk/cell_id"].shape[0], f["cohesive/edge_id"].shape[0] if "cohesive" in f else -1
                orders.append({cells: _serial_order(f, "bulk", "cell_id", 1),
                               3 * cells: _serial_order(f, "bulk", "cell_id", 3),
                               edges: _serial_order(f, "cohesive", "edge_id", 1),
                               2 * edges: _serial_order(f, "cohesive", "edge_id", 2)})
        for name in sorted(set(names_a) & set(names_b)):
            x, y = fa[name][...], fb[name][...]
            if other_ranks and name.endswith("topology"):
                continue  # the connectivity of each rank's rows: the geometry compares the cells
            if orders and x.ndim and x.shape == y.shape and orders[0].get(len(x)) is not None:
                x, y = x[orders[0][len(x)]], y[orders[1][len(y)]]
            if x.dtype != y.dtype or x.shape != y.shape or x.tobytes() != y.tobytes():
                out.append(f"fields.h5 {name}: differs")
    return out


def differences(a: Path, b: Path, other_ranks: bool = False) -> list[str]:
    """Everything two run folders' outputs disagree on (empty: the same results)."""
    return (summary_differences(a, b, other_ranks) + history_differences(a, b, other_ranks)
            + field_differences(a, b, other_ranks))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m pfdem.output.compare", description=__doc__.splitlines()[0])
    p.add_argument("a", type=Path)
    p.add_argument("b", type=Path)
    p.add_argument("--other-ranks", action="store_true",
                   help="the runs ran on different numbers of ranks (rows in serial order, sums to round-off)")
    args = p.parse_args(argv)
    found = differences(args.a, args.b, args.other_ranks)
    for line in found:
        print(line)
    print(f"{args.a} and {args.b}: " + ("identical" if not found else f"{len(found)} differences"))
    return 1 if found else 0


if __name__ == "__main__":
    raise SystemExit(main())
