"""Tests of the trajectory guidance: set-points, straight legs, LOS, zigzag (spec section 5)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sailnmpc.core.angles import wrap_angle
from sailnmpc.core.types import ReferenceSource, WindSample
from sailnmpc.guidance.los import (
    GuidanceParams,
    clip_no_go,
    drift_angle,
    los_guidance,
    los_heading,
    lyapunov_speed,
)
from sailnmpc.guidance.setpoints import SetpointSchedule
from sailnmpc.guidance.tracking import ConstantSpeedLimit, TrajectoryGuidance
from sailnmpc.guidance.trajectory import StraightLegTrajectory, path_errors
from sailnmpc.guidance.zigzag import ZigzagStateMachine, zigzag_heading, zigzag_speed

DEG = math.pi / 180.0
COMB = [(1000.0, 1.0, math.pi / 2), (1000.0, 0.5, 0.0), (1000.0, 1.0, -math.pi / 2)]
#: the laws as these tests check them: the paper's (Table 8, spec 5) with the 3 s tack lead
#: they were written for; the package's defaults add the README's deviations
LAWS = {
    "k4": 0.05,
    "zigzag_speed_floor": 0.0,
    "zigzag_tack_speed_mps": 0.0,
    "tack_lead_s": 3.0,
    "corner_tack_s": 0.0,
    "corner_lead_s": 0.0,
    "los_lead_s": 0.0,
}


def laws(**changes: float) -> GuidanceParams:
    """:data:`LAWS` with ``changes``."""
    return GuidanceParams(**{**LAWS, **changes})


def kinematic_run(legs, wind_from, t_end, start=(0.0, 0.0), psi0=0.0, u0=0.5, leeway=0.0,
                  rate=10 * DEG, tau_u=3.0, params=None, noise=0.0, seed=0, dt=0.1,
                  to_leeward=False, close_hauled_course=None):  # fmt: skip
    """Point-mass "boat": heading rate-limited towards psi_d, total speed a first-order lag
    towards U_d = u_d / cos(beta), constant leeway angle (with ``to_leeward`` always away
    from the wind, on either tack); returns the guidance and a log [t, x_e, y_e, mode, tack,
    psi]."""
    rng = np.random.default_rng(seed)
    params = laws() if params is None else params
    guid = TrajectoryGuidance(
        StraightLegTrajectory(legs), params, ConstantSpeedLimit(2.0),
        close_hauled_course_rad=close_hauled_course,
    )  # fmt: skip
    x, y = start
    psi, speed = psi0, u0
    log = np.empty((int(round(t_end / dt)), 6))
    state = np.zeros(10)
    for k in range(log.shape[0]):
        t = k * dt
        drift = leeway
        if to_leeward:
            drift = leeway if wrap_angle(psi - wind_from) >= 0.0 else -leeway
        state[:8] = [speed * math.cos(drift), speed * math.sin(drift), 0, 0, 0, psi, x, y]
        wind = WindSample(12.0, wind_from + noise * rng.uniform(-1.0, 1.0))
        ref = guid(t, state, wind)
        err = wrap_angle(ref.psi_rad - psi)
        psi = wrap_angle(psi + max(-rate * dt, min(rate * dt, err)))
        speed += (ref.u_mps / math.cos(guid.last.beta_rad) - speed) * dt / tau_u
        x += speed * math.cos(psi + drift) * dt
        y += speed * math.sin(psi + drift) * dt
        log[k] = (t, ref.x_e_m, ref.y_e_m, ref.mode, ref.tack, psi)
    return guid, log


# ---------------------------------------------------------------- set-points


def test_schedule_holds_each_entry_from_its_time():
    sched = SetpointSchedule([(0.0, 1.5, 90 * DEG), (100.0, 1.0, 90 * DEG), (200.0, 1.0, 50 * DEG)])
    st, w = np.zeros(10), WindSample(12.0, 0.0)
    assert isinstance(sched, ReferenceSource)
    assert sched(0.0, st, w).u_mps == 1.5
    assert sched(99.9, st, w).u_mps == 1.5
    assert sched(1000 * 0.1, st, w).u_mps == 1.0
    assert sched(250.0, st, w).psi_rad == pytest.approx(50 * DEG)
    assert sched(250.0, st, w).mode == 0
    late = SetpointSchedule([(5.0, 2.0, 0.3), (10.0, 1.0, 0.1)])
    assert late(0.0, st, w).u_mps == 2.0


@pytest.mark.parametrize(
    ("entries", "field"),
    [
        ([(0.0, 1.0, 0.0), (0.0, 1.0, 0.0)], "reference.schedule[1].t_s"),
        ([(0.0, 1.0, 0.0), (10.0, 1.0, 0.0), (5.0, 1.0, 0.0)], "reference.schedule[2].t_s"),
        ([(math.nan, 1.0, 0.0)], "reference.schedule[0].t_s"),
        ([(0.0, 1.0, 0.0), (math.inf, 1.0, 0.0)], "reference.schedule[1].t_s"),
        ([(0.0, math.nan, 0.0)], "reference.schedule[0].u_mps"),
        ([(0.0, 1.0, math.inf)], "reference.schedule[0].psi_rad"),
        ([(0.0, 1.0)], "reference.schedule[0]"),
        ([], "reference.schedule"),
    ],
)
def test_schedule_validation_names_the_field(entries, field):
    with pytest.raises(ValueError, match=field.replace("[", r"\[").replace("]", r"\]")):
        SetpointSchedule(entries)


# ---------------------------------------------------------------- trajectory


def test_comb_closed_form_corners_and_end():
    traj = StraightLegTrajectory(COMB)
    assert traj.position(0.0) == pytest.approx((0.0, 0.0))
    assert traj.position(1000.0) == pytest.approx((0.0, 1000.0), abs=1e-9)
    assert traj.position(2000.0) == pytest.approx((500.0, 1000.0), abs=1e-9)
    assert traj.position(3000.0) == pytest.approx((500.0, 0.0), abs=1e-9)
    corners = np.array(traj.corners())
    np.testing.assert_allclose(corners, [(0, 0), (0, 1000), (500, 1000), (500, 0)], atol=1e-9)
    # leg i is active on (T_{i-1}, T_i] (spec 6.3), robust to k * 0.1 rounding
    assert [traj.leg_index(t) for t in (0.0, 1000.0, 10000 * 0.1, 1000.1, 2000.0, 2500.0)] == [
        0, 0, 0, 1, 1, 2
    ]  # fmt: skip
    assert traj.course(500.0) == pytest.approx(math.pi / 2)
    assert traj.speed(1500.0) == 0.5
    # after the end the point stops (U_A = 0, last course held) unless extend=True
    assert traj.position(3100.0) == pytest.approx((500.0, 0.0))
    assert traj.speed(3100.0) == 0.0 and traj.course(3100.0) == pytest.approx(-math.pi / 2)
    ext = StraightLegTrajectory(COMB, extend=True)
    assert ext.position(3100.0) == pytest.approx((500.0, -100.0))


def test_closed_form_equals_euler_update_on_sample_times():
    traj = StraightLegTrajectory(COMB, start=(3.0, -2.0))
    dt, x, y = 0.1, 3.0, -2.0
    for k in range(30000):
        t_next = (k + 1) * dt
        leg = traj.legs[traj.leg_index(t_next)]  # the leg active on (t_k, t_k+1]
        x += leg.speed_mps * math.cos(leg.course_rad) * dt
        y += leg.speed_mps * math.sin(leg.course_rad) * dt
        if (k + 1) % 2500 == 0:
            assert traj.position(t_next) == pytest.approx((x, y), abs=1e-6)
    assert (x, y) == pytest.approx((503.0, -2.0), abs=1e-6)


@pytest.mark.parametrize("course_deg", [0.0, 90.0, 180.0, -90.0, 30.0, 200.0, 315.0])
def test_path_errors_ahead_and_right_are_positive(course_deg):
    c = course_deg * DEG
    xd, yd, ahead, right = 12.0, -7.0, 4.0, 2.5
    # "right of the path" is the course turned +90 deg (clockwise, NED)
    x = xd + ahead * math.cos(c) + right * math.cos(c + math.pi / 2)
    y = yd + ahead * math.sin(c) + right * math.sin(c + math.pi / 2)
    assert path_errors(x, y, xd, yd, c) == pytest.approx((ahead, right))


def test_path_errors_named_cases():
    assert path_errors(0.0, 5.0, 0.0, 0.0, 0.0)[1] > 0  # path north, boat east: right
    assert path_errors(-5.0, 0.0, 0.0, 0.0, math.pi / 2)[1] > 0  # path east, boat south
    assert path_errors(0.0, 5.0, 0.0, 0.0, math.pi / 2)[0] > 0  # path east, boat east: ahead


def test_trajectory_validation():
    with pytest.raises(ValueError, match=r"trajectory\.legs\[1\]\.duration_s"):
        StraightLegTrajectory([(10.0, 1.0, 0.0), (0.0, 1.0, 0.0)])
    with pytest.raises(ValueError, match=r"trajectory\.legs\[0\]\.speed_mps"):
        StraightLegTrajectory([(10.0, -1.0, 0.0)])
    with pytest.raises(ValueError, match=r"trajectory\.legs\[0\]\.course_rad"):
        StraightLegTrajectory([(10.0, 1.0, math.nan)])
    with pytest.raises(ValueError, match=r"trajectory\.legs"):
        StraightLegTrajectory([])


# ---------------------------------------------------------------- LOS laws


def test_los_heading_analytic():
    p = laws()
    assert los_heading(0.3, 0.05, p.lookahead_m, p.lookahead_m) == pytest.approx(
        0.3 - 0.05 - math.pi / 4
    )
    assert los_heading(0.3, 0.05, -p.lookahead_m, p.lookahead_m) == pytest.approx(
        0.3 - 0.05 + math.pi / 4
    )
    assert los_heading(1.0, 0.0, 0.0, 3.0) == 1.0


def test_lyapunov_speed_on_track_and_guards():
    p = laws()
    for x_e in (-5.0, -1.0, 1.0, 2.0):
        assert lyapunov_speed(1.0, x_e, 0.0, p) == pytest.approx(1.0 - p.k1 * x_e)
    # singular curve Delta x_e = y_e^2 falls back to U_A - k1 x_e
    assert lyapunov_speed(1.0, 3.0, 3.0, p) == pytest.approx(1.0 - p.k1 * 3.0)
    # the law makes V_dot = -k1 x_e^2 - k2 y_e^2 (spec 5.2) with psi = psi_d, beta = 0
    x_e, y_e, u_a, d = -2.0, 1.5, 1.0, p.lookahead_m
    u_d = lyapunov_speed(u_a, x_e, y_e, p)
    v_dot = u_d * (d * x_e - y_e**2) / math.hypot(y_e, d) - u_a * x_e
    assert v_dot == pytest.approx(-p.k1 * x_e**2 - p.k2 * y_e**2)


def test_los_guidance_clamps_saturates_and_clips():
    p = laws()
    cmd = los_guidance(-2.0, 0.0, 0.5, 0.0, 1.0, 0.04, -math.pi / 2, 2.0, p)
    assert cmd.speed_mps == pytest.approx(1.2) and not cmd.saturated
    assert cmd.heading_rad == pytest.approx(0.46)
    # far behind: U_d = U_max, saturated heading law psi_A - beta - atan(k3 y_e / U_max)
    cmd = los_guidance(-40.0, 2.0, 90 * DEG, 0.0, 1.0, 0.0, 0.0, 2.0, p)
    assert cmd.saturated and cmd.speed_mps == 2.0
    assert cmd.heading_rad == pytest.approx(90 * DEG - math.atan(0.1 * 2.0 / 2.0))
    # far ahead: lower clamp U_min
    assert los_guidance(40.0, 0.0, 90 * DEG, 0.0, 1.0, 0.0, 0.0, 2.0, p).speed_mps == 0.3
    # U_max below U_min never empties the clamp interval
    assert los_guidance(-40.0, 0.0, 90 * DEG, 0.0, 1.0, 0.0, 0.0, 0.1, p).speed_mps == 0.3


@pytest.mark.parametrize(
    ("path_deg", "wind_deg", "y_e", "expected_deg"),
    [(90, 0, 10.0, 50), (-90, 0, -10.0, -50), (290, 200, 10.0, 250), (110, 200, -10.0, 150)],
)
def test_los_no_go_clip_to_path_side(path_deg, wind_deg, y_e, expected_deg):
    p = laws()
    cmd = los_guidance(0.0, y_e, path_deg * DEG, 0.0, 1.0, 0.0, wind_deg * DEG, 2.0, p)
    assert cmd.clipped
    assert wrap_angle(cmd.heading_rad - expected_deg * DEG) == pytest.approx(0.0, abs=1e-12)
    assert clip_no_go(100 * DEG, 90 * DEG, 0.0, p) == (100 * DEG, False)


def test_drift_angle_guards():
    p = laws()
    assert drift_angle(1.0, 0.1, 0.0, p) == pytest.approx(math.atan2(0.1, 1.0))
    assert drift_angle(1.0, 0.1, 0.5, p) == pytest.approx(math.atan2(0.1 * math.cos(0.5), 1.0))
    assert drift_angle(0.2, 0.1, 0.0, p) == 0.0  # slow: beta = 0
    assert drift_angle(-1.0, 0.1, 0.0, p) == 0.0  # backwards: no pi flip
    assert drift_angle(1.0, 1.0, 0.0, p) == pytest.approx(15 * DEG)
    assert drift_angle(1.0, -1.0, 0.0, p) == pytest.approx(-15 * DEG)


def test_params_validation():
    with pytest.raises(ValueError, match=r"guidance\.lookahead_m"):
        GuidanceParams(lookahead_m=0.0)
    with pytest.raises(ValueError, match=r"guidance\.k1"):
        GuidanceParams(k1=math.nan)
    with pytest.raises(ValueError, match=r"guidance\.zigzag_entry"):
        GuidanceParams(zigzag_entry="side")


# ---------------------------------------------------------------- LOS closed loop


@pytest.mark.parametrize("start", [(-5.0, -10.0), (8.0, 3.0), (-20.0, 25.0), (2.0, 0.0)])
@pytest.mark.parametrize("leeway_deg", [0.0, 6.0])
def test_los_kinematic_closed_loop_converges(start, leeway_deg):
    _, log = kinematic_run([(300.0, 1.0, math.pi / 2)], 0.0, 300.0, start, leeway=leeway_deg * DEG)
    assert set(log[:, 3]) == {1.0}
    assert np.abs(log[-200:, 1]).max() < 0.05 and np.abs(log[-200:, 2]).max() < 0.05


@pytest.mark.parametrize(("path_deg", "wind_deg"), [(135, 0), (300, 200), (180, 90), (0, 180)])
def test_los_closed_loop_other_courses(path_deg, wind_deg):
    _, log = kinematic_run(
        [(300.0, 1.0, path_deg * DEG)], wind_deg * DEG, 300.0, (6.0, -4.0), psi0=wind_deg * DEG
    )
    assert set(log[:, 3]) == {1.0}
    assert np.abs(log[-200:, 1:3]).max() < 0.05


@pytest.mark.parametrize(("course_deg", "wind_deg"), [(60.0, 0.0), (-60.0, 0.0), (150.0, 90.0)])
def test_leeward_of_a_close_reach_tacks_back_to_the_path(course_deg, wind_deg):
    """A leg 60 deg off the wind with 12 deg leeway: close-hauled at the no-go boundary plus
    theta (50 deg) the course over ground is 62 deg, wider than the leg. Started 25 m to
    leeward, the paper's LOS stays clipped and the offset does not close; with
    ``leeward_tack = "tack"`` the boat tacks onto the windward board, comes back to the path
    and stays within the corridor."""
    course = course_deg * DEG
    s_a = 1.0 if wrap_angle(course - wind_deg * DEG) > 0.0 else -1.0
    right = course + math.pi / 2  # y_e > 0; leeward is the side s_a
    start = (25.0 * s_a * math.cos(right), 25.0 * s_a * math.sin(right))
    lee = {"leeway": 12 * DEG, "to_leeward": True, "psi0": course, "close_hauled_course": 62 * DEG}
    run = {
        how: kinematic_run(
            [(400.0, 1.0, course)],
            wind_deg * DEG,
            400.0,
            start,
            params=laws(leeward_tack=how),
            **lee,
        )
        for how in ("none", "tack")
    }
    _, paper = run["none"]
    guid, ours = run["tack"]
    assert set(paper[:, 3]) == {1.0} and s_a * paper[-1000:, 2].min() > 25.0
    assert 2.0 in set(ours[:, 3]) and ours[-1, 3] == 1.0
    assert np.abs(ours[-2000:, 2]).max() < laws().corridor_m
    assert guid.n_tacks >= 1


# ---------------------------------------------------------------- zigzag


def test_zigzag_heading_and_speed_laws():
    p = laws()
    assert zigzag_heading(0.0, 1, p) == pytest.approx(50 * DEG)
    assert zigzag_heading(0.0, -1, p) == pytest.approx(-50 * DEG)
    assert zigzag_heading(200 * DEG, 1, p) == pytest.approx(wrap_angle(250 * DEG))
    u = zigzag_speed(0.5, 0.0, -2.0, 3.0, 50 * DEG, 0.0, 0.0, 2.0, p)
    assert u == pytest.approx((0.5 + 0.05 * 2.0) / math.cos(50 * DEG))
    assert zigzag_speed(0.5, 0.0, 0.0, 0.0, 89 * DEG, 0.0, 0.0, 9.0, p) == pytest.approx(2.5)
    assert zigzag_speed(0.5, 0.0, 50.0, 0.0, 50 * DEG, 0.0, 0.0, 2.0, p) == 0.3


def test_state_machine_no_chattering_and_tack_completion():
    p = laws(min_tack_interval_s=10.0)
    zz = ZigzagStateMachine(p)
    assert zz.enter(0.0, 40 * DEG, 0.0, 0.0) == 1
    # y_e jitters around +d while the heading is still on the old tack: one switch only
    for k in range(100):
        zz.update(20.0 + 0.1 * k, 50 * DEG, 0.0, 10.0 + 0.05 * (-1) ** k)
    assert zz.n_tacks == 1 and zz.sigma == -1 and zz.tack_times_s == [20.0]
    # tack not complete (heading still on the +1 side): no switch back even at y_e <= -d
    zz.update(40.0, 30 * DEG, 0.0, -12.0)
    assert zz.sigma == -1 and zz.n_tacks == 1
    # heading crossed and settled on the -1 side: the corridor rule acts again
    zz.update(41.0, -48 * DEG, 0.0, -12.0)
    assert zz.sigma == 1 and zz.n_tacks == 2
    # minimum interval: the next tack, even if complete, waits min_tack_interval_s
    zz.update(42.0, 52 * DEG, 0.0, 11.0)
    assert zz.sigma == 1
    zz.update(51.5, 52 * DEG, 0.0, 11.0)
    assert zz.sigma == -1 and zz.tack_times_s == [20.0, 41.0, 51.5]


def test_zigzag_entry_rules():
    p = laws()
    assert ZigzagStateMachine(p).enter(0.0, -30 * DEG, 0.0, 20 * DEG) == -1  # heading side
    paper = laws(zigzag_entry="los")
    assert ZigzagStateMachine(paper).enter(0.0, -30 * DEG, 0.0, 20 * DEG) == 1  # LOS side


def test_zigzag_kinematic_tack_count_matches_geometry():
    # fast point mass on the close-hauled tack from the start: lateral speed U sin(50 deg)
    # with U = U_A / cos(50 deg); tacks at y_e = +-d every 2 d / v_lat after the first at d
    p = laws(tack_lead_s=0.0)  # the paper switching rule on y_e
    u_a = 0.5
    v_lat = u_a * math.tan(50 * DEG)
    guid, log = kinematic_run(
        [(600.0, u_a, 0.0)], 0.0, 600.0, psi0=50 * DEG, u0=u_a / math.cos(50 * DEG),
        rate=90 * DEG, tau_u=0.1, params=p,
    )  # fmt: skip
    assert set(log[:, 3]) == {2.0}
    d = p.corridor_m
    predicted = math.floor((600.0 - d / v_lat) / (2 * d / v_lat)) + 1
    assert predicted - 1 <= guid.n_tacks <= predicted
    assert np.abs(log[:, 2]).max() <= d + 0.5
    gaps = np.diff(guid.tack_times_s)
    assert gaps.min() > 0.95 * 2 * d / v_lat
    # every tack happens at the corridor edge on the side the previous tack led to
    for t_tack in guid.tack_times_s:
        k = int(round(t_tack / 0.1))
        assert log[k - 1, 4] * log[k, 2] >= d and log[k, 4] == -log[k - 1, 4]


@pytest.mark.parametrize("wind_deg", [0.0, 45.0, 90.0, 200.0])
@pytest.mark.parametrize("offset_deg", [0.0, 30.0])
def test_zigzag_any_wind_direction(wind_deg, offset_deg):
    # path turned to match the wind (and 30 deg off it, still inside the no-go zone);
    # slow boat (10 deg/s turns), noisy wind direction +-5 deg. With the 30 deg offset one
    # tack is 80 deg off the path, U_d saturates at 2 m/s and the 100 deg turn overshoots more.
    w = wind_deg * DEG
    guid, log = kinematic_run(
        [(600.0, 0.5, w + offset_deg * DEG)], w, 600.0, psi0=w + 90 * DEG, noise=5 * DEG
    )
    assert set(log[:, 3]) == {2.0} and set(log[:, 4]) == {-1.0, 1.0}
    overshoot = 3.0 if offset_deg == 0.0 else 6.0
    assert np.abs(log[:, 2]).max() <= laws().corridor_m + overshoot
    assert np.abs(log[1000:, 1]).mean() < 2.0  # keeps pace with the point along track
    assert guid.n_tacks >= 5
    # no chattering: crossing the 2 d corridor at U_max = 2 m/s takes >= 10 s
    assert np.diff(guid.tack_times_s).min() > 15.0


def test_zigzag_small_corridor_respects_guards():
    p = laws(corridor_m=0.5, min_tack_interval_s=10.0)
    guid, _ = kinematic_run([(300.0, 0.5, 0.0)], 0.0, 300.0, psi0=0.0, params=p, noise=5 * DEG)
    gaps = np.diff(guid.tack_times_s)
    assert guid.n_tacks >= 5 and gaps.min() >= p.min_tack_interval_s


def test_comb_modes_per_leg_and_reset():
    guid, log = kinematic_run(COMB, 0.0, 3000.0, noise=5 * DEG)
    t = log[:, 0]
    assert set(log[(t > 0) & (t <= 1000), 3]) == {1.0}
    assert set(log[(t > 1000) & (t <= 2000), 3]) == {2.0}
    assert set(log[(t > 2000), 3]) == {1.0}
    assert guid.zigzag_entry_times_s == pytest.approx((1000.1,))
    assert all(1000.0 < tt <= 2000.0 for tt in guid.tack_times_s) and guid.n_tacks >= 10
    assert np.abs(log[(t > 1000) & (t <= 2000), 2]).max() < 13.0
    guid.reset()
    assert guid.n_tacks == 0 and guid.tack_times_s == ()


def test_speed_limit_evaluated_at_reference_heading():
    calls = []

    def limit(heading, wind):
        calls.append(heading)
        return 1.5

    traj = StraightLegTrajectory([(100.0, 1.0, 90 * DEG), (100.0, 0.5, 0.0)])
    guid = TrajectoryGuidance(traj, laws(), limit)
    state = np.array([1.0, 0, 0, 0, 0, 0.6, 0.0, 0.0, 0, 0])
    ref = guid(0.0, state, WindSample(12.0, 0.0))
    assert ref.mode == 1 and calls[-1] == pytest.approx(90 * DEG)
    ref = guid(150.0, state, WindSample(12.0, 0.0))
    assert ref.mode == 2 and ref.tack == 1 and calls[-1] == pytest.approx(50 * DEG)
    assert guid.last.u_max_mps == 1.5 and ref.psi_rad == pytest.approx(50 * DEG)
    assert not guid.last.through_wind  # 34 deg -> 50 deg stays on the starboard-bow side
    ref = guid(150.1, np.array([1.0, 0, 0, 0, 0, 0.6, 75.0, 112.0, 0, 0]), WindSample(12.0, 0.0))
    assert ref.tack == -1 and guid.last.tacking and guid.last.through_wind
    assert ref.u_mps == pytest.approx(guid.last.speed_mps * math.cos(guid.last.beta_rad))


def test_wind_filter_smooths_direction():
    p = laws(wind_filter_tau_s=5.0)
    guid = TrajectoryGuidance(StraightLegTrajectory([(100.0, 0.5, 0.0)]), p)
    state = np.array([1.0, 0, 0, 0, 0, 0.6, 0.0, 0.0, 0, 0])
    guid(0.0, state, WindSample(12.0, 0.0))
    guid(0.1, state, WindSample(12.0, 10 * DEG))
    assert 0.0 < guid.last.psi_tw_rad < 0.5 * DEG


@pytest.mark.parametrize("next_course", [90.0, -90.0])
@pytest.mark.parametrize("leg_s", [137.0, 151.0, 163.0, 175.0])
def test_corner_tack_reaches_the_corner_near_the_path(leg_s, next_course):
    # upwind leg then a reach: with the corner rule the boat arrives at the corner close to
    # the path whatever the leg length; without it it can be up to d off
    legs = [(leg_s, 0.5, 0.0), (60.0, 1.0, next_course * DEG)]
    u0 = 0.5 / math.cos(50 * DEG)
    corner_k = int(round(leg_s / 0.1)) - 1
    errs = {}
    for corner in (0.0, 8.0):
        p = laws(corner_tack_s=corner, tack_lead_s=0.0)
        guid, log = kinematic_run(legs, 0.0, leg_s + 5.0, psi0=50 * DEG, u0=u0, rate=20 * DEG,
                                  tau_u=0.1, params=p)  # fmt: skip
        errs[corner] = abs(log[corner_k, 2])
        assert np.abs(log[: corner_k + 1, 2]).max() <= p.corridor_m + 1.0
    assert errs[8.0] < 3.0
    assert errs[8.0] <= errs[0.0] + 1.0


def test_anticipated_leg_projects_the_reference_point_onto_the_next_line():
    traj = StraightLegTrajectory(COMB)
    assert traj.anticipated(990.0, 0.0) == traj.sample(990.0)
    assert traj.anticipated(990.0, 5.0) == traj.sample(990.0)  # 10 s left > 5 s lead
    s = traj.anticipated(997.0, 5.0)
    # next leg (north through the corner (0, 1000)); the point (0, 997) projects onto it at
    # the corner itself, since the legs are perpendicular
    assert s.leg == 1 and s.course_rad == 0.0 and s.speed_mps == 0.5
    assert (s.x_d_m, s.y_d_m) == pytest.approx((0.0, 1000.0))
    oblique = StraightLegTrajectory([(100.0, 1.0, 0.0), (100.0, 1.0, 45 * DEG)])
    s = oblique.anticipated(98.0, 5.0)  # point 2 m before the corner (100, 0)
    along = -2.0 * math.cos(45 * DEG)
    assert (s.x_d_m, s.y_d_m) == pytest.approx((100.0 + along * math.cos(45 * DEG),
                                                along * math.sin(45 * DEG)))  # fmt: skip
    assert traj.anticipated(2990.0, 50.0) == traj.sample(2990.0)  # no leg after the last


def test_corner_lead_turns_early_but_logs_the_true_errors():
    p = laws(corner_lead_s=5.0)
    traj = StraightLegTrajectory(COMB)
    guid = TrajectoryGuidance(traj, p, ConstantSpeedLimit(2.0))
    state = np.array([1.0, 0, 0, 0, 0, 90 * DEG, 0.3, 996.0, 0, 0])  # on leg 1, 4 s to go
    ref = guid(996.0, state, WindSample(12.0, 0.0))
    assert ref.mode == 2 and ref.tack == 1  # already sailing the upwind leg's zigzag
    assert (ref.x_e_m, ref.y_e_m) == pytest.approx(traj.errors(996.0, 0.3, 996.0))
    assert (ref.x_d_m, ref.y_d_m) == pytest.approx(traj.position(996.0))
    guid, log = kinematic_run(COMB, 0.0, 1100.0, params=p)
    t = log[:, 0]
    assert set(log[(t > 995.05) & (t <= 1000), 3]) == {2.0}
    assert set(log[(t > 0) & (t < 994.95), 3]) == {1.0}


def test_los_lead_damps_the_overshoot_joining_a_line():
    # path east, the boat 6 m to its left (north) heading south-east at 1 m/s and turning at
    # most 5 deg/s: with the LOS acting on y_e predicted 1.5 s ahead it does not cross the line
    legs = [(120.0, 1.0, 90 * DEG)]
    over = {}
    for lead in (0.0, 1.5):
        p = laws(los_lead_s=lead)
        _, log = kinematic_run(legs, 0.0, 120.0, start=(6.0, 0.0), psi0=135 * DEG, u0=1.0,
                               rate=5 * DEG, params=p)  # fmt: skip
        y_e = log[:, 2]
        over[lead] = max(0.0, y_e.max())  # y_e > 0: south of the eastbound path, past it
        assert np.abs(y_e[log[:, 0] > 90.0]).max() < 0.2  # converges either way
    assert over[0.0] > 0.3 and over[1.5] < 0.5 * over[0.0]
