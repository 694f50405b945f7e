"""Output of a speed polar (:mod:`sailnmpc.model.polar`): ``polar.json``, the polar figure and
a text table (paper Fig. 1; spec section 3)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from matplotlib.projections.polar import PolarAxes

from sailnmpc.analysis.plots import new_figure
from sailnmpc.model.polar import Polar
from sailnmpc.sim.outputs import atomic_write


def write_polar(polar: Polar, out_dir: Path) -> list[Path]:
    """Write ``polar.json`` and ``polar.png`` (both halves, no-go zone shaded) into ``out_dir``.

    Both files are written atomically. Returns the two paths.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    json_path = out_dir / "polar.json"
    png_path = out_dir / "polar.png"
    text = json.dumps(polar.to_json_dict(), indent=2) + "\n"
    atomic_write(json_path, lambda fh: fh.write(text), binary=False)

    fig = new_figure((6.0, 6.0))
    ax = fig.add_subplot(projection="polar")
    assert isinstance(ax, PolarAxes)
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    theta = np.concatenate([-polar.twa_rad[::-1], polar.twa_rad[1:]])
    speed = np.concatenate([polar.speed_mps[::-1], polar.speed_mps[1:]])
    ax.plot(theta, speed, "b-", lw=1.8, label="max steady speed")
    rmax = 1.1 * float(np.max(polar.speed_mps)) if np.max(polar.speed_mps) > 0 else 1.0
    zone = np.linspace(-polar.no_go_half_rad, polar.no_go_half_rad, 50)
    ax.fill_between(zone, 0.0, rmax, color="red", alpha=0.2, label="no-go zone (best VMG)")
    ax.set_ylim(0.0, rmax)
    ax.set_title(
        f"Speed polar (m/s), true wind {polar.wind_speed_mps:g} m/s from 0 deg;\n"
        f"no-go half-angle {math.degrees(polar.no_go_half_rad):.1f} deg",
        fontsize=10,
    )
    ax.legend(loc="lower left", fontsize=8)
    atomic_write(png_path, lambda fh: fig.savefig(fh, format="png", dpi=120), binary=True)
    return [json_path, png_path]


def print_polar_table(polar: Polar) -> str:
    """Text table of the polar: TWA (deg), speed (m/s), sail, rudder, roll (deg), sway and
    velocity made good to windward (m/s)."""
    lines = [
        f"polar at true wind {polar.wind_speed_mps:g} m/s, "
        f"no-go half-angle {math.degrees(polar.no_go_half_rad):.1f} deg (best VMG to windward "
        f"{polar.best_vmg_mps:.3f} m/s)",
        f"{'TWA':>6} {'speed':>7} {'sail':>7} {'rudder':>7} {'roll':>6} {'sway':>7} {'VMG':>7}",
        f"{'deg':>6} {'m/s':>7} {'deg':>7} {'deg':>7} {'deg':>6} {'m/s':>7} {'m/s':>7}",
    ]
    for t, u, s, d, f, v, g in zip(
        polar.twa_rad,
        polar.speed_mps,
        polar.sail_rad,
        polar.rudder_rad,
        polar.roll_rad,
        polar.sway_mps,
        polar.vmg_mps(),
        strict=True,
    ):
        lines.append(
            f"{math.degrees(t):6.1f} {u:7.3f} {math.degrees(s):7.2f} "
            f"{math.degrees(d):7.2f} {math.degrees(f):6.2f} {v:7.3f} {g:7.3f}"
        )
    return "\n".join(lines)
