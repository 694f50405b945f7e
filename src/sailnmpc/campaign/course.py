"""The ``course`` axis of a campaign (``sailnmpc sweep any-course``): what each run made good
along its desired course and how well it held it, per course as a text table (the figure is
:func:`sailnmpc.campaign.figures.course_figure`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from sailnmpc.campaign.edit import numeric as _numeric

#: per panel of course.png: title and, per reference kind, the flattened metric shown
COURSE_PANELS = (
    ("speed made good along the course (m/s)", ("phases.1.made_good_mps", "legs.1.made_good_mps")),
    ("set-points: mean |heading error| (deg)", ("phases.1.heading_error_mean_deg",)),
    ("legs: mean |cross-track error| (m)", ("legs.1.y_e_settled_mean_m",)),
)


def course_value(entry: dict[str, Any], names: tuple[str, ...]) -> float | None:
    """The first of the metrics ``names`` a run has (a set-point run has ``phases.1.*``, its
    first phase after the settling time; a leg run ``legs.1.*``, after
    ``analysis.leg_settle_s``), or None."""
    for name in names:
        v = entry["metrics"].get(name)
        if _numeric(v):
            return float(v)
    return None


def value_order(v: Any) -> tuple[bool, float, str]:
    """Sort key of axis values: numbers ascending, then anything else by its text."""
    return (not _numeric(v), float(v) if _numeric(v) else 0.0, str(v))


def _groups(entries: list[dict[str, Any]], key: str) -> list[Any]:
    return sorted({e["values"].get(key) for e in entries}, key=value_order)


def course_rows(entries: list[dict[str, Any]]) -> list[str]:
    """The text table of a campaign with a ``course`` axis: per course, for each reference
    kind (``reference`` choice), the median speed made good along the course at each wind
    speed (``wind.speed_mps`` values, over initial headings and seeds) and the worst run's
    error (set-points: mean |heading error|, deg; legs: mean |cross-track error|, m), and
    the runs that did not finish ok."""
    runs = [e for e in entries if _numeric(e["values"].get("course"))]
    if not runs:
        return []
    speeds = _groups(runs, "wind.speed_mps")
    kinds = list(dict.fromkeys(str(e["values"].get("reference")) for e in runs))
    wind = "/".join(f"{v:g}" if _numeric(v) else "-" for v in speeds)
    head = ["course"]
    for kind in kinds:
        err = "worst heading error deg" if kind.startswith("setpoint") else "worst cross-track m"
        head += [f"{kind}: made good m/s at {wind} m/s wind", err]
    head.append("not ok")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for course in sorted({float(e["values"]["course"]) for e in runs}):
        at = [e for e in runs if float(e["values"]["course"]) == course]
        cells = [f"{course:g}"]
        for kind in kinds:
            mine = [
                e for e in at if str(e["values"].get("reference")) == kind and e["status"] == "ok"
            ]
            made = []
            for v in speeds:
                got = [
                    course_value(e, COURSE_PANELS[0][1])
                    for e in mine
                    if e["values"].get("wind.speed_mps") == v
                ]
                vals = [x for x in got if x is not None]
                made.append(f"{float(np.median(vals)):.2f}" if vals else "-")
            metric = COURSE_PANELS[1][1] if kind.startswith("setpoint") else COURSE_PANELS[2][1]
            errs = [x for x in (course_value(e, metric) for e in mine) if x is not None]
            cells += ["/".join(made), f"{max(errs):.2f}" if errs else "-"]
        cells.append(str(sum(e["status"] != "ok" for e in at)))
        lines.append("| " + " | ".join(cells) + " |")
    return lines
