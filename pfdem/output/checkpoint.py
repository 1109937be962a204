"""Checkpoints of a run and the restart from one: ``output.checkpoint_every``, ``pfdem run --restart OUT``.

A run's state is everything the time loop changes: the integrator's loop variables (u,
v_{n+1/2}, the works, the step and its segment), the model's edges and groups, contact's
candidate list, the active set, the step estimate, the stability check and the monitors'
counters and schedules. Rather than a list of fields kept by hand (which a new feature would
silently leave out), the checkpoint walks the object graph from the integrator and the
restartable monitors and saves every attribute of every pfdem object in it, except the
objects of the modules that hold only what the scene and the partition define
(:data:`CONSTANT_MODULES`), which the restarted run builds again from the same scene. What is
not a pfdem object, a container, a number or an array (an MPI communicator, a PETSc star
forest, a compiled kernel, an open file) is kept as the restarted run made it.

The restart builds the run again from its scene, exactly as the first run did (mesh,
partition, model), and then writes the saved state into it: every state object, list and
dict in place (what holds a reference to one sees the saved values), every array replaced
by the saved one. Arrays are saved as the memory block they view, so two views of one block
stay views of one block, and an object met twice is restored once. The state is restored to
the last bit, and the restarted run continues as the uninterrupted one would.

The file, ``OUT/checkpoint.h5``, is written collectively (parallel HDF5 on several ranks):
per rank ``rank{r}/tree`` (the object graph as plain Python values, pickled; only built-in
types, read back with an unpickler that loads no class) and ``rank{r}/buffers`` (the arrays'
bytes), and the stamp as attributes: pfdem's version, the resolved scene, the rank count,
the partitioner, the folder relative scene paths start from, and the time and step saved.
It is written under a temporary name and renamed once complete: a run killed while it
writes keeps the checkpoint before. A restart is refused (exit 2, nothing written) when the
stamp differs from the run asked for: another scene, version, rank count or partitioner; and
when the checkpoint lacks an attribute of the new run's state (written by another build of
the same version, before that attribute existed), which it would leave as the new run built
it, not as the killed run had it.
"""

from __future__ import annotations

import io
import os
import pickle
from dataclasses import dataclass
from importlib import import_module
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pfdem import __version__
from pfdem.errors import SceneError
from pfdem.solver.monitors import Every, Monitor, StepState, next_time

if TYPE_CHECKING:
    from mpi4py import MPI

    from pfdem.scene.schema import Scene
    from pfdem.solver.stepper import Simulation

FILE = "checkpoint.h5"
#: Whose objects are state: walked and saved attribute by attribute.
STATE_MODULES = ("pfdem.",)
#: pfdem modules whose objects the scene and the partition define: kept as the restarted run builds them.
CONSTANT_MODULES = ("pfdem.scene", "pfdem.partition", "pfdem.parallel", "pfdem.solver.exchange", "pfdem.laws.loads")
_KEEP = ("k",)
_MISSING = object()


def _is_state(obj: object, modules: tuple[str, ...]) -> bool:
    mod = type(obj).__module__
    return mod.startswith(modules) and not mod.startswith(CONSTANT_MODULES)


def _attribute_names(obj: object) -> list[str]:
    """The attributes of a state object a checkpoint saves: every one but those its class names
    in ``not_checkpointed`` (e.g. open files the object opens again in its own ``resume``)."""
    names = list(getattr(obj, "__dict__", {}))
    for cls in type(obj).__mro__:
        names += [s for s in getattr(cls, "__slots__", ()) if s not in ("__dict__", "__weakref__")]
    skip = getattr(type(obj), "not_checkpointed", ())
    return [n for n in names if hasattr(obj, n) and n not in skip]


def _outermost(a: np.ndarray) -> np.ndarray:
    """The array that owns the memory ``a`` views (a itself when it owns it)."""
    base = a
    while isinstance(base.base, np.ndarray):
        base = base.base
    return base


