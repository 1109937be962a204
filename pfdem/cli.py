"""The pfdem command line: argument parsing only; maps errors to exit statuses.

Exit status: 0 success, 2 bad scene or command line, 3 numerical instability,
1 anything else. PETSc options go after ``--``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from pfdem import __version__
from pfdem.errors import PfdemError, SceneError
from pfdem.parallel import stop_all_if_alone
from pfdem.partition import PARTITIONERS  # a plain tuple: importing it loads no PETSc

if TYPE_CHECKING:
    from collections.abc import Callable

    from mpi4py import MPI


class Parser(argparse.ArgumentParser):
    """argparse that raises SceneError (exit 2, one line) instead of printing usage and exiting."""

    def error(self, message: str) -> None:
        raise SceneError(f"{self.prog}: {message}")


def parser() -> argparse.ArgumentParser:
    p = Parser(prog="pfdem", description="Finite-discrete element simulation of blasting in polycrystalline rock.")
    p.add_argument("--version", action="version", version=f"pfdem {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)

    def scene_command(name: str, help_text: str, output: bool, restart: bool = False):
        c = sub.add_parser(name, help=help_text)
        c.add_argument("scene", nargs="?" if restart else None,
                       help="scene file (.toml) or preset name" + (" (with --restart: OUT/scene.toml if left out)"
                                                                    if restart else ""))
        c.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                       help="override one scene value, e.g. --set geometry.h_inner=0.4e-3 (repeatable)")
        c.add_argument("-q", "--quiet", action="store_true", help="print only errors")
        if output:
            c.add_argument("-o", "--output", required=not restart, metavar="OUT", help="output folder")
        if restart:
            c.add_argument("--restart", metavar="OUT", help="continue the run in OUT from its last checkpoint "
                           "(output.checkpoint_every); same scene, pfdem version and rank count")
        return c

    scene_command("scene", "print the fully resolved scene as TOML", output=False)
    mesh = scene_command("mesh", "build and partition the mesh; write OUT/mesh.xdmf", output=True)
    run = scene_command("run", "run one simulation; write the fields, histories and summary to OUT", output=True,
                        restart=True)
    run.epilog = "exit status 3: the simulation became numerically unstable"
    for c in (mesh, run):
        c.add_argument("--partitioner", default="metis", choices=PARTITIONERS,
                       help="metis (default), ptscotch or simple")
    sweep = sub.add_parser("sweep", help="run a parameter sweep: one pfdem run per case, a summary table")
    sweep.add_argument("sweep", help="sweep file (.toml) or sweep preset name (e.g. paper-sweep)")
    sweep.add_argument("-o", "--output", required=True, metavar="OUT", help="output folder (a sweep resumes in it)")
    sweep.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                       help="override one scene value in every case (repeatable)")
    sweep.add_argument("-q", "--quiet", action="store_true", help="print only errors")
    sweep.epilog = "exit status 1 when a case failed (the others still ran; see OUT/summary.csv)"
    plot = sub.add_parser("plot", help="PNG figures of a finished run (crack map, von Mises, gauges, energy) or sweep")
    plot.add_argument("output", metavar="OUT", help="the folder of a finished run or sweep")
    plot.add_argument("--times", default="3.4e-6,7.3e-6", metavar="T1,T2",
                      help="s, the times of the von Mises snapshots (the nearest frames)")
    plot.add_argument("-q", "--quiet", action="store_true", help="print only errors")
    bench = sub.add_parser("bench", help="benchmarks (measurements, not tests): accuracy, stability, speed")
    bench_sub = bench.add_subparsers(dest="benchmark", metavar="BENCHMARK", parser_class=Parser, required=True)

    def bench_command(name: str, help_text: str, options: dict):
        """A benchmark: ``-o OUT``, its comma-separated options (name -> (default, help)), ``-q``."""
        c = bench_sub.add_parser(name, help=help_text)
        c.add_argument("-o", "--output", required=True, metavar="OUT", help="output folder")
        for option, (default, help_option) in options.items():
            c.add_argument(option, default=default, help=help_option)
        c.add_argument("-q", "--quiet", action="store_true", help="print only errors")

    bench_command("accuracy", "run time against error: the elastic ring, the penalty, fracture observables", {
        "--families": ("ring,penalty,fracture", "comma-separated: ring, penalty, fracture"),
        "--sizes": ("1e-3,0.5e-3,0.25e-3,0.125e-3", "m, the ring's mesh sizes"),
        "--factors": ("1,3,10,20,30,100,300,1000", "the penalty family's stiffness factors"),
        "--seeds": ("1,2,3,4,5", "the fracture family's microstructure seeds"),
        "--models": ("intrinsic,extrinsic", "the fracture family's cohesive models")})
    bench_command("stability", "stress test: cfl, penalty stiffness, pressure, bad triangles, long runs", {
        "--families": ("cfl,stiffness,pressure,mesh,long", "comma-separated: cfl, stiffness, pressure, mesh, long"),
        "--long-end": ("1e-3", "s, the length of the long run")})
    bench_command("speed", "time-loop throughput by phase, memory, the roofline (medians)", {
        "--cases": ("paper,200k",
                    "comma-separated: paper, paper-adaptive, paper-nocontact, paper-full, paper-1us, 200k, 200k-full, "
                    "200k-fracture"),
        "--ranks": ("1,2", "comma-separated rank counts"),
        "--repeat": ("3", "runs per case and rank count (the median is reported)")})
    return p


def split_petsc_args(argv: list[str]) -> tuple[list[str], list[str]]:
    if "--" in argv:
        i = argv.index("--")
        return argv[:i], argv[i + 1 :]
    return argv, []


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ours, petsc_args = split_petsc_args(argv)
    rank = mpi_rank()
    try:
        args = parser().parse_args(ours)
        if args.command is None:
            parser().print_help()
            return 2
        return COMMANDS[args.command](args, petsc_args)
    except PfdemError as exc:
        stop_all_if_alone(exc)  # raised on this rank alone: printed here, every rank stopped
        if rank == 0:
            print(f"pfdem: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt as exc:
        stop_all_if_alone(exc)
        return 130
    except Exception as exc:
        stop_all_if_alone(exc)  # a bug on one rank must not leave the others waiting in a collective
        raise


def mpi_rank() -> int:
    """This process's rank when started by mpirun, without initialising MPI for serial commands."""
    import os

    for var in ("OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"):
        if var in os.environ:
            return int(os.environ[var])
    return 0


