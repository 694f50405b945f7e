"""Figures like the paper's (Figs 10-14), drawn with matplotlib's object API (a
:class:`~matplotlib.figure.Figure` on its own Agg canvas): no pyplot, no backend switch.

Every ``*_figure`` function takes results and a path, writes one image (PNG or SVG, from the
path's suffix) and returns the path. A time ``window`` ``(t0, t1)`` in s draws only those
samples. A window of more than :data:`MAX_FULL_POINTS` samples (a long run) is drawn as
:data:`LONG_RUN_BINS` bins of equal sample count: each line is the bin means and a band
the bin's min-max, so a 3000 s run draws at most ``2 * LONG_RUN_BINS + 2`` points per
line instead of a solid block; the actuator rates, which chatter at their limit, are then
drawn as the mean |rate| per bin and the share of the time at the rate limit.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from sailnmpc.core.angles import wrap_angles
from sailnmpc.sim.log import Result

#: a window of at most this many samples is drawn sample by sample
MAX_FULL_POINTS = 2000
#: a longer window is drawn as this many bins (mean line, min-max band)
LONG_RUN_BINS = 500
#: a rate counts as "at the limit" from this fraction of the limit
AT_LIMIT_FRACTION = 0.99


def _wrap_deg(a: np.ndarray) -> np.ndarray:
    return np.degrees(wrap_angles(a))


def new_figure(figsize: tuple[float, float], dpi: float | None = None) -> Figure:
    """A figure attached to its own Agg canvas (nothing global is touched)."""
    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def window_slice(t: np.ndarray, window: tuple[float, float] | None) -> slice:
    """The samples of times ``t`` (s, increasing) with ``t0 <= t <= t1``; all for ``None``.

    Raises
    ------
    ValueError
        If the window holds no sample.
    """
    if window is None:
        return slice(0, len(t))
    i0 = int(np.searchsorted(t, window[0], side="left"))
    i1 = int(np.searchsorted(t, window[1], side="right"))
    if i1 <= i0:
        raise ValueError(
            f"window {window[0]:g}-{window[1]:g} s holds no sample of the run "
            f"({t[0]:g}-{t[-1]:g} s)"
            if len(t)
            else "the run has no sample"
        )
    return slice(i0, i1)


class Series:
    """The samples one figure draws: a time window of a run and, for a window of more than
    ``max_points`` samples, ``bins`` bins of equal sample count (lines of the bin means,
    bands of the bin min-max).

    Parameters
    ----------
    result : Result
        The run's log.
    window : tuple of float, optional
        ``(t0, t1)`` in s; the whole run when ``None``.
    max_points, bins : int
        Drawn sample by sample up to ``max_points`` samples, else as ``bins`` bins.
    """

    def __init__(
        self,
        result: Result,
        window: tuple[float, float] | None = None,
        max_points: int = MAX_FULL_POINTS,
        bins: int = LONG_RUN_BINS,
    ) -> None:
        self.result = result
        self.sl = window_slice(result.t_s, window)
        t = result.t_s[self.sl]
        n = len(t)
        self.starts = None if n <= max_points else np.linspace(0, n, bins + 1).astype(int)[:-1]
        self.t = t if self.starts is None else self.mean(t)
        #: bin duration (s), 0 when drawn sample by sample
        self.bin_s = 0.0 if self.starts is None else float((t[-1] - t[0]) / bins)

    @property
    def binned(self) -> bool:
        return self.starts is not None

    def col(self, name: str) -> np.ndarray:
        """Column ``name`` over the window (every sample)."""
        return self.result[name][self.sl]

    def mean(self, y: np.ndarray) -> np.ndarray:
        """Bin means of the windowed samples ``y`` (NaN where a bin holds a NaN)."""
        assert self.starts is not None
        counts = np.diff(np.append(self.starts, len(y)))
        return np.add.reduceat(y, self.starts) / counts

    def line(self, ax: Axes, y: np.ndarray, *fmt: str, **kw: Any) -> None:
        """Draw ``y`` (windowed samples): as it is, or bin means with a min-max band."""
        if self.starts is None:
            ax.plot(self.t, y, *fmt, **kw)
            return
        (ln,) = ax.plot(self.t, self.mean(y), *fmt, **kw)
        lo, hi = np.minimum.reduceat(y, self.starts), np.maximum.reduceat(y, self.starts)
        ax.fill_between(self.t, lo, hi, color=ln.get_color(), alpha=0.25, lw=0)

    def note(self) -> str:
        """What a binned figure shows (for its title); "" when drawn sample by sample."""
        if self.starts is None:
            return ""
        return f"lines: means over {self.bin_s:.3g} s bins, bands: min-max"


def _save(fig: Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def _rates(a: Axes, s: Series, rate_limits_radps: tuple[float, float] | None) -> None:
    """Panel (f): the rates as they are, or (binned) mean |rate| and time at the limit."""
    names = (("sail", "omega_s_radps"), ("rudder", "omega_r_radps"))
    if not s.binned:
        for label, col in names:
            a.plot(s.t, np.degrees(s.col(col)), label=f"{label} rate")
        a.set_ylabel("rate (deg/s)")
        a.set_title("(f) actuator rates")
        return
    for i, (label, col) in enumerate(names):
        mag = np.abs(np.degrees(s.col(col)))
        text = f"{label}: mean |rate|"
        if rate_limits_radps is not None:
            limit = np.degrees(rate_limits_radps[i])
            share = 100.0 * float(np.mean(mag >= AT_LIMIT_FRACTION * limit))
            text += f", at the {limit:g} deg/s limit {share:.0f}% of the time"
        a.plot(s.t, s.mean(mag), label=text)
    a.set_ylim(bottom=0.0)
    a.set_ylabel("mean |rate| (deg/s)")
    a.set_title(f"(f) actuator rates: mean |rate| per {s.bin_s:.3g} s")


def draw_states(
    ax: np.ndarray, s: Series, rate_limits_radps: tuple[float, float] | None = None
) -> None:
    """Draw the six panels of Fig. 11 (a-f) on ``ax`` (3 x 2 axes)."""
    col = s.col
    a = ax[0, 0]
    s.line(a, col("u_mps"), label="u")
    s.line(a, col("v_mps"), label="v")
    if np.any(np.isfinite(col("u_ref_mps"))):
        s.line(a, col("u_ref_mps"), "k--", lw=0.8, label="u_ref")
    a.set_ylabel("speed (m/s)")
    a.set_title("(a) velocity")
    a = ax[0, 1]
    s.line(a, np.degrees(col("phi_rad")), label="roll")
    s.line(a, np.degrees(np.unwrap(col("psi_rad"))), label="heading")
    if np.any(np.isfinite(col("psi_ref_rad"))):
        s.line(a, np.degrees(col("psi_ref_rad")), "k--", lw=0.8, label="heading ref")
    a.set_ylabel("angle (deg)")
    a.set_title("(b) attitude")
    a = ax[1, 0]
    if np.any(np.isfinite(col("u_ref_mps"))):
        s.line(a, col("u_ref_mps") - col("u_mps"), label="speed error (m/s)")
        heading_error = _wrap_deg(col("psi_ref_rad") - col("psi_rad")) / 10.0
        s.line(a, heading_error, label="heading error / 10 (deg)")
    a.set_title("(c) errors")
    a = ax[1, 1]
    s.line(a, np.degrees(col("delta_s_rad")), label="sail")
    s.line(a, np.degrees(col("delta_r_rad")), label="rudder")
    a.set_ylabel("angle (deg)")
    a.set_title("(d) sail and rudder")
    a = ax[2, 0]
    s.line(a, col("wind_speed_mps"), label="speed (m/s)")
    s.line(a, _wrap_deg(col("wind_from_rad")), label="from (deg)")
    a.set_title("(e) true wind")
    a.set_xlabel("t (s)")
    _rates(ax[2, 1], s, rate_limits_radps)
    ax[2, 1].set_xlabel("t (s)")
    for a in ax.flat:
        if a.get_legend_handles_labels()[0]:
            a.legend(loc="best", fontsize=8)


def _suptitle(fig: Figure, title: str, s: Series) -> None:
    text = "; ".join(p for p in (title, s.note()) if p)
    if text:
        fig.suptitle(text)


def states_plot(
    result: Result,
    title: str = "",
    window: tuple[float, float] | None = None,
    rate_limits_radps: tuple[float, float] | None = None,
) -> Figure:
    """The states figure (six panels like Fig. 11 a-f) over ``window``, not yet saved.

    ``rate_limits_radps``: the (sail, rudder) rate limits (rad/s), for the share of the time
    at the limit in a binned panel (f).
    """
    s = Series(result, window)
    fig = new_figure((11, 9))
    ax = fig.subplots(3, 2, sharex=True)
    draw_states(ax, s, rate_limits_radps)
    _suptitle(fig, title, s)
    return fig


def states_figure(
    result: Result,
    path: Path,
    title: str = "",
    window: tuple[float, float] | None = None,
    rate_limits_radps: tuple[float, float] | None = None,
) -> Path:
    """Six panels like Fig. 11 (a-f): velocity, attitude, errors, sail/rudder, wind, rates."""
    return _save(states_plot(result, title, window, rate_limits_radps), path)


def _corridor(a: Axes, xd: np.ndarray, yd: np.ndarray, upwind: np.ndarray, d: float) -> None:
    """The corridor lines at +-d (m) beside the reference path on upwind samples; each
    sample's normal from its step to the next, the lines broken where the path turns."""
    dx, dy = np.diff(xd, append=xd[-1]), np.diff(yd, append=yd[-1])
    norm = np.hypot(dx, dy)
    ok = norm > 1e-9
    xd, yd, dx, dy, norm, upwind = xd[ok], yd[ok], dx[ok], dy[ok], norm[ok], upwind[ok]
    nx, ny = -dy / norm, dx / norm
    turn = np.append(False, nx[1:] * nx[:-1] + ny[1:] * ny[:-1] < math.cos(math.radians(20)))
    show = upwind & ~turn
    for sgn in (-1.0, 1.0):
        cx = np.where(show, xd + sgn * d * nx, np.nan)
        cy = np.where(show, yd + sgn * d * ny, np.nan)
        a.plot(cy, cx, "r:", lw=0.8, label="corridor" if sgn > 0 else None)


