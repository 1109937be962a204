"""Parameter sweeps: one base scene, a grid or list of overrides, one ``pfdem run`` per case.

Sweep file (TOML; every key optional but ``base`` or per-case ``scene``)::

    base = "paper-baseline"   # preset name or scene file (relative to the sweep file)
    ranks = 1                 # MPI ranks per case (mpirun -n ranks)
    parallel = 2              # cases running at a time
    [set]                     # overrides for every case (dotted scene keys)
    t_end = 4e-6
    [grid]                    # every combination of these values (first key slowest)
    "interfaces.grain_boundary.tensile_strength" = [30e6, 25e6, 20e6]
    seed = [1, 2, 3]
    [[cases]]                 # and/or explicit cases: overrides, an optional name and scene
    name = "weak"
    "interfaces.grain_boundary.tensile_strength" = 20e6

Each case runs in its own process group into ``OUT/<case>/`` (the full output of a run).
A case whose folder holds a ``summary.json`` is complete and is not run again, so a
killed sweep resumes where it stopped. A case that fails is recorded with its exit
status and message (``OUT/<case>/failed.txt``), and the others go on. After every case,
``OUT/summary.csv`` is rewritten: one row per case with ``case``, ``status``, a column
per overridden key (its dotted path) and the case's summary.json flattened with dotted
names. ``OUT/statistics.csv`` gives the mean and standard deviation of every numeric
figure over the seeds of each otherwise identical group of cases, and ``OUT/sweep.json``
names the overridden keys and the cases (what ``pfdem plot OUT`` draws).
"""

from __future__ import annotations

import csv
import itertools
import json
import os
import signal
import subprocess
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from pfdem import launch
from pfdem.errors import SceneError
from pfdem.scene.toml import value as toml_value

if TYPE_CHECKING:
    from collections.abc import Callable

SWEEP_KEYS = ("base", "ranks", "parallel", "set", "grid", "cases")


@dataclass
class Case:
    name: str
    scene: str
    overrides: dict = field(default_factory=dict)  # the case's own overrides (dotted key -> value)


@dataclass
class Sweep:
    cases: list[Case]
    common: dict  # overrides for every case
    ranks: int = 1
    parallel: int = 1


def sweep_presets() -> list[str]:
    from importlib import resources

    folder = resources.files("pfdem.scene") / "presets" / "sweeps"
    return sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml"))


def read_sweep(source: str, extra: list[str] = ()) -> Sweep:
    """Parse a sweep file (or a shipped sweep preset) and check every case's scene."""
    from importlib import resources

    path = Path(source)
    if path.is_file():
        text, base_dir = path.read_text(), path.resolve().parent
    elif source in sweep_presets():
        text, base_dir = (resources.files("pfdem.scene") / "presets" / "sweeps" / f"{source}.toml").read_text(), None
    else:
        raise SceneError(f"sweep '{source}' is neither a file nor a sweep preset "
                         f"(presets: {', '.join(sweep_presets())})")
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"sweep '{source}' is not valid TOML: {exc}") from None
    for key in raw:
        if key not in SWEEP_KEYS:
            raise SceneError(f"sweep key '{key}' is unknown (allowed: {', '.join(SWEEP_KEYS)})")
    for key in ("ranks", "parallel"):
        if not isinstance(raw.get(key, 1), int) or raw.get(key, 1) < 1:
            raise SceneError(f"sweep key '{key}' = {raw[key]!r}: expected a whole number >= 1")

    def scene_of(name):
        if base_dir is not None and Path(base_dir, name).suffix == ".toml":
            return str(Path(base_dir, name))
        return name

    base = raw.get("base")
    grid = raw.get("grid", {})
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise SceneError(f"sweep grid '{key}' = {values!r}: expected a non-empty list of values")
    cases = []
    if grid:
        if base is None:
            raise SceneError("sweep: a [grid] needs 'base', the scene it varies")
        keys = list(grid)
        for combo in itertools.product(*(grid[k] for k in keys)):
            cases.append(Case(f"case-{len(cases):03d}", scene_of(base), dict(zip(keys, combo))))
    for entry in raw.get("cases", []):
        entry = dict(entry)
        name = str(entry.pop("name", f"case-{len(cases):03d}"))
        scene = entry.pop("scene", base)
        if scene is None:
            raise SceneError(f"sweep case '{name}': no 'scene' and no 'base'")
        cases.append(Case(name, scene_of(scene), entry))
    if not cases:
        raise SceneError("sweep: no cases (give a [grid] or [[cases]])")
    names = [c.name for c in cases]
    if len(set(names)) != len(names):
        raise SceneError(f"sweep: case names repeat ({', '.join(sorted({n for n in names if names.count(n) > 1}))})")
    common = dict(raw.get("set", {}))
    from pfdem.scene.load import parse_value

    for item in extra:  # the command line's --set: one more override for every case
        key, sep, text = item.partition("=")
        if not sep:
            raise SceneError(f"--set '{item}': expected KEY=VALUE")
        common[key.strip()] = parse_value(text.strip())
    sweep = Sweep(cases, common, raw.get("ranks", 1), raw.get("parallel", 1))
    from pfdem.scene import load_scene

    for case in cases:  # every case must be a valid scene before anything runs
        try:
            load_scene(case.scene, settings(sweep, case))
        except SceneError as exc:
            raise SceneError(f"sweep case '{case.name}': {exc}") from None
    return sweep


def settings(sweep: Sweep, case: Case) -> list[str]:
    """The case's ``--set`` items: the common overrides, then its own."""
    return [f"{k}={toml_value(v)}" for k, v in {**sweep.common, **case.overrides}.items()]


