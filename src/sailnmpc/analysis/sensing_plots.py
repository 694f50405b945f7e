"""The figure of a run with sensors (docs/sensing.md): true vs estimated track with the GPS
fixes, true / raw / estimated true-wind direction, and the position errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sailnmpc.analysis.plots import new_figure, window_slice
from sailnmpc.core.angles import wrap_angles
from sailnmpc.sim.log import Result


def _deg(a: np.ndarray) -> np.ndarray:
    return np.degrees(wrap_angles(a))


def sensing_figure(
    result: Result, path: Path, title: str = "", window: tuple[float, float] | None = None
) -> Path:
    """A run with sensors: (a) the true and the estimated track with the GPS fixes, (b) the
    true, the raw (from the apparent wind) and the filtered estimated wind direction, (c)
    the position error of the estimate and of the raw GPS fixes (samples in ``window``)."""
    sl = window_slice(result.t_s, window)

    def col(name: str) -> np.ndarray:
        return result[name][sl]

    t = col("t_s")
    fig = new_figure((11, 9))
    grid = fig.add_gridspec(2, 2)
    a = fig.add_subplot(grid[:, 0])
    a.plot(col("gps_y_m"), col("gps_x_m"), ".", ms=1.0, color="0.7", label="GPS fixes")
    a.plot(col("y_m"), col("x_m"), lw=1.0, label="true")
    a.plot(col("y_est_m"), col("x_est_m"), lw=0.8, ls="--", label="estimated")
    a.set_xlabel("y east (m)")
    a.set_ylabel("x north (m)")
    a.set_aspect("equal", adjustable="datalim")
    a.legend(loc="best", fontsize=8)
    a.set_title("(a) track")
    b = fig.add_subplot(grid[0, 1])
    b.plot(t, _deg(col("wind_from_raw_rad")), lw=0.4, color="0.7", label="raw")
    b.plot(t, _deg(col("wind_from_rad")), lw=0.6, label="true")
    b.plot(t, _deg(col("wind_from_est_rad")), lw=1.0, label="estimated")
    b.set_ylabel("deg")
    b.legend(loc="best", fontsize=8)
    b.set_title("(b) true-wind direction (from)")
    c = fig.add_subplot(grid[1, 1], sharex=b)
    x, y = col("x_m"), col("y_m")
    gps = np.hypot(col("gps_x_m") - x, col("gps_y_m") - y)
    fix = np.isfinite(gps)
    c.plot(t[fix], gps[fix], ".", ms=1.0, color="0.7", label="raw GPS")
    c.plot(t, np.hypot(col("x_est_m") - x, col("y_est_m") - y), lw=0.8, label="estimate")
    c.set_xlabel("t (s)")
    c.set_ylabel("m")
    c.legend(loc="best", fontsize=8)
    c.set_title("(c) position error")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path
