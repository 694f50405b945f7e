"""Wind models: constant, the paper's variable wind, and a CSV time series.

Convention (meteorological, spec [A1]): the wind direction is the direction the wind blows
**from**, in radians clockwise from north (x north, y east). A wind "from 0" blows from the
north towards the south. Every model returns a :class:`~sailnmpc.core.types.WindSample`
at a sample time; the simulator holds it over the control sample (zero-order hold).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np

from sailnmpc.core.types import WindSample
from sailnmpc.environment.series import CsvSeries


@runtime_checkable
class WindModel(Protocol):
    """Anything that gives the true wind at time ``t`` (s)."""

    def at(self, t: float) -> WindSample:
        """True wind at ``t``."""


@dataclass(frozen=True)
class ConstantWind:
    """Steady wind of ``speed_mps`` from ``from_rad``."""

    speed_mps: float = 12.0
    from_rad: float = 0.0

    def at(self, t: float) -> WindSample:
        return WindSample(self.speed_mps, self.from_rad)


class PaperVariableWind:
    """The paper's variable wind (Section 5.1.2, Table 4; spec 6.2 and [A24]).

    ``V(t) = V0 + A sin(2 pi f t) + a_v n_v`` and ``psi_tw(t) = psi0 + a_psi n_psi``, with
    ``n_v, n_psi ~ U(-1, 1)`` independent, drawn once per sample of ``sample_time_s`` and held.
    Paper values: V0 = 12 m/s, A = 1 m/s, f = 0.1 Hz (``sin(0.2 pi t)``), a_v = 1 m/s,
    a_psi = 5 deg. The draws for sample ``k`` depend only on ``(seed, k)``, so the wind is
    the same whatever order it is queried in.
    """

    _BLOCK = 4096

    def __init__(
        self,
        *,
        seed: int,
        speed_mps: float = 12.0,
        from_rad: float = 0.0,
        sample_time_s: float = 0.1,
        sine_amplitude_mps: float = 1.0,
        sine_frequency_hz: float = 0.1,
        speed_noise_mps: float = 1.0,
        direction_noise_rad: float = math.radians(5.0),
    ) -> None:
        if sample_time_s <= 0:
            raise ValueError("scenario.sample_time_s: must be > 0")
        self.seed = int(seed)
        self.speed_mps = speed_mps
        self.from_rad = from_rad
        self.sample_time_s = sample_time_s
        self.sine_amplitude_mps = sine_amplitude_mps
        self.sine_frequency_hz = sine_frequency_hz
        self.speed_noise_mps = speed_noise_mps
        self.direction_noise_rad = direction_noise_rad
        self._blocks: dict[int, np.ndarray] = {}

    def reseed(self, seed: int) -> None:
        """Draw the noise from ``seed`` from now on (the same as a new model with it)."""
        self.seed = int(seed)
        self._blocks.clear()

    def _noise(self, k: int) -> tuple[float, float]:
        block, offset = divmod(k, self._BLOCK)
        draws = self._blocks.get(block)
        if draws is None:
            rng = np.random.default_rng([self.seed, block])
            draws = rng.uniform(-1.0, 1.0, size=(self._BLOCK, 2))
            self._blocks[block] = draws
        return float(draws[offset, 0]), float(draws[offset, 1])

    def at(self, t: float) -> WindSample:
        k = max(0, math.floor(t / self.sample_time_s + 1e-9))
        t_k = k * self.sample_time_s
        n_v, n_psi = self._noise(k)
        speed = (
            self.speed_mps
            + self.sine_amplitude_mps * math.sin(2.0 * math.pi * self.sine_frequency_hz * t_k)
            + self.speed_noise_mps * n_v
        )
        return WindSample(max(0.0, speed), self.from_rad + self.direction_noise_rad * n_psi)


class CsvWind:
    """Wind from a CSV time series with columns ``t_s, speed_mps, from_deg``
    (:class:`~sailnmpc.environment.series.CsvSeries`: linear interpolation, the direction
    unwrapped, end values held; every error names ``wind.file``, the file and the row)."""

    def __init__(self, path: Path, max_speed_mps: float = math.inf) -> None:
        self.series = CsvSeries(path, "wind.file", "from_deg", max_speed_mps)
        self.path = self.series.path

    def at(self, t: float) -> WindSample:
        return WindSample(*self.series.at(t))
