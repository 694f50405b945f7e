"""Close-ups of one tack and one corner, chosen from the log (track and states over about
60 s at full resolution), drawn beside the whole-run figures.

The tack shown is the tack nearest the largest settled error: the largest |x_e| (or, on
a set-point run without a trajectory, the largest |heading error|) over the samples at
least ``settle_s`` after the start of their leg or set-point. The corner shown is the leg
boundary (or set-point change) after which that error peaks highest within the window.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from sailnmpc.analysis import plots
from sailnmpc.core.angles import wrap_angles
from sailnmpc.sim.log import Result

#: the close-up length (s)
CLOSEUP_S = 60.0


@dataclass(frozen=True)
class FigureSpec:
    """What the figures of a run need beyond its log (SI units, radians).

    Attributes
    ----------
    title : str
        The scenario's name.
    corridor_m : float or None
        Corridor half-width d (m) of a trajectory run; ``None`` for a set-point run.
    corner_times_s : tuple of float
        Leg boundaries (trajectory) or set-point changes (s), without t = 0.
    settle_s : float
        Settling time after each leg start or set-point change (s).
    rate_limits_radps : tuple of float or None
        Sail and rudder rate limits (rad/s).
    """

    title: str = ""
    corridor_m: float | None = None
    corner_times_s: tuple[float, ...] = ()
    settle_s: float = 0.0
    rate_limits_radps: tuple[float, float] | None = None

    @classmethod
    def from_scenario(cls, scenario: dict) -> FigureSpec:
        """From an expanded scenario (``summary.json``'s ``scenario``: degrees as in TOML)."""
        ref = scenario.get("reference") or {}
        analysis = scenario.get("analysis") or {}
        limits = scenario.get("limits") or {}
        if ref.get("kind") == "trajectory":
            ends = np.cumsum([leg["duration_s"] for leg in ref.get("legs", [])])
            corners = tuple(float(t) for t in ends[:-1])
            corridor = (scenario.get("guidance") or {}).get("corridor_m")
            settle = analysis.get("leg_settle_s", 0.0)
        else:
            corners = tuple(float(p["t_s"]) for p in ref.get("schedule", []) if p["t_s"] > 0)
            corridor, settle = None, analysis.get("settle_s", 0.0)
        sail_rate, rudder_rate = (
            limits.get("sail_rate_max_degps"),
            limits.get("rudder_rate_max_degps"),
        )
        return cls(
            title=str((scenario.get("scenario") or {}).get("name", "")),
            corridor_m=None if corridor is None else float(corridor),
            corner_times_s=corners,
            settle_s=float(settle or 0.0),
            rate_limits_radps=None
            if sail_rate is None or rudder_rate is None
            else (math.radians(sail_rate), math.radians(rudder_rate)),
        )


def settled_mask(t: np.ndarray, corner_times_s: tuple[float, ...], settle_s: float) -> np.ndarray:
    """Samples at least ``settle_s`` after the start (t[0] or a corner) of their segment."""
    starts = np.array([t[0], *sorted(corner_times_s)])
    seg = np.searchsorted(starts, t, side="right") - 1
    return t - starts[np.maximum(seg, 0)] >= settle_s


def tack_times(result: Result) -> np.ndarray:
    """Times (s) at which the logged tack changes from one side to the other (-1 <-> 1)."""
    tack = result["tack"]
    k = np.flatnonzero((tack[1:] != tack[:-1]) & (tack[1:] != 0) & (tack[:-1] != 0)) + 1
    return result.t_s[k]


def _error(result: Result) -> np.ndarray:
    """|x_e| (m) where the run tracks a trajectory, else |heading error| (rad); NaN -> 0."""
    xe = result["x_e_m"]
    if np.any(np.isfinite(xe)):
        err = np.abs(xe)
    else:
        err = np.abs(wrap_angles(result["psi_ref_rad"] - result["psi_rad"]))
    return np.nan_to_num(err, nan=0.0)


def _fit(t: np.ndarray, a: float, width: float) -> tuple[float, float]:
    """The window ``[a, a + width]`` shifted (then clipped) into the run's time span."""
    a = max(float(t[0]), min(float(a), float(t[-1]) - width))
    return a, min(a + width, float(t[-1]))


def choose_closeups(
    result: Result, spec: FigureSpec, width_s: float = CLOSEUP_S
) -> dict[str, tuple[float, float]]:
    """The close-up windows ``{"tack": (t0, t1), "corner": (t0, t1)}`` (s) of a run.

    A key is left out when the run has no tack (no corner) to show, and both when the run
    lasts at most ``2 * width_s`` (its whole-run figures then show every sample of little
    more than a close-up). The tack window is centred on its tack; the corner window starts
    a quarter of ``width_s`` before the corner.
    """
    t = result.t_s
    if len(t) < 2 or t[-1] - t[0] <= 2.0 * width_s:
        return {}
    err = _error(result)
    settled = settled_mask(t, spec.corner_times_s, spec.settle_s)
    out = {}
    tacks = tack_times(result)
    if len(tacks):
        pool = settled if np.any(settled) else np.ones_like(settled)
        t_worst = t[int(np.argmax(np.where(pool, err, -1.0)))]
        t_tack = tacks[int(np.argmin(np.abs(tacks - t_worst)))]
        out["tack"] = _fit(t, t_tack - width_s / 2, width_s)
    corners = [c for c in spec.corner_times_s if t[0] < c < t[-1]]
    if corners:
        peaks = [err[(t >= c) & (t <= c + 0.75 * width_s)].max(initial=0.0) for c in corners]
        corner = corners[int(np.argmax(peaks))]
        out["corner"] = _fit(t, corner - 0.25 * width_s, width_s)
    return out


def closeup_plot(
    result: Result, window: tuple[float, float], spec: FigureSpec, what: str
) -> Figure:
    """Track (left, with heading arrows) and the six state panels over ``window``."""
    fig = plots.new_figure((16, 9))
    grid = fig.add_gridspec(3, 3, width_ratios=(1.3, 1.0, 1.0))
    track = fig.add_subplot(grid[:, 0])
    sl = plots.window_slice(result.t_s, window)
    plots.draw_track(track, result, sl, spec.corridor_m, arrows=13)
    track.set_title("track (arrows: heading)")
    first = fig.add_subplot(grid[0, 1])
    ax = np.array(
        [
            [
                first if (i, j) == (0, 0) else fig.add_subplot(grid[i, j + 1], sharex=first)
                for j in range(2)
            ]
            for i in range(3)
        ]
    )
    s = plots.Series(result, window)
    plots.draw_states(ax, s, spec.rate_limits_radps)
    t = s.t
    fig.suptitle(
        f"{spec.title}: close-up of a {what}, t = {t[0]:.1f}-{t[-1]:.1f} s"
        + ("" if s.binned else " (every sample)")
    )
    return fig


def closeup_figure(
    result: Result, path: Path, window: tuple[float, float], spec: FigureSpec, what: str
) -> Path:
    """Write :func:`closeup_plot` to ``path`` (PNG or SVG from its suffix)."""
    fig = closeup_plot(result, window, spec, what)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return path
