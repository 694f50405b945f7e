"""Sensors, the EKF and the true wind from the apparent wind (issue 17, part B): analytic
true wind on a moving, heeling boat, noise-free sensing reproduces the true state, seeded
determinism, the estimate beats the raw GPS, and the loop without sensors is unchanged."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from sailnmpc.analysis.metrics import sensing_metrics
from sailnmpc.api import load_scenario, simulate_scenario
from sailnmpc.campaign.edit import apply_overrides
from sailnmpc.core.state import N_SIM_STATE, S
from sailnmpc.core.types import CurrentSample, WindSample
from sailnmpc.model.dynamics import NumpyMath, apparent_wind
from sailnmpc.model.params import BoatParams
from sailnmpc.sensing.estimator import StateEstimator
from sailnmpc.sensing.sensors import Measurements, Sensors
from sailnmpc.sensing.settings import EstimatorSettings, SensorSettings
from sailnmpc.sensing.wind_estimate import true_wind_from_apparent
from sailnmpc.sim.log import COLUMN_NAMES, SENSING_COLUMNS
from tests.test_campaign import TINY, sweep_main

BOAT = BoatParams()
IDEAL = SensorSettings(
    gps_noise_m=0.0,
    gps_latency_s=0.0,
    compass_noise_rad=0.0,
    gyro_noise_radps=0.0,
    roll_noise_rad=0.0,
    vane_noise_rad=0.0,
    anemometer_noise_mps=0.0,
)


def _state(**values: float) -> np.ndarray:
    x = np.zeros(N_SIM_STATE)
    for name, value in values.items():
        x[S[name.upper()]] = value
    return x


def test_true_wind_of_a_heeled_boat_on_a_beam_reach_by_hand():
    # heading east, 2 m/s, heeled 30 deg, wind 10 m/s from north: the vane sees the wind's
    # lateral part projected on the heeled rig, 10 cos 30 from port, and 2 m/s head-on
    x = _state(u=2.0, phi=math.radians(30.0), psi=math.radians(90.0))
    awa = math.atan2(-10.0 * math.cos(math.radians(30.0)), 2.0)
    aws = math.hypot(10.0 * math.cos(math.radians(30.0)), 2.0)
    wind = true_wind_from_apparent(awa, aws, x, BOAT)
    assert wind.speed_mps == pytest.approx(10.0, abs=1e-12)
    assert wind.from_rad == pytest.approx(0.0, abs=1e-12)


def test_true_wind_inverts_the_models_apparent_wind_on_a_moving_rolling_turning_boat():
    rng = np.random.default_rng(5)
    for _ in range(50):
        u, v = rng.uniform(-0.5, 3.0), rng.uniform(-0.5, 0.5)
        p, r = rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)
        phi, psi = rng.uniform(-0.6, 0.6), rng.uniform(-4.0, 4.0)
        speed, origin = rng.uniform(2.0, 20.0), rng.uniform(-math.pi, math.pi)
        x = _state(u=u, v=v, p=p, r=r, phi=phi, psi=psi)
        a_x, a_y = apparent_wind(NumpyMath, (u, v, p, r), phi, psi, speed, origin, BOAT)
        est = true_wind_from_apparent(math.atan2(a_y, a_x), math.hypot(a_x, a_y), x, BOAT)
        assert est.speed_mps == pytest.approx(speed, rel=1e-12)
        assert math.remainder(est.from_rad - origin, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)


def test_true_wind_in_a_current_by_hand():
    # heading north at rest in the water, set north at 1 m/s by the current, wind 3 m/s from
    # south: over ground the boat runs before the wind at 1 m/s, so the vane sees 2 m/s astern
    x = _state(psi=0.0)
    current = CurrentSample(north_mps=1.0)
    wind = true_wind_from_apparent(math.pi, 2.0, x, BOAT, current)
    assert wind.speed_mps == pytest.approx(3.0, abs=1e-12)
    assert math.remainder(wind.from_rad - math.pi, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    # blind to the current the same reading gives the 2 m/s relative to the water
    assert true_wind_from_apparent(math.pi, 2.0, x, BOAT).speed_mps == pytest.approx(2.0)


def test_true_wind_inverts_the_models_apparent_wind_in_a_current():
    rng = np.random.default_rng(6)
    for _ in range(50):
        u, v, p, r = rng.uniform(-0.5, 3.0), *rng.uniform(-0.4, 0.4, size=3)
        phi, psi = rng.uniform(-0.6, 0.6), rng.uniform(-4.0, 4.0)
        speed, origin = rng.uniform(2.0, 20.0), rng.uniform(-math.pi, math.pi)
        c = CurrentSample(*rng.uniform(-1.0, 1.0, size=2))
        x = _state(u=u, v=v, p=p, r=r, phi=phi, psi=psi)
        flow = (c.north_mps, c.east_mps)
        a_x, a_y = apparent_wind(NumpyMath, (u, v, p, r), phi, psi, speed, origin, BOAT, flow)
        est = true_wind_from_apparent(math.atan2(a_y, a_x), math.hypot(a_x, a_y), x, BOAT, c)
        assert est.speed_mps == pytest.approx(speed, rel=1e-12)
        assert math.remainder(est.from_rad - origin, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)


def test_sensor_rates_latency_and_noise_levels():
    dt = 0.1
    delayed = Sensors(SensorSettings(gps_noise_m=0.0), BOAT, dt, seed=1)  # 5 Hz, 0.2 s late
    reads = []
    for k in range(10):
        m = delayed.measure(k, _state(x=float(k), y=-float(k)), WindSample(10.0, 0.0))
        reads.append(m.gps_x_m)
    # the fix of sample k describes the boat two samples earlier; 5 Hz: every second sample
    assert np.isnan(reads[:2]).all() and reads[2] == 0.0 and reads[4] == 2.0
    assert np.isnan(reads[3]) and np.isnan(reads[5])
    noisy = Sensors(SensorSettings(), BOAT, dt, seed=2)
    psi = np.array(
        [noisy.measure(k, _state(), WindSample(10.0, 0.0)).compass_rad for k in range(4000)]
    )
    assert np.std(psi) == pytest.approx(math.radians(1.0), rel=0.05)


def test_seeded_sensors_repeat_and_differ_between_seeds():
    def readings(seed: int) -> list[float]:
        s = Sensors(SensorSettings(), BOAT, 0.1, seed)
        return [s.measure(k, _state(u=1.0), WindSample(12.0, 0.3)).vane_rad for k in range(20)]

    assert readings(3) == readings(3)
    assert readings(3) != readings(4)


def _comb(duration: float, **sets: object):
    scen, base = load_scenario("paper-comb")
    return apply_overrides(scen, {"scenario.duration_s": duration, **sets}, "test"), base


def test_noise_free_sensing_reproduces_the_true_state():
    scen, base = _comb(40.0, **{"sensors.preset": "ideal"})
    res = simulate_scenario(scen, base)
    assert res.columns == COLUMN_NAMES + SENSING_COLUMNS
    m = sensing_metrics(res)
    assert m["position_rms_m"] < 0.01
    assert m["heading_rms_deg"] < 0.01 and m["roll_rms_deg"] < 0.01
    assert m["u_rms_mps"] < 0.02 and m["v_rms_mps"] < 0.01
    assert m["wind_from_raw_rms_deg"] < 0.2  # the raw true wind: exact up to the velocity error
    # the logged path errors are the true position's; the guidance's differ by the rotation
    # of the position error into the path frame (legs 1: course 90 deg, x_e along east)
    dy = res["y_m"] - res["y_est_m"]
    dx = res["x_m"] - res["x_est_m"]
    np.testing.assert_allclose(res["x_e_m"] - res["x_e_est_m"], dy, atol=1e-9)
    np.testing.assert_allclose(res["y_e_m"] - res["y_e_est_m"], -dx, atol=1e-9)


def test_noise_free_sensing_in_a_known_current_reproduces_the_true_state():
    # the EKF predicts with the scenario's current and the wind estimate subtracts it: with
    # ideal sensors both stay close (0.3 m/s across leg 1, 40 s: position RMS 0.014 m, against
    # 0.010 m in still water and 0.28 m for a filter blind to the current)
    sets = {"current.kind": "constant", "current.speed_mps": 0.3, "current.towards_deg": 0.0}
    scen, base = _comb(40.0, **{"sensors.preset": "ideal", **sets})
    m = sensing_metrics(simulate_scenario(scen, base))
    assert m["position_rms_m"] < 0.02
    assert m["u_rms_mps"] < 0.02 and m["v_rms_mps"] < 0.01
    assert m["wind_from_raw_rms_deg"] < 0.2


def test_estimate_beats_raw_gps_and_filtered_wind_beats_raw_wind():
    scen, base = _comb(30.0, **{"sensors.preset": "typical"})
    a = simulate_scenario(scen, base)
    m = sensing_metrics(a)
    assert m["position_rms_m"] < 0.4 * m["gps_rms_m"]
    assert m["wind_from_rms_deg"] < m["wind_from_raw_rms_deg"]
    b = simulate_scenario(scen, base)  # seeded: the same run again
    np.testing.assert_array_equal(a.data[:, a.columns.index("x_est_m")], b["x_est_m"])
    c = simulate_scenario(apply_overrides(scen, {"sensors.seed": 9}, "test"), base)
    assert not np.array_equal(a["gps_x_m"], c["gps_x_m"], equal_nan=True)
    np.testing.assert_array_equal(a["wind_from_rad"], c["wind_from_rad"])  # same wind


def test_without_sensors_the_log_keeps_its_columns():
    scen, base = _comb(1.0)
    assert scen.sensors is None
    assert simulate_scenario(scen, base).columns == COLUMN_NAMES


def test_sweep_adds_a_sensors_table_and_varies_its_keys(scenario_file, tmp_path, monkeypatch):
    out = tmp_path / "sweep"
    argv = ["sweep", str(scenario_file(TINY)), "--out", str(out), "--workers", "1", "--quiet"]
    argv += ["--set", "sensors.preset=typical", "--vary", "sensors.gps_noise_m=0.5,3"]
    assert sweep_main(argv, monkeypatch) == 0
    rms = {}
    for run in sorted((out / "runs").iterdir()):
        summary = json.loads((run / "summary.json").read_text())
        rms[summary["scenario"]["sensors"]["gps_noise_m"]] = summary["metrics"]["sensing"]
    assert set(rms) == {0.5, 3.0}
    assert rms[0.5]["gps_rms_m"] < rms[3.0]["gps_rms_m"]


def test_output_lag_smooths_the_position_without_changing_the_filter():
    def estimator(tau: float) -> StateEstimator:
        est = dataclasses.replace(EstimatorSettings(), output_tau_s=tau)
        settings = SensorSettings(gps_latency_s=0.0, estimator=est)
        return StateEstimator(settings, BOAT, 0.1, _state(u=1.0, psi=math.radians(90.0)))

    nan = math.nan
    plain, lagged = estimator(0.0), estimator(3.0)
    steps: dict[float, list[float]] = {0.0: [], 3.0: []}
    last = {0.0: 0.0, 3.0: 0.0}
    behind = []  # lagged output minus its filter's position (m)
    for k in range(200):
        fix = 1.0 if k < 100 and k % 2 == 0 else nan  # GPS 1 m north of the estimate, 5 Hz
        for tau, est in ((0.0, plain), (3.0, lagged)):
            gps_x = est.x[S.X] + fix
            meas = Measurements(gps_x, est.x[S.Y], 0, nan, nan, nan, nan, nan, nan)
            out = est.correct(meas, 0.0, 0.0)
            steps[tau].append(abs(out[S.X] - last[tau]))
            last[tau] = out[S.X]
            if tau:
                behind.append(out[S.X] - est.x[S.X])
            est.predict(np.zeros(2), WindSample(12.0, 0.0))
        np.testing.assert_array_equal(plain.x, lagged.x)  # the filter itself is the same
    assert max(steps[3.0][1:100]) < 0.5 * max(steps[0.0][1:100])
    # after the last fix the output catches up with the filter as exp(-t / 3 s)
    assert abs(behind[-1]) == pytest.approx(abs(behind[100]) * math.exp(-9.9 / 3.0), rel=1e-9)
    assert abs(behind[100]) > 0.05
