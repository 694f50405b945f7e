"""The sail-side supervisor (issue 14): the wing ends on the side that drives the boat.

Closed-loop facts with the default controller (``solver = "rti"``), wind 12 m/s from the
north unless said, runs built through the schema and the public API.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sailnmpc.api import simulate_scenario
from sailnmpc.control.nmpc.sail_steady import apparent_wind_angle, steady_apparent_wind_angle
from sailnmpc.control.nmpc.sailside import SailSide
from sailnmpc.control.nmpc.sailside_settings import SailSideSettings
from sailnmpc.core.state import N_SIM_STATE, S
from sailnmpc.core.types import Reference
from sailnmpc.model.params import seagull
from sailnmpc.scenarios.schema import parse_scenario

SAIL_MAX = math.radians(90.0)


def _run(
    heading0: float,
    schedule: list[tuple[float, float, float]],
    duration: float,
    *,
    sail0: float = 0.0,
    u0: float = 0.5,
    wind: str = "constant",
    controller: dict | None = None,
):
    data = {
        "scenario": {"name": "t-sail-side", "duration_s": duration},
        "initial": {"u_mps": u0, "heading_deg": heading0, "sail_deg": sail0},
        "wind": {"kind": wind, "speed_mps": 12.0, "from_deg": 0.0},
        "reference": {
            "kind": "setpoints",
            "schedule": [{"t_s": t, "u_mps": u, "heading_deg": h} for t, u, h in schedule],
        },
        "controller": {"kind": "nmpc", **(controller or {})},
    }
    return simulate_scenario(parse_scenario(data))


def _tail(res, seconds: float) -> np.ndarray:
    return res["t_s"] >= res["t_s"][-1] - seconds


def _heading_error_deg(res, heading_deg: float) -> np.ndarray:
    e = np.degrees(res["psi_rad"]) - heading_deg
    return np.abs(np.remainder(e + 180.0, 360.0) - 180.0)


def test_apparent_wind_angle_sign_convention() -> None:
    """Beam reach with the wind over the port side: beta = atan2(-V, u), negative."""
    beta = steady_apparent_wind_angle(math.pi / 2, 1.0, 12.0, 0.0, seagull())
    assert beta == pytest.approx(math.atan2(-12.0, 1.0), abs=1e-12)
    x = np.zeros(N_SIM_STATE)
    x[S.U], x[S.PSI] = 1.0, math.pi / 2
    assert apparent_wind_angle(x, 12.0, 0.0, seagull()) == pytest.approx(beta, abs=1e-12)


def test_supervisor_triggers_only_on_a_held_windward_wing_that_costs_speed() -> None:
    """Wind from port. Beam reach (the windward stop gives no thrust): a wing planned at the
    windward stop (+90 deg) starts a crossing towards the leeward side after ``confirm_s``.
    Broad reach (135 deg, the stop drives at 79 % of the leeward maximum): only when the
    boat is slow. A wing planned inside the travel, and dead downwind (both sides the same),
    never."""
    bp = seagull()
    dt = 0.1
    steps = int(round(SailSideSettings().confirm_s / dt))

    def run(psi: float, u: float, planned: float, n: int = steps + 1):
        x = np.zeros(N_SIM_STATE)
        x[S.U], x[S.PSI], x[S.DS] = u, psi, SAIL_MAX
        ref = Reference(u_mps=1.0, psi_rad=psi)
        side = SailSide(bp, SAIL_MAX, dt)
        return [side(x, ref, 12.0, 0.0, planned, u) for _ in range(n)], side

    out, side = run(math.pi / 2, 1.0, SAIL_MAX)
    active = [not math.isnan(p.heading_rad) for p in out]
    assert not any(active[: steps - 1]) and active[-1]
    assert side.side == -1 and side.crossings == 1
    broad = math.radians(135.0)
    assert run(broad, 0.7, SAIL_MAX)[1].crossings == 1
    assert run(broad, 1.0, SAIL_MAX)[1].crossings == 0
    assert run(math.pi / 2, 0.7, math.radians(60.0))[1].crossings == 0
    assert run(math.pi, 0.7, SAIL_MAX)[1].crossings == 0


def test_wing_playing_about_the_centreline_branch_edge_is_moved_to_the_eased_branch() -> None:
    """Close reach (60 deg, wind from port, 5 deg below the set-point): the wing on the
    centreline branch (-10 deg, the thrust maximum is near -25 deg) for 2 s, then 1 s just
    past the branch's edge (-22 deg), and again, as the NMPC trims it in the variable wind:
    the TRIM phase still starts, when the net time on the branch reaches ``trim_confirm_s``
    (the count goes down off the branch instead of back to 0: 3 trim_confirm_s - 4 s); a
    wing that stays past the edge never."""
    from sailnmpc.control.nmpc.sailside import Phase

    bp = seagull()
    dt = 0.1
    psi_d = math.radians(60.0)
    ref = Reference(u_mps=1.0, psi_rad=psi_d)
    x = np.zeros(N_SIM_STATE)
    x[S.U], x[S.PSI] = 1.3, psi_d - math.radians(5.0)

    def first_trim(angles_deg) -> float:
        side = SailSide(bp, SAIL_MAX, dt)
        for k, a in enumerate(angles_deg):
            x[S.DS] = math.radians(a)
            side(x, ref, 12.0, 0.0, x[S.DS], x[S.U])
            if side.phase == Phase.TRIM:
                return k * dt
        return math.inf

    n = 400
    playing = [-10.0 if k % 30 < 20 else -22.0 for k in range(n)]
    confirm = SailSideSettings().trim_confirm_s
    assert first_trim(playing) == pytest.approx(3.0 * confirm - 4.0, abs=0.25)
    assert first_trim([-10.0] * n) == pytest.approx(confirm - dt, abs=0.15)
    assert math.isinf(first_trim([-22.0] * n))


def test_wing_ends_leeward_from_a_windward_start() -> None:
    """Beam reach (heading 90 deg, wind from port) started with the wing at +60 deg, on the
    windward side beyond the thrust minimum: the wing ends on the leeward side (negative)
    and the boat sails its set-point."""
    res = _run(90.0, [(0.0, 1.0, 90.0)], 80.0, sail0=60.0)
    tail = _tail(res, 15.0)
    assert np.all(res["delta_s_rad"][tail] < -math.radians(45.0))
    assert np.mean(np.abs(res["u_mps"][tail] - 1.0)) < 0.05
    assert np.mean(_heading_error_deg(res, 90.0)[tail]) < 1.0


def test_without_the_supervisor_the_wing_stays_at_the_windward_stop() -> None:
    """The same start with ``sail_side.enabled = false`` (the paper's formulation): the wing is held
    at the windward stop and the boat is slow, which is what the supervisor fixes."""
    res = _run(
        90.0, [(0.0, 1.0, 90.0)], 80.0, sail0=60.0, controller={"sail_side": {"enabled": False}}
    )
    tail = _tail(res, 15.0)
    assert np.all(res["delta_s_rad"][tail] > math.radians(80.0))
    assert np.mean(res["u_mps"][tail]) < 0.9


def test_mirror_symmetry() -> None:
    """Mirroring the start and the course about the wind mirrors the wing angle: the whole
    run to 1e-3 rad until the supervisor's first switching decision (where rounding at the
    1e-6 level can move a switch by one sample), and the settled wing and roll after it."""
    a = _run(90.0, [(0.0, 1.0, 90.0)], 80.0, sail0=60.0)
    b = _run(-90.0, [(0.0, 1.0, -90.0)], 80.0, sail0=-60.0)
    early = a["t_s"] < 10.0
    np.testing.assert_allclose(a["delta_s_rad"][early], -b["delta_s_rad"][early], atol=1e-3)
    tail = _tail(a, 15.0)
    for name in ("delta_s_rad", "phi_rad"):
        assert np.mean(a[name][tail]) == pytest.approx(-np.mean(b[name][tail]), abs=5e-3)


def test_gybe_settles() -> None:
    """From a broad reach (135 deg) to the other broad reach (225 deg) through dead
    downwind: heading within 2 deg and speed within 0.1 m/s within 40 s, roll within the
    Table 1 bound throughout."""
    lead = _run(135.0, [(0.0, 1.0, 135.0)], 60.0)
    x = lead.final_state
    data_init = {
        "u0": float(x[S.U]),
        "sail0": math.degrees(float(x[S.DS])),
    }
    res = _run(math.degrees(float(x[S.PSI])), [(0.0, 1.0, 225.0)], 60.0, **data_init)
    after = res["t_s"] >= 40.0
    assert np.all(_heading_error_deg(res, 225.0)[after] <= 2.0)
    assert np.all(np.abs(res["u_mps"][after] - 1.0) <= 0.1)
    assert np.max(np.abs(np.degrees(res["phi_rad"]))) <= 25.0


def test_beam_on_start_with_the_wing_at_zero_keeps_the_roll_bound_after_the_transient() -> None:
    """Beam-on start, wing at 0: the first seconds heel beyond 25 deg whatever the controller
    does (the wing moves 30 deg in 3 s; see the README), but from 15 s on the roll stays
    within the Table 1 bound and the boat reaches its set-point."""
    res = _run(90.0, [(0.0, 1.0, 90.0)], 80.0)
    t = res["t_s"]
    assert np.max(np.abs(np.degrees(res["phi_rad"][t >= 15.0]))) <= 25.0
    tail = _tail(res, 15.0)
    assert np.mean(np.abs(res["u_mps"][tail] - 1.0)) < 0.05
    assert np.all(res["delta_s_rad"][tail] < 0.0)


@pytest.mark.slow
@pytest.mark.parametrize(
    "heading0",
    [
        0.0,
        45.0,
        90.0,
        135.0,
        180.0,
        225.0,
        270.0,
        315.0,
    ],
)
def test_setpoints_from_any_heading(heading0: float) -> None:
    """Set-points from every 45 deg of initial heading towards 60 / 90 / 120 deg in the
    paper's variable wind: the acceptance bars of issue 14 over t = 100-150 s."""
    for course in (60.0, 90.0, 120.0):
        res = _run(heading0, [(0.0, 1.0, course)], 150.0, wind="paper-variable")
        t = res["t_s"]
        win = t >= 100.0
        assert np.mean(_heading_error_deg(res, course)[win]) <= 1.0
        assert np.mean(np.abs(res["u_mps"][win] - 1.0)) <= 0.05
        assert np.all(res["u_mps"][t >= 30.0] >= 0.0)
        assert np.max(np.abs(np.degrees(res["phi_rad"][t >= 15.0]))) <= 25.0


def test_shipped_any_start_campaign_expands_to_the_acceptance_grid() -> None:
    """``any-start-setpoints``: 8 initial headings x 18 courses (50-305 deg off the wind,
    every 15 deg), every pair once."""
    from sailnmpc.campaign.cli import shipped_campaigns
    from sailnmpc.campaign.runs import expand
    from sailnmpc.campaign.spec import build_campaign, load_campaign_file

    section, folder = load_campaign_file(shipped_campaigns()["any-start-setpoints"])
    runs = expand(build_campaign("", file_section=section, file_dir=folder))
    assert len(runs) == 8 * 18
    offsets = set()
    for run in runs:
        scen = run.scenario
        wind = scen["wind"]["from_deg"]
        (entry,) = scen["reference"]["schedule"]
        offsets.add(
            (
                round((scen["initial"]["heading_deg"] - wind) % 360.0, 6),
                round((entry["heading_deg"] - wind) % 360.0, 6),
            )
        )
    assert len(offsets) == 8 * 18
    assert {c for _, c in offsets} == {50.0 + 15.0 * i for i in range(18)}
