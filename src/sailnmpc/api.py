"""Python API: load a scenario, simulate it, summarise and write the results.

>>> from sailnmpc.api import load_scenario, simulate_scenario
>>> scen, base = load_scenario("open-loop-beam-reach")
>>> result = simulate_scenario(scen, base)
>>> result["u_mps"][-1]  # doctest: +SKIP
"""

from __future__ import annotations

import json
import math
import platform
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from sailnmpc.analysis import metrics
from sailnmpc.analysis.formats import FigureFormat
from sailnmpc.analysis.mission_summary import mission_metrics
from sailnmpc.scenarios import checks, schema
from sailnmpc.scenarios.build import build_setup, limits, load_scenario
from sailnmpc.scenarios.geo_schema import local_frame
from sailnmpc.sim.log import Log, Result
from sailnmpc.sim.loop import Setup, simulate
from sailnmpc.sim.messages import casadi_warnings_collected
from sailnmpc.sim.outputs import output_transaction

__all__ = ["load_scenario", "simulate_scenario", "summarize", "write_run", "run_to_dir"]


def simulate_scenario(
    scen: schema.Scenario,
    base_dir: Path = Path("."),
    controller_section: Any | None = None,
    progress: Callable[[int, Log], None] | None = None,
    solver_messages: bool = False,
) -> Result:
    """Build the scenario's setup once and run it; returns the :class:`Result`.

    ``scen`` is a validated :class:`~sailnmpc.scenarios.schema.Scenario` (see
    :func:`load_scenario`). CasADi's warnings are withheld from stderr and counted into
    ``result.extra["casadi_warnings"]`` (:func:`summarize` turns them into one warning)
    unless ``solver_messages`` is true.
    """
    if not isinstance(scen, schema.Scenario):
        raise TypeError(
            "simulate(scen, base_dir): scen must be a Scenario, e.g. from "
            f"sailnmpc.load_scenario(NAME_OR_PATH) (got {type(scen).__name__})"
        )
    setup = build_setup(scen, Path(base_dir), controller_section=controller_section)
    with casadi_warnings_collected(not solver_messages) as casadi_warnings:
        result = simulate(setup, progress=progress)
    result.extra["setup"] = setup
    result.extra["casadi_warnings"] = casadi_warnings
    return result


