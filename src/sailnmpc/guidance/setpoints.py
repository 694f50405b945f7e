"""Piecewise-constant set-point schedules (paper Sections 5.1.1 and 5.1.2; spec 6.1, 6.2).

A :class:`SetpointSchedule` is a :class:`sailnmpc.core.types.ReferenceSource` that returns
``Reference(u_d, psi_d)`` (mode 0) from a list of ``(t_s, u_mps, psi_rad)`` entries, each held
from its ``t_s`` on. Scenario 2 of the paper, for instance, is::

    SetpointSchedule([(0, 1.5, pi/2), (100, 1.0, pi/2), (200, 1.0, radians(50))])
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Sequence
from typing import Any

import numpy as np

from sailnmpc.core.types import CurrentSample, Reference, WindSample
from sailnmpc.guidance.trajectory import finite_triple


def _entry_values(item: Any, i: int) -> tuple[float, float, float]:
    t_s, u_mps, psi_rad = finite_triple(
        item, ("t_s", "u_mps", "psi_rad"), f"reference.schedule[{i}]"
    )
    return t_s, u_mps, psi_rad


class SetpointSchedule:
    """Surge-speed and heading set-points held piecewise constant in time.

    Parameters
    ----------
    entries : sequence of ``(t_s, u_mps, psi_rad)`` (or objects with those attributes): from
        time ``t_s`` (s) on, u_d = ``u_mps`` (m/s) and psi_d = ``psi_rad`` (rad, clockwise from
        north). Times must be finite and strictly increasing. If the first ``t_s`` is > 0 the
        first entry also applies before it (from the start).
    time_tol_s : an entry already applies at ``t_s - time_tol_s`` (s), which absorbs the
        rounding of sample times such as ``k * 0.1``.
    notices : one-line notes about the schedule (e.g. a heading replaced by a close-hauled
        one, :func:`sailnmpc.scenarios.guidance_build.setpoint_schedule`), kept as
        :attr:`notices` for the run's warnings.

    Raises
    ------
    ValueError
        Naming the offending field, e.g. ``reference.schedule[2].t_s``.
    """

    def __init__(
        self, entries: Sequence[Any], time_tol_s: float = 1e-9, notices: Sequence[str] = ()
    ) -> None:
        items = list(entries)
        if not items:
            raise ValueError("reference.schedule: at least one entry is required")
        values = [_entry_values(item, i) for i, item in enumerate(items)]
        for i in range(1, len(values)):
            if not values[i][0] > values[i - 1][0]:
                raise ValueError(
                    f"reference.schedule[{i}].t_s: times must be strictly increasing "
                    f"({values[i][0]!r} after {values[i - 1][0]!r})"
                )
        self.entries: tuple[tuple[float, float, float], ...] = tuple(values)
        self._times = tuple(v[0] - float(time_tol_s) for v in values)
        self._refs = tuple(Reference(u_mps=v[1], psi_rad=v[2]) for v in values)
        self.notices: tuple[str, ...] = tuple(notices)

    def reset(self) -> None:
        """Nothing to forget (stateless)."""

    def index(self, t: float) -> int:
        """Index of the entry active at time ``t`` (s)."""
        i = bisect_right(self._times, t) - 1
        return i if i > 0 else 0

    def __call__(
        self, t: float, state: np.ndarray, wind: WindSample, current: CurrentSample | None = None
    ) -> Reference:
        """The set-point active at ``t`` (mode 0; the guidance fields stay NaN)."""
        return self._refs[self.index(t)]
