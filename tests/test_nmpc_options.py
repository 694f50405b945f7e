"""The NMPC problem, its solver options and the solve status: every option reachable from a
scenario and validated once, the status table, the parameter layout."""

from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np
import pytest

from sailnmpc.control.nmpc.options import (
    SHORT_NAMES,
    Backend,
    Fallback,
    Hessian,
    HpipmMode,
    IpoptOptions,
    QpSolver,
    RtiOptions,
    SolverOptions,
)
from sailnmpc.control.nmpc.problem import (
    N_PARAM,
    PARAM_NAMES,
    X0,
    NlpParameters,
    NmpcProblem,
    Param,
)
from sailnmpc.core.status import SolveStatus, status_word, word_usable
from sailnmpc.scenarios.build import build_setup
from sailnmpc.scenarios.schema import ScenarioError
from sailnmpc.scenarios.sections import build
from tests.paper_helpers import edited

BASE = "paper-constant-wind"


def _leaves(cls: type, prefix: str = "") -> list[tuple[str, dataclasses.Field]]:
    """(dotted scenario path, dataclass field) of every solver option."""
    out = []
    for f in dataclasses.fields(cls):
        name = f.name.removesuffix("_rad") + "_deg" if f.name.endswith("_rad") else f.name
        if dataclasses.is_dataclass(f.type) or f.default is dataclasses.MISSING:
            sub = type(f.default_factory())
            out += _leaves(sub, f"{prefix}{name}.")
        else:
            out.append((prefix + name, f))
    return out


def _other_value(f: dataclasses.Field):
    """A valid value different from the field's default (in scenario units)."""
    d = f.default
    if isinstance(d, enum.Enum):
        return next(m.value for m in type(d) if m is not d)
    if isinstance(d, bool):
        return not d
    if d is None:  # optional HPIPM option: an integer switch or a positive number
        return 1 if "int" in str(f.type) else 0.5
    if isinstance(d, int):
        return d + 1
    if f.name.endswith("_rad"):
        return math.degrees(d) * 2.0
    return d * 2.0 if d else 0.5


def _set(path: str, value) -> dict:
    """The ``controller`` table with ``solver.<path> = value``."""
    table: dict = {}
    node = table
    parts = path.split(".")
    for part in parts[:-1]:
        node = node.setdefault(part, {})
    node[parts[-1]] = value
    return {"kind": "nmpc", "solver": table}


def _get(options: SolverOptions, path: str):
    node = options
    for part in path.split("."):
        node = getattr(node, part.removesuffix("_deg") + "_rad" if part.endswith("_deg") else part)
    return node


LEAVES = _leaves(SolverOptions)


def test_the_leaves_cover_every_solver_option():
    names = {path for path, _ in LEAVES}
    assert {"backend", "rti.hessian", "rti.qp_solver", "rti.fallback", "rti.iterations"} <= names
    assert {"ipopt.max_iter", "ipopt.tol", "hpipm.mode", "hpipm.comp_res_exit"} <= names
    n_fields = sum(len(dataclasses.fields(c)) for c in (RtiOptions, IpoptOptions)) + 1
    assert len(LEAVES) == n_fields + len(dataclasses.fields(type(SolverOptions().hpipm)))


@pytest.mark.parametrize(("path", "field"), LEAVES, ids=[p for p, _ in LEAVES])
def test_every_solver_option_is_reachable_from_a_scenario(path, field):
    value = _other_value(field)
    scen = edited(BASE, controller=_set(path, value))
    options = build(SolverOptions, scen.controller.solver)
    got = _get(options, path)
    expected = math.radians(value) if path.endswith("_deg") else value
    if isinstance(got, enum.Enum):
        got = got.value
    assert got == expected
    assert got != (field.default.value if isinstance(field.default, enum.Enum) else field.default)
    # every other option keeps its one default
    for other, f in LEAVES:
        if other != path:
            assert _get(options, other) == f.default, other


@pytest.mark.parametrize(("path", "field"), LEAVES, ids=[p for p, _ in LEAVES])
def test_a_bad_option_is_a_one_line_error_naming_it(path, field):
    with pytest.raises(ScenarioError) as err:
        edited(BASE, controller=_set(path, "bogus" if not isinstance(field.default, str) else 3))
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(f"{BASE}: controller.solver.{path}: ")