def draw_track(
    a: Axes, result: Result, sl: slice, corridor_m: float | None = None, arrows: int = 0
) -> None:
    """The track of samples ``sl`` from above (east right, north up), the reference point's
    path and, on upwind legs, the corridor of half-width ``corridor_m``; ``arrows`` heading
    arrows spread over the samples."""
    x, y = result["x_m"][sl], result["y_m"][sl]
    a.plot(y, x, lw=1.0, label="boat")
    if arrows:
        k = np.linspace(0, len(x) - 1, arrows).astype(int)
        psi = result["psi_rad"][sl][k]
        a.quiver(y[k], x[k], np.sin(psi), np.cos(psi), color="C0", width=0.004, label="heading")
    xd, yd = result["x_d_m"][sl], result["y_d_m"][sl]
    if np.any(np.isfinite(xd)):
        a.plot(yd, xd, "k--", lw=0.8, label="reference")
        if corridor_m and len(xd) > 1:
            _corridor(a, xd, yd, result["mode"][sl] == 2, corridor_m)
    a.set_xlabel("y east (m)")
    a.set_ylabel("x north (m)")
    a.set_aspect("equal", adjustable="datalim")
    a.legend(loc="best", fontsize=8)


def mission_circles(summary: dict[str, Any]) -> list[tuple[float, float, float, str]]:
    """``(north_m, east_m, radius_m, label)`` of a run's marks or station circle, from its
    ``summary.json`` (``metrics.mission``; none without a mission reference)."""
    mission = summary.get("metrics", {}).get("mission") or {}
    marks = mission.get("marks", [])
    circles = [(m["north_m"], m["east_m"], m["radius_m"], str(m["name"])) for m in marks]
    st = mission.get("station")
    if st:
        circles.append((st["north_m"], st["east_m"], st["radius_m"], "station"))
    return circles


