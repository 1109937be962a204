"""Compiled (numba) time-stepping kernels, one module per law of the method.

- :mod:`~pfdem.solver.kernels.bulk`: the CST, its forces, strain energy and stiffness rows;
- :mod:`~pfdem.solver.kernels.cohesive`: the edge pass (damage, per-point forces) and its energy;
- :mod:`~pfdem.solver.kernels.extrinsic`: the extrinsic edges' check, insertion, forces and vertex groups;
- :mod:`~pfdem.solver.kernels.integrate`: the cell pass fused with the kick and the drift;
- :mod:`~pfdem.solver.kernels.contact`: the contact pairs' forces and friction;
- :mod:`~pfdem.solver.kernels.borehole`: the wall pressure, its work and the hole's area;
- :mod:`~pfdem.solver.kernels.arrays`: compile options and array helpers.

They compute exactly the equations of :mod:`pfdem.laws`, whose scalar functions they inline.
"""

from __future__ import annotations

import numpy as np

from pfdem.solver.kernels.bulk import bulk_forces
from pfdem.solver.kernels.extrinsic import insertion_states


def warm_up() -> None:
    """Compile (or load from the cache) the kernels that first run inside the time loop, on tiny
    problems: the bulk kernel of the damping forces and the extrinsic edges' insertion; the force
    kernels first run at step 0, before the loop's clock, and contact warms its own kernel up
    (:meth:`pfdem.solver.contact.Contact.warm_up`)."""
    u = np.zeros((6, 2))
    f = np.zeros((6, 2))
    nodes = np.arange(6).reshape(2, 3)
    grad = np.ones((2, 3, 2))
    one = np.ones(2)
    bulk_forces(u, nodes, np.arange(2), grad, one, one, one, False, f)
    none = np.zeros(0, np.int64)
    insertion_states(none, np.zeros((0, 4)), np.zeros(0, np.int8), np.ones((2, 5)), np.zeros(0), np.zeros((0, 2)),
                     np.zeros((0, 2)))