def init_petsc(petsc_args: list[str]) -> MPI.Comm:
    import petsc4py

    petsc4py.init(["pfdem"] + petsc_args)
    from mpi4py import MPI

    return MPI.COMM_WORLD


def cmd_scene(args: argparse.Namespace, petsc_args: list[str]) -> int:
    from pfdem.scene import load_scene, scene_to_toml, warnings

    scene = load_scene(args.scene, args.overrides)
    if mpi_rank() == 0:
        for w in ([] if args.quiet else warnings(scene)):
            print(f"pfdem: warning: {w}", file=sys.stderr)
        sys.stdout.write(scene_to_toml(scene))
    return 0


def prepare(args: argparse.Namespace, petsc_args: list[str], base_dir: str | None = None,
            before_mesh: Callable | None = None) -> tuple:
    """Scene, communicator, mesh (rank 0) and its distribution: what mesh and run share.
    ``base_dir``: where the scene's relative paths start (default: its folder);
    ``before_mesh(scene, comm)``: a check before anything is built."""
    from pfdem.scene import load_scene, warnings

    scene = load_scene(args.scene, args.overrides, base_dir)
    comm = init_petsc(petsc_args)
    if before_mesh is not None:
        before_mesh(scene, comm)
    if comm.rank == 0 and not args.quiet:
        for w in warnings(scene):
            print(f"pfdem: warning: {w}", file=sys.stderr)
    from pfdem.mesh import build_mesh
    from pfdem.partition import distribute
    from pfdem.solver.contact import ghost_layers

    t0 = time.perf_counter()
    mesh, error = None, None
    if comm.rank == 0:
        try:
            mesh = build_mesh(scene)
        except PfdemError as exc:
            error = exc
    error = comm.bcast(error, root=0)
    if error is not None:
        error.collective = True  # every rank raises it now
        raise error
    t_mesh = time.perf_counter() - t0
    part = distribute(mesh, comm, args.partitioner, overlap=ghost_layers(scene))
    t_part = time.perf_counter() - t0 - t_mesh
    return scene, comm, mesh, part, t_mesh, t_part


def speaker(quiet: bool, comm: MPI.Comm | None = None) -> Callable[..., None]:
    """print (flushed) unless quiet; under MPI on rank 0 only."""
    talks = not quiet and (comm is None or comm.rank == 0)
    return (lambda *a: print(*a, flush=True)) if talks else (lambda *a: None)


