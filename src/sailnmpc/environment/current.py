"""Water currents: constant, tidal (sinusoidal) and a CSV time series.

Convention (oceanographic): a current's direction is where the water flows **to**, in radians
clockwise from north (x north, y east) - the opposite of the wind's "from" - and the scenario
key is ``towards_deg`` so that nobody confuses the two. A current is uniform in space; every
model returns a :class:`~sailnmpc.core.types.CurrentSample` (velocity over ground, m/s north /
east) at a sample time, held over the control sample like the wind. How the boat feels it is
:mod:`sailnmpc.model.dynamics` (water forces on the velocity relative to the water, the
kinematics over ground, the apparent wind over ground).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, runtime_checkable

from sailnmpc.core.types import CurrentSample
from sailnmpc.environment.series import CsvSeries


@runtime_checkable
class CurrentModel(Protocol):
    """Anything that gives the current at time ``t`` (s)."""

    def at(self, t: float) -> CurrentSample:
        """Current at ``t``."""


def current_towards(speed_mps: float, towards_rad: float) -> CurrentSample:
    """The current of ``speed_mps`` flowing towards ``towards_rad`` (clockwise from north)."""
    return CurrentSample(speed_mps * math.cos(towards_rad), speed_mps * math.sin(towards_rad))


@dataclass(frozen=True)
class ConstantCurrent:
    """Steady current of ``speed_mps`` (m/s) flowing towards ``towards_rad``."""

    speed_mps: float = 0.0
    towards_rad: float = 0.0

    def at(self, t: float) -> CurrentSample:
        return current_towards(self.speed_mps, self.towards_rad)


@dataclass(frozen=True)
class TidalCurrent:
    """A tidal stream along one axis: ``c(t) = mean + amplitude cos(2 pi t / period + phase)``
    (m/s) towards ``towards_rad`` (a negative value flows the other way: the ebb).

    The default period is the principal lunar semi-diurnal tide M2, 12.42 h; phase 0 is the
    strongest flood at ``t = 0``.
    """

    amplitude_mps: float = 0.0
    towards_rad: float = 0.0
    period_s: float = 44714.0
    phase_rad: float = 0.0
    mean_mps: float = 0.0

    def __post_init__(self) -> None:
        if not self.period_s > 0.0:
            raise ValueError("current.period_s: must be > 0")

    def speed_at(self, t: float) -> float:
        """Signed speed (m/s) towards ``towards_rad`` at ``t`` (s)."""
        arg = 2.0 * math.pi * t / self.period_s + self.phase_rad
        return self.mean_mps + self.amplitude_mps * math.cos(arg)

    def at(self, t: float) -> CurrentSample:
        return current_towards(self.speed_at(t), self.towards_rad)


class CsvCurrent:
    """Current from a CSV time series with columns ``t_s, speed_mps, towards_deg``
    (:class:`~sailnmpc.environment.series.CsvSeries`; errors name ``current.file``)."""

    def __init__(self, path: Path, max_speed_mps: float = math.inf) -> None:
        self.series = CsvSeries(path, "current.file", "towards_deg", max_speed_mps)
        self.path = self.series.path

    def at(self, t: float) -> CurrentSample:
        return current_towards(*self.series.at(t))