class Capture:
    """An object graph as plain Python values (tuples tagged by kind) and the arrays' memory blocks.

    Tags: ``("o", id, module, class, {attribute: value})`` a state object, ``("r", id)`` one
    met before, ``("l"|"d"|"S", id, items)`` list, dict (key-value pairs), set, ``("t", items)``
    tuple, ``("a", block, offset, shape, strides, dtype)`` an array viewing a saved block,
    ``("s", dtype, bytes)`` a numpy scalar, ``("y", dtype)`` a dtype, ``("k",)`` kept as the
    restarted run has it; built-in scalars as themselves.
    """

    def __init__(self, modules: tuple[str, ...] = STATE_MODULES):
        self.modules = modules
        self.memo: dict[int, int] = {}
        self.alive: list = []  # keeps the objects met alive, so that their ids stay unique
        self.blocks: list[np.ndarray] = []  # the saved memory blocks, as uint8
        self.block_of: dict[int, int] = {}

    def _seen(self, obj: object) -> tuple | int:
        key = id(obj)
        if key in self.memo:
            return ("r", self.memo[key])
        self.memo[key] = len(self.memo)
        self.alive.append(obj)
        return self.memo[key]

    def _array(self, a: np.ndarray) -> tuple:
        if a.dtype.hasobject:
            raise TypeError("an array of Python objects cannot be checkpointed")
        base = _outermost(a)
        if not (base.flags.c_contiguous or base.flags.f_contiguous):
            base = a = np.ascontiguousarray(a)  # memory not owned by numpy: saved as a copy
        if id(base) not in self.block_of:
            memory = base if base.flags.c_contiguous else base.T
            self.block_of[id(base)] = len(self.blocks)
            self.blocks.append(memory.reshape(-1).view(np.uint8))
            self.alive.append(base)
        offset = a.__array_interface__["data"][0] - base.__array_interface__["data"][0]
        return ("a", self.block_of[id(base)], offset, a.shape, a.strides, a.dtype.str)

    def value(self, x: object) -> object:
        if x is None or isinstance(x, (bool, int, float, complex, str, bytes)):
            return x
        if isinstance(x, np.ndarray):
            seen = self._seen(x)
            return seen if isinstance(seen, tuple) else ("A", seen, self._array(x))
        if isinstance(x, np.generic):
            return ("s", x.dtype.str, x.tobytes())
        if isinstance(x, np.dtype):
            return ("y", x.str)
        if type(x) is tuple:
            return ("t", [self.value(v) for v in x])
        if type(x) in (list, dict, set) or _is_state(x, self.modules):
            seen = self._seen(x)
            if isinstance(seen, tuple):
                return seen
            if type(x) is list:
                return ("l", seen, [self.value(v) for v in x])
            if type(x) is dict:
                return ("d", seen, [(self.value(k), self.value(v)) for k, v in x.items()])
            if type(x) is set:
                return ("S", seen, [self.value(v) for v in x])
            return ("o", seen, type(x).__module__, type(x).__qualname__, self._attributes(x))
        return _KEEP

    def _attributes(self, obj: object) -> dict:
        return {n: self.value(getattr(obj, n)) for n in _attribute_names(obj)}


