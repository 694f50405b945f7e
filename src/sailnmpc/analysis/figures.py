"""The figure files of a run or compare folder: written by ``sailnmpc run`` / ``compare``,
redrawn from ``timeseries.csv`` by ``sailnmpc report DIR --window T0:T1 --format svg``.

A run folder gets ``states``, ``track`` (with the close-up windows marked), ``errors``
(trajectory runs), ``closeup-tack`` / ``closeup-corner`` (see
:mod:`sailnmpc.analysis.closeup`) and, with sensors, ``sensing``; a window draws ``states``,
``track``, ``errors`` (and ``sensing``) over that window only (at full resolution up to
:data:`~sailnmpc.analysis.plots.MAX_FULL_POINTS` samples).
"""

from __future__ import annotations

import json
from pathlib import Path

from sailnmpc.analysis import closeup, plots, sensing_plots
from sailnmpc.analysis.formats import FigureFormat
from sailnmpc.scenarios.schema import ScenarioError
from sailnmpc.sim.log import Result


def window_folder(window: tuple[float, float]) -> str:
    """The sub-folder name of a window's figures and report, e.g. ``window-100-160s``."""
    return f"window-{window[0]:g}-{window[1]:g}s"


def write_run_figures(
    result: Result,
    out: Path,
    spec: closeup.FigureSpec,
    fmt: FigureFormat = FigureFormat.PNG,
    window: tuple[float, float] | None = None,
    circles: list[tuple[float, float, float, str]] | None = None,
) -> list[Path]:
    """Draw the figures of one run into folder ``out``; returns the files written.
    ``circles``: a course's marks or a station on the track
    (:func:`~sailnmpc.analysis.plots.mission_circles`).

    Raises
    ------
    ValueError
        If ``window`` holds no sample of the run.
    """
    ext = FigureFormat(fmt).value
    written = [
        plots.states_figure(
            result, out / f"states.{ext}", spec.title, window, spec.rate_limits_radps
        )
    ]
    closeups = {} if window is not None else closeup.choose_closeups(result, spec)
    marks = {f"{name} close-up": win for name, win in closeups.items()}
    written.append(
        plots.track_figure(
            result, out / f"track.{ext}", spec.corridor_m, spec.title, window, marks, circles
        )
    )
    if spec.corridor_m is not None:
        written.append(
            plots.tracking_errors_figure(result, out / f"errors.{ext}", spec.corridor_m, window)
        )
    for name, win in closeups.items():
        path = out / f"closeup-{name}.{ext}"
        written.append(closeup.closeup_figure(result, path, win, spec, name))
    if "x_est_m" in result.columns:  # a run with sensors (docs/sensing.md)
        path = out / f"sensing.{ext}"
        written.append(sensing_plots.sensing_figure(result, path, spec.title, window))
    return written


def _read(run_dir: Path) -> tuple[Result, dict]:
    csv, summary = run_dir / "timeseries.csv", run_dir / "summary.json"
    for path in (csv, summary):
        if not path.is_file():
            raise ScenarioError(f"{path}: no such file (the figures are drawn from it)")
    try:
        return Result.from_csv(csv), json.loads(summary.read_text(encoding="utf-8"))
    except (OSError, ValueError, IndexError, KeyError) as err:
        raise ScenarioError(f"{run_dir}: cannot read the run: {err}".splitlines()[0]) from None


def redraw(
    run_dir: Path,
    target: Path,
    fmt: FigureFormat,
    window: tuple[float, float] | None,
    subs: list[str] | None = None,
) -> None:
    """Redraw the figures of a run folder (``subs`` None) or of a compare folder's
    sub-folders ``subs`` (and ``compare.*``) from their logs into ``target``.

    Raises
    ------
    ScenarioError
        A log or summary is missing or unreadable, or ``window`` holds no sample (one line).
    """
    names = [""] if subs is None else subs
    runs = {name: _read(run_dir / name) for name in names}
    try:
        for result, _ in runs.values():
            plots.window_slice(result.t_s, window)
    except ValueError as err:
        raise ScenarioError(f"--window: {err}") from None
    target.mkdir(exist_ok=True)  # only now: bad input writes nothing
    spec = closeup.FigureSpec()
    for name, (result, summary) in runs.items():
        spec = closeup.FigureSpec.from_scenario(summary.get("scenario", {}))
        (target / name).mkdir(exist_ok=True)
        circles = plots.mission_circles(summary)
        write_run_figures(result, target / name, spec, fmt, window, circles)
    if subs is not None:
        results = {name: result for name, (result, _) in runs.items()}
        plots.compare_figure(results, target / f"compare.{fmt}", spec.title, window)
