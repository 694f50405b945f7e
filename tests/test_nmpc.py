"""NMPC transcription, IPOPT back-end and closed-loop behaviour (paper Section 3.2; spec 4)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import fsolve

from sailnmpc.control.nmpc import (
    Backend,
    Integrator,
    IpoptOptions,
    IpoptSolver,
    NmpcController,
    NmpcProblem,
    SolverOptions,
    Transcription,
    nogo_active,
)
from sailnmpc.core.angles import heading_reference
from sailnmpc.core.state import CONTROL_STATE, N_SIM_STATE, S
from sailnmpc.core.status import SolveStatus
from sailnmpc.core.types import Reference, WindSample
from sailnmpc.model.dynamics import NumpyMath, rhs
from sailnmpc.model.params import Limits, PlantConfig, seagull
from sailnmpc.model.plant import Plant

WIND = WindSample(12.0, 0.0)
#: paper Table 2 NMPC weights (spec 4.2)
TABLE2 = {"P": (1, 0, 0, 0, 5, 16, 0, 0), "Q": (0.01, 1e-4), "R": (5, 0, 0, 0, 15, 25, 0, 0)}
ROLL_MAX_DEG = 25.0
RATE_MAX = math.radians(10.0)
#: the reference back-end, converged every sample
IPOPT = SolverOptions(backend=Backend.IPOPT)


def _trim(psi: float, delta_s: float) -> np.ndarray:
    """An equilibrium of the 8-state model (p = r = 0, all accelerations zero) at heading
    ``psi`` and sail angle ``delta_s``, solving for u, v, phi and the rudder angle."""
    bp = seagull()

    def residual(z: np.ndarray) -> np.ndarray:
        u, v, phi, dr = z
        x = [u, v, 0.0, 0.0, phi, psi, 0.0, 0.0, delta_s, dr]
        d = rhs(NumpyMath, x, [0.0, 0.0], WIND.speed_mps, WIND.from_rad, bp)
        return np.array([d[S.U], d[S.V], d[S.P], d[S.R]])

    z, _, ok, msg = fsolve(residual, [1.0, 0.0, 0.0, 0.0], full_output=True)
    assert ok == 1, msg
    u, v, phi, dr = z
    return np.array([u, v, 0.0, 0.0, phi, psi, delta_s, dr])


@pytest.fixture(scope="module")
def table2_controller() -> NmpcController:
    return NmpcController(seagull(), Limits(), NmpcProblem(**TABLE2), IPOPT)


def _closed_loop(ctl: NmpcController, seconds: float, psi_d_deg: float = 130.0):
    plant = Plant(seagull(), Limits(), PlantConfig(sample_time_s=0.1))
    x = np.zeros(N_SIM_STATE)
    x[S.U] = 0.5
    ref = Reference(1.0, math.radians(psi_d_deg))
    ctl.reset()
    states, cmds = [x], []
    for k in range(round(seconds / 0.1)):
        cmd = ctl(0.1 * k, x, ref, WIND)
        cmds.append(cmd)
        x = plant.step(x, cmd.rates_radps, WIND)
        states.append(x)
    return np.array(states), cmds


def test_problem_dimensions_and_hard_bounds():
    n = 5
    tr = Transcription(seagull(), Limits(), NmpcProblem(horizon=n))
    assert tr.n_w == 8 * (n + 1) + 2 * n + 3 * n
    assert tr.n_g == 8 + n * (8 + 5)
    # hard actuator bounds of Table 1 on every stage k >= 1 and every input
    assert np.allclose(tr.ubw[tr.idx_x[1:, 6]], math.radians(90.0))
    assert np.allclose(tr.lbw[tr.idx_x[1:, 7]], -math.radians(30.0))
    assert np.allclose(tr.ubw[tr.idx_u], RATE_MAX)
    assert np.all(tr.lbw[tr.idx_s[1:]] == 0.0)
    # roll slack fixed at 0 from stage 3 in the primary problem, free in the soft one
    assert np.all(tr.ubw[tr.idx_s[3:, 1]] == 0.0)
    assert np.all(np.isinf(tr.ubw_soft[tr.idx_s[1:]]))


def test_gauss_newton_residual_reproduces_objective():
    tr = Transcription(seagull(), Limits(), NmpcProblem(horizon=4, integrator=Integrator.RK4))
    rng = np.random.default_rng(1)
    f_obj = tr.functions
    import casadi as ca

    f_res = ca.Function("r", [tr.w, tr.p], [ca.sumsqr(tr.residual)])
    for _ in range(3):
        w = rng.normal(size=tr.n_w)
        w[tr.idx_s[1:]] = np.abs(w[tr.idx_s[1:]])
        p = tr.parameters(rng.normal(size=8), 1.0, 2.0, 12.0, 0.3, 1.0)
        j = float(f_obj(w, p)[0])
        assert j == pytest.approx(float(f_res(w, p)) + tr.slack_gradient @ w, rel=1e-12)


def test_sail_pull_is_the_stated_cost_and_smooth_in_the_parameters():
    """The sail pull adds w / N sum_k (delta_s_k - target)^2 to the residual cost, and the
    residual's derivative in p is finite at w = 0 (a sqrt(w) in the NLP made IPOPT's
    parametric multipliers NaN on every solve)."""
    import casadi as ca

    tr = Transcription(seagull(), Limits(), NmpcProblem(horizon=4))
    f_res = ca.Function("r", [tr.w, tr.p], [ca.sumsqr(tr.residual)])
    jac_p = ca.Function("j", [tr.w, tr.p], [ca.jacobian(tr.residual, tr.p)])
    rng = np.random.default_rng(2)
    w = rng.normal(size=tr.n_w)
    x0 = rng.normal(size=8)
    off = tr.parameters(x0, 1.0, 2.0, 12.0, 0.3, 1.0)
    on = tr.parameters(x0, 1.0, 2.0, 12.0, 0.3, 1.0, 1000.0, -0.7)
    xs = tr.unpack(w)[0]
    pull = 1000.0 / 4 * float(np.sum((xs[1:, 6] - (-0.7)) ** 2))
    assert float(f_res(w, on)) - float(f_res(w, off)) == pytest.approx(pull, rel=1e-12)
    assert np.isfinite(np.array(jac_p(w, off))).all()


def test_trimmed_equilibrium_with_matching_reference_is_optimal_at_zero_cost():
    x_eq = _trim(math.radians(90.0), math.radians(-40.0))  # beam reach, wind from port
    assert 0.3 < x_eq[0] < 3.0 and abs(x_eq[4]) < math.radians(25)
    st = NmpcProblem(horizon=10, P=(1, 0, 0, 0, 0, 16, 0, 0), R=(1, 0, 0, 0, 0, 16, 0, 0))
    tr = Transcription(seagull(), Limits(), st)
    p = tr.parameters(x_eq, x_eq[0], x_eq[5], WIND.speed_mps, WIND.from_rad, 1.0)
    w_eq = tr.pack(np.tile(x_eq, (11, 1)), np.zeros((10, 2)))
    j, g = (np.asarray(v).ravel() for v in tr.functions(w_eq, p))
    assert j[0] == pytest.approx(0.0, abs=1e-12)
    assert np.all(g >= tr.lbg - 1e-9) and np.all(g <= tr.ubg + 1e-9)
    res = IpoptSolver(tr).solve(p, tr.initial_guess(p))
    assert res.success
    xs, us = tr.unpack(res.w)
    assert abs(res.cost) < 1e-5  # interior-point slacks may sit at -1e-8
    # the applied (first) rates hold the trim; Q's sail-rate weight is 0, so the tail inputs,
    # which hardly move the cost, are only determined to IPOPT's tolerance
    assert np.abs(us[0]).max() < 1e-4
    assert np.abs(xs - x_eq).max() < 1e-4


def test_shift_moves_every_stage_one_sample_forward():
    tr = Transcription(seagull(), Limits(), NmpcProblem(horizon=6))
    rng = np.random.default_rng(0)
    xs, us, sl = rng.normal(size=(7, 8)), rng.normal(size=(6, 2)), rng.random((6, 3))
    w = tr.pack(xs, us, sl)
    xs2, us2 = tr.unpack(tr.shift(w))
    assert np.array_equal(xs2[:-1], xs[1:]) and np.array_equal(xs2[-1], xs[-1])
    assert np.array_equal(us2[:-1], us[1:]) and np.array_equal(us2[-1], us[-1])
    assert np.array_equal(tr.slacks(tr.shift(w))[:-1], sl[1:])
    # the propagated variant ends on F(X_N, U_{N-1}) under the wind in p
    p = tr.parameters(xs[0], 1.0, 0.0, 12.0, 0.0, 1.0)
    xs3, _ = tr.unpack(tr.shift_propagated(w, p))
    assert np.allclose(xs3[-1], np.asarray(tr.step(xs[-1], us[-1], 12.0, 0.0, [0.0, 0.0])).ravel())


def test_heading_reference_and_tack_rule():
    # [A11]: shortest turn, unwrapped near the current heading
    psi = math.radians(350.0)
    assert heading_reference(psi, math.radians(10.0)) == pytest.approx(math.radians(370.0))
    assert heading_reference(-3.0, 3.0) == pytest.approx(-3.0 - (2 * math.pi - 6.0))
    # [A13]: no-go constraint off while crossing to the other side of the wind
    assert nogo_active(math.radians(40.0), math.radians(-50.0), 0.0) == 0.0
    assert nogo_active(math.radians(60.0), math.radians(130.0), 0.0) == 1.0
    assert nogo_active(0.0, math.radians(130.0), 0.0) == 0.0  # head to wind: X0 of the paper


def test_first_step_respects_bounds_and_warm_start(table2_controller):
    ctl = table2_controller
    ctl.reset()
    x = np.zeros(N_SIM_STATE)
    x[S.U] = 0.5
    cmd = ctl(0.0, x, Reference(1.0, math.radians(130.0)), WIND)
    assert cmd.status == "ok"
    assert np.all(np.abs(cmd.rates_radps) <= RATE_MAX + 1e-12)
    xs, us = ctl.last_plan
    assert np.allclose(xs[0], x[list(CONTROL_STATE)])
    assert np.all(np.abs(xs[:, 6]) <= math.radians(90) + 1e-6)
    assert np.all(np.abs(xs[:, 7]) <= math.radians(30) + 1e-6)
    # the boat starts head to wind: the plan turns to starboard (towards 130 deg)
    assert xs[-1, 5] > xs[0, 5] and us[0, 1] > 0
    assert cmd.solve_time_s > 0 and cmd.iterations > 0
    ctl.reset()
    assert ctl.last_plan is None


def test_failed_solve_falls_back_to_shifted_plan():
    ctl = NmpcController(seagull(), Limits(), NmpcProblem(horizon=10, **TABLE2), IPOPT)
    x = np.zeros(N_SIM_STATE)
    x[S.U] = 0.5
    ref = Reference(1.0, math.radians(130.0))
    ctl(0.0, x, ref, WIND)
    _, us_prev = ctl.last_plan
    ctl.solver = IpoptSolver(ctl.transcription, IpoptOptions(max_iter=1))  # cannot converge
    x1 = Plant(seagull(), Limits(), PlantConfig()).step(x, us_prev[0], WIND)
    cmd = ctl(0.1, x1, ref, WIND)
    assert cmd.status is SolveStatus.FALLBACK and not cmd.status.usable
    assert cmd.word.startswith("fallback:maxiter+")
    assert np.allclose(cmd.rates_radps, us_prev[1])
    # no plan at all: zero rates, no exception
    ctl.reset()
    cmd = ctl(0.0, x, ref, WIND)
    assert cmd.status is SolveStatus.FALLBACK and np.all(cmd.rates_radps == 0.0)


def test_closed_loop_reaches_heading_within_roll_bound(table2_controller):
    """Scenario 1 (spec 6.1) shortened to 30 s: head to wind -> 130 deg, u_d = 1 m/s."""
    states, cmds = _closed_loop(table2_controller, 30.0)
    heading_err = np.degrees(np.abs(states[-50:, S.PSI] - math.radians(130.0)))
    assert heading_err.max() < 0.5
    assert np.degrees(np.abs(states[:, S.PHI])).max() <= ROLL_MAX_DEG + 0.02
    assert abs(states[-1, S.U] - 1.0) < 0.05
    assert all(c.status.usable for c in cmds)
    assert all(np.all(np.abs(c.rates_radps) <= RATE_MAX + 1e-12) for c in cmds)


def test_rk4_prediction_model_also_steers_to_heading():
    ctl = NmpcController(
        seagull(), Limits(), NmpcProblem(integrator=Integrator.RK4, **TABLE2), IPOPT
    )
    states, cmds = _closed_loop(ctl, 20.0)
    assert np.degrees(np.abs(states[-20:, S.PSI] - math.radians(130.0))).max() < 2.0
    assert np.degrees(np.abs(states[:, S.PHI])).max() <= ROLL_MAX_DEG + 0.05
    assert sum(c.status is SolveStatus.FALLBACK for c in cmds) == 0