def draw_circles(ax: Axes, circles: list[tuple[float, float, float, str]]) -> None:
    """Marks or a station on a map-like axis (east right, north up): the acceptance circle,
    the centre and its label."""
    from matplotlib.patches import Circle

    for north, east, radius, label in circles:
        ax.add_patch(Circle((east, north), radius, fill=False, color="tab:red", lw=0.9))
        ax.plot([east], [north], "+", color="tab:red", ms=6)
        ax.annotate(label, (east, north), textcoords="offset points", xytext=(4, 4), fontsize=8)


def track_figure(
    result: Result,
    path: Path,
    corridor_m: float | None = None,
    title: str = "",
    window: tuple[float, float] | None = None,
    marks: dict[str, tuple[float, float]] | None = None,
    circles: list[tuple[float, float, float, str]] | None = None,
) -> Path:
    """Track in the horizontal plane (east right, north up), like Fig. 12; with the
    reference point's path and, for trajectories, the corridor of half-width d. ``marks``:
    named time windows (s) drawn thick and labelled (the close-ups); ``circles``
    (:func:`mission_circles`): a course's marks or a station, like a map."""
    fig = new_figure((7, 7))
    a = fig.subplots()
    draw_track(a, result, window_slice(result.t_s, window), corridor_m)
    if circles:
        draw_circles(a, circles)
    for i, (name, win) in enumerate((marks or {}).items()):
        sl = window_slice(result.t_s, win)
        x, y = result["x_m"][sl], result["y_m"][sl]
        a.plot(y, x, color=f"C{i + 1}", lw=3.0, alpha=0.8, label=name)
    if marks:
        a.legend(loc="best", fontsize=8)
    a.set_title(title or "track")
    return _save(fig, path)