def cmd_mesh(args: argparse.Namespace, petsc_args: list[str]) -> int:
    from pfdem.output import write_scene
    from pfdem.output.xdmf import write_mesh
    from pfdem.stats import mesh_statistics, partition_statistics

    scene, comm, mesh, part, t_mesh, t_part = prepare(args, petsc_args)
    say = speaker(args.quiet, comm)
    out = Path(args.output)
    write_scene(out, scene, comm)
    xdmf = write_mesh(out, part, comm)
    lines = partition_statistics(part, comm)
    if comm.rank == 0:
        say(f"pfdem {__version__}: mesh of scene '{scene.name}' on {comm.size} rank(s)")
        for line in mesh_statistics(mesh) + lines:
            say("  " + line)
        say(f"  time: mesh {t_mesh:.2f} s, partition + distribute {t_part:.2f} s")
        say(f"  wrote {xdmf} (open in ParaView; cell fields grain, mineral, rank)")
    return 0


def cmd_run(args: argparse.Namespace, petsc_args: list[str]) -> int:
    from pfdem.output import checkpoint, run_monitors, write_scene
    from pfdem.output.summary import mesh_figures
    from pfdem.resources import return_free_memory
    from pfdem.solver.model import has_corner_nodes
    from pfdem.solver.stepper import Simulation

    t0 = time.perf_counter()
    out, saved, base_dir = restart_folder(args)
    stamp = None

    def stamped(scene, comm):  # before meshing: a refused restart builds and writes nothing
        nonlocal stamp
        stamp = checkpoint.stamp_for(scene, comm.size, args.partitioner)
        if saved is not None:
            checkpoint.check(saved, stamp, out)

    scene, comm, mesh, part, t_mesh, t_part = prepare(args, petsc_args, base_dir, stamped)
    say = speaker(args.quiet, comm)
    # Rank 0's serial mesh is read for the summary's figures only, and goes before the model is
    # built, with the free heap that meshing leaves behind.
    figures = mesh_figures(mesh, has_corner_nodes(scene)) if comm.rank == 0 else None
    del mesh
    return_free_memory()
    sim = Simulation(scene, part, comm)  # refuses a run over solver.max_steps: nothing written yet
    if saved is not None:  # read once; refused if of another build, before any output is opened
        tree, blocks = checkpoint.read(out, comm)
        checkpoint.check_state(tree, sim, out)
    else:
        write_scene(out, scene, comm)
    say(f"pfdem {__version__}: scene '{scene.name}' on {comm.size} rank(s): "
        f"{comm.allreduce(len(sim.model.owned_cells))} cells, dt = {sim.dt:.4g} s "
        f"(stable estimate {sim.dt_stable:.4g} s, cfl {scene.solver.cfl}), {sim.nsteps} steps to {scene.t_end:.4g} s"
        + (" at the first step (adaptive: re-estimated as the stiffness changes)" if sim.adaptive else ""))
    if sim.raised_edges:
        say(f"  {sim.raised_edges} cohesive edges use a penalty raised to K = t0^2 / G_min so that softening "
            "is possible")
    monitors = run_monitors(out, sim, say, figures, t0, stamp, resume=saved is not None)
    part.drop_plex()  # nor is the DMPlex (the free heap goes back at the loop's start: Simulation.run)
    if saved is not None:
        checkpoint.resume(tree, blocks, sim, monitors, out)
        say(f"  restarted from the checkpoint at t = {saved.t:.6g} s, step {saved.step}")
    timing = sim.run(monitors)
    summary = monitors[-1].written
    if comm.rank != 0:
        return 0
    say(f"  done: {timing['steps']} steps in {timing['stepping_time_s']:.2f} s "
        f"({summary['cell_steps_per_s']:.3g} cell-steps/s); broken edges {summary['fracture']['broken']}; "
        f"max |balance error| {summary['energy']['max_abs_balance_error']:.2e}")
    say(f"  wrote {out / 'fields.xdmf'} (open in ParaView), gauges.csv, energy.csv, load.csv, summary.json")
    return 0


def restart_folder(args: argparse.Namespace) -> tuple[Path, object, str | None]:
    """``pfdem run``'s output folder, the stamp of the checkpoint it restarts from (None for a new
    run) and the folder the scene's relative paths start from (the first run's, when the scene is
    OUT/scene.toml). Refuses a command line that names no scene or two folders (exit 2)."""
    if args.restart is None:
        if args.scene is None:
            raise SceneError("pfdem run: a scene is needed (a .toml file or a preset name), or --restart OUT")
        return Path(args.output), None, None
    from pfdem.output import checkpoint

    out = Path(args.restart)
    if args.output is not None and Path(args.output).resolve() != out.resolve():
        raise SceneError(f"pfdem run: -o {args.output} and --restart {args.restart} name two folders: a restart "
                         "continues the run in its own folder")
    saved = checkpoint.read_stamp(out)
    if args.scene is not None:
        return out, saved, None
    args.scene = str(out / "scene.toml")
    return out, saved, saved.base_dir