def versions() -> dict[str, str]:
    """Versions of the packages that produced a result."""
    out = {"python": platform.python_version()}
    for pkg in ("sailnmpc", "casadi", "numpy", "scipy"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "unknown"
    return out


def _schedule(scen: schema.Scenario) -> list[tuple[float, float, float]] | None:
    ref = scen.reference
    if isinstance(ref, schema.SetpointsSection):
        return [(e.t_s, e.u_mps, math.radians(e.heading_deg)) for e in ref.schedule]
    return None


def _leg_ends(scen: schema.Scenario) -> list[float] | None:
    ref = scen.reference
    if isinstance(ref, schema.TrajectorySection):
        return list(np.cumsum([leg.duration_s for leg in ref.legs]))
    return None


def summarize(scen: schema.Scenario, result: Result, controller: Any | None = None) -> dict:
    """The ``summary.json`` content: expanded scenario, metrics (``outcome``, ``termination``,
    ...), ``warnings`` (one-line strings), ``unsailable`` (see :func:`run_warnings`),
    ``reduced_targets`` (leg speeds beyond the boat's reach and what was tracked instead,
    :class:`~sailnmpc.guidance.feasible.ReducedTarget`), versions."""
    lim = limits(scen.limits)
    # the direction noise is drawn afresh every sample: the zone's edge jumps by up to 2 x amp
    noise = getattr(scen.wind, "direction_noise_deg", 0.0)
    m = metrics.basic_metrics(result, lim, math.radians(2.0 * noise))
    sched = _schedule(scen)
    reference = getattr(result.extra.get("setup"), "reference", None)
    if sched is not None:
        settle = scen.analysis.settle_s
        asked = [e[2] for e in sched]
        sched = list(getattr(reference, "entries", sched))  # as tracked (close-hauled)
        m["phases"] = metrics.phase_metrics(result, sched, scen.scenario.duration_s, settle, asked)
        if scen.analysis.steady_from_s is not None:
            # a shortened run (``--duration``) takes its last quarter as the steady window
            duration = scen.scenario.duration_s
            steady_from = min(scen.analysis.steady_from_s, 0.75 * duration)
            m["steady"] = metrics.phase_metrics(
                result, sched[-1:], duration, steady_from - sched[-1][0]
            )[0]
    ends = _leg_ends(scen)
    if ends is not None and isinstance(scen.reference, schema.TrajectorySection):
        # the speeds tracked (a leg beyond the boat's reach tracks a reduced target)
        trajectory = getattr(reference, "trajectory", None)
        legs = trajectory.legs if trajectory is not None else scen.reference.legs
        speeds = [leg.speed_mps for leg in legs]
        m["legs"] = metrics.leg_metrics(result, ends, speeds, scen.analysis.leg_settle_s)
    score = mission_metrics(scen, result)
    if score is not None:  # a [mission] or a course of marks (issue 16)
        m["score"] = score
    mission = getattr(reference, "mission_summary", None)
    if mission is not None:  # waypoint courses and station keeping (issue 16)
        m["mission"] = mission()
    if scen.sensors is not None:
        m["sensing"] = metrics.sensing_metrics(result)
    expanded = scen.model_dump(mode="json")
    if controller is not None:
        expanded["controller"] = controller.model_dump(mode="json")
    unsailable, warnings = run_warnings(scen, result)
    return {
        "scenario": expanded,
        "metrics": m,
        "warnings": warnings,
        "unsailable": unsailable,
        "reduced_targets": [r.to_json_dict() for r in getattr(reference, "reduced_targets", ())],
        "versions": versions(),
    }


def run_warnings(scen: schema.Scenario, result: Result) -> tuple[list[dict], list[str]]:
    """``(unsailable, warnings)`` of a run for ``summary.json``.

    ``unsailable`` lists the set-points inside the no-go zone, from the one detector
    (:func:`sailnmpc.scenarios.checks.unsailable_setpoints`, which the set-point schedule
    also sails by); ``warnings`` has one line for each of them, then the ``notices``
    (one-line strings) that the run's reference source and controller gathered, if they
    have that attribute and the line is not there yet (a set-point sailed close-hauled is
    both), then one line counting CasADi's withheld warnings.
    """
    setup = result.extra.get("setup")
    found = checks.unsailable_setpoints(scen, setup.wind if setup is not None else None)
    notices = [
        str(n)
        for part in ((setup.reference, setup.controller) if setup is not None else ())
        for n in getattr(part, "notices", ())
    ]
    warnings = [e.warning() for e in found]  # a set-point sailed close-hauled: also a notice
    warnings += [n for n in dict.fromkeys(notices) if n not in warnings]
    unsailable = [e.to_json_dict() for e in found]
    casadi_warnings = result.extra.get("casadi_warnings")
    if casadi_warnings is not None and casadi_warnings.count:
        warnings.append(casadi_warnings.summary())
    return unsailable, warnings


def write_run(
    out: Path,
    scen: schema.Scenario,
    result: Result,
    summary: dict,
    figures: bool = True,
    figure_format: FigureFormat = FigureFormat.PNG,
) -> list[Path]:
    """Write ``timeseries.csv``, ``timing.csv`` (the wall-clock columns), ``summary.json``,
    ``track_wgs84.csv`` when the scenario has a ``[geography]``
    (:mod:`~sailnmpc.analysis.wgs84_track`) and the figures (in ``figure_format``; see
    :func:`sailnmpc.analysis.figures.write_run_figures`) into folder ``out`` (with sensors also
    ``sensing``: true vs estimated track and wind direction)."""
    written = [out / "timeseries.csv", out / "timing.csv", out / "summary.json"]
    written[0].write_text(result.to_csv_text())
    written[1].write_text(result.timing_csv_text())
    written[2].write_text(json.dumps(summary, indent=2, sort_keys=True, default=float) + "\n")
    frame = local_frame(scen)
    if frame is not None and scen.geography is not None:
        from sailnmpc.analysis.wgs84_track import FILE_NAME, track_csv_text

        text = track_csv_text(result.t_s, result["x_m"], result["y_m"], frame, scen.geography.start)
        written.append(out / FILE_NAME)
        written[-1].write_text(text)
    if figures:
        from sailnmpc.analysis import closeup  # matplotlib only when figures are drawn
        from sailnmpc.analysis.figures import write_run_figures
        from sailnmpc.analysis.plots import mission_circles

        spec = closeup.FigureSpec.from_scenario(summary["scenario"])
        circles = mission_circles(summary)
        written += write_run_figures(result, out, spec, figure_format, circles=circles)
    return written


def run_to_dir(
    scen: schema.Scenario,
    base_dir: Path,
    out_dir: Path,
    controller_section: Any | None = None,
    progress: Callable[[int, Log], None] | None = None,
    figures: bool = True,
    solver_messages: bool = False,
    *,
    force: bool = False,
    report: bool = False,
    figure_format: FigureFormat = FigureFormat.PNG,
) -> tuple[Result, dict]:
    """Simulate and write everything into ``out_dir`` as one transaction.

    ``out_dir`` is locked and checked before the simulation starts: a folder holding
    results is refused (:class:`~sailnmpc.sim.outputs.OutputError`) unless ``force``, and
    is then replaced whole. The files (and ``report.html`` if ``report``) are written into
    a temporary sibling folder that is swapped in at the end, so an exception or an
    interrupt leaves the old folder (or none) untouched; see
    :func:`~sailnmpc.sim.outputs.output_transaction`. ``solver_messages``: see
    :func:`simulate_scenario`. ``figure_format``: PNG or SVG figures.
    """
    with output_transaction(out_dir, force=force) as tmp:
        result = simulate_scenario(scen, base_dir, controller_section, progress, solver_messages)
        summary = summarize(scen, result, controller_section)
        write_run(tmp, scen, result, summary, figures, figure_format)
        if report:
            from sailnmpc.analysis.report import write_report

            write_report(tmp)
    return result, summary


def setup_of(result: Result) -> Setup:
    """The Setup a result was produced with (kept in ``result.extra``)."""
    return result.extra["setup"]