def test_range_and_cross_field_rules_are_checked_at_load_time():
    for path, value in (("rti.iterations", 0), ("ipopt.tol", 0.0), ("rti.ref_jump_psi_deg", -1)):
        with pytest.raises(ScenarioError, match=f"controller.solver.{path}: "):
            edited(BASE, controller=_set(path, value))
    exact_conic = {"rti": {"hessian": "exact", "qp_solver": "osqp"}}
    with pytest.raises(ScenarioError, match="controller.solver.rti: .*needs qp_solver"):
        edited(BASE, controller={"kind": "nmpc", "solver": exact_conic})
    with pytest.raises(ScenarioError, match="controller.solver: .*expected one of ipopt"):
        edited(BASE, controller={"kind": "nmpc", "solver": "snopt"})
    with pytest.raises(ScenarioError, match="controller.solver.rti.bogus: unknown key"):
        edited(BASE, controller=_set("rti.bogus", 1))


def test_short_names_are_tables():
    for name in SHORT_NAMES:
        scen = edited(BASE, controller={"kind": "nmpc", "solver": name})
        options = build(SolverOptions, scen.controller.solver)
        assert options == SolverOptions.named(name) and options.name == name
    assert SolverOptions.named("rti-exact").rti.hessian is Hessian.EXACT
    assert SolverOptions() == SolverOptions.named("rti")  # the one default back-end


def test_scenario_options_reach_the_built_back_end():
    solver = {
        "backend": "rti",
        "rti": {"hessian": "exact", "iterations": 3, "fallback": "ipopt-always"},
        "ipopt": {"max_iter": 77, "warm_start_multipliers": True},
        "hpipm": {"mode": "balance", "iter_max": 25},
    }
    setup = build_setup(edited(BASE, controller={"kind": "nmpc", "solver": solver}))
    ctrl = setup.controller.inner
    rti = ctrl.solver
    assert rti.exact and rti.max_iter == 3 and rti.fallback is Fallback.IPOPT_ALWAYS
    assert ctrl.options.hpipm.mode is HpipmMode.BALANCE and ctrl.options.hpipm.iter_max == 25
    # the rescue's IPOPT takes the scenario's iteration cap, never the multiplier warm start
    assert rti._ipopt.options == IpoptOptions(max_iter=77, warm_start_multipliers=False)
    ipopt = build_setup(edited(BASE, controller={"kind": "nmpc", "solver": "ipopt"}))
    assert ipopt.controller.inner.options.backend is Backend.IPOPT


def test_problem_fields_reach_the_transcription():
    ctrl = {"kind": "nmpc", "horizon": 7, "no_go_half_deg": 40.0, "integrator": "rk4"}
    setup = build_setup(edited(BASE, controller=ctrl))
    tr = setup.controller.inner.transcription
    assert tr.horizon == 7 and tr.no_go_half_rad == math.radians(40.0)
    assert tr.problem.sample_time_s == 0.1  # the scenario's sample time
    assert NmpcProblem(P=(1.0,) * 8).R == (1.0,) * 8  # the terminal weight defaults to P
    with pytest.raises(ScenarioError, match="controller.no_go_half_deg: "):
        edited(BASE, controller={"kind": "nmpc", "no_go_half_deg": 95.0})


def test_solve_status_usable_table():
    usable = {SolveStatus.OK, SolveStatus.ACCEPTABLE, SolveStatus.SOFT, SolveStatus.RESCUED}
    for status in SolveStatus:
        assert status.usable == (status in usable), status
        assert SolveStatus.of_word(status.value) is status
        assert word_usable(status.value) == status.usable
    word = status_word(SolveStatus.FALLBACK, "maxiter+infeasible")
    assert word == "fallback:maxiter+infeasible"
    assert SolveStatus.of_word(word) is SolveStatus.FALLBACK and not word_usable(word)
    assert SolveStatus.of_word("status3") is SolveStatus.FAILED  # an outside solver's word
    assert status_word(SolveStatus.RESCUED) == "fallback-ipopt" and word_usable("fallback-ipopt")


def test_parameter_layout_round_trip():
    rng = np.random.default_rng(3)
    p = rng.normal(size=N_PARAM)
    named = NlpParameters.unpack(p)
    assert np.array_equal(named.pack(), p)
    assert np.array_equal(named.x0, p[X0]) and named.nogo_on == p[Param.NOGO_ON]
    assert named.u_d == p[Param.U_D] and named.psi_ref == p[Param.PSI_REF]
    assert named.wind_speed == p[Param.WIND_SPEED] and named.wind_from == p[Param.WIND_FROM]
    assert len(PARAM_NAMES) == N_PARAM and PARAM_NAMES[Param.NOGO_ON] == "nogo_on"
    with pytest.raises(ValueError, match="x0"):
        dataclasses.replace(named, x0=np.zeros(3)).pack()


def test_exact_hessian_needs_the_direct_hpipm_driver():
    with pytest.raises(ValueError, match="qp_solver"):
        RtiOptions(hessian=Hessian.EXACT, qp_solver=QpSolver.OSQP)
