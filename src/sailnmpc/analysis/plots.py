"""Figures like the paper's (Figs 10-14), drawn with matplotlib's object API (a
:class:`~matplotlib.figure.Figure` on its own Agg canvas): no pyplot, no backend switch.

Every function takes results and a path, writes one PNG and returns the path.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from sailnmpc.core.angles import wrap_angles
from sailnmpc.sim.log import Result


def _wrap_deg(a: np.ndarray) -> np.ndarray:
    return np.degrees(wrap_angles(a))


def new_figure(figsize: tuple[float, float], dpi: float | None = None) -> Figure:
    """A figure attached to its own Agg canvas (nothing global is touched)."""
    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def states_figure(result: Result, path: Path, title: str = "") -> Path:
    """Six panels like Fig. 11 (a-f): velocity, attitude, errors, sail/rudder, wind, rates."""
    t = result.t_s
    fig = new_figure((11, 9))
    ax = fig.subplots(3, 2, sharex=True)
    a = ax[0, 0]
    a.plot(t, result["u_mps"], label="u")
    a.plot(t, result["v_mps"], label="v")
    if np.any(np.isfinite(result["u_ref_mps"])):
        a.plot(t, result["u_ref_mps"], "k--", lw=0.8, label="u_ref")
    a.set_ylabel("speed (m/s)")
    a.set_title("(a) velocity")
    a.legend(loc="best", fontsize=8)
    a = ax[0, 1]
    a.plot(t, np.degrees(result["phi_rad"]), label="roll")
    a.plot(t, np.degrees(np.unwrap(result["psi_rad"])), label="heading")
    if np.any(np.isfinite(result["psi_ref_rad"])):
        a.plot(t, np.degrees(result["psi_ref_rad"]), "k--", lw=0.8, label="heading ref")
    a.set_ylabel("angle (deg)")
    a.set_title("(b) attitude")
    a.legend(loc="best", fontsize=8)
    a = ax[1, 0]
    if np.any(np.isfinite(result["u_ref_mps"])):
        a.plot(t, result["u_ref_mps"] - result["u_mps"], label="speed error (m/s)")
        a.plot(
            t,
            _wrap_deg(result["psi_ref_rad"] - result["psi_rad"]) / 10.0,
            label="heading error / 10 (deg)",
        )
        a.legend(loc="best", fontsize=8)
    a.set_title("(c) errors")
    a = ax[1, 1]
    a.plot(t, np.degrees(result["delta_s_rad"]), label="sail")
    a.plot(t, np.degrees(result["delta_r_rad"]), label="rudder")
    a.set_ylabel("angle (deg)")
    a.set_title("(d) sail and rudder")
    a.legend(loc="best", fontsize=8)
    a = ax[2, 0]
    a.plot(t, result["wind_speed_mps"], label="speed (m/s)")
    a.plot(t, _wrap_deg(result["wind_from_rad"]), label="from (deg)")
    a.set_title("(e) true wind")
    a.legend(loc="best", fontsize=8)
    a.set_xlabel("t (s)")
    a = ax[2, 1]
    a.plot(t, np.degrees(result["omega_s_radps"]), label="sail rate")
    a.plot(t, np.degrees(result["omega_r_radps"]), label="rudder rate")
    a.set_ylabel("rate (deg/s)")
    a.set_title("(f) actuator rates")
    a.legend(loc="best", fontsize=8)
    a.set_xlabel("t (s)")
    if title:
        fig.suptitle(title)
    return _save(fig, path)


def track_figure(
    result: Result, path: Path, corridor_m: float | None = None, title: str = ""
) -> Path:
    """Track in the horizontal plane (east right, north up), like Fig. 12; with the
    reference point's path and, for trajectories, the corridor of half-width d."""
    fig = new_figure((7, 7))
    a = fig.subplots()
    a.plot(result["y_m"], result["x_m"], lw=1.0, label="boat")
    if np.any(np.isfinite(result["x_d_m"])):
        xd, yd = result["x_d_m"], result["y_d_m"]
        a.plot(yd, xd, "k--", lw=0.8, label="reference")
        if corridor_m:
            dx, dy = np.gradient(xd), np.gradient(yd)
            norm = np.hypot(dx, dy)
            ok = norm > 1e-9
            nx, ny = -dy[ok] / norm[ok], dx[ok] / norm[ok]
            upwind = result["mode"][ok] == 2
            for sgn in (-1.0, 1.0):
                cx = np.where(upwind, xd[ok] + sgn * corridor_m * nx, np.nan)
                cy = np.where(upwind, yd[ok] + sgn * corridor_m * ny, np.nan)
                a.plot(cy, cx, "r:", lw=0.8, label="corridor" if sgn > 0 else None)
    a.set_xlabel("y east (m)")
    a.set_ylabel("x north (m)")
    a.set_aspect("equal", adjustable="datalim")
    a.legend(loc="best", fontsize=8)
    a.set_title(title or "track")
    return _save(fig, path)


def tracking_errors_figure(result: Result, path: Path, corridor_m: float | None = None) -> Path:
    """Along- and cross-track errors and position (like Fig. 13 b-c)."""
    t = result.t_s
    fig = new_figure((10, 6))
    ax = fig.subplots(2, 1, sharex=True)
    ax[0].plot(t, result["x_m"], label="x north (m)")
    ax[0].plot(t, result["y_m"], label="y east (m)")
    ax[0].plot(t, result["x_d_m"], "k--", lw=0.7, label="x_d, y_d")
    ax[0].plot(t, result["y_d_m"], "k--", lw=0.7)
    ax[0].legend(loc="best", fontsize=8)
    ax[0].set_title("position")
    ax[1].plot(t, result["x_e_m"], label="x_e along-track (m)")
    ax[1].plot(t, result["y_e_m"], label="y_e cross-track (m)")
    if corridor_m:
        for s in (-1, 1):
            ax[1].axhline(s * corridor_m, color="r", ls=":", lw=0.8)
    ax[1].legend(loc="best", fontsize=8)
    ax[1].set_xlabel("t (s)")
    ax[1].set_title("tracking errors")
    return _save(fig, path)


def compare_figure(results: dict[str, Result], path: Path, title: str = "") -> Path:
    """Three panels like Fig. 10: velocity, attitude and control errors of each controller."""
    fig = new_figure((11, 9))
    ax = fig.subplots(3, 2, sharex=True)
    for name, res in results.items():
        t = res.t_s
        ax[0, 0].plot(t, res["u_mps"], label=name)
        ax[0, 1].plot(t, res["v_mps"], label=name)
        ax[1, 0].plot(t, np.degrees(res["phi_rad"]), label=name)
        ax[1, 1].plot(t, np.degrees(np.unwrap(res["psi_rad"])), label=name)
        ax[2, 0].plot(t, res["u_ref_mps"] - res["u_mps"], label=name)
        ax[2, 1].plot(t, _wrap_deg(res["psi_ref_rad"] - res["psi_rad"]), label=name)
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
    if title:
        fig.suptitle(title)
    return _save(fig, path)
