"""Linear MPC baseline with successive linearisation (spec 7.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sailnmpc.control.mpc import LinearMpcController
from sailnmpc.control.settings import MpcSettings
from sailnmpc.core.state import CONTROL_STATE, N_SIM_STATE, S
from sailnmpc.core.types import Reference, WindSample
from sailnmpc.model.dynamics import NumpyMath, control_rhs
from sailnmpc.model.params import Limits, PlantConfig, seagull
from sailnmpc.model.plant import Plant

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


#: the mirror image about the wind axis (wind from north): u, x keep their sign, the lateral
#: and rotational quantities (v, p, r, phi, psi, y, delta_s, delta_r) change it
MIRROR = np.array([1.0, -1.0, -1.0, -1.0, -1.0, -1.0, 1.0, -1.0, -1.0, -1.0])


def _closed_loop(mpc: LinearMpcController, sign: float, steps: int) -> tuple[np.ndarray, list]:
    mpc.reset()
    plant = Plant(seagull(), Limits(), PlantConfig(sample_time_s=0.1))
    x = np.zeros(N_SIM_STATE)
    x[S.U], x[S.PSI] = 0.5, sign * math.radians(20.0)
    ref = Reference(1.0, sign * math.radians(130.0))
    states, statuses = [], []
    for k in range(steps):
        cmd = mpc(0.1 * k, x, ref, WIND)
        statuses.append(cmd.status)
        assert np.all(np.abs(cmd.rates_radps) <= RATE_MAX + 1e-12)
        x = plant.step(x, cmd.rates_radps, WIND)
        states.append(x.copy())
    return np.array(states), statuses


def test_closed_loop_is_mirror_symmetric_and_bounded(mpc):
    """The boat, the wind (from north) and the MPC's cost and bounds are symmetric under the
    reflection about the wind axis, so the successive-linearisation MPC (spec 7.1) steering to
    -130 deg from -20 deg must sail the exact mirror image of the run to +130 deg from +20 deg
    (to rounding), while the actuator-rate and roll bounds hold."""
    port, port_status = _closed_loop(mpc, 1.0, 150)
    starboard, starboard_status = _closed_loop(mpc, -1.0, 150)
    assert port_status == starboard_status
    assert port_status.count("ok") >= 0.95 * len(port_status)
    np.testing.assert_allclose(starboard, port * MIRROR, rtol=0.0, atol=1e-9)
    assert np.all(np.abs(port[:, S.PHI]) < math.radians(25.5))
    assert np.ptp(port[:, S.PSI]) > math.radians(30.0)  # a real manoeuvre, not a still boat
