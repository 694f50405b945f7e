"""Shared closed-loop helpers of the NMPC benchmark and its naive ``casadi.Opti`` row.

Problem data for the workers, the closed-loop cost recomputed from a log, the result of one
row (:class:`Run`), the NLP parameter vector, and the two controllers that take the place of
the package's NMPC in the closed loop: :class:`ExternalController` (a do-mpc / acados solver
client) and :class:`NaiveOptiController` (the ``opti`` row).
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

SRC = Path(__file__).resolve().parents[2] / "src"
N_X, N_W = 8, 2
IX_U, IX_PHI, IX_PSI, IX_DS, IX_DR = 0, 4, 5, 6, 7


def import_sailnmpc() -> None:
    """Make ``import sailnmpc.model.dynamics`` work, also from a foreign interpreter.

    A worker interpreter may have only numpy and casadi and not this package installed: then
    this tree's ``src/`` goes on ``sys.path``. ``import sailnmpc`` itself imports nothing
    (its names load on first use), so ``sailnmpc.model`` needs no more than numpy and casadi.
    """
    try:
        import sailnmpc.model.dynamics  # noqa: F401
    except ModuleNotFoundError:
        sys.path.insert(0, str(SRC))
        import sailnmpc.model.dynamics  # noqa: F401, F811


def problem_data(tr, ipopt=None) -> dict:
    """Everything a worker needs to build the same OCP as ``tr``.

    Parameters
    ----------
    tr : sailnmpc.control.nmpc.transcription.Transcription
        The transcription of the scenario's NMPC.
    ipopt : sailnmpc.control.nmpc.options.IpoptOptions, optional
        The IPOPT options whose ``max_iter`` and ``tol`` the workers use (default: the
        package's defaults, those of the shipped scenarios).

    Returns
    -------
    dict
        JSON-serialisable boat and limit parameters, horizon, sample time, weights, slack
        penalties, IPOPT tolerances, no-go half angle, rate bounds and the indices of the
        entries of the parameter vector ``p`` (``param``: name -> index).
    """
    from sailnmpc.control.nmpc.options import IpoptOptions
    from sailnmpc.control.nmpc.problem import Param

    st = tr.problem
    ipopt = IpoptOptions() if ipopt is None else ipopt
    return {
        "boat": dataclasses.asdict(tr.boat),
        "limits": dataclasses.asdict(tr.limits),
        "horizon": st.horizon,
        "dt": st.sample_time_s,
        "P": list(st.P),
        "Q": list(st.Q),
        "R": list(st.R),
        "rho1": st.slack_linear,
        "rho2": st.slack_quadratic,
        "roll_hard_from_stage": st.roll_hard_from_stage,
        "max_iter": ipopt.max_iter,
        "tol": ipopt.tol,
        "no_go_half_rad": tr.no_go_half_rad,
        "rate_max": [float(v) for v in tr.rate_max],
        "param": {m.name.lower(): int(m) for m in Param},
    }


def casadi_model(data: dict):
    """The 8-state rhs of sailnmpc, built with whatever CasADi this interpreter has.

    Parameters
    ----------
    data : dict
        Problem data from :func:`problem_data`.

    Returns
    -------
    casadi.Function
        ``f(x, w, wind_speed, wind_from)`` of ``casadi_rhs(bp, control_state=True)``.
    """
    import_sailnmpc()
    from sailnmpc.model.dynamics import casadi_rhs
    from sailnmpc.model.params import BoatParams

    return casadi_rhs(BoatParams(**data["boat"]), control_state=True)


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Wrap angles to [-pi, pi)."""
    return np.remainder(a + np.pi, 2 * np.pi) - np.pi


def stage_cost(result, problem) -> float:
    """Closed-loop cost: Eq. (5) stage cost summed over the logged samples.

    Parameters
    ----------
    result : sailnmpc.sim.log.Result
        The log of a closed-loop run.
    problem : sailnmpc.control.nmpc.problem.NmpcProblem
        The NMPC problem (weights ``P`` and ``Q``).

    Returns
    -------
    float
        sum_k P_u (u - u_d)^2 + P_phi phi^2 + P_psi wrap(psi - psi_d)^2 + Q omega^2.
    """
    p, q = problem.P, problem.Q
    e_u = result["u_mps"] - result["u_ref_mps"]
    e_psi = wrap_angle(result["psi_rad"] - result["psi_ref_rad"])
    c = p[0] * e_u**2 + p[4] * result["phi_rad"] ** 2 + p[5] * e_psi**2
    c += q[0] * result["omega_s_radps"] ** 2 + q[1] * result["omega_r_radps"] ** 2
    return float(np.sum(c))


@dataclass
class Run:
    """One closed-loop run of one back-end.

    Attributes
    ----------
    name : str
        The row's back-end name.
    duration_s : float
        Simulated span (s).
    times : numpy.ndarray
        Solve time of every control step (s).
    wall_per_sample_s : float
        Whole-loop wall time per sample (s).
    cost : float
        Closed-loop cost (:func:`stage_cost`).
    violations : int
        Constraint violations counted on the log.
    failures : int
        Samples whose status is not ``ok``.
    inner : numpy.ndarray or None
        The solver's own time per step (workers only).
    extra : dict
        Tracking metrics (``e_u`` / ``e_psi_deg`` or ``legs``).
    """

    name: str
    duration_s: float
    times: np.ndarray
    wall_per_sample_s: float
    cost: float
    violations: int
    failures: int
    inner: np.ndarray | None = None
    extra: dict = field(default_factory=dict)


def nlp_parameters(tr, state, ref, wind) -> np.ndarray:
    """The NLP parameter vector exactly as :class:`NmpcController` builds it.

    Parameters
    ----------
    tr : Transcription
        The transcription of the NMPC.
    state : array_like
        The plant state.
    ref : Reference sample
        Reference speed ``u_mps`` and heading ``psi_rad``.
    wind : Wind sample
        Wind ``speed_mps`` and ``from_rad``.

    Returns
    -------
    numpy.ndarray
        [x0 (8), u_d, psi_ref, wind speed, wind from, nogo_on].
    """
    from sailnmpc.control.nmpc.controller import nogo_active
    from sailnmpc.core.angles import heading_reference
    from sailnmpc.core.state import CONTROL_STATE, S

    state = np.asarray(state, dtype=float)
    psi = float(state[S.PSI])
    psi_ref = heading_reference(psi, ref.psi_rad)
    nogo = nogo_active(psi, psi_ref, wind.from_rad, tr.no_go_half_rad)
    x0 = state[list(CONTROL_STATE)]
    return tr.parameters(x0, ref.u_mps, psi_ref, wind.speed_mps, wind.from_rad, nogo)


class ExternalController:
    """Controller protocol over a solver client (do-mpc / acados, local or in a worker).

    Parameters
    ----------
    tr : Transcription
        The transcription whose parameter vector is sent to the client.
    client : WorkerClient or LocalClient
        The solver client (``reset``, ``solve(p)``, ``close``).
    """

    def __init__(self, tr, client) -> None:
        self.tr, self.client = tr, client
        self.inner_times: list[float] = []

    def reset(self) -> None:
        """Reset the solver's warm start and the recorded inner times."""
        self.client.reset()
        self.inner_times = []

    def __call__(self, t, state, ref, wind, current=None):
        """One control step: solve for the current parameters, return a ``Command``."""
        from sailnmpc.core.status import SolveStatus
        from sailnmpc.core.types import Command

        ans = self.client.solve(nlp_parameters(self.tr, state, ref, wind))
        self.inner_times.append(ans.get("t_inner", math.nan))
        rates = np.clip(np.asarray(ans["rates"], dtype=float), -self.tr.rate_max, self.tr.rate_max)
        word = str(ans["status"])  # the worker's word, e.g. "ok", "soft", "fallback:status3"
        status = SolveStatus.of_word(word)
        detail = word.partition(":")[2] if status is SolveStatus.FALLBACK else ""
        if status is SolveStatus.FAILED and word != status.value:
            detail = word  # a word the package does not know: logged as "failed:<word>"
        t, it = float(ans["t"]), int(ans.get("it", 0))
        return Command(rates, status, t, it, math.nan, detail)


class NaiveOptiController:
    """The NMPC of Eq. (4)-(6) written naively with ``casadi.Opti``.

    The whole problem is re-declared and solved by IPOPT from scratch every sample (same
    model, weights, soft constraints, Euler step and no-go logic as the transcription).

    Parameters
    ----------
    tr : Transcription
        The transcription whose problem, limits and model are used.
    """

    def __init__(self, tr) -> None:
        from sailnmpc.model.dynamics import casadi_rhs

        self.tr = tr
        self.f = casadi_rhs(tr.boat, control_state=True)

    def reset(self) -> None:
        """Nothing to forget (no warm start)."""

    def __call__(self, t, state, ref, wind, current=None):
        """One control step: build and solve the Opti problem, return a ``Command``."""
        import casadi as ca

        from sailnmpc.control.nmpc.problem import NlpParameters
        from sailnmpc.core.status import SolveStatus
        from sailnmpc.core.types import Command

        tr, st, lim = self.tr, self.tr.problem, self.tr.limits
        t0 = time.perf_counter()
        named = NlpParameters.unpack(nlp_parameters(tr, state, ref, wind))
        x0, u_d, psi_ref, nogo = named.x0, named.u_d, named.psi_ref, named.nogo_on
        n, dt = st.horizon, st.sample_time_s
        opti = ca.Opti()
        x = opti.variable(8, n + 1)
        w = opti.variable(2, n)
        xi = opti.variable(3, n)
        xr = ca.vertcat(u_d, 0, 0, 0, 0, psi_ref, 0, 0)
        cost = 0
        opti.subject_to(x[:, 0] == x0)
        for k in range(n):
            xn = x[:, k] + dt * self.f(x[:, k], w[:, k], wind.speed_mps, wind.from_rad)
            opti.subject_to(x[:, k + 1] == xn)
            e = x[:, k + 1] - xr
            cost += ca.sum1(ca.DM(st.P) * e**2) + ca.sum1(ca.DM(st.Q) * w[:, k] ** 2)
            cost += st.slack_linear * ca.sum1(xi[:, k]) + st.slack_quadratic * ca.sumsqr(xi[:, k])
            opti.subject_to(opti.bounded(-tr.rate_max, w[:, k], tr.rate_max))
            opti.subject_to(opti.bounded(-lim.sail_max_rad, x[6, k + 1], lim.sail_max_rad))
            opti.subject_to(opti.bounded(-lim.rudder_max_rad, x[7, k + 1], lim.rudder_max_rad))
            opti.subject_to(xi[:, k] >= 0)
            if k + 1 >= st.roll_hard_from_stage:
                opti.subject_to(xi[1, k] == 0)
            opti.subject_to(x[0, k + 1] + xi[0, k] >= lim.u_min_mps)
            opti.subject_to(x[0, k + 1] - xi[0, k] <= lim.u_max_mps)
            opti.subject_to(ca.fabs(x[4, k + 1]) - xi[1, k] <= lim.roll_max_rad)
            ng = nogo * (ca.cos(x[5, k + 1] - wind.from_rad) - math.cos(tr.no_go_half_rad))
            opti.subject_to(ng - xi[2, k] <= 0)
        cost += ca.sum1(ca.DM(st.R) * (x[:, n] - xr) ** 2)
        opti.minimize(cost)
        opti.set_initial(x, np.tile(x0[:, None], (1, n + 1)))
        opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
        try:
            sol = opti.solve()
            rates, status = np.asarray(sol.value(w[:, 0])).ravel(), SolveStatus.OK
        except RuntimeError:
            rates = np.asarray(opti.debug.value(w[:, 0])).ravel()
            status = SolveStatus.FALLBACK
        rates = np.clip(rates, -tr.rate_max, tr.rate_max)
        return Command(rates, status, time.perf_counter() - t0, 0, math.nan)
