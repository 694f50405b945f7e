"""Warnings about a valid scenario that asks for something the boat cannot do.

Errors (the schema) stop a run before it starts; these only warn: the run goes ahead, the CLI
prints one line per warning on stderr and ``summary.json`` records them (``warnings``, one
line each; ``unsailable``, one entry per target). The controller then does the best sailable
thing (issue 14).

The check here is static: a heading set-point inside the no-go zone of the wind's mean
direction (``|wrap(psi_d - psi_tw)| < limits.no_go_half_deg``, paper Table 1, spec [A2]).
"""

from __future__ import annotations

import math
from typing import Any

from sailnmpc.scenarios import schema


def mean_wind_from_deg(scen: schema.Scenario, t_s: float, wind: Any | None = None) -> float:
    """The direction (deg) the wind blows from on average at ``t_s``: the ``[wind]`` table's
    ``from_deg`` (constant and paper-variable wind, whose direction noise has zero mean), or
    the CSV series at ``t_s`` (``wind`` is then its model; NaN without one)."""
    w = scen.wind
    if isinstance(w, schema.ConstantWindSection | schema.PaperWindSection):
        return float(w.from_deg)
    if wind is None:
        return math.nan
    return math.degrees(wind.at(t_s).from_rad)


def unsailable_setpoints(scen: schema.Scenario, wind: Any | None = None) -> list[dict[str, Any]]:
    """Set-points whose heading lies inside the no-go zone (one entry each).

    Parameters
    ----------
    scen : Scenario
        A validated scenario; only a ``[reference] kind = "setpoints"`` schedule is checked.
    wind : WindModel, optional
        The run's wind model (needed for CSV wind only).

    Returns
    -------
    list of dict
        ``field`` (e.g. ``reference.schedule[2].heading_deg``), ``t_s``, ``heading_deg``,
        ``wind_from_deg``, ``off_wind_deg`` (signed, wrapped to [-180, 180)) and
        ``no_go_half_deg``. Set-points that start after the run's end are not checked.
    """
    ref = scen.reference
    if not isinstance(ref, schema.SetpointsSection):
        return []
    half = scen.limits.no_go_half_deg
    found = []
    for i, entry in enumerate(ref.schedule):
        if i > 0 and entry.t_s >= scen.scenario.duration_s:
            continue  # never reached
        from_deg = mean_wind_from_deg(scen, entry.t_s, wind)
        off = math.remainder(entry.heading_deg - from_deg, 360.0)
        if abs(off) < half:
            found.append(
                {
                    "field": f"reference.schedule[{i}].heading_deg",
                    "t_s": entry.t_s,
                    "heading_deg": entry.heading_deg,
                    "wind_from_deg": from_deg,
                    "off_wind_deg": off,
                    "no_go_half_deg": half,
                }
            )
    return found


def unsailable_warning(entry: dict[str, Any]) -> str:
    """One line describing an entry of :func:`unsailable_setpoints`."""
    return (
        f"{entry['field']} = {entry['heading_deg']:g} deg (from t = {entry['t_s']:g} s) is "
        f"inside the no-go zone: {abs(entry['off_wind_deg']):.1f} deg off the wind from "
        f"{entry['wind_from_deg']:g} deg, closer than limits.no_go_half_deg = "
        f"{entry['no_go_half_deg']:g} deg; unsailable"
    )