class Restore:
    """The inverse of :class:`Capture`, into an existing object graph (module docstring)."""

    def __init__(self, blocks: list[np.ndarray], modules: tuple[str, ...] = STATE_MODULES):
        self.blocks, self.modules = blocks, modules
        self.made: dict[int, object] = {}

    def value(self, enc: object, fresh: object = _MISSING) -> object:
        """The object ``enc`` describes, written into ``fresh`` (what the new run has there) where
        it can be."""
        if not isinstance(enc, tuple):
            return enc
        tag = enc[0]
        if tag == "k":
            if fresh is _MISSING:
                raise ValueError("the checkpoint keeps an object the restarted run does not have")
            return fresh
        if tag == "r":
            return self.made[enc[1]]
        if tag == "s":
            return np.frombuffer(enc[2], np.dtype(enc[1]))[0]
        if tag == "y":
            return np.dtype(enc[1])
        if tag == "t":
            items = fresh if type(fresh) is tuple and len(fresh) == len(enc[1]) else ()
            return tuple(self.value(v, items[i] if items else _MISSING) for i, v in enumerate(enc[1]))
        if tag == "A":
            self.made[enc[1]] = saved = self._array(enc[2])
            return saved
        if tag == "l":
            out = fresh if type(fresh) is list else []
            self.made[enc[1]] = out
            items = [self.value(v, out[i] if i < len(out) else _MISSING) for i, v in enumerate(enc[2])]
            out[:] = items
            return out
        if tag == "d":
            out = fresh if type(fresh) is dict else {}
            self.made[enc[1]] = out
            items = {}
            for k, v in enc[2]:
                key = self.value(k)
                items[key] = self.value(v, out.get(key, _MISSING))
            out.clear()
            out.update(items)
            return out
        if tag == "S":
            out = fresh if type(fresh) is set else set()
            self.made[enc[1]] = out
            items = {self.value(v) for v in enc[2]}
            out.clear()
            out.update(items)
            return out
        if tag == "o":
            _, key, module, qualname, attributes = enc
            cls = _class(module, qualname, self.modules)
            obj = fresh if type(fresh) is cls else cls.__new__(cls)
            self.made[key] = obj
            for name, v in attributes.items():
                current = getattr(obj, name, _MISSING)
                object.__setattr__(obj, name, self.value(v, current))
            return obj
        raise ValueError(f"unknown checkpoint entry {tag!r}")

    def _array(self, enc: tuple) -> np.ndarray:
        _, block, offset, shape, strides, dtype = enc
        return np.ndarray(shape, np.dtype(dtype), buffer=self.blocks[block], offset=offset, strides=strides)


def _class(module: str, qualname: str, modules: tuple[str, ...]) -> type:
    if not module.startswith(modules) or module.startswith(CONSTANT_MODULES):
        raise ValueError(f"the checkpoint names a class outside the run's state: {module}.{qualname}")
    obj = import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


class _PlainUnpickler(pickle.Unpickler):
    """Loads built-in values only: a checkpoint names no class to import."""

    def find_class(self, module: str, name: str) -> type:
        raise pickle.UnpicklingError(f"a checkpoint holds plain values only, not {module}.{name}")


# ---------------------------------------------------------------------------- the file
@dataclass
class Stamp:
    """What a checkpoint was written by and for: the run it may continue."""

    pfdem_version: str
    scene: str  # the resolved scene, as TOML
    ranks: int
    partitioner: str
    base_dir: str  # the folder relative scene paths start from
    t: float = 0.0
    step: int = 0


def stamp_for(scene: Scene, ranks: int, partitioner: str) -> Stamp:
    from pfdem.scene import scene_to_toml

    return Stamp(__version__, scene_to_toml(scene), ranks, partitioner, str(Path(scene.base_dir).resolve()))


def write(out: Path, comm: MPI.Comm, stamp: Stamp, root: dict, modules: tuple[str, ...] = STATE_MODULES) -> None:
    """OUT/checkpoint.h5 of the state reachable from ``root`` (collective)."""
    from pfdem.output.xdmf import open_h5

    cap = Capture(modules)
    tree = np.frombuffer(pickle.dumps(cap.value(root), protocol=5), np.uint8)
    sizes = np.array([len(tree)] + [len(b) for b in cap.blocks], np.int64)
    every = comm.allgather(sizes) if comm.size > 1 else [sizes]
    tmp = out / (FILE + ".tmp")
    f = open_h5(tmp, comm)
    try:
        for r, s in enumerate(every):
            f.create_dataset(f"rank{r}/sizes", (len(s),), np.int64)
            f.create_dataset(f"rank{r}/tree", (int(s[0]),), np.uint8)
            f.create_dataset(f"rank{r}/buffers", (int(s[1:].sum()),), np.uint8)
        me = f"rank{comm.rank}"
        f[f"{me}/sizes"][:] = sizes
        f[f"{me}/tree"][:] = tree
        start = 0
        for b in cap.blocks:
            if len(b):
                f[f"{me}/buffers"][start : start + len(b)] = b
            start += len(b)
        for name, value in vars(stamp).items():
            f.attrs[name] = value
    finally:
        f.close()
    if comm.size > 1:
        comm.Barrier()
    if comm.rank == 0:
        os.replace(tmp, out / FILE)


