"""Tests of the steady-state speed polar (src/sailnmpc/model/polar.py; paper Fig. 1, spec [A15])."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from sailnmpc.analysis.polar_output import print_polar_table, write_polar
from sailnmpc.core.state import S
from sailnmpc.core.types import WindSample, rate_towards
from sailnmpc.model.dynamics import NumpyMath, rhs
from sailnmpc.model.params import Limits, PlantConfig, seagull
from sailnmpc.model.plant import Plant
from sailnmpc.model.polar import Polar, compute_polar


@pytest.fixture(scope="module")
def polar() -> Polar:
    return compute_polar(seagull(), Limits(), 12.0)


def test_grid_of_angles() -> None:
    pol = compute_polar(seagull(), Limits(), 12.0, twa_step_deg=5.0)
    assert pol.twa_rad.size == 37
    np.testing.assert_allclose(np.degrees(pol.twa_rad), np.arange(0.0, 181.0, 5.0), atol=1e-12)
    for arr in (pol.speed_mps, pol.sail_rad, pol.rudder_rad, pol.roll_rad, pol.sway_mps):
        assert arr.shape == pol.twa_rad.shape
        assert np.all(np.isfinite(arr))


def test_points_are_steady_states_within_limits(polar: Polar) -> None:
    """Each point solves u_dot = v_dot = p_dot = r_dot = 0 (p = r = 0), on both sides of the
    wind, and respects Table 1's roll, sail and rudder bounds."""
    lim = Limits()
    bp = seagull()
    assert np.all(polar.speed_mps >= 0.0)
    assert np.all(np.abs(polar.roll_rad) <= lim.roll_max_rad + 1e-9)
    assert np.all(np.abs(polar.sail_rad) <= lim.sail_max_rad + 1e-9)
    assert np.all(np.abs(polar.rudder_rad) <= lim.rudder_max_rad + 1e-9)
    for side in (1.0, -1.0):
        for t in polar.twa_rad:
            a = side * t
            x = [
                polar.speed_at(a),
                polar.sway_at(a),
                0.0,
                0.0,
                polar.roll_at(a),
                a,
                0.0,
                0.0,
                polar.sail_at(a),
                polar.rudder_at(a),
            ]
            d = rhs(NumpyMath, x, [0.0, 0.0], 12.0, 0.0, bp)
            assert np.max(np.abs(d[:4])) < 1e-6


def test_negligible_speed_head_to_wind(polar: Polar) -> None:
    assert polar.speed_at(0.0) < 0.01
    assert polar.speed_at(math.radians(5.0)) < 0.05


def test_no_go_half_angle_is_best_vmg_and_plausible(polar: Polar) -> None:
    half = math.degrees(polar.no_go_half_rad)
    assert 30.0 < half < 60.0
    # the grid's best upwind VMG (max-speed trims) lies within a few degrees of it
    vmg = polar.vmg_mps()
    k = int(np.argmax(np.where(polar.twa_rad < math.pi / 2, vmg, -np.inf)))
    assert abs(math.degrees(polar.twa_rad[k]) - half) <= 6.0
    # the refined optimum (trim and angle free) beats every grid point (max-speed trims)
    assert vmg[k] <= polar.best_vmg_mps < vmg[k] + 0.1
    # much faster (and more sailable) outside the zone than deep inside it
    assert polar.speed_at(math.radians(10.0)) < 0.3 * float(np.max(polar.speed_mps))


def test_no_go_angle_insensitive_to_wind_speed() -> None:
    angles = [
        math.degrees(compute_polar(seagull(), Limits(), v, twa_step_deg=10.0).no_go_half_rad)
        for v in (8.0, 16.0)
    ]
    assert abs(angles[0] - angles[1]) < 3.0


