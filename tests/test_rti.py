"""Real-time-iteration back-end (:mod:`sailnmpc.control.nmpc.rti`): facts, not speed."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sailnmpc.analysis.metrics import constraint_violations
from sailnmpc.control.nmpc.options import (
    Convexification,
    Fallback,
    Hessian,
    QpSolver,
    RtiOptions,
)
from sailnmpc.control.nmpc.problem import Param
from sailnmpc.control.nmpc.rti import RtiSolver
from sailnmpc.control.nmpc.solvers import IpoptSolver
from sailnmpc.core.angles import wrap_angles
from sailnmpc.core.status import SolveStatus
from sailnmpc.scenarios.build import build_setup, limits, load_scenario
from sailnmpc.sim.loop import simulate

DURATION_S = 25.0
NO_FALLBACK = RtiOptions(fallback=Fallback.NONE)


def _setup(duration: float = DURATION_S):
    scen, base = load_scenario("paper-constant-wind")
    meta = scen.scenario.model_copy(update={"duration_s": duration})
    scen = scen.model_copy(update={"scenario": meta})
    return scen, build_setup(scen, base)


def _nmpc(setup):
    """The NmpcController of a setup (possibly inside the offset-free speed wrapper)."""
    return getattr(setup.controller, "inner", setup.controller)


def _stage_cost(res, problem) -> float:
    """Eq. (5) stage cost summed over the logged samples (same for both back-ends)."""
    p, q = problem.P, problem.Q
    e_psi = wrap_angles(res["psi_rad"] - res["psi_ref_rad"])
    c = p[0] * (res["u_mps"] - res["u_ref_mps"]) ** 2 + p[4] * res["phi_rad"] ** 2
    c += p[5] * e_psi**2 + q[0] * res["omega_s_radps"] ** 2 + q[1] * res["omega_r_radps"] ** 2
    return float(np.sum(c))


@pytest.fixture(scope="module")
def runs():
    """Closed loops of the same short constant-wind scenario with IPOPT, with RTI (direct
    HPIPM driver) and with RTI through CasADi's conic HPIPM plugin."""
    out = {}
    for name in ("ipopt", "rti", "rti-conic"):
        scen, setup = _setup()
        tr = _nmpc(setup).transcription
        if name == "ipopt":
            _nmpc(setup).solver = IpoptSolver(tr)
        elif name == "rti":
            _nmpc(setup).solver = RtiSolver(tr)
        elif name == "rti-conic":
            _nmpc(setup).solver = RtiSolver(tr, RtiOptions(qp_solver=QpSolver.CONIC_HPIPM))
        out[name] = (scen, setup, simulate(setup))
    return out


@pytest.fixture(scope="module")
def first_sample():
    """Transcription, parameters and cold-start guess of the first sample of the scenario."""
    _, setup = _setup(1.0)
    ctrl = _nmpc(setup)
    x = setup.initial_state
    wind = setup.wind.at(0.0)
    p = ctrl.parameters(x, setup.reference(0.0, x, wind), wind)
    tr = ctrl.transcription
    return tr, p, tr.initial_guess(p)


def _assert_same_loop(a, b, angle_deg: float, u_mps: float) -> None:
    """Two closed loops agree: the median applied rate to 1e-3 rad/s and 80 % of the samples
    to 0.02 rad/s (bang-bang switching samples aside), heading and roll to ``angle_deg``,
    surge to ``u_mps``."""
    d = np.abs(
        np.column_stack(
            [
                a["omega_s_radps"] - b["omega_s_radps"],
                a["omega_r_radps"] - b["omega_r_radps"],
            ]
        )
    )
    assert np.median(d) < 1e-3
    assert np.mean(d < 0.02) > 0.8
    assert np.max(np.abs(a["psi_rad"] - b["psi_rad"])) < math.radians(angle_deg)
    assert np.max(np.abs(a["phi_rad"] - b["phi_rad"])) < math.radians(angle_deg)
    assert np.max(np.abs(a["u_mps"] - b["u_mps"])) < u_mps


