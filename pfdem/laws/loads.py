"""Borehole pressure histories, chosen by name (``explosive.load``).

Each load is a callable ``pressure(t, volume_ratio)`` in Pa, with ``volume_ratio`` the
current borehole area over its initial area.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np

from pfdem.errors import SceneError
from pfdem.laws.jwl import isentrope, jwl_pressure

if TYPE_CHECKING:
    from collections.abc import Callable

LOADS: dict[str, type] = {}


class Explosive(Protocol):
    """The explosive's parameters a load reads (the scene's ``[explosive]`` table, SI units)."""

    load: str
    A: float
    B: float
    R1: float
    R2: float
    omega: float
    E0: float
    initial_pressure: float
    rise_time: float
    peak_pressure: float
    decay_time: float
    file: str


def register(name: str) -> Callable[[type], type]:
    def wrap(cls):
        LOADS[name] = cls
        cls.name = name
        return cls

    return wrap


def make_load(explosive: Explosive, base_dir: str = ".") -> Callable[[float, float], float]:
    """The load named by ``explosive.load``."""
    if explosive.load not in LOADS:
        raise SceneError(f"explosive.load = \"{explosive.load}\": expected one of {', '.join(LOADS)}")
    return LOADS[explosive.load](explosive, base_dir)


def ramp(t: float, rise_time: float) -> float:
    """min(t / rise_time, 1)."""
    return min(t / rise_time, 1.0)


@register("jwl")
class JWLLoad:
    """p = min(t / rise_time, 1) * p_s(v1 * A / A0): the products' isentrope p_s through
    (v = 1, e = E0), entered at the relative volume v1 where p_s(v1) = initial_pressure
    (the products have filled the hole), followed as the hole grows."""

    uses_volume = True

    def __init__(self, e: Explosive, base_dir: str = "."):
        self.rise_time = e.rise_time
        self.isentrope = isentrope(e.A, e.B, e.R1, e.R2, e.omega, e.E0)
        self.v1 = self.isentrope.volume_at(e.initial_pressure)

    def __call__(self, t: float, volume_ratio: float) -> float:
        return ramp(t, self.rise_time) * float(self.isentrope.pressure(self.v1 * volume_ratio))


@register("pulse")
class PulseLoad:
    """p = peak t / rise_time for t < rise_time, then peak exp(-(t - rise_time) / decay_time)."""

    uses_volume = False

    def __init__(self, e: Explosive, base_dir: str = "."):
        self.peak, self.rise, self.decay = e.peak_pressure, e.rise_time, e.decay_time

    def __call__(self, t: float, volume_ratio: float = 1.0) -> float:
        if t < self.rise:
            return self.peak * t / self.rise
        return self.peak * float(np.exp(-(t - self.rise) / self.decay))


@register("table")
class TableLoad:
    """p(t) linearly interpolated in a CSV with columns t,p (header optional); 0 after the last row."""

    uses_volume = False

    def __init__(self, e: Explosive, base_dir: str = "."):
        path = Path(e.file) if Path(e.file).is_absolute() else Path(base_dir) / e.file
        try:
            rows = [r.split(",")[:2] for r in path.read_text().splitlines() if r.strip()]
            if rows and not all(is_float(x) for x in rows[0]):
                rows = rows[1:]  # a header line
            data = np.array([[float(x) for x in r] for r in rows])
        except (OSError, ValueError, IndexError) as exc:
            raise SceneError(f"explosive.file = \"{e.file}\": expected a CSV with columns t,p ({exc})") from None
        if data.ndim != 2 or len(data) < 2 or np.any(np.diff(data[:, 0]) <= 0):
            raise SceneError(f"explosive.file = \"{e.file}\": needs at least two rows with increasing t")
        self.t, self.p = data[:, 0], data[:, 1]

    def __call__(self, t: float, volume_ratio: float = 1.0) -> float:
        if t > self.t[-1]:
            return 0.0
        return float(np.interp(t, self.t, self.p))


def is_float(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


@register("none")
class NoLoad:
    uses_volume = False

    def __init__(self, e: Explosive, base_dir: str = "."):
        pass

    def __call__(self, t: float, volume_ratio: float = 1.0) -> float:
        return 0.0


def explosion_pressure(e: Explosive) -> float:
    """The constant-volume explosion pressure p(1, E0), Pa."""
    return float(jwl_pressure(1.0, e.E0, e.A, e.B, e.R1, e.R2, e.omega))
