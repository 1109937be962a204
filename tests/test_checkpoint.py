"""The checkpoint's object graph (pfdem.output.checkpoint.Capture / Restore): what a restarted run
needs of the saved state is that it comes back to the last bit, with the same sharing — two
views of one array stay views of one memory block, an object held twice is restored once,
and the objects the new run has already built are written in place, so whatever holds a
reference to them sees the saved values."""

from __future__ import annotations

import io
import pickle

import numpy as np
import pytest

from pfdem.output.checkpoint import Capture, Restore, _PlainUnpickler

MODULES = (__name__,)


class Edges:
    """A stand-in for a state object: arrays, views of them, a counter, a shared neighbour."""

    not_checkpointed = ("handle",)

    def __init__(self, n: int):
        self.state = np.zeros((n, 3))
        self.damage = self.state[:, 0]  # a view of state
        self.opening = self.state[:, 1:]  # another view of state
        self.ids = np.arange(n, dtype=np.int32)
        self.broken = 0
        self.kinds = {"intragranular": 0, "grain_boundary": 0}
        self.handle = object()  # an open file, a communicator: not saved


class Model:
    def __init__(self, n: int):
        self.edges = Edges(n)
        self.also = self.edges  # the same object reached twice
        self.history = [1.0]
        self.comm = object()  # not a state object: kept as the new run made it
        self.step = np.int64(0)
        self.shape = (n, 3)


def roundtrip(saved_root, fresh_root):
    """Capture ``saved_root``, pickle it as the file does, restore it into ``fresh_root``."""
    cap = Capture(MODULES)
    tree = pickle.dumps(cap.value(saved_root), protocol=5)
    blocks = [b.copy() for b in cap.blocks]
    return Restore(blocks, MODULES).value(_PlainUnpickler(io.BytesIO(tree)).load(), fresh_root)


def advanced(n: int = 5) -> Model:
    m = Model(n)
    rng = np.random.default_rng(1)
    m.edges.state[:] = rng.random((n, 3))
    m.edges.ids[:] = rng.permutation(n)
    m.edges.broken = 3
    m.edges.kinds["grain_boundary"] = 2
    m.history += [2.0, 3.0]
    m.step = np.int64(1234)
    return m


def test_a_restored_graph_has_the_saved_values_to_the_last_bit():
    saved, fresh = advanced(), Model(5)
    fresh_edges, fresh_comm, fresh_kinds = fresh.edges, fresh.comm, fresh.edges.kinds
    out = roundtrip({"model": saved}, {"model": fresh})
    m = out["model"]
    assert m is fresh and m.edges is fresh_edges, "state objects are written in place"
    assert m.edges.kinds is fresh_kinds and m.edges.kinds == saved.edges.kinds
    assert np.array_equal(m.edges.state, saved.edges.state) and m.edges.state.dtype == np.float64
    assert np.array_equal(m.edges.ids, saved.edges.ids) and m.edges.ids.dtype == np.int32
    assert m.edges.broken == 3 and m.history == [1.0, 2.0, 3.0]
    assert m.step == 1234 and type(m.step) is np.int64 and m.shape == (5, 3)
    assert m.comm is fresh_comm, "what is not state stays as the new run built it"


def test_views_of_one_array_stay_views_and_a_shared_object_is_restored_once():
    out = roundtrip({"model": advanced()}, {"model": Model(5)})
    e = out["model"].edges
    assert out["model"].also is e
    e.state[2, 0] = 42.0
    e.state[3, 2] = -7.0
    assert e.damage[2] == 42.0 and e.opening[3, 1] == -7.0, "the views share the restored memory"
    assert all(a.flags.aligned and a.flags.writeable for a in (e.state, e.damage, e.opening, e.ids))


def test_attributes_a_class_does_not_checkpoint_are_left_as_the_new_run_has_them():
    fresh = Model(5)
    handle = fresh.edges.handle
    roundtrip({"model": advanced()}, {"model": fresh})
    assert fresh.edges.handle is handle


def test_a_checkpoint_names_no_class_to_load():
    """The tree is plain values: an unpickler that loads no class reads it, and refuses a file
    that would make it import (and run) anything."""
    with pytest.raises(pickle.UnpicklingError, match="plain values only"):
        _PlainUnpickler(io.BytesIO(pickle.dumps(Model(2)))).load()
    with pytest.raises(pickle.UnpicklingError):
        _PlainUnpickler(io.BytesIO(pickle.dumps(np.zeros(2)))).load()


def test_arrays_of_python_objects_are_refused():
    m = Model(2)
    m.edges.kinds = np.array([object(), object()])
    with pytest.raises(TypeError, match="Python objects"):
        Capture(MODULES).value(m)
