"""Currents and waves (issue 17, part A): the physical facts of the one model in a current,
the seeded irregular sea, the guidance over ground, and the scenario tables."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sailnmpc.api import simulate_scenario, summarize
from sailnmpc.campaign.edit import apply_overrides, rotate_data
from sailnmpc.core.state import N_SIM_STATE, S
from sailnmpc.core.types import CurrentSample, WindSample
from sailnmpc.environment.current import ConstantCurrent, CsvCurrent, TidalCurrent
from sailnmpc.environment.waves import IrregularSea, SeaState, jonswap
from sailnmpc.guidance.set_drift import (
    crab_angle,
    reach_over_ground,
    slowest_over_ground,
    water_track,
)
from sailnmpc.model.dynamics import NumpyMath, apparent_wind, rhs
from sailnmpc.model.params import Limits, PlantConfig, seagull
from sailnmpc.model.plant import Plant
from sailnmpc.scenarios import schema

R = math.radians


def _scenario(**tables: object) -> schema.Scenario:
    data: dict[str, object] = {
        "scenario": {"name": "sea", "duration_s": 20.0},
        "initial": {"u_mps": 0.8, "heading_deg": 90.0},
        "wind": {"kind": "constant", "speed_mps": 8.0, "from_deg": 0.0},
        "controller": {"kind": "pid"},
        "reference": {
            "kind": "trajectory",
            "legs": [{"duration_s": 20.0, "speed_mps": 1.0, "course_deg": 90.0}],
        },
    }
    data.update(tables)
    return schema.parse_scenario(data, "sea.toml")


def test_a_drifting_boat_moves_with_the_current() -> None:
    # no wind and no sail force: nothing acts on the water-relative velocity, which stays 0,
    # so the boat moves over ground exactly with the current, at its speed and direction
    boat = dataclasses.replace(seagull(), sail_coeff=0.0)
    plant = Plant(boat, Limits(), PlantConfig())
    current = ConstantCurrent(0.3, R(60.0)).at(0.0)
    x = np.zeros(N_SIM_STATE)
    x[S.PSI] = R(200.0)
    for _ in range(100):  # 10 s
        x = plant.step(x, np.zeros(2), WindSample(0.0, 0.0), current)
    assert np.allclose(x[[S.U, S.V, S.P, S.R, S.PHI]], 0.0, atol=1e-12)
    assert x[S.X] == pytest.approx(10.0 * 0.3 * math.cos(R(60.0)), abs=1e-9)
    assert x[S.Y] == pytest.approx(10.0 * 0.3 * math.sin(R(60.0)), abs=1e-9)


def test_apparent_wind_is_the_wind_over_the_water() -> None:
    # the air is still over ground: a boat in a current sees the apparent wind of a boat in
    # still water whose true wind is the wind relative to the water (wind minus current)
    bp = seagull()
    nu, phi, psi = (1.1, -0.05, 0.02, 0.03), R(12.0), R(70.0)
    wind_speed, wind_from = 9.0, R(20.0)
    cur = CurrentSample(0.4, -0.3)
    # the wind's velocity (towards) minus the current's, as a from-direction
    wn = -wind_speed * math.cos(wind_from) - cur.north_mps
    we = -wind_speed * math.sin(wind_from) - cur.east_mps
    rel_speed, rel_from = math.hypot(wn, we), math.atan2(-we, -wn)
    with_current = apparent_wind(
        NumpyMath, nu, phi, psi, wind_speed, wind_from, bp, (cur.north_mps, cur.east_mps)
    )
    still = apparent_wind(NumpyMath, nu, phi, psi, rel_speed, rel_from, bp)
    assert np.allclose(with_current, still, rtol=0, atol=1e-12)


def test_zero_current_and_no_waves_leave_the_model_unchanged() -> None:
    bp = seagull()
    x = [0.9, 0.1, 0.02, -0.03, 0.2, 1.0, 3.0, 4.0, 0.4, -0.1]
    plain = rhs(NumpyMath, x, [0.1, -0.2], 10.0, 0.3, bp)
    zero = rhs(NumpyMath, x, [0.1, -0.2], 10.0, 0.3, bp, (0.0, 0.0), (0.0, 0.0, 0.0))
    assert np.array_equal(plain, zero)


def test_zero_current_run_is_identical_to_no_current() -> None:
    base = simulate_scenario(_scenario())
    zero = simulate_scenario(_scenario(current={"kind": "constant", "speed_mps": 0.0}))
    for name in ("t", "state", "rates", "ref"):
        a, b = getattr(base, name, None), getattr(zero, name, None)
        if a is not None:
            assert np.array_equal(np.asarray(a), np.asarray(b)), name
    assert np.array_equal(base.final_state, zero.final_state)


def test_jonswap_variance_is_hs_squared_over_16() -> None:
    w = np.linspace(0.05, 40.0, 400_000)
    for gamma in (1.0, 3.3):
        m0 = float(np.sum(jonswap(w, 0.3, 3.0, gamma)) * (w[1] - w[0]))
        assert m0 == pytest.approx(0.3**2 / 16.0, rel=0.02)  # DNV's A_gamma: within ~1 %


def test_sea_elevation_variance_matches_hs_and_is_seeded() -> None:
    sea = IrregularSea(SeaState(significant_height_m=0.3, peak_period_s=3.0), seed=1)
    t = np.arange(0.0, 7200.0, 0.25)
    eta = np.array([sea.elevation(float(ti)) for ti in t])
    # two hours of a 3-s sea: the sample variance of a Gaussian process with this spectrum
    # has a relative spread of a few per cent
    assert float(np.var(eta)) == pytest.approx(0.3**2 / 16.0, rel=0.08)
    assert abs(float(np.mean(eta))) < 0.01
    again = IrregularSea(SeaState(significant_height_m=0.3, peak_period_s=3.0), seed=1)
    other = IrregularSea(SeaState(significant_height_m=0.3, peak_period_s=3.0), seed=2)
    bp = seagull()
    a = sea.loads(12.3, 4.0, -2.0, R(80.0), bp)
    assert a == again.loads(12.3, 4.0, -2.0, R(80.0), bp)
    assert a != other.loads(12.3, 4.0, -2.0, R(80.0), bp)


def test_wave_loads_follow_the_slope_and_vanish_head_on() -> None:
    bp = seagull()
    sea = IrregularSea(SeaState(from_rad=0.0), seed=3)
    # waves from the north: a boat heading north (or south) meets them on the bow, no slope
    # across the hull, no sway or roll load
    head = sea.loads(5.0, 0.0, 0.0, 0.0, bp)
    assert abs(head.sway_n) < 1e-9 and abs(head.roll_nm) < 1e-9 and abs(head.yaw_nm) < 1e-9
    beam = sea.loads(5.0, 0.0, 0.0, R(90.0), bp)
    # roll load = GM x sway load (both from the same slope, coefficients 1)
    assert beam.roll_nm == pytest.approx(bp.gm_t_m * beam.sway_n, rel=1e-12)
    flat = IrregularSea(SeaState(significant_height_m=0.0), seed=3)
    assert flat.loads(5.0, 0.0, 0.0, R(90.0), bp).sway_n == 0.0


def test_waves_move_the_plant_only_and_are_deterministic() -> None:
    waves = {"significant_height_m": 0.3, "peak_period_s": 3.0, "from_deg": 0.0}
    a = simulate_scenario(_scenario(waves=waves))
    b = simulate_scenario(_scenario(waves=waves))
    still = simulate_scenario(_scenario())
    assert np.array_equal(a.final_state, b.final_state)
    assert not np.array_equal(a.final_state, still.final_state)


def test_current_models() -> None:
    c = ConstantCurrent(0.5, R(90.0)).at(3.0)
    assert c.north_mps == pytest.approx(0.0, abs=1e-15) and c.east_mps == pytest.approx(0.5)
    tide = TidalCurrent(1.0, 0.0, period_s=100.0, phase_rad=0.0)
    assert tide.at(0.0).north_mps == pytest.approx(1.0)
    assert tide.at(50.0).north_mps == pytest.approx(-1.0)  # the ebb flows the other way
    assert tide.at(25.0).speed_mps == pytest.approx(0.0, abs=1e-12)


def test_csv_current(tmp_path) -> None:  # noqa: ANN001
    f = tmp_path / "tide.csv"
    f.write_text("t_s,speed_mps,towards_deg\n0,0.0,350\n10,1.0,10\n")
    c = CsvCurrent(f).at(5.0)  # halfway: 0.5 m/s towards north (through 0, not 180)
    assert c.north_mps == pytest.approx(0.5) and c.east_mps == pytest.approx(0.0, abs=1e-12)
    f.write_text("t_s,speed_mps,from_deg\n0,0.0,350\n")
    with pytest.raises(ValueError, match=r"current\.file: .*header must be"):
        CsvCurrent(f)


def test_water_track_makes_good_the_course_over_ground() -> None:
    cur = CurrentSample(-0.15, 0.25)
    for course in (R(0.0), R(90.0), R(225.0)):
        set_rad, speed = water_track(course, 0.8, cur, 0.3)
        heading = course + set_rad
        gn = speed * math.cos(heading) + cur.north_mps
        ge = speed * math.sin(heading) + cur.east_mps
        assert math.atan2(ge, gn) == pytest.approx(math.remainder(course, 2 * math.pi))
        assert math.hypot(gn, ge) == pytest.approx(0.8)
    # a current at the boat's own speed against the course: nothing is made good
    assert reach_over_ground(1.0, CurrentSample(0.0, -1.0), R(90.0)) == 0.0
    assert reach_over_ground(1.0, CurrentSample(0.0, 0.5), R(90.0)) == pytest.approx(1.5)


def test_crab_angle_holds_the_course_and_the_slowest_speed_rises_to_windward() -> None:
    cur = CurrentSample(0.2, 0.0)  # towards the north, the wind's from-direction
    course, speed = R(90.0), 1.3
    gamma = crab_angle(course, speed, cur)
    gn = speed * math.cos(course + gamma) + cur.north_mps
    assert gn == pytest.approx(0.0, abs=1e-12)  # no drift off the line to the east
    bp, sail_max = seagull(), R(90.0)
    still = slowest_over_ground(course, CurrentSample(), 12.0, 0.0, bp, sail_max, 3.0)
    assert still < 0.05  # on a beam reach the eased wing depowers the boat
    # set to windward the boat bears away to hold the line, where the eased wing still drives:
    # it cannot sail slower than about 1.1 m/s, more in more wind; set to leeward it can
    slow = [slowest_over_ground(course, cur, w, 0.0, bp, sail_max, 3.0) for w in (10.0, 12.0)]
    assert 1.0 < slow[1] < 1.2 and slow[0] < slow[1]
    lee = slowest_over_ground(course, CurrentSample(-0.2, 0.0), 12.0, 0.0, bp, sail_max, 3.0)
    assert lee < 0.05


def test_a_cross_current_shifts_the_boards_not_the_upwind_reach() -> None:
    from sailnmpc.guidance.feasible import tacking_made_good
    from sailnmpc.model.polar import compute_polar

    polar = compute_polar(seagull(), Limits(), 12.0)
    still = tacking_made_good(polar, 0.0, R(50.0), 1.0)
    # dead upwind the two boards make the same speed along the course: a current across it
    # changes only how long each is sailed
    assert tacking_made_good(polar, 0.0, R(50.0), 1.0, 0.2) == pytest.approx(still, rel=1e-12)
    off = tacking_made_good(polar, R(20.0), R(50.0), 1.0)
    assert tacking_made_good(polar, R(20.0), R(50.0), 1.0, 0.2) != pytest.approx(off)


def test_current_against_the_course_at_the_boats_speed_is_reported_unreachable() -> None:
    # the leg (east at 1 m/s) in a current of 2 m/s towards the west: faster than the boat
    scen = _scenario(current={"kind": "constant", "speed_mps": 2.0, "towards_deg": 270.0})
    scen = scen.model_copy(
        update={"scenario": scen.scenario.model_copy(update={"duration_s": 1.0})}
    )
    result = simulate_scenario(scen)
    summary = summarize(scen, result)
    assert any("unreachable" in w for w in summary["warnings"])
    (entry,) = summary["reduced_targets"]
    assert entry["unreachable"] and entry["reachable_mps"] == 0.0
    assert entry["current_towards_deg"] == pytest.approx(-90.0)


def test_tables_can_be_added_by_set_and_rotate() -> None:
    scen = _scenario()
    assert scen.current is None and scen.waves is None
    edited = apply_overrides(
        scen,
        {
            "current.kind": "tidal",
            "current.speed_mps": 0.4,
            "current.towards_deg": 30.0,
            "waves.significant_height_m": 0.5,
            "guidance.ignore_current": True,
        },
        "--set",
    )
    assert edited.current.kind == "tidal" and edited.current.speed_mps == 0.4
    assert edited.waves.significant_height_m == 0.5 and edited.waves.peak_period_s == 3.0
    assert edited.guidance.ignore_current is True
    with pytest.raises(schema.ScenarioError, match=r"^--set: current\.speed_mps: "):
        apply_overrides(scen, {"current.kind": "constant", "current.speed_mps": -1.0}, "--set")
    with pytest.raises(schema.ScenarioError, match=r"^--set: current: .*discriminator 'kind'"):
        apply_overrides(scen, {"current.speed_mps": 0.2}, "--set")  # which kind of current?
    data = {"current": {"kind": "constant", "towards_deg": 10.0}, "waves": {"from_deg": 170.0}}
    rotate_data(data, 45.0, "r")
    assert data["current"]["towards_deg"] == 55.0 and data["waves"]["from_deg"] == -145.0


@pytest.mark.parametrize("y_m, due", [(4.0, True), (-2.0, False)])
def test_in_a_current_the_zigzag_enters_its_tack_at_full_speed(y_m: float, due: bool) -> None:
    from sailnmpc.guidance.los import GuidanceParams
    from sailnmpc.guidance.tracking import ConstantSpeedLimit, TrajectoryGuidance
    from sailnmpc.guidance.trajectory import StraightLegTrajectory

    # upwind leg north at 0.3 m/s, wind from the north; the boat 1 m ahead of its target on
    # the starboard board (heading 50 deg, 1 m/s: 0.77 m/s outwards), d = 10 m, tack lead 4 s
    p = GuidanceParams()
    state = np.array([1.0, 0.0, 0.0, 0.0, 0.0, R(50.0), 4.0, y_m, 0.0, 0.0])
    wind, against = WindSample(12.0, 0.0), CurrentSample(-0.2, 0.0)
    speeds = {}
    for current in (None, against):
        guid = TrajectoryGuidance(StraightLegTrajectory([(100.0, 0.3, 0.0)]), p,
                                  ConstantSpeedLimit(1.5))  # fmt: skip
        ref = guid(10.0, state, wind, current)
        assert ref.tack == 1 and ref.x_e_m == pytest.approx(1.0)
        speeds[current is None] = guid.last.speed_mps
    # ahead of the target the speed law slows the boat; in a current, with the next tack due
    # within tack_entry_s = 8 s ((10 - 4) / 0.77 - 4 = 3.8 s), it asks for U_max instead
    assert speeds[True] < 1.5
    assert (speeds[False] == 1.5) is due
