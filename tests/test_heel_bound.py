"""The least peak heel from a beam-on start (issue 14): an optimal-control bound and how the
closed loop compares with it.

From beam-on with the wing at 0 (u0 = 0.5 m/s, wind from the north) the wing, at Table 1's
10 deg/s, cannot ease fast enough: no control of wing *and* rudder keeps the heel below
58.6 deg at 16 m/s (the capsize stop is at 60 deg) or 36.5 deg at 12 m/s
(``python benchmarks/beam_on_start.py``: six initial guesses, all to the same optimum).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sailnmpc.analysis.heel_bound import least_peak_roll
from sailnmpc.api import simulate_scenario
from sailnmpc.core.state import N_SIM_STATE, S
from sailnmpc.core.types import WindSample
from sailnmpc.model.params import Limits, PlantConfig, seagull
from sailnmpc.scenarios.schema import parse_scenario

CAPSIZE_DEG = 60.0


def _beam_on(heading_deg: float) -> np.ndarray:
    x0 = np.zeros(N_SIM_STATE)
    x0[S.U] = 0.5
    x0[S.PSI] = math.radians(heading_deg)
    return x0


def _bound(heading_deg: float, wind_speed: float, guess: tuple[float, float]):
    winds = [WindSample(wind_speed, 0.0)] * 40  # 4 s: the heel peaks at 3.0 s
    return least_peak_roll(seagull(), Limits(), PlantConfig(), _beam_on(heading_deg), winds,
                           guesses=[guess])  # fmt: skip


def _run(heading0: float, course: float, wind_speed: float, controller: dict) -> dict:
    data = {
        "scenario": {"name": "t-beam-on", "duration_s": 60.0},
        "initial": {"u_mps": 0.5, "heading_deg": heading0},
        "wind": {"kind": "constant", "speed_mps": wind_speed, "from_deg": 0.0},
        "reference": {
            "kind": "setpoints",
            "schedule": [{"t_s": 0.0, "u_mps": 1.0, "heading_deg": course}],
        },
        "controller": controller,
    }
    return simulate_scenario(parse_scenario(data))


def test_no_table1_control_keeps_a_16_mps_beam_on_start_below_58_deg() -> None:
    """The OCP's optimum lies between 58 deg and the capsize angle, is mirror-symmetric in
    the wind's side, agrees with its replay through the plant, and is no worse than the best
    open-loop full-rate ease (58.96 deg, wing to +90 with the rudder at 0 from heading 90)."""
    port = _bound(90.0, 16.0, (math.radians(90.0), 0.0))
    starboard = _bound(270.0, 16.0, (math.radians(-90.0), 0.0))
    peak = math.degrees(port.peak_rad)
    assert 58.0 < peak < 58.96 < CAPSIZE_DEG
    assert math.degrees(starboard.peak_rad) == pytest.approx(peak, abs=1e-4)
    assert math.degrees(port.replay_peak_rad) == pytest.approx(peak, abs=1e-3)
    # the optimum eases the wing at its full rate and peaks when the roll rate changes sign
    k = round(port.t_peak_s / 0.1)
    assert port.t_peak_s == pytest.approx(3.0, abs=0.15)
    assert abs(math.degrees(port.states[k, S.DS])) == pytest.approx(10.0 * port.t_peak_s, abs=1.0)


@pytest.mark.parametrize("heading0, course", [(90.0, 110.0), (270.0, 250.0)])
def test_default_controller_survives_a_16_mps_beam_on_start_near_the_bound(
    heading0: float, course: float
) -> None:
    """The default NMPC from a 16 m/s beam-on start (constant wind) cannot heel less than the
    optimal-control bound, comes within 1 deg of it without capsizing, and keeps the Table 1
    roll bound from 15 s on; the paper's literal NMPC (no sail-side supervisor, no start-up
    ease, paper weights) eases the same way and heels as far."""
    bound = 58.64  # deg, benchmarks/beam_on_start.py (all six guesses)
    for controller in ({"kind": "nmpc"},
                       {"kind": "nmpc", "sail_side": {"enabled": False},
                        "start_ease_roll_max_deg": 0.0,
                        "P": [5.0, 0.0, 0.0, 0.0, 5.0, 16.0, 0.0, 0.0]}):  # fmt: skip
        res = _run(heading0, course, 16.0, controller)
        assert res["t_s"][-1] >= 59.8  # not capsized
        # at 16 m/s the leeward start-up ease would capsize: the wing goes to windward
        k = int(np.searchsorted(res["t_s"], 2.0))
        windward = 1.0 if heading0 == 90.0 else -1.0
        assert windward * res["delta_s_rad"][k] > math.radians(15.0)
        roll = np.abs(np.degrees(res["phi_rad"]))
        assert bound - 0.01 <= np.max(roll) <= bound + 1.0
        if controller.get("sail_side") is None:
            assert np.max(roll[res["t_s"] >= 15.0]) <= 25.0


def _leg(heading0: float, wind_speed: float, controller: dict, duration: float) -> dict:
    """A beam-reach leg on the course ``heading0`` (wind from the north; 90 deg: the comb's
    first leg), started on it."""
    data = {
        "scenario": {"name": "t-beam-leg", "duration_s": duration},
        "initial": {"u_mps": 0.5, "heading_deg": heading0},
        "wind": {"kind": "constant", "speed_mps": wind_speed, "from_deg": 0.0},
        "reference": {
            "kind": "trajectory",
            "legs": [{"duration_s": duration, "speed_mps": 1.0, "course_deg": heading0}],
        },
        "controller": controller,
    }
    return simulate_scenario(parse_scenario(data))


@pytest.mark.parametrize("heading0", [90.0, 270.0])
def test_start_ease_puts_the_wing_to_leeward_and_joins_a_beam_reach_leg(heading0: float) -> None:
    """Beam-on at 12 m/s, wing at 0: the start-up ease eases the wing to leeward from the first
    samples (boom to starboard with the wind on the port beam, heading 90) and the boat joins
    the beam-reach leg it starts on within 12 m (10.1 m measured); without it
    (``start_ease_roll_max_deg = 0``) the NMPC eases to windward, the wing has to come across
    the boat later and the boat is blown more than 15 m to leeward of the line (19.9 m)."""
    leeward = -1.0 if heading0 == 90.0 else 1.0  # sign of the leeward wing angle
    on = _leg(heading0, 12.0, {"kind": "nmpc"}, 100.0)
    off = _leg(heading0, 12.0, {"kind": "nmpc", "start_ease_roll_max_deg": 0.0}, 100.0)
    k = int(np.searchsorted(on["t_s"], 2.0))
    assert leeward * on["delta_s_rad"][k] > math.radians(15.0)
    assert leeward * off["delta_s_rad"][k] < -math.radians(15.0)
    for res in (on, off):
        assert np.max(np.abs(np.degrees(res["phi_rad"]))) < 50.0
    # the leg runs east or west from the origin: the cross-track error is the north offset x
    assert np.max(np.abs(on["x_m"])) <= 12.0 < 15.0 < np.max(np.abs(off["x_m"]))
