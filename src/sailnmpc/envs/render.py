"""``render_mode="rgb_array"``: one frame of the boat seen from above, drawn with the
animation's geometry (:func:`sailnmpc.analysis.animate.boat_geometry`, east right, north up)
on a figure with its own Agg canvas, built once and updated in place per frame."""

from __future__ import annotations

import math

import numpy as np

from sailnmpc.analysis.animate import boat_geometry, wind_arrow
from sailnmpc.analysis.plots import new_figure
from sailnmpc.core.state import S
from sailnmpc.core.types import Reference, WindSample


class BoatRenderer:
    """Frames of ``size_px`` x ``size_px`` pixels of a ``window_m`` view that follows the
    boat (drawn ``boat_scale`` times its size), with its track, the reference point of the
    path and the wind arrow.

    Parameters
    ----------
    title : str
        Text at the top right (the scenario's name).
    corridor_m : float
        Half-width of the upwind corridor, drawn about the reference point (0: none).
    size_px, window_m, boat_scale
        Frame size (pixels), side of the view (m), drawing scale of the boat.
    """

    def __init__(
        self,
        title: str = "",
        corridor_m: float = 0.0,
        size_px: int = 400,
        window_m: float = 60.0,
        boat_scale: float = 2.0,
    ) -> None:
        self.window_m = window_m
        self.boat_scale = boat_scale
        self.corridor_m = corridor_m
        self.fig = new_figure((size_px / 100, size_px / 100), dpi=100)
        ax = self.fig.add_axes((0.13, 0.1, 0.84, 0.8))
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("y east (m)", fontsize=8)
        ax.set_ylabel("x north (m)", fontsize=8)
        ax.tick_params(labelsize=7)
        self.ax = ax
        (self.trail,) = ax.plot([], [], color="tab:blue", lw=1.0)
        (self.hull,) = ax.plot([], [], color="k", lw=1.0)
        (self.sail,) = ax.plot([], [], color="tab:orange", lw=2.0, solid_capstyle="round")
        (self.rudder,) = ax.plot([], [], color="tab:red", lw=1.6)
        (self.ref,) = ax.plot([], [], "kx", ms=6, mew=1.2)
        (self.wind,) = ax.plot([], [], color="tab:green", lw=1.8)
        self.info = self.fig.text(0.13, 0.93, "", fontsize=8, family="monospace")
        if title:
            self.fig.text(0.97, 0.965, title, fontsize=8, ha="right")

    def frame(
        self, state: np.ndarray, ref: Reference, wind: WindSample, t: float, track: np.ndarray
    ) -> np.ndarray:
        """The RGB frame (``(H, W, 3)`` uint8) of ``state`` at ``t`` (s), ``track`` the
        positions so far (``(n, 2)``, north / east m)."""
        x, y = float(state[S.X]), float(state[S.Y])
        geo = boat_geometry(
            x, y, float(state[S.PSI]), float(state[S.DS]), float(state[S.DR]), self.boat_scale
        )
        for artist, key in ((self.hull, "hull"), (self.sail, "sail"), (self.rudder, "rudder")):
            artist.set_data(geo[key][:, 1], geo[key][:, 0])
        self.trail.set_data(track[:, 1], track[:, 0])
        if math.isfinite(ref.x_d_m) and math.isfinite(ref.y_d_m):
            self.ref.set_data([ref.y_d_m], [ref.x_d_m])
        else:
            self.ref.set_data([], [])
        half = self.window_m / 2
        self.ax.set_xlim(y - half, y + half)
        self.ax.set_ylim(x - half, x + half)
        east, north = wind_arrow(wind.from_rad)
        cy, cx, arm = y + 0.75 * half, x + 0.75 * half, 0.15 * half
        self.wind.set_data([cy - arm * east, cy + arm * east], [cx - arm * north, cx + arm * north])
        self.info.set_text(
            f"t {t:6.1f} s  u {state[S.U]:4.2f} m/s  roll {math.degrees(state[S.PHI]):5.1f} deg"
            f"  wind {wind.speed_mps:4.1f} m/s"
        )
        canvas = self.fig.canvas
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()  # type: ignore[attr-defined]