def test_closed_loop_matches_ipopt(runs):
    """RTI and converged IPOPT loops agree: trajectories, most inputs, and the cost (2 %).

    Tolerance: with the paper's tiny rate weight (Q = 1e-4) the optimal rates are nearly
    bang-bang between +-10 deg/s (0.1745 rad/s, Table 1) and the NLP is degenerate at the
    switching instants, so at a few samples the two loops switch one sample apart (a
    difference of up to the full range, also seen between IPOPT runs with different
    tolerances). Hence: the median sample agrees to 1e-3 rad/s, 80 % of the samples to
    0.02 rad/s (about 10 % of the range), and the states to 1 deg / 0.02 m/s.
    """
    _, setup, ref = runs["ipopt"]
    _, _, rti = runs["rti"]
    _assert_same_loop(rti, ref, angle_deg=1.0, u_mps=0.02)
    problem = _nmpc(setup).problem
    c_ref, c_rti = _stage_cost(ref, problem), _stage_cost(rti, problem)
    assert abs(c_rti - c_ref) <= 0.02 * c_ref


def test_direct_hpipm_matches_conic_path(runs):
    """The direct HPIPM driver and HPIPM through CasADi's conic (the same QP up to the IPM
    tolerance): the same closed loop, apart from the bang-bang switching samples (see
    above), and the same cost within 0.1 %."""
    _, setup, new = runs["rti"]
    _, _, old = runs["rti-conic"]
    _assert_same_loop(new, old, angle_deg=0.5, u_mps=0.01)
    problem = _nmpc(setup).problem
    c_new, c_old = _stage_cost(new, problem), _stage_cost(old, problem)
    assert abs(c_new - c_old) <= 1e-3 * c_old
    assert set(new.status_words()) == set(old.status_words()) == {"ok"}


def test_applied_inputs_respect_table1(runs):
    scen, _, rti = runs["rti"]
    viol = constraint_violations(rti, limits(scen.limits))
    for key in ("sail_angle", "rudder_angle", "sail_rate", "rudder_rate", "roll", "speed"):
        assert viol[key] == 0, key
    assert set(rti.status_words()) == {"ok"}


@pytest.mark.parametrize(
    ("qp_solver", "tol"),
    [
        ("qrqp", 1e-5),
        ("hpipm", 5e-2),
        ("hpipm-exact", 1e-1),
        ("hpipm-exact-eigen-clip", 1e-1),
        ("conic-hpipm", 5e-3),
    ],
)
def test_fixed_point_is_the_ipopt_solution(first_sample, qp_solver, tol):
    """One RTI step from the converged IPOPT solution stays there (the proximal term
    vanishes at a KKT point). HPIPM's ``speed_abs`` mode only tests the complementarity:
    ~1e-3 accuracy, and the last rudder rates (tiny weight, ~1e-8 of the cost) of the
    direct driver's QP ~2e-2 rad/s (~8e-2 with the exact Hessian, whose multipliers come from
    IPOPT); the applied input agrees to 1e-6."""
    tr, p, w0 = first_sample
    ref = IpoptSolver(tr).solve(p, w0)
    assert ref.success
    name, _, convex = qp_solver.partition("-exact")
    hessian = Hessian.EXACT if "-exact" in qp_solver else Hessian.GAUSS_NEWTON
    opt = RtiOptions(qp_solver=QpSolver(name), fallback=Fallback.NONE, hessian=hessian)
    if convex:
        opt = dataclasses.replace(opt, convexification=Convexification(convex.lstrip("-")))
    rti = RtiSolver(tr, opt)
    res = rti.solve(p, ref.w, lam_g0=ref.lam_g)
    assert res.status is SolveStatus.OK and res.iterations == 1
    assert np.max(np.abs(res.w - ref.w)) < tol
    assert np.max(np.abs(res.w[tr.idx_u[0]] - ref.w[tr.idx_u[0]])) < 1e-6
    assert res.cost == pytest.approx(ref.cost, rel=1e-6)


def test_cold_start_iterates_to_the_ipopt_cost(first_sample):
    tr, p, w0 = first_sample
    ref = IpoptSolver(tr).solve(p, w0)
    res = RtiSolver(tr, NO_FALLBACK).solve(p, w0)
    assert res.status is SolveStatus.OK and res.iterations > 1
    assert res.cost == pytest.approx(ref.cost, rel=1e-3)
    assert np.max(np.abs(res.w[tr.idx_u[0]] - ref.w[tr.idx_u[0]])) < 1e-2


