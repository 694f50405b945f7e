"""Animation of a run seen from above (east right, north up), drawn on a figure with its own
Agg canvas (matplotlib's object API; no pyplot, no backend switch).

The boat is drawn from its logged state: hull outline at heading ``psi``, the sail as a line
from the mast at ``delta_s`` to the centreline (``delta_s > 0``: boom to port), the rudder at
``delta_r`` (``delta_r > 0``: trailing edge to starboard). Body axes: x forward, y starboard;
earth axes: x north, y east; heading clockwise from north. A GIF is always written
(PillowWriter); an MP4 too when ``ffmpeg`` is on ``PATH``.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
from matplotlib import animation
from matplotlib.figure import Figure

from sailnmpc.analysis.plots import new_figure
from sailnmpc.scenarios.schema import ScenarioError
from sailnmpc.sim.log import Result
from sailnmpc.sim.outputs import OutputError, check_writable


class AnimateError(ScenarioError):
    """The folder cannot be animated; ``str(err)`` is one line."""


def hull_outline() -> np.ndarray:
    """Body-frame hull outline of the 3.5 m Seagull, shape ``(n, 2)`` (x forward, y starboard).

    The transom is at the rudder stock (x = -1.6 m, Table A1), the bow 3.5 m ahead.
    """
    half = np.array([[1.9, 0.0], [1.3, 0.32], [0.4, 0.45], [-0.8, 0.43], [-1.6, 0.33]])
    port = half[::-1] * np.array([1.0, -1.0])
    return np.vstack([half, port[:-1]])


def body_to_earth(
    points: np.ndarray, x: float, y: float, psi: float, scale: float = 1.0
) -> np.ndarray:
    """Rotate body-frame points ``(xb, yb)`` by heading ``psi`` and shift them to ``(x, y)``.

    Parameters
    ----------
    points : np.ndarray
        Shape ``(n, 2)``: body x forward, body y starboard (m).
    x, y : float
        Earth position of the body origin: x north, y east (m).
    psi : float
        Heading, clockwise from north (rad).
    scale : float
        Drawing scale of the boat about its origin.

    Returns
    -------
    np.ndarray
        Shape ``(n, 2)``: earth x north, y east (m).
    """
    c, s = math.cos(psi), math.sin(psi)
    rot = np.array([[c, -s], [s, c]])
    return np.array([x, y]) + scale * np.asarray(points, dtype=float) @ rot.T


def boat_geometry(
    x: float,
    y: float,
    psi: float,
    delta_s: float,
    delta_r: float,
    scale: float = 1.0,
    mast_x: float = 0.29,
    boom_m: float = 1.5,
    rudder_x: float = -1.6,
    rudder_m: float = 0.45,
) -> dict[str, np.ndarray]:
    """Earth-frame coordinates (columns x north, y east) of the hull, sail and rudder.

    Parameters
    ----------
    x, y, psi : float
        Position (m, north / east) and heading (rad, clockwise from north).
    delta_s : float
        Sail angle to the centreline (rad); ``> 0`` puts the boom end to port.
    delta_r : float
        Rudder angle (rad); ``> 0`` puts the trailing edge to starboard.
    scale : float
        Drawing scale of the boat (1 = true size).
    mast_x, boom_m, rudder_x, rudder_m : float
        Mast and rudder stock positions on the centreline (m, body x) and the lengths of the
        boom and the rudder blade drawn (m).

    Returns
    -------
    dict
        ``hull`` (closed polygon), ``sail`` (mast, boom end) and ``rudder`` (stock, trailing
        edge), each of shape ``(n, 2)``.
    """
    sail = np.array(
        [[mast_x, 0.0], [mast_x - boom_m * math.cos(delta_s), -boom_m * math.sin(delta_s)]]
    )
    rudder = np.array(
        [[rudder_x, 0.0], [rudder_x - rudder_m * math.cos(delta_r), rudder_m * math.sin(delta_r)]]
    )
    hull = hull_outline()
    hull = np.vstack([hull, hull[:1]])
    return {
        name: body_to_earth(pts, x, y, psi, scale)
        for name, pts in (("hull", hull), ("sail", sail), ("rudder", rudder))
    }


def wind_arrow(from_rad: float) -> tuple[float, float]:
    """Unit vector (east, north) pointing where the wind blows TO, in plot coordinates."""
    return -math.sin(from_rad), -math.cos(from_rad)


def corridor_lines(result: Result, corridor_m: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """The two corridor bounds (east, north arrays, NaN off the upwind legs, mode == 2)."""
    xd, yd = result["x_d_m"], result["y_d_m"]
    upwind = (result["mode"] == 2) & np.isfinite(xd) & np.isfinite(yd)
    if not np.any(upwind) or len(result) < 2:
        return []
    dx, dy = np.gradient(np.nan_to_num(xd)), np.gradient(np.nan_to_num(yd))
    norm = np.hypot(dx, dy)
    ok = upwind & (norm > 1e-9)
    safe = np.where(ok, norm, 1.0)
    nx, ny = -dy / safe, dx / safe
    return [
        (
            np.where(ok, yd + s * corridor_m * ny, np.nan),
            np.where(ok, xd + s * corridor_m * nx, np.nan),
        )
        for s in (-1.0, 1.0)
    ]


def frame_indices(
    n: int, dt: float, fps: float, speedup: float | None, max_frames: int
) -> np.ndarray:
    """Sample indices of the frames: ``speedup`` seconds of run per second of animation
    (default: whatever fits the run into ``max_frames`` frames), at most ``max_frames``."""
    duration = max(dt * (n - 1), dt)
    if speedup is None:
        count = max_frames
    else:
        count = min(max_frames, int(math.ceil(duration / speedup * fps)) + 1)
    count = max(2, min(count, n))
    return np.unique(np.round(np.linspace(0, n - 1, count)).astype(int))


def _read_run(run_dir: Path) -> tuple[Result, dict]:
    csv, summ = run_dir / "timeseries.csv", run_dir / "summary.json"
    if not csv.is_file():
        hint = (
            " (a compare folder: animate one of its sub-folders)"
            if (run_dir / "compare.json").is_file()
            else ""
        )
        raise AnimateError(f"{run_dir}: not a run folder, no timeseries.csv{hint}")
    try:
        result = Result.from_csv(csv)
        summary = json.loads(summ.read_text()) if summ.is_file() else {}
    except (OSError, ValueError) as err:
        raise AnimateError(f"{csv}: cannot read: {err}".splitlines()[0]) from None
    if len(result) < 2:
        raise AnimateError(f"{csv}: fewer than 2 samples, nothing to animate")
    return result, summary


def _outputs(run_dir: Path, out: Path | None) -> tuple[Path, Path | None]:
    gif = run_dir / "animation.gif" if out is None else Path(out)
    if gif.suffix.lower() not in (".gif", ".mp4"):
        raise AnimateError(f"--out {gif}: expected a .gif or .mp4 file name")
    gif = gif.with_suffix(".gif")
    mp4 = gif.with_suffix(".mp4") if shutil.which("ffmpeg") else None
    return gif, mp4


def _save(anim: animation.FuncAnimation, path: Path, writer: animation.AbstractMovieWriter) -> None:
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
        os.close(fd)
        anim.save(tmp, writer=writer, dpi=100)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except OSError as err:
        raise OutputError(f"{path}: cannot write: {err.strerror or err}") from None
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)


def build_animation(
    result: Result,
    summary: dict,
    fps: float = 20.0,
    speedup: float | None = None,
    max_frames: int = 300,
    window_m: float = 60.0,
    boat_scale: float = 2.0,
    size_px: int = 480,
    follow_step_m: float = 0.0,
) -> tuple[Figure, animation.FuncAnimation]:
    """The figure and FuncAnimation of a run (call ``anim.save``).

    Parameters
    ----------
    result : Result
        The run's log (e.g. :meth:`Result.from_csv`).
    summary : dict
        The run's ``summary.json`` (name, corridor half-width); may be empty.
    fps, speedup, max_frames
        See :func:`frame_indices`.
    window_m : float
        Side of the square view that follows the boat (m).
    boat_scale : float
        Drawing scale of the boat (it is 3.5 m long: tiny in a 60 m view).
    size_px : int
        Width and height of the frames (pixels, at 100 dpi).
    follow_step_m : float
        If > 0, the view re-centres in steps of this size instead of every frame.
    """
    scen = summary.get("scenario", {})
    name = scen.get("scenario", {}).get("name", "")
    corridor = (scen.get("guidance") or {}).get("corridor_m")
    t, x, y = result.t_s, result["x_m"], result["y_m"]
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.1
    idx = frame_indices(len(result), dt, fps, speedup, max_frames)
    run_per_s = (t[idx[-1]] - t[idx[0]]) / max(len(idx) / fps, 1e-9)
    has_ref = bool(np.any(np.isfinite(result["x_d_m"])))
    lines = corridor_lines(result, float(corridor)) if corridor else []

    fig = new_figure((size_px / 100, size_px / 100), dpi=100)
    ax = fig.add_axes((0.11, 0.09, 0.86, 0.84))
    ins = fig.add_axes((0.70, 0.66, 0.26, 0.26))
    for a in (ax, ins):
        a.set_aspect("equal", adjustable="box")
        if has_ref:
            a.plot(result["y_d_m"], result["x_d_m"], "k--", lw=0.6, alpha=0.6)
        for ce, cn in lines:
            a.plot(ce, cn, "r:", lw=0.8)
    ax.set_xlabel("y east (m)", fontsize=8)
    ax.set_ylabel("x north (m)", fontsize=8)
    ax.tick_params(labelsize=7)
    ins.plot(y, x, color="0.75", lw=0.6)
    pad = max(5.0, 0.05 * max(np.ptp(x), np.ptp(y)))
    ins.set_xlim(np.nanmin(y) - pad, np.nanmax(y) + pad)
    ins.set_ylim(np.nanmin(x) - pad, np.nanmax(x) + pad)
    ins.set_xticks([])
    ins.set_yticks([])
    ins.set_facecolor((1, 1, 1, 0.85))

    (trail,) = ax.plot([], [], color="tab:blue", lw=1.0)
    (hull,) = ax.plot([], [], color="k", lw=1.0)
    (sail,) = ax.plot([], [], color="tab:orange", lw=2.0, solid_capstyle="round")
    (rudder,) = ax.plot([], [], color="tab:red", lw=1.6)
    (ref,) = ax.plot([], [], "kx", ms=6, mew=1.2)
    (ins_trail,) = ins.plot([], [], color="tab:blue", lw=0.8)
    (ins_dot,) = ins.plot([], [], "o", color="tab:blue", ms=3)
    arrow = ax.annotate(
        "",
        xy=(0.12, 0.85),
        xytext=(0.12, 0.85),
        xycoords="axes fraction",
        textcoords="axes fraction",
        arrowprops={"arrowstyle": "-|>", "color": "tab:green", "lw": 1.8},
    )
    wind_text = ax.text(
        0.12, 0.70, "", transform=ax.transAxes, ha="center", fontsize=7, color="tab:green"
    )
    ax.text(0.12, 0.95, "wind", transform=ax.transAxes, ha="center", fontsize=7, color="tab:green")
    info = fig.text(0.11, 0.945, "", fontsize=8, family="monospace")
    fig.text(
        0.97,
        0.01,
        f"boat x{boat_scale:g}, run x{run_per_s:.0f}",
        fontsize=6,
        ha="right",
        color="0.4",
    )
    if name:
        fig.text(0.97, 0.945, name, fontsize=8, ha="right")

    def draw(j: int) -> None:
        k = int(idx[j])
        geo = boat_geometry(
            x[k],
            y[k],
            result["psi_rad"][k],
            result["delta_s_rad"][k],
            result["delta_r_rad"][k],
            scale=boat_scale,
        )
        for artist, key in ((hull, "hull"), (sail, "sail"), (rudder, "rudder")):
            artist.set_data(geo[key][:, 1], geo[key][:, 0])
        trail.set_data(y[: k + 1], x[: k + 1])
        ins_trail.set_data(y[: k + 1], x[: k + 1])
        ins_dot.set_data([y[k]], [x[k]])
        if has_ref and np.isfinite(result["x_d_m"][k]):
            ref.set_data([result["y_d_m"][k]], [result["x_d_m"][k]])
        else:
            ref.set_data([], [])
        half = window_m / 2
        cy, cx = y[k], x[k]
        if follow_step_m > 0:
            cy, cx = (follow_step_m * round(v / follow_step_m) for v in (cy, cx))
        ax.set_xlim(cy - half, cy + half)
        ax.set_ylim(cx - half, cx + half)
        e, n = wind_arrow(result["wind_from_rad"][k])
        arrow.xy = (0.12 + 0.08 * e, 0.85 + 0.08 * n)
        arrow.set_position((0.12 - 0.08 * e, 0.85 - 0.08 * n))
        wind_text.set_text(f"{result['wind_speed_mps'][k]:.1f} m/s")
        info.set_text(
            f"t {t[k]:6.1f} s  u {result['u_mps'][k]:4.2f} m/s  "
            f"roll {math.degrees(result['phi_rad'][k]):5.1f} deg"
        )

    anim = animation.FuncAnimation(fig, draw, frames=len(idx), interval=1000 / fps, blit=False)
    return fig, anim


def animate(
    run_dir: Path,
    out: Path | None = None,
    fps: float = 20.0,
    speedup: float | None = None,
    max_frames: int = 300,
    window_m: float = 60.0,
    boat_scale: float = 2.0,
) -> list[Path]:
    """Animate a run folder: ``animation.gif`` (and ``.mp4`` when ffmpeg is on PATH).

    Parameters
    ----------
    run_dir : Path
        A run folder (``timeseries.csv``, optionally ``summary.json``).
    out : Path, optional
        The GIF path (default ``run_dir/animation.gif``); the MP4 gets the same stem.
    fps : float
        Frames per second of the animation.
    speedup : float, optional
        Seconds of run per second of animation; default: fit the run into ``max_frames``.
    max_frames : int
        Upper bound on the frame count (the log is subsampled).
    window_m, boat_scale
        See :func:`build_animation`.

    Returns
    -------
    list of Path
        The files written (each written to a temporary file and renamed into place).
    """
    if not (fps > 0 and math.isfinite(fps)):
        raise AnimateError(f"--fps: expected a value > 0 (got {fps})")
    if speedup is not None and not (speedup > 0 and math.isfinite(speedup)):
        raise AnimateError(f"--speedup: expected a value > 0 (got {speedup})")
    if max_frames < 2:
        raise AnimateError(f"--max-frames: expected at least 2 (got {max_frames})")
    run_dir = Path(run_dir)
    result, summary = _read_run(run_dir)
    gif, mp4 = _outputs(run_dir, out)
    check_writable(gif.parent)
    _, anim = build_animation(result, summary, fps, speedup, max_frames, window_m, boat_scale)
    written = []
    # matplotlib's stubs say fps: int; the writers take any positive frame rate (--fps 12.5)
    _save(anim, gif, animation.PillowWriter(fps=fps))  # type: ignore[arg-type]
    written.append(gif)
    if mp4 is not None:
        _save(anim, mp4, animation.FFMpegWriter(fps=fps, bitrate=800))  # type: ignore[arg-type]
        written.append(mp4)
    return written
