"""Benchmarks (measurements, not tests): ``pfdem bench accuracy|stability|speed``, or the older
``./run python -m pfdem.bench.NAME`` scripts."""

from __future__ import annotations

import argparse
import csv
from pathlib import Path
from typing import TYPE_CHECKING

from pfdem.sweep import atomic_csv

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence


def write_table(path: Path, rows: list[dict], columns: Sequence | None = None) -> None:
    """rows (dicts) as a CSV table at path, written whole and then moved into place; the columns
    default to every key, in the order first seen."""
    atomic_csv(path, list(columns or dict.fromkeys(k for r in rows for k in r)), rows)


def read_table(path: Path) -> list[dict]:
    """The rows of a CSV table (strings), or none if the file is missing."""
    if not path.is_file():
        return []
    with open(path) as f:
        return list(csv.DictReader(f))


def table(doc: str, option: str, default: str, parse: Callable, run_once: Callable, columns: Sequence | None) -> None:
    """The benchmarks' shared command line: one row per value of ``--OPTION`` and of ``--ranks``.

    ``columns``: (header, key, format) triples over the dict that ``run_once(value, ranks)`` returns.
    """
    p = argparse.ArgumentParser(description=doc.splitlines()[0])
    p.add_argument(f"--{option}", default=default)
    p.add_argument("--ranks", default="1,2")
    a = p.parse_args()
    widths = [max(len(h), len(format(0, f)) if f[-1] in "dfge" else len(h)) for h, _, f in columns]
    print(" ".join(f"{h:>{w}}" for (h, _, _), w in zip(columns, widths)))
    for value in map(parse, getattr(a, option).split(",")):
        for ranks in map(int, a.ranks.split(",")):
            row = run_once(value, ranks)
            print(" ".join(f"{format(row[k], f):>{w}}" for (_, k, f), w in zip(columns, widths)), flush=True)