def read_stamp(out: Path) -> Stamp:
    """The stamp of OUT's checkpoint, or a clear refusal naming what is missing (exit 2)."""
    import h5py

    path = out / FILE
    if not path.is_file():
        raise SceneError(f"--restart {out}: no checkpoint in '{out}' (write one with output.checkpoint_every > 0)")
    try:
        with h5py.File(path, "r", locking=False) as f:
            a = f.attrs
            return Stamp(*(a[k].item() if hasattr(a[k], "item") else a[k] for k in
                           ("pfdem_version", "scene", "ranks", "partitioner", "base_dir", "t", "step")))
    except (OSError, KeyError) as exc:
        raise SceneError(f"--restart {out}: '{path}' is not a pfdem checkpoint ({exc})") from None


def check(saved: Stamp, wanted: Stamp, out: Path) -> None:
    """Refuses a restart the checkpoint was not written for (SceneError: exit 2, one line)."""
    if saved.pfdem_version != wanted.pfdem_version:
        raise SceneError(f"--restart {out}: the checkpoint was written by pfdem {saved.pfdem_version}, this is "
                         f"pfdem {wanted.pfdem_version}")
    if saved.ranks != wanted.ranks:
        raise SceneError(f"--restart {out}: the checkpoint was written on {saved.ranks} rank(s), this run has "
                         f"{wanted.ranks}: restart on {saved.ranks}")
    if saved.partitioner != wanted.partitioner:
        raise SceneError(f"--restart {out}: the checkpoint was written with --partitioner {saved.partitioner}, "
                         f"not {wanted.partitioner}")
    if saved.scene != wanted.scene:
        import difflib

        diff = [d for d in difflib.unified_diff(saved.scene.splitlines(), wanted.scene.splitlines(), lineterm="", n=0)
                if d[:1] in "+-" and d[:3] not in ("+++", "---")]
        raise SceneError(f"--restart {out}: the checkpoint is of another scene (checkpoint / this run: "
                         f"{'; '.join(diff[:4])})")


def read(out: Path, comm: MPI.Comm) -> tuple[object, list[np.ndarray]]:
    """This rank's saved tree and memory blocks."""
    import h5py

    kw = {"driver": "mpio", "comm": comm} if comm.size > 1 else {}
    with h5py.File(out / FILE, "r", locking=False, **kw) as f:
        me = f"rank{comm.rank}"
        sizes = f[f"{me}/sizes"][:]
        tree = _PlainUnpickler(io.BytesIO(f[f"{me}/tree"][:].tobytes())).load()
        buffers = f[f"{me}/buffers"][:]
    ends = np.cumsum(sizes[1:])
    # Each block copied into memory of its own: aligned for any dtype, as the saved block was.
    blocks = [buffers[e - n : e].copy() for e, n in zip(ends, sizes[1:])]
    return tree, blocks


def restore(tree: object, blocks: list[np.ndarray], root: dict, modules: tuple[str, ...] = STATE_MODULES) -> dict:
    """Writes the saved state into ``root``'s objects (module docstring); returns the restored root."""
    return Restore(blocks, modules).value(tree, root)


def _state_attributes(root: object, modules: tuple[str, ...] = STATE_MODULES) -> dict[str, set[str]]:
    """{class: the attributes a checkpoint saves} of the live state objects reachable from root,
    walked as :class:`Capture` walks them (arrays and other values not entered)."""
    found: dict[str, set[str]] = {}
    seen: set[int] = set()
    todo = [root]
    while todo:
        x = todo.pop()
        if id(x) in seen:
            continue
        seen.add(id(x))
        if type(x) in (list, tuple, set):
            todo += list(x)
        elif type(x) is dict:
            todo += list(x.values())
        elif _is_state(x, modules):
            names = _attribute_names(x)
            found.setdefault(type(x).__qualname__, set()).update(names)
            todo += [getattr(x, n) for n in names]
    return found