def test_speed_shape(polar: Polar) -> None:
    """In this model (flat-plate sail with normal force only, hull resistance x kF = 6.23) the
    polar speed grows with TWA from close-hauled all the way to a very flat maximum dead
    downwind. The maximum stays below Table 1's 3 m/s (spec [A4]) and about 1.4 m/s is
    available at 50 deg (spec [A15])."""
    u = polar.speed_mps
    deg = np.degrees(polar.twa_rad)
    umax = float(np.max(u))
    assert 2.0 < umax < 3.0
    assert np.all(np.diff(u[deg >= 10.0]) > -1e-6)
    assert polar.speed_at(math.radians(150.0)) > 0.98 * umax
    assert 1.3 < polar.speed_at(math.radians(50.0)) < 1.5
    assert 2.0 < polar.speed_at(math.radians(90.0)) < 2.3


def test_leeward_trim_signs(polar: Polar) -> None:
    """Wind from port (TWA > 0): boom to starboard (delta_s < 0), heel to starboard and leeway
    to starboard (spec sections 1.2, 3)."""
    inside = (polar.twa_rad > math.radians(10.0)) & (polar.twa_rad < math.radians(175.0))
    assert np.all(polar.sail_rad[inside] < 0.0)
    assert np.all(polar.roll_rad[inside] > 0.0)
    assert np.all(polar.sway_mps[inside] > 0.0)


def test_mirror_symmetry_and_wrapping(polar: Polar) -> None:
    a = np.radians(np.linspace(0.0, 180.0, 73))
    np.testing.assert_allclose(polar.speed_at(-a), polar.speed_at(a), atol=1e-14)
    for fn in (polar.sail_at, polar.rudder_at, polar.roll_at, polar.sway_at):
        np.testing.assert_allclose(fn(-a[:-1]), -fn(a[:-1]), atol=1e-14)
    t = math.radians(37.0)
    assert polar.speed_at(t + 2.0 * math.pi) == pytest.approx(polar.speed_at(t), abs=1e-12)
    assert polar.speed_at(t - 4.0 * math.pi) == pytest.approx(polar.speed_at(t), abs=1e-12)
    assert polar.speed_at(2.0 * math.pi - t) == pytest.approx(polar.speed_at(t), abs=1e-12)
    assert isinstance(polar.speed_at(t), float)
    # dead downwind maps onto +180 deg from either side (no spurious flip of the sail)
    for b in (math.pi, -math.pi, 3.0 * math.pi):
        assert polar.sail_at(b) == polar.sail_rad[-1]
    # interpolation between grid points
    mid = 0.5 * (polar.speed_mps[9] + polar.speed_mps[10])
    assert polar.speed_at(math.radians(47.5)) == pytest.approx(mid, abs=1e-12)


def test_json_structure_and_files(polar: Polar, tmp_path: Path) -> None:
    d = polar.to_json_dict()
    assert set(d) == {"wind_speed_mps", "no_go_half_angle_deg", "best_vmg_mps", "points"}
    assert d["wind_speed_mps"] == 12.0
    assert d["no_go_half_angle_deg"] == pytest.approx(math.degrees(polar.no_go_half_rad))
    assert len(d["points"]) == 37
    for p in d["points"]:
        assert {"twa_deg", "speed_mps", "sail_deg", "roll_deg"} <= set(p)
        assert all(isinstance(v, float) for v in p.values())
    assert [p["twa_deg"] for p in d["points"]] == pytest.approx(list(range(0, 181, 5)))
    back = Polar.from_json_dict(json.loads(json.dumps(d)))
    np.testing.assert_allclose(back.speed_mps, polar.speed_mps, atol=1e-6)
    np.testing.assert_allclose(back.sail_rad, polar.sail_rad, atol=1e-7)
    assert back.best_vmg_mps == pytest.approx(polar.best_vmg_mps, abs=1e-6)

    paths = write_polar(polar, tmp_path / "out")
    assert [p.name for p in paths] == ["polar.json", "polar.png"]
    assert json.loads(paths[0].read_text()) == json.loads(json.dumps(d))
    assert paths[1].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["polar.json", "polar.png"]
    write_polar(polar, tmp_path / "out")  # overwrite in place
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["polar.json", "polar.png"]