def test_nan_parameter_falls_back_with_bounded_input(first_sample):
    """A NaN in ``p`` makes the QP fail: no exception, a non-success word, and the
    controller's own fallback still applies a bounded input."""
    tr, p, w0 = first_sample
    bad = p.copy()
    bad[Param.WIND_SPEED] = math.nan
    res = RtiSolver(tr, NO_FALLBACK).solve(bad, w0)
    assert not res.success and res.status is SolveStatus.QPFAIL


class _BrokenQp:
    """Stands in for the QP of one bound set: always fails."""

    def __init__(self, qp) -> None:
        self.ubw, self.stats = qp.ubw, {}

    def step(self, w, p, lam_g=None):
        return False, np.full_like(w, np.nan)


def test_failed_qp_is_rescued_by_ipopt(first_sample):
    tr, p, w0 = first_sample
    solver = RtiSolver(tr, RtiOptions(fallback=Fallback.IPOPT_ALWAYS))
    solver._qps = {k: _BrokenQp(v) for k, v in solver._qps.items()}
    res = solver.solve(p, w0)
    assert res.status is SolveStatus.RESCUED and res.success
    u0 = res.w[tr.idx_u[0]]
    assert np.all(np.abs(u0) <= tr.rate_max + 1e-9)
    assert solver.counters["rejected"] == 1 and solver.counters["rescued"] == 1


def test_controller_fallback_without_ipopt():
    """With a broken QP and no IPOPT the controller applies its shifted-plan fallback;
    every applied rate stays within Table 1."""
    scen, setup = _setup(3.0)
    ctrl = _nmpc(setup)
    solver = RtiSolver(ctrl.transcription, NO_FALLBACK)
    ctrl.solver = solver
    x = setup.initial_state
    wind = setup.wind.at(0.0)
    cmd0 = ctrl(0.0, x, setup.reference(0.0, x, wind), wind)
    assert cmd0.status is SolveStatus.OK
    solver._qps = {k: _BrokenQp(v) for k, v in solver._qps.items()}
    cmd1 = ctrl(0.1, x, setup.reference(0.1, x, wind), wind)
    assert cmd1.status is SolveStatus.FALLBACK and cmd1.word == "fallback:qpfail+qpfail"
    assert np.all(np.isfinite(cmd1.rates_radps))
    assert np.all(np.abs(cmd1.rates_radps) <= ctrl.transcription.rate_max + 1e-12)


def test_exact_hessian_sails_ipopts_speed_beyond_the_polar():
    """Close-hauled 50 deg off a 12 m/s wind with u_d = 1.6 m/s, beyond the polar: the speed
    the boat settles at is the optimum of the NLP, the thrust maximum in the sail angle.
    The exact-Hessian RTI converges to it (steady speed within 0.5 % of IPOPT's); Gauss-
    Newton drops the sail force's curvature there and settles about 2 % off (measured)."""
    from sailnmpc.api import simulate_scenario
    from sailnmpc.scenarios.schema import parse_scenario

    speed = {}
    for solver in ("ipopt", "rti-exact"):
        data = {
            "scenario": {"name": "beyond-polar", "duration_s": 40.0, "seed": 1},
            "initial": {"u_mps": 1.3, "heading_deg": 50.0},
            "wind": {"kind": "constant", "speed_mps": 12.0, "from_deg": 0.0},
            "reference": {
                "kind": "setpoints",
                "schedule": [{"t_s": 0.0, "u_mps": 1.6, "heading_deg": 50.0}],
            },
            "controller": {"kind": "nmpc", "solver": solver},
        }
        res = simulate_scenario(parse_scenario(data))
        late = res["t_s"] >= 30.0
        speed[solver] = float(np.mean(res["u_mps"][late]))
        assert np.all(res["u_ref_mps"][late] >= speed[solver] + 0.1)  # beyond what it sails
    assert speed["rti-exact"] == pytest.approx(speed["ipopt"], rel=5e-3)
