"""Linear MPC baseline with successive linearisation (spec 7.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sailnmpc.control.mpc import LinearMpcController, MpcSettings
from sailnmpc.core.state import CONTROL_STATE, N_SIM_STATE, S
from sailnmpc.core.types import Reference, WindSample
from sailnmpc.model.dynamics import NumpyMath, control_rhs
from sailnmpc.model.params import Limits, seagull
from sailnmpc.model.plant import Plant, PlantConfig

WIND = WindSample(12.0, 0.0)
RATE_MAX = math.radians(10.0)


@pytest.fixture(scope="module")
def mpc() -> LinearMpcController:
    return LinearMpcController(seagull(), Limits(), MpcSettings())


def _f(x8: np.ndarray, w: np.ndarray) -> np.ndarray:
    return np.asarray(control_rhs(NumpyMath, list(x8), list(w), 12.0, 0.0, seagull()), float)


def test_settings_validation():
    with pytest.raises(ValueError, match="controller.qp_solver"):
        MpcSettings(qp_solver="gurobi")
    with pytest.raises(ValueError, match="controller.R"):
        MpcSettings(R=(1.0,))


def test_linearisation_matches_finite_differences(mpc):
    x8 = np.array([1.0, 0.1, 0.02, 0.05, 0.1, 2.0, -0.6, 0.1])
    a, b, c = mpc.linearise(x8, WIND)
    assert np.allclose(c + a @ x8, _f(x8, np.zeros(2)), atol=1e-10)  # affine term (spec 7.1)
    h = 1e-6
    a_fd = np.column_stack(
        [(_f(x8 + h * e, np.zeros(2)) - _f(x8 - h * e, np.zeros(2))) / (2 * h) for e in np.eye(8)]
    )
    b_fd = np.column_stack([(_f(x8, h * e) - _f(x8, -h * e)) / (2 * h) for e in np.eye(2)])
    assert np.allclose(a, a_fd, rtol=1e-5, atol=1e-6)
    assert np.allclose(b, b_fd, atol=1e-9)
    assert np.allclose(b[6:], np.eye(2))  # the inputs are the actuator rates


def test_first_qp_is_bounded_and_follows_linear_prediction(mpc):
    mpc.reset()
    x = np.zeros(N_SIM_STATE)
    x[S.U] = 0.5
    cmd = mpc(0.0, x, Reference(1.0, math.radians(130.0)), WIND)
    assert cmd.status == "ok"
    assert np.all(np.abs(cmd.rates_radps) <= RATE_MAX + 1e-12)
    xs, us = mpc.last_plan
    a, b, c = mpc.last_linearisation
    x8 = x[list(CONTROL_STATE)]
    assert np.allclose(xs[0], x8, atol=1e-8)
    assert np.allclose(xs[1], x8 + 0.1 * (c + a @ x8 + b @ us[0]), atol=1e-7)
    assert np.all(np.abs(xs[:, 6]) <= math.radians(90) + 1e-7)
    assert np.all(np.abs(xs[:, 7]) <= math.radians(30) + 1e-7)


def test_closed_loop_is_bounded_but_worse_than_nmpc(mpc):
    """Scenario 1 setting for 25 s. The successive-linearisation MPC is the paper's weaker
    baseline: here (spec 7.1 [V]) it squares the sail and settles tens of degrees off the
    130 deg set-point, whereas the NMPC reaches it within 0.5 deg (test_nmpc)."""
    mpc.reset()
    plant = Plant(seagull(), Limits(), PlantConfig(sample_time_s=0.1))
    x = np.zeros(N_SIM_STATE)
    x[S.U] = 0.5
    ref = Reference(1.0, math.radians(130.0))
    statuses = []
    for k in range(250):
        cmd = mpc(0.1 * k, x, ref, WIND)
        statuses.append(cmd.status)
        assert np.all(np.abs(cmd.rates_radps) <= RATE_MAX + 1e-12)
        x = plant.step(x, cmd.rates_radps, WIND)
    assert statuses.count("ok") >= 0.95 * len(statuses)
    assert np.all(np.isfinite(x))
    heading_err_deg = abs(math.degrees(x[S.PSI]) - 130.0)
    assert heading_err_deg > 5.0  # honest: the linear MPC does not track the heading
    assert abs(x[S.PHI]) < math.radians(25.5)