def command(sweep: Sweep, case: Case, out: Path) -> list[str]:
    return launch.command("run", case.scene, out, settings(sweep, case), sweep.ranks)


def complete(folder: Path) -> bool:
    return (folder / "summary.json").is_file()


def run_sweep(sweep: Sweep, out: Path, say: Callable[..., None] = print) -> dict:
    """Run every case not yet complete, ``parallel`` at a time; return {case: status}."""
    out.mkdir(parents=True, exist_ok=True)
    status = {}
    todo = []
    for case in sweep.cases:
        if complete(out / case.name):
            status[case.name] = "done"
        else:
            todo.append(case)
    if len(todo) < len(sweep.cases):
        say(f"  {len(sweep.cases) - len(todo)} of {len(sweep.cases)} cases already complete in {out}")
    running = {}
    try:
        while todo or running:
            while todo and len(running) < sweep.parallel:
                case = todo.pop(0)
                folder = out / case.name
                folder.mkdir(exist_ok=True)
                (folder / "failed.txt").unlink(missing_ok=True)
                log = open(folder / "run.log", "w")
                proc = subprocess.Popen(command(sweep, case, folder), stdout=log, stderr=subprocess.STDOUT,
                                        start_new_session=True, env=launch.clean_environment())
                running[case.name] = (proc, log, time.perf_counter())
                say(f"  {case.name}: started ({' '.join([case.scene, *settings(sweep, case)])})")
            time.sleep(0.1)
            for name, (proc, log, start) in list(running.items()):
                if proc.poll() is None:
                    continue
                log.close()
                del running[name]
                folder = out / name
                if proc.returncode == 0 and complete(folder):
                    status[name] = "done"
                    say(f"  {name}: done in {time.perf_counter() - start:.1f} s")
                else:
                    message = launch.last_error(folder / "run.log")
                    (folder / "failed.txt").write_text(f"exit status {proc.returncode}\n{message}\n")
                    status[name] = "failed"
                    say(f"  {name}: failed (exit {proc.returncode}): {message}")
                write_tables(sweep, out, status)
    except BaseException:
        # Interrupted (Ctrl-C) or failed: the cases run in their own process groups, which a
        # Ctrl-C on the terminal does not reach, so stop them; a later sweep reruns them.
        stop(running, say)
        write_tables(sweep, out, status)
        raise
    write_tables(sweep, out, status)
    return status


def stop(running: dict, say: Callable[..., None], grace: float = 5.0) -> None:
    """End the running cases' process groups: SIGTERM, then SIGKILL after ``grace`` seconds."""
    for proc, _, _ in running.values():
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGTERM)
    deadline = time.perf_counter() + grace
    for name, (proc, log, _) in running.items():
        try:
            proc.wait(max(0.0, deadline - time.perf_counter()))
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        log.close()
        say(f"  {name}: stopped (it reruns when the sweep resumes)")


def flatten(data: dict, prefix: str = "") -> dict:
    """{"a": {"b": 1}} -> {"a.b": 1}."""
    flat = {}
    for key, val in data.items():
        name = f"{prefix}{key}"
        if isinstance(val, dict):
            flat.update(flatten(val, name + "."))
        else:
            flat[name] = val
    return flat


def write_tables(sweep: Sweep, out: Path, status: dict) -> None:
    """OUT/summary.csv and OUT/statistics.csv from the cases finished so far (written atomically).
    The statistics of a figure run over the cases of a group where it is defined (not null)."""
    keys = list(dict.fromkeys(k for c in sweep.cases for k in {**sweep.common, **c.overrides}))
    rows = []
    for case in sweep.cases:
        row = {"case": case.name, "status": status.get(case.name, "pending"), "scene": case.scene}
        row.update({k: {**sweep.common, **case.overrides}.get(k, "") for k in keys})
        folder = out / case.name
        if complete(folder):
            row.update(flatten(json.loads((folder / "summary.json").read_text())))
        elif (folder / "failed.txt").is_file():
            row["message"] = (folder / "failed.txt").read_text().strip().replace("\n", ": ")
        rows.append(row)
    columns = list(dict.fromkeys(c for row in rows for c in row))
    atomic_csv(out / "summary.csv", columns, rows)
    tmp = out / "sweep.json.tmp"
    tmp.write_text(json.dumps({"overridden": keys, "cases": [c.name for c in sweep.cases]}, indent=1) + "\n")
    os.replace(tmp, out / "sweep.json")
    varied = [k for k in keys if k != "seed"]
    groups = {}
    for row in rows:
        if row["status"] == "done":
            groups.setdefault(tuple(str(row.get(k, "")) for k in ["scene", *varied]), []).append(row)
    stats = []
    for group_key, members in groups.items():
        entry = dict(zip(["scene", *varied], group_key))
        entry["cases"] = len(members)
        for col in columns:
            # over the members where the figure is defined (a preference is null where nothing broke)
            vals = [v for v in (m.get(col) for m in members) if v is not None]
            if col in keys or not vals or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                  for v in vals):
                continue
            mean = sum(vals) / len(vals)
            entry[f"{col}.mean"] = mean
            entry[f"{col}.std"] = (sum((v - mean) ** 2 for v in vals) / max(len(vals) - 1, 1)) ** 0.5
        stats.append(entry)
    atomic_csv(out / "statistics.csv", list(dict.fromkeys(c for s in stats for c in s)), stats)


def atomic_csv(path: Path, columns: list[str], rows: list[dict]) -> None:
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns, restval="")
        writer.writeheader()
        writer.writerows(rows)
    os.replace(tmp, path)
