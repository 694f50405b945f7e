"""Warnings about a valid scenario that asks for something the boat cannot do.

Errors (the schema) stop a run before it starts; these only warn: the run goes ahead, the CLI
prints one line per warning on stderr and ``summary.json`` records them (``warnings``, one
line each; ``unsailable``, one entry per target). The controller then does the best sailable
thing (issue 14).

The one detector of an unsailable set-point: a heading inside the no-go zone of the wind's
mean direction over the set-point's phase (``|wrap(psi_d - psi_tw)| < limits.no_go_half_deg``,
paper Table 1, spec [A2]). The set-point schedule the run sails
(:func:`sailnmpc.scenarios.guidance_build.setpoint_schedule`) and the run's warnings
(:func:`sailnmpc.api.run_warnings`) both take its entries.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from sailnmpc.core.angles import in_no_go
from sailnmpc.core.types import WindSample
from sailnmpc.environment.wind import WindModel
from sailnmpc.guidance.feasible import close_hauled
from sailnmpc.scenarios import schema


def mean_wind(
    scen: schema.Scenario, wind: WindModel | None, t0_s: float, t1_s: float
) -> WindSample:
    """The mean wind over ``[t0_s, t1_s]``: the ``[wind]`` table's speed and direction for
    constant and paper-variable wind (their noise and sine have zero mean), else the CSV
    series ``wind`` sampled every second (speed averaged, direction as a circular mean; NaN
    without the model)."""
    w = scen.wind
    if isinstance(w, schema.ConstantWindSection | schema.PaperWindSection):
        return WindSample(w.speed_mps, math.radians(w.from_deg))
    if wind is None:
        return WindSample(math.nan, math.nan)
    times = np.arange(t0_s, max(t1_s, t0_s) + 1e-9, 1.0)
    samples = [wind.at(float(t)) for t in times]
    c = sum(math.cos(x.from_rad) for x in samples)
    s = sum(math.sin(x.from_rad) for x in samples)
    return WindSample(float(np.mean([x.speed_mps for x in samples])), math.atan2(s, c))


@dataclass(frozen=True)
class UnsailableSetpoint:
    """A set-point heading inside the no-go zone of its phase's mean wind.

    Attributes
    ----------
    index : int
        Its position in ``reference.schedule``.
    t_s : float
        When it starts (s).
    heading_deg : float
        The heading asked for (deg, as written).
    wind_from_rad : float
        The phase's mean wind direction (rad, coming from).
    no_go_half_deg : float
        ``limits.no_go_half_deg``.
    sailed_rad : float or None
        The close-hauled heading sailed instead (rad, wrapped), or None when the heading is
        tried as given (``guidance.nogo_setpoints = "as-given"``).
    """

    index: int
    t_s: float
    heading_deg: float
    wind_from_rad: float
    no_go_half_deg: float
    sailed_rad: float | None

    @property
    def field(self) -> str:
        """The scenario field, e.g. ``reference.schedule[2].heading_deg``."""
        return f"reference.schedule[{self.index}].heading_deg"

    def warning(self) -> str:
        """One line for the run's warnings."""
        from_deg = math.degrees(self.wind_from_rad) % 360.0
        if self.sailed_rad is not None:
            return (
                f"{self.field} = {self.heading_deg:g} deg is inside the no-go zone of the "
                f"wind from {from_deg:.0f} deg: sailing close-hauled at "
                f"{math.degrees(self.sailed_rad) % 360.0:.1f} deg instead"
            )
        off = math.remainder(self.heading_deg - from_deg, 360.0)
        return (
            f"{self.field} = {self.heading_deg:g} deg (from t = {self.t_s:g} s) is inside the "
            f"no-go zone: {abs(off):.1f} deg off the wind from {from_deg:g} deg, closer than "
            f"limits.no_go_half_deg = {self.no_go_half_deg:g} deg; unsailable"
        )

    def to_json_dict(self) -> dict[str, Any]:
        """``summary.json`` ``unsailable`` entry: ``field``, ``t_s``, ``heading_deg``,
        ``wind_from_deg``, ``off_wind_deg`` (signed, wrapped to [-180, 180)),
        ``no_go_half_deg`` and ``sailed_deg`` (deg in [0, 360), or null)."""
        from_deg = math.degrees(self.wind_from_rad) % 360.0
        sailed = None if self.sailed_rad is None else math.degrees(self.sailed_rad) % 360.0
        return {
            "field": self.field,
            "t_s": self.t_s,
            "heading_deg": self.heading_deg,
            "wind_from_deg": from_deg,
            "off_wind_deg": math.remainder(self.heading_deg - from_deg, 360.0),
            "no_go_half_deg": self.no_go_half_deg,
            "sailed_deg": sailed,
        }


def unsailable_setpoints(
    scen: schema.Scenario, wind: WindModel | None = None
) -> list[UnsailableSetpoint]:
    """Set-points whose heading lies inside the no-go zone of the phase's mean wind (one
    entry each, in schedule order), with the heading sailed instead.

    ``wind`` is the run's wind model (needed for CSV wind only): :func:`mean_wind` over each
    set-point's phase, from its ``t_s`` to the next one's or the run's end. With
    ``guidance.nogo_setpoints = "close-hauled"`` the heading sailed is the close-hauled one
    on the tack nearer to the heading sailed before
    (:func:`~sailnmpc.guidance.feasible.close_hauled`). Only a ``[reference] kind =
    "setpoints"`` schedule is checked; set-points that start after the run's end are not.
    """
    ref = scen.reference
    if not isinstance(ref, schema.SetpointsSection):
        return []
    half = scen.limits.no_go_half_deg
    half_rad = math.radians(half)
    board = half_rad + math.radians(scen.guidance.overshoot_deg)  # spec 5.3
    replace = scen.guidance.nogo_setpoints == "close-hauled"
    ends = [e.t_s for e in ref.schedule[1:]] + [scen.scenario.duration_s]
    before = math.radians(scen.initial.heading_deg)  # the heading sailed before each entry
    found = []
    for i, entry in enumerate(ref.schedule):
        psi = math.radians(entry.heading_deg)
        if i == 0 or entry.t_s < scen.scenario.duration_s:  # reached
            from_rad = mean_wind(scen, wind, entry.t_s, max(ends[i], entry.t_s)).from_rad
            if in_no_go(psi, from_rad, half_rad):
                sailed = None
                if replace:
                    prefer = 1 if math.sin(before - from_rad) >= 0.0 else -1
                    sailed = close_hauled(psi, from_rad, half_rad, board, prefer)
                found.append(
                    UnsailableSetpoint(i, entry.t_s, entry.heading_deg, from_rad, half, sailed)
                )
                psi = psi if sailed is None else sailed
        before = psi
    return found
