"""Animation: boat geometry in the earth frame (analytic cases), wind arrow, corridor, frame
sampling, and a short GIF with the expected frame count."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

from sailnmpc.analysis import animate as anim_mod
from sailnmpc.analysis.animate import (
    AnimateError,
    animate,
    boat_geometry,
    corridor_lines,
    frame_indices,
    wind_arrow,
)
from sailnmpc.api import run_to_dir
from sailnmpc.scenarios.schema import parse_scenario
from sailnmpc.sim.log import Result

SCENARIO = {
    "scenario": {"name": "t-anim", "duration_s": 30.0, "sample_time_s": 0.1, "seed": 1},
    "initial": {"u_mps": 0.5, "heading_deg": 90.0},
    "wind": {"kind": "constant", "speed_mps": 12.0, "from_deg": 0.0},
    "reference": {
        "kind": "trajectory",
        "legs": [
            {"duration_s": 10.0, "speed_mps": 1.0, "course_deg": 90.0},
            {"duration_s": 20.0, "speed_mps": 0.5, "course_deg": 0.0},
        ],
    },
    "guidance": {"corridor_m": 4.0},
    "controller": {"kind": "pid"},
}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("anim") / "run"
    run_to_dir(parse_scenario(SCENARIO), Path("."), out, figures=False)
    return out


def test_heading_east_puts_the_bow_east() -> None:
    geo = boat_geometry(10.0, 20.0, math.radians(90.0), 0.0, 0.0)
    hull = geo["hull"]
    bow = hull[np.argmax(hull[:, 1])]
    assert bow == pytest.approx([10.0, 21.9])  # x north unchanged, 1.9 m east of the CG
    assert np.allclose(hull[0], hull[-1])  # closed polygon
    stern = hull[np.argmin(hull[:, 1])]
    assert stern[1] == pytest.approx(20.0 - 1.6)
    # the centred sail and rudder lie on the centreline (x north = 10), aft of their pivots
    assert geo["sail"][:, 0] == pytest.approx([10.0, 10.0])
    assert geo["sail"][1, 1] < geo["sail"][0, 1]
    assert geo["rudder"][:, 0] == pytest.approx([10.0, 10.0])


def test_positive_sail_angle_puts_the_boom_to_port() -> None:
    # heading east: port is north
    mast, end = boat_geometry(0.0, 0.0, math.radians(90.0), math.radians(30.0), 0.0)["sail"]
    assert mast == pytest.approx([0.0, 0.29])
    # boom 1.5 m long, 30 deg off the aft centreline towards port (north): 0.75 m north
    assert end == pytest.approx([0.75, 0.29 - 1.5 * math.sqrt(3.0) / 2.0])
    assert end[0] > 0.0  # north of the hull
    # heading north: port is west
    _, end = boat_geometry(0.0, 0.0, 0.0, math.radians(30.0), 0.0)["sail"]
    assert end[1] < 0.0 and end[0] < 0.29
    _, end = boat_geometry(0.0, 0.0, 0.0, math.radians(-30.0), 0.0)["sail"]
    assert end[1] > 0.0  # boom to starboard (east)


def test_positive_rudder_angle_puts_the_trailing_edge_to_starboard() -> None:
    stock, edge = boat_geometry(0.0, 0.0, 0.0, 0.0, math.radians(20.0))["rudder"]
    assert stock == pytest.approx([-1.6, 0.0])
    assert edge[1] > 0.0 and edge[0] < -1.6  # heading north: starboard is east
    _, edge = boat_geometry(0.0, 0.0, math.radians(90.0), 0.0, math.radians(20.0))["rudder"]
    assert edge[0] < 0.0  # heading east: starboard is south


def test_scale_enlarges_about_the_boat_origin() -> None:
    one = boat_geometry(5.0, -3.0, 1.0, 0.4, -0.2)
    two = boat_geometry(5.0, -3.0, 1.0, 0.4, -0.2, scale=2.0)
    origin = np.array([5.0, -3.0])
    for key in one:
        assert np.allclose(two[key] - origin, 2.0 * (one[key] - origin))


def test_wind_arrow_points_where_the_wind_blows_to() -> None:
    assert wind_arrow(0.0) == pytest.approx((0.0, -1.0))  # from north: points south
    assert wind_arrow(math.radians(90.0)) == pytest.approx((-1.0, 0.0))  # from east: west
    assert wind_arrow(math.radians(225.0)) == pytest.approx((math.sqrt(0.5), math.sqrt(0.5)))


def test_frame_indices() -> None:
    idx = frame_indices(2001, 0.1, 20.0, None, 300)
    assert len(idx) == 300 and idx[0] == 0 and idx[-1] == 2000
    assert np.all(np.diff(idx) > 0)
    idx = frame_indices(2001, 0.1, 20.0, 20.0, 300)  # 200 s at x20 = 10 s = 200 frames
    assert len(idx) == 201
    assert len(frame_indices(11, 0.1, 20.0, None, 300)) == 11  # never more frames than samples


def test_corridor_is_drawn_on_the_upwind_leg_only(run_dir: Path) -> None:
    result = Result.from_csv(run_dir / "timeseries.csv")
    lines = corridor_lines(result, 4.0)
    assert len(lines) == 2
    (e1, n1), (e2, n2) = lines
    upwind = result["mode"] == 2
    assert np.any(upwind) and np.any(~upwind)
    assert np.all(np.isnan(e1[~upwind]))
    ok = np.isfinite(e1) & np.isfinite(e2)
    assert ok.sum() > 0.8 * upwind.sum()
    assert np.hypot(e1 - e2, n1 - n2)[ok] == pytest.approx(8.0)


def test_gif_has_the_expected_frames(
    run_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(anim_mod.shutil, "which", lambda name: None)  # no ffmpeg: GIF only
    out = tmp_path / "sub" / "boat.mp4"
    written = animate(run_dir, out, fps=10.0, max_frames=12)
    gif = tmp_path / "sub" / "boat.gif"
    assert written == [gif]
    with Image.open(gif) as im:
        assert im.size == (480, 480)
        assert im.n_frames == 12
        assert im.info.get("duration") == 100  # ms per frame at 10 fps
    assert sorted(p.name for p in gif.parent.iterdir()) == ["boat.gif"]  # no temporary file


def test_default_output_and_speedup(run_dir: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(anim_mod.shutil, "which", lambda name: None)
    written = animate(run_dir, fps=5.0, speedup=10.0)  # 30 s at x10 = 3 s = 15 frames + 1
    assert written == [run_dir / "animation.gif"]
    with Image.open(written[0]) as im:
        assert im.n_frames == 16


def test_mp4_beside_the_gif_when_ffmpeg_is_on_path(
    run_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    frames = []

    class FakeFFMpegWriter(anim_mod.animation.AbstractMovieWriter):
        """Stands in for FFMpegWriter: counts the frames, writes a marker file."""

        def __init__(self, fps: float, bitrate: int) -> None:
            super().__init__(fps=fps, bitrate=bitrate)

        def setup(self, fig: Any, outfile: Any, dpi: Any = None) -> None:
            super().setup(fig, outfile, dpi)

        def grab_frame(self, **savefig_kwargs: Any) -> None:
            frames.append(self.fig.canvas.get_width_height())

        def finish(self) -> None:
            Path(self.outfile).write_bytes(b"fake mp4")

    monkeypatch.setattr(anim_mod.shutil, "which", lambda name: f"/usr/bin/{name}")
    monkeypatch.setattr(anim_mod.animation, "FFMpegWriter", FakeFFMpegWriter)
    written = animate(run_dir, tmp_path / "a.gif", fps=8.0, max_frames=5)
    assert written == [tmp_path / "a.gif", tmp_path / "a.mp4"]
    assert frames == [(480, 480)] * 5
    assert (tmp_path / "a.mp4").read_bytes() == b"fake mp4"


def test_errors_are_one_line(run_dir: Path, tmp_path: Path) -> None:
    (tmp_path / "compare.json").write_text(json.dumps({}))
    for kwargs, words in (
        ({"run_dir": tmp_path}, ["timeseries.csv", "compare folder"]),
        ({"run_dir": run_dir, "fps": 0.0}, ["--fps"]),
        ({"run_dir": run_dir, "speedup": -1.0}, ["--speedup"]),
        ({"run_dir": run_dir, "out": tmp_path / "a.png"}, [".gif"]),
    ):
        with pytest.raises(AnimateError) as err:
            animate(**kwargs)
        msg = str(err.value)
        assert "\n" not in msg and all(w in msg for w in words), msg
