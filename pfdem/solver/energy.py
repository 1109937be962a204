"""The energy account of a run (J per m of thickness), reduced over all ranks.

* external work W = sum over steps of (f_ext_n + f_ext_{n+1})/2 . (u_{n+1} - u_n);
* kinetic K = 1/2 sum m v^2 with v_n = v_{n-1/2} + dt/2 a_n, strain U = 1/2 sum A s:e;
* cohesive_elastic C = sum w psi, the springs' stored energy,
  psi = ((1 - D [d_n > 0]) K_n d_n^2 + (1 - D) K_s d_s^2) / 2;
* dissipated D = sum w psi_0 dD over the steps (psi_0 at the step's mid-separation),
  psi_0 = (K_n <d_n>^2 + K_s d_s^2)/2 the undamaged tensile energy (the rate -dpsi/dD dD of
  a damage model: never negative, and exactly G per unit area for a complete failure), plus
  the work of viscous damping;
* contact: the penalty energy of the acting contact springs is held in C (``contact_elastic``
  alone) and the friction work in D (``contact`` alone);
* balance_error = (W - K - U - C - D) / max(W, tiny); with an initial velocity (programmatic
  use) its kinetic energy K_0 joins W: (W + K_0 - K - U - C - D) / (W + K_0).

Each rank sums its owned cells, owned edges and advanced nodes, so one reduction counts each
part once; the totals agree between rank counts to round-off.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from mpi4py import MPI

if TYPE_CHECKING:
    from pfdem.solver.contact import Contact
    from pfdem.solver.model import Model

TINY = 1e-30


@dataclass(frozen=True)
class Energies:
    """The global energies at one step (module docstring)."""

    kinetic: float
    strain: float
    cohesive_elastic: float  # the contact penalty's included
    dissipated: float  # the friction work included
    external_work: float
    contact_elastic: float
    contact: float  # friction work
    initial: float  # K_0, the kinetic energy given at t = 0

    @property
    def held(self) -> float:
        """K + U + C."""
        return self.kinetic + self.strain + self.cohesive_elastic

    @property
    def supplied(self) -> float:
        """W + K_0."""
        return self.external_work + self.initial

    @property
    def balance_error(self) -> float:
        """(W + K_0 - K - U - C - D) / max(|W + K_0|, tiny)."""
        supplied = self.supplied
        return (supplied - self.kinetic - self.strain - self.cohesive_elastic - self.dissipated) / max(abs(supplied),
                                                                                                       TINY)


def reduce_energies(model: Model, contact: Contact, comm: MPI.Comm, u: np.ndarray, v: np.ndarray, work: float,
                    dissipated: float, friction: float, initial: float | None) -> Energies:
    """The global energies from this rank's shares, in one reduction (none on one rank). ``work``,
    ``dissipated`` and ``friction`` are this rank's sums so far; ``initial`` is K_0, or None at
    t = 0, where it is the energy held now."""
    kinetic = model.kinetic_energy(v)
    strain_e = model.strain_energy(u)
    coh_e = model.edges.energy()
    penalty = contact.potential if contact.on else 0.0
    local = np.array([kinetic, strain_e, coh_e + penalty, dissipated + friction, work, penalty, friction])
    total = comm.allreduce(local, op=MPI.SUM) if comm.size > 1 else local
    kinetic, strain_e, coh_e, dissipated, work, penalty, friction = (float(x) for x in total)
    if initial is None:
        initial = kinetic + strain_e + coh_e
    return Energies(kinetic, strain_e, coh_e, dissipated, work, penalty, friction, initial)