def _saved_attributes(enc: object) -> dict[str, set[str]]:
    """{class: the attributes saved} of every object in an encoded tree."""
    found: dict[str, set[str]] = {}
    todo = [enc]
    while todo:
        x = todo.pop()
        if type(x) is tuple and x and x[0] == "o":
            _, _, _, qualname, attributes = x
            found.setdefault(qualname, set()).update(attributes)
            todo += list(attributes.values())
        elif type(x) in (tuple, list):
            todo += list(x)
    return found


def check_state(tree: object, sim: Simulation, out: Path) -> None:
    """Refuses (exit 2, before any output is opened) a checkpoint, OUT's saved ``tree`` from
    :func:`read`, that lacks an attribute of the new run's state: written by another build of
    this version, before the attribute existed, it would leave it as the new run built it, not
    as the killed run had it. Collective."""
    saved = _saved_attributes(tree)
    missing = sorted(f"{cls}.{n}" for cls, names in _state_attributes(sim).items() if cls in saved
                     for n in names - saved[cls])
    if sim.comm.size > 1:  # decided together: a rank that refused alone would leave the others waiting
        missing = sorted(set().union(*sim.comm.allgather(missing)))
    if missing:
        raise SceneError(f"--restart {out}: the checkpoint was written by another build of pfdem {__version__}, "
                         f"whose state lacks {', '.join(missing[:4])}: run the scene again from the start")


# ------------------------------------------------------------------------ in a run
def saved_monitors(monitors: list[Monitor]) -> list[Monitor]:
    """The monitors whose state a checkpoint holds, in the order it saves and restores them."""
    return [mon for mon in monitors if mon.restartable]


class Checkpoints(Monitor):
    """Writes OUT/checkpoint.h5 every ``output.checkpoint_every`` of simulated time (not at the last
    step: the run is complete then). Due steps form u and v at the step's end; the integrator
    saves after the step is complete (its size re-estimated too), through :meth:`save`."""

    writes = True
    restartable = False  # its schedule is its own: the restarted run's starts from the saved time
    saves_run = True

    def __init__(self, out: Path, sim: Simulation, stamp: Stamp, monitors: list[Monitor]):
        self.out, self.stamp, self.monitors = out, stamp, monitors
        self.schedule = Every(sim.scene.output.checkpoint_every, zero_is_each_step=False)
        self.pending = False

    def start(self, state: StepState) -> None:
        pass

    def resume(self, state: StepState) -> None:
        self.schedule.next = next_time(state.t, self.schedule.every, state.dt)  # the next after the saved one

    def due(self, step: int, t: float, dt: float, last: bool) -> bool:
        return self.schedule.due(t, dt, last) and not last

    def __call__(self, state: StepState) -> None:
        self.pending = True

    def save(self, sim: Simulation, loop: dict) -> None:
        """The checkpoint of ``sim`` and the restartable monitors after the step to ``loop["t"]``."""
        self.pending = False
        monitors = saved_monitors(self.monitors)
        for mon in monitors:
            mon.before_checkpoint()
        stamp = Stamp(**{**vars(self.stamp), "t": float(loop["t"]), "step": int(loop["n"])})
        write(self.out, sim.comm, stamp, {"sim": sim, "monitors": monitors, "loop": loop})


def resume(tree: object, blocks: list[np.ndarray], sim: Simulation, monitors: list[Monitor], out: Path) -> None:
    """Puts OUT's checkpoint, as :func:`read` gave it, into the newly built ``sim`` and ``monitors``
    (collective): their state in place, the loop's variables in ``sim.resume_loop`` for
    :meth:`Simulation.run`."""
    restartable = saved_monitors(monitors)
    root = restore(tree, blocks, {"sim": sim, "monitors": restartable, "loop": {}})
    if [type(m) for m in root["monitors"]] != [type(m) for m in restartable]:
        raise SceneError(f"--restart {out}: the checkpoint's monitors differ from this run's")
    sim.resume_loop = root["loop"]
