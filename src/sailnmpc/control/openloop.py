"""Open-loop controller: fixed or scheduled sail and rudder angles."""

from __future__ import annotations

import bisect
from collections.abc import Sequence

import numpy as np

from sailnmpc.core.state import S
from sailnmpc.core.types import Command, CurrentSample, Reference, WindSample, rate_towards
from sailnmpc.model.params import Limits


class OpenLoopController:
    """Slews the actuators (at their rate limit) to scheduled angles.

    Parameters
    ----------
    schedule : sequence of (t_s, sail_rad, rudder_rad)
        Target angles held from each ``t_s`` on (sorted by time; the first entry also
        applies before its time).
    limits : Limits
        Rate limits used to convert angle targets to rates.
    sample_time_s : float
        Control sample (s).
    """

    def __init__(
        self, schedule: Sequence[tuple[float, float, float]], limits: Limits, sample_time_s: float
    ) -> None:
        if not schedule:
            raise ValueError("controller.schedule: needs at least one entry")
        self._times = [float(e[0]) for e in schedule]
        self._targets = [(float(e[1]), float(e[2])) for e in schedule]
        self._limits = limits
        self._dt = sample_time_s

    def reset(self) -> None:
        """Stateless: nothing to reset."""

    def __call__(
        self,
        t: float,
        state: np.ndarray,
        ref: Reference,
        wind: WindSample,
        current: CurrentSample | None = None,
    ) -> Command:
        i = max(0, bisect.bisect_right(self._times, t + 1e-9) - 1)
        sail, rudder = self._targets[i]
        lim = self._limits
        rates = np.array(
            [
                rate_towards(sail, state[S.DS], lim.sail_rate_max_radps, self._dt),
                rate_towards(rudder, state[S.DR], lim.rudder_rate_max_radps, self._dt),
            ]
        )
        return Command(rates)