def test_table(polar: Polar) -> None:
    text = print_polar_table(polar)
    lines = text.splitlines()
    assert len(lines) == 3 + 37
    assert "TWA" in lines[1] and "rudder" in lines[1]
    assert lines[-1].split()[0] == "180.0"


def test_u_max(polar: Polar) -> None:
    wind = WindSample(12.0, 0.3)
    beam = 0.3 + math.pi / 2
    assert polar.u_max(beam, wind) == pytest.approx(0.9 * polar.speed_at(math.pi / 2))
    assert polar.u_max(beam, wind, margin=1.0) == pytest.approx(polar.speed_at(math.pi / 2))
    # mirrored and wrapped headings
    assert polar.u_max(0.3 - math.pi / 2, wind) == pytest.approx(polar.u_max(beam, wind))
    assert polar.u_max(beam + 2.0 * math.pi, wind) == pytest.approx(polar.u_max(beam, wind))
    # linear wind scaling, then the cap
    half = WindSample(6.0, 0.3)
    assert polar.u_max(beam, half) == pytest.approx(0.5 * polar.u_max(beam, wind))
    assert polar.u_max(beam, WindSample(40.0, 0.3)) == 3.0
    assert polar.u_max(beam, WindSample(40.0, 0.3), cap=2.5) == 2.5
    # no speed head to wind or without wind
    assert polar.u_max(0.3, wind) < 0.01
    assert polar.u_max(beam, WindSample(0.0, 0.3)) == 0.0


def test_wind_scaling_accuracy(polar: Polar) -> None:
    """Linear scaling of the 12 m/s polar predicts the 8 and 16 m/s polars within 6 %
    outside the no-go zone (under-predicts at 8 m/s, over-predicts at 16 m/s)."""
    for v, sign in ((8.0, -1.0), (16.0, 1.0)):
        other = compute_polar(seagull(), Limits(), v, twa_step_deg=10.0)
        keep = other.twa_rad >= math.radians(40.0)
        scaled = polar.speed_at(other.twa_rad[keep]) * v / 12.0
        rel = (scaled - other.speed_mps[keep]) / other.speed_mps[keep]
        assert np.max(np.abs(rel)) < 0.06
        assert np.all(sign * rel >= -1e-9)


@pytest.mark.parametrize("twa_deg", [90.0, -90.0, 45.0, 135.0])
def test_polar_speed_reached_in_simulation(polar: Polar, twa_deg: float) -> None:
    """Plant (RK4) with the sail held at the polar's angle and a PD rudder heading-hold
    settles at the polar speed (beam reach is the main case)."""
    lim = Limits()
    plant = Plant(seagull(), lim, PlantConfig())
    dt = plant.config.sample_time_s
    wind = WindSample(12.0, 0.0)
    twa = math.radians(twa_deg)
    ds, dr0 = polar.sail_at(twa), polar.rudder_at(twa)
    x = np.zeros(10)
    x[S.U], x[S.PSI], x[S.DS], x[S.DR] = 1.0, twa, ds, dr0
    speeds = []
    for _ in range(2000):  # 200 s
        dr_cmd = float(
            np.clip(dr0 + (twa - x[S.PSI]) - x[S.R], -lim.rudder_max_rad, lim.rudder_max_rad)
        )
        rates = np.array(
            [
                rate_towards(ds, x[S.DS], lim.sail_rate_max_radps, dt),
                rate_towards(dr_cmd, x[S.DR], lim.rudder_rate_max_radps, dt),
            ]
        )
        x = plant.step(x, rates, wind)
        speeds.append(x[S.U])
    settled = float(np.mean(speeds[-200:]))
    assert settled == pytest.approx(polar.speed_at(twa), rel=0.01)
    assert abs(x[S.PSI] - twa) < math.radians(0.5)
    assert x[S.PHI] == pytest.approx(polar.roll_at(twa), abs=math.radians(0.2))