def cmd_sweep(args: argparse.Namespace, petsc_args: list[str]) -> int:
    from pfdem.errors import PfdemError as Failed
    from pfdem.sweep import read_sweep, run_sweep

    say = speaker(args.quiet)
    sweep = read_sweep(args.sweep, args.overrides)  # every case checked before anything is written
    say(f"pfdem {__version__}: sweep '{args.sweep}', {len(sweep.cases)} cases, {sweep.ranks} rank(s) each, "
        f"{sweep.parallel} at a time")
    status = run_sweep(sweep, Path(args.output), say)
    failed = sorted(name for name, s in status.items() if s != "done")
    say(f"  wrote {Path(args.output) / 'summary.csv'} and statistics.csv")
    if failed:
        raise Failed(f"{len(failed)} of {len(status)} sweep cases failed ({', '.join(failed)}); "
                     "see OUT/<case>/failed.txt")
    return 0


def cmd_plot(args: argparse.Namespace, petsc_args: list[str]) -> int:
    from pfdem.plot import plot_run, plot_sweep

    say = speaker(args.quiet)
    out = Path(args.output)
    if (out / "sweep.json").is_file() and (out / "summary.csv").is_file():
        for path in plot_sweep(out):
            say(f"  wrote {path}")
        return 0
    missing = [f for f in ("fields.h5", "fields.xdmf", "gauges.csv", "energy.csv") if not (out / f).is_file()]
    if missing:
        raise SceneError(f"pfdem plot: '{out}' is neither a finished run (missing {', '.join(missing)}) nor a sweep")
    try:
        times = [float(t) for t in args.times.split(",") if t.strip()]
    except ValueError:
        raise SceneError(f"--times = '{args.times}': expected comma-separated times in s, e.g. 3.4e-6,7.3e-6") from None
    for path in plot_run(out, times):
        say(f"  wrote {path}")
    return 0


def number_list(option: str, text: str, kind: type = float) -> list:
    """A comma-separated list of numbers from the command line, or one clear error naming the option."""
    try:
        values = [kind(v) for v in text.split(",") if v.strip()]
    except ValueError:
        values = []
    if not values or any(v <= 0 for v in values):
        raise SceneError(f"--{option} = '{text}': expected a comma-separated list of positive numbers")
    return values


def cmd_bench(args: argparse.Namespace, petsc_args: list[str]) -> int:
    say = speaker(args.quiet)
    if args.benchmark == "accuracy":
        from pfdem.bench import accuracy

        families = choices("families", args.families, ("ring", "penalty", "fracture"))
        models = choices("models", args.models, ("intrinsic", "extrinsic"))
        accuracy.run(Path(args.output), families, number_list("sizes", args.sizes),
                     number_list("factors", args.factors), number_list("seeds", args.seeds, int), say, models)
        say(f"  wrote {Path(args.output) / 'work_precision.csv'}")
    elif args.benchmark == "stability":
        from pfdem.bench import stability

        families = choices("families", args.families, ("cfl", "stiffness", "pressure", "mesh", "long"))
        stability.run(Path(args.output), families, number_list("long-end", args.long_end)[0], say)
        say(f"  wrote {Path(args.output) / 'stability.csv'}")
    elif args.benchmark == "speed":
        from pfdem.bench import speed
        from pfdem.bench.solver import CASES

        cases = choices("cases", args.cases, tuple(CASES))
        speed.run(Path(args.output), cases, number_list("ranks", args.ranks, int),
                  number_list("repeat", args.repeat, int)[0], say)
        say(f"  wrote {Path(args.output) / 'speed_summary.csv'}")
    return 0


def choices(option: str, text: str, allowed: tuple) -> list[str]:
    """A comma-separated selection from ``allowed``, or one clear error naming the option."""
    picked = [f.strip() for f in text.split(",") if f.strip()]
    if not picked or any(f not in allowed for f in picked):
        raise SceneError(f"--{option} = '{text}': expected a comma-separated list of {', '.join(allowed)}")
    return picked


COMMANDS = {"scene": cmd_scene, "mesh": cmd_mesh, "run": cmd_run, "sweep": cmd_sweep, "plot": cmd_plot,
            "bench": cmd_bench}

if __name__ == "__main__":
    raise SystemExit(main())