def tracking_errors_figure(
    result: Result,
    path: Path,
    corridor_m: float | None = None,
    window: tuple[float, float] | None = None,
) -> Path:
    """Along- and cross-track errors and position (like Fig. 13 b-c)."""
    s = Series(result, window)
    fig = new_figure((10, 6))
    ax = fig.subplots(2, 1, sharex=True)
    s.line(ax[0], s.col("x_m"), label="x north (m)")
    s.line(ax[0], s.col("y_m"), label="y east (m)")
    s.line(ax[0], s.col("x_d_m"), "k--", lw=0.7, label="x_d, y_d")
    s.line(ax[0], s.col("y_d_m"), "k--", lw=0.7)
    ax[0].legend(loc="best", fontsize=8)
    ax[0].set_title("position")
    s.line(ax[1], s.col("x_e_m"), label="x_e along-track (m)")
    s.line(ax[1], s.col("y_e_m"), label="y_e cross-track (m)")
    if corridor_m:
        for sgn in (-1, 1):
            ax[1].axhline(sgn * corridor_m, color="r", ls=":", lw=0.8)
    ax[1].legend(loc="best", fontsize=8)
    ax[1].set_xlabel("t (s)")
    ax[1].set_title("tracking errors")
    _suptitle(fig, "", s)
    return _save(fig, path)


def compare_figure(
    results: dict[str, Result],
    path: Path,
    title: str = "",
    window: tuple[float, float] | None = None,
) -> Path:
    """Three panels like Fig. 10: velocity, attitude and control errors of each controller."""
    fig = new_figure((11, 9))
    ax = fig.subplots(3, 2, sharex=True)
    s = None
    for name, res in results.items():
        s = Series(res, window)
        col = s.col
        s.line(ax[0, 0], col("u_mps"), label=name)
        s.line(ax[0, 1], col("v_mps"), label=name)
        s.line(ax[1, 0], np.degrees(col("phi_rad")), label=name)
        s.line(ax[1, 1], np.degrees(np.unwrap(col("psi_rad"))), label=name)
        s.line(ax[2, 0], col("u_ref_mps") - col("u_mps"), label=name)
        s.line(ax[2, 1], _wrap_deg(col("psi_ref_rad") - col("psi_rad")), label=name)
    labels = [
        ("(a) surge u (m/s)", "(a) sway v (m/s)"),
        ("(b) roll (deg)", "(b) heading (deg)"),
        ("(c) speed error (m/s)", "(c) heading error (deg)"),
    ]
    for i in range(3):
        for j in range(2):
            ax[i, j].set_title(labels[i][j])
            ax[i, j].legend(loc="best", fontsize=8)
    ax[2, 0].set_xlabel("t (s)")
    ax[2, 1].set_xlabel("t (s)")
    if s is not None:
        _suptitle(fig, title, s)
    return _save(fig, path)
