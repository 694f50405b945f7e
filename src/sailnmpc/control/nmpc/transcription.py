"""Solver-independent multiple-shooting transcription of the paper's NMPC (spec 4.1-4.3).

The optimal-control problem of paper Section 3.2 (Eq. 4-6 and Table 1) is transcribed once
per ``(boat parameters, limits, problem)`` into a parametric NLP::

    min_w  J(w, p)   s.t.   lbw <= w <= ubw,   lbg <= g(w, p) <= ubg

and reused at every control sample, the per-sample values entering through ``p``.

Decision vector ``w`` (stage-wise ordering, convenient for structure-exploiting back-ends)::

    [X_0, U_0,  X_1, S_1, U_1,  ...,  X_{N-1}, S_{N-1}, U_{N-1},  X_N, S_N]

with ``X_k`` the 8-state ``[u, v, p, r, phi, psi, delta_s, delta_r]`` (m/s, m/s, rad/s,
rad/s, rad, rad, rad, rad), ``U_k = [omega_s, omega_r]`` (rad/s) and ``S_k = [xi_u, xi_phi,
xi_nogo] >= 0`` the slacks of the soft constraints of stage ``k`` (m/s, rad, and
dimensionless for the cosine no-go form).

Parameter vector ``p`` (17 entries, named by :class:`~.problem.NlpParameters`)::

    [x0 (8), u_d (m/s), psi_ref (rad, already unwrapped near x0's psi, spec [A11]),
     wind_speed (m/s), wind_from (rad), nogo_on (0 or 1, spec [A13]),
     sail_pull_root_weight, sail_pull_to (rad), current_north, current_east (m/s)]

Constraint vector ``g`` (stage-wise)::

    [X_0 - x0 (8),  for k = 0..N-1: (F(X_k, U_k) - X_{k+1} (8), soft(X_{k+1}, S_{k+1}) (5))]

where ``F`` is one explicit-Euler step (paper Section 3.2.3) or one RK4 step of the 8-state
model, and ``soft`` holds ``u + xi_u >= 0``, ``u - xi_u <= u_max``, ``phi + xi_phi >=
-phi_max``, ``phi - xi_phi <= phi_max`` and ``nogo_on (cos(psi - psi_tw) - cos(half)) -
xi_nogo <= 0`` (spec 4.3, smooth no-go form).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from sailnmpc.codegen import BufferedFunction
from sailnmpc.control.nmpc.problem import (
    N_PARAM,
    X0,
    Integrator,
    NlpParameters,
    NmpcProblem,
    Param,
)
from sailnmpc.core.state import N_CTRL_STATE, N_INPUT, S, control_index
from sailnmpc.model.dynamics import casadi_rhs
from sailnmpc.model.params import BoatParams, Limits

N_SLACK = 3  # xi_u, xi_phi, xi_nogo per stage k = 1..N
N_SOFT = 5  # soft-constraint rows per stage
_IX_DS = control_index(S.DS)
_IX_DR = control_index(S.DR)
_IX_U = control_index(S.U)
_IX_PHI = control_index(S.PHI)
_IX_PSI = control_index(S.PSI)


def discrete_step(
    f: ca.Function,
    x: ca.SX,
    w: ca.SX,
    vw: ca.SX,
    dw: ca.SX,
    cur: ca.SX,
    dt: float,
    integrator: Integrator,
) -> ca.SX:
    """One prediction step X_{k+1} = F(X_k, U_k) of length ``dt`` (s) in the wind
    ``(vw, dw)`` and the current ``cur`` = (c_n, c_e) (m/s).

    ``"euler"`` is the paper's X(k+1) = X(k) + T f(X(k), u(k)) (Section 3.2.3, spec 4.1);
    ``"rk4"`` is one classical Runge-Kutta step under a zero-order hold on ``w``.
    """
    if integrator is Integrator.EULER:
        return x + dt * f(x, w, vw, dw, cur)
    k1 = f(x, w, vw, dw, cur)
    k2 = f(x + 0.5 * dt * k1, w, vw, dw, cur)
    k3 = f(x + 0.5 * dt * k2, w, vw, dw, cur)
    k4 = f(x + dt * k3, w, vw, dw, cur)
    return x + (dt / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)


class Transcription:
    """The NMPC NLP of spec 4.1-4.3, built once.

    Parameters
    ----------
    boat : BoatParams
        Prediction-model parameters.
    limits : Limits
        Paper Table 1 (hard actuator bounds; soft u, phi and no-go bounds).
    problem : NmpcProblem
        Horizon, sample time, weights, integrator and slack penalties.

    Attributes
    ----------
    w, p : casadi.SX
        Decision and parameter vectors.
    objective : casadi.SX
        J(w, p) of Eq. (5) plus the slack penalty (spec 4.2).
    residual : casadi.SX
        Gauss-Newton residual r(w, p) with ``objective == sumsqr(residual) + slack_gradient @ w``.
    slack_gradient : numpy.ndarray
        Constant gradient of the linear slack term rho1 * sum(xi) with respect to ``w``.
    g, lbg, ubg : casadi.SX, numpy.ndarray, numpy.ndarray
        Constraints and their bounds (equalities have ``lbg == ubg == 0``).
    lbw, ubw : numpy.ndarray
        Simple bounds on ``w`` (hard actuator angle and rate limits, slacks >= 0, roll
        slacks of stages >= ``roll_hard_from_stage`` fixed to 0).
    ubw_soft : numpy.ndarray
        Upper bounds with every slack free (all soft constraints soft, spec [A12]).
    idx_x, idx_u, idx_s : numpy.ndarray
        Integer index arrays of shape (N+1, 8), (N, 2) and (N+1, 3) into ``w``
        (row 0 of ``idx_s`` is -1: stage 0 has no slacks).
    step : casadi.Function
        ``F(x, w, wind_speed, wind_from, current) -> x_next``, the prediction step
        (``current`` = (c_n, c_e), m/s).
    """

    def __init__(self, boat: BoatParams, limits: Limits, problem: NmpcProblem) -> None:
        self.boat = boat
        self.limits = limits
        self.problem = settings = problem
        n, nx, nu = settings.horizon, N_CTRL_STATE, N_INPUT
        self.horizon = n
        half = limits.no_go_half_rad if settings.no_go_half_rad is None else settings.no_go_half_rad
        self.no_go_half_rad = float(half)

        f = casadi_rhs(boat, control_state=True, current=True)
        xs, ws = ca.SX.sym("x", nx), ca.SX.sym("w", nu)
        vws, dws = ca.SX.sym("wind_speed"), ca.SX.sym("wind_from")
        cs = ca.SX.sym("current", 2)
        x_next = discrete_step(f, xs, ws, vws, dws, cs, settings.sample_time_s, settings.integrator)
        self.step = ca.Function("F", [xs, ws, vws, dws, cs], [x_next])
        self._step_buf = BufferedFunction(self.step)  # the same Function, no per-call overhead

        p = ca.SX.sym("p", N_PARAM)
        x0, u_d, psi_ref = p[X0.start : X0.stop], p[Param.U_D], p[Param.PSI_REF]
        vw, dw, nogo_on = p[Param.WIND_SPEED], p[Param.WIND_FROM], p[Param.NOGO_ON]
        cur = ca.vertcat(p[Param.CURRENT_NORTH], p[Param.CURRENT_EAST])
        x_ref = ca.vertcat(u_d, 0, 0, 0, 0, psi_ref, 0, 0)

        # ---- decision vector, stage-wise ----
        parts, offset = [], 0
        idx_x = np.zeros((n + 1, nx), dtype=int)
        idx_u = np.zeros((n, nu), dtype=int)
        idx_s = -np.ones((n + 1, N_SLACK), dtype=int)
        xk_list: list[ca.SX] = []
        uk_list: list[ca.SX] = []
        sk_list: list[ca.SX] = [ca.SX(0, 1)]  # stage 0 (x_0 fixed) has no slacks
        for k in range(n + 1):
            xk = ca.SX.sym(f"X_{k}", nx)
            parts.append(xk)
            xk_list.append(xk)
            idx_x[k] = np.arange(offset, offset + nx)
            offset += nx
            if k >= 1:
                sk = ca.SX.sym(f"S_{k}", N_SLACK)
                parts.append(sk)
                sk_list.append(sk)
                idx_s[k] = np.arange(offset, offset + N_SLACK)
                offset += N_SLACK
            if k < n:
                uk = ca.SX.sym(f"U_{k}", nu)
                parts.append(uk)
                uk_list.append(uk)
                idx_u[k] = np.arange(offset, offset + nu)
                offset += nu
        w = ca.vertcat(*parts)
        self.n_w = offset
        self.idx_x, self.idx_u, self.idx_s = idx_x, idx_u, idx_s

        # ---- simple bounds: hard actuator angles (k >= 1) and rates, slacks >= 0 ----
        lbw = -np.inf * np.ones(offset)
        ubw = np.inf * np.ones(offset)
        for k in range(1, n + 1):
            lbw[idx_x[k, _IX_DS]], ubw[idx_x[k, _IX_DS]] = -limits.sail_max_rad, limits.sail_max_rad
            lbw[idx_x[k, _IX_DR]] = -limits.rudder_max_rad
            ubw[idx_x[k, _IX_DR]] = limits.rudder_max_rad
            lbw[idx_s[k]] = 0.0
        rate_max = np.array([limits.sail_rate_max_radps, limits.rudder_rate_max_radps])
        for k in range(n):
            lbw[idx_u[k]], ubw[idx_u[k]] = -rate_max, rate_max
        self.ubw_soft = ubw.copy()
        for k in range(settings.roll_hard_from_stage, n + 1):
            ubw[idx_s[k, 1]] = 0.0
        self.lbw, self.ubw = lbw, ubw
        self.rate_max = rate_max

        # ---- constraints ----
        cos_half = math.cos(self.no_go_half_rad)
        g = [xk_list[0] - x0]
        lbg = [np.zeros(nx)]
        ubg = [np.zeros(nx)]
        for k in range(n):
            xn, sn = xk_list[k + 1], sk_list[k + 1]
            g.append(self.step(xk_list[k], uk_list[k], vw, dw, cur) - xn)
            lbg.append(np.zeros(nx))
            ubg.append(np.zeros(nx))
            u_k, phi_k, psi_k = xn[_IX_U], xn[_IX_PHI], xn[_IX_PSI]
            g.append(
                ca.vertcat(
                    u_k + sn[0],
                    u_k - sn[0],
                    phi_k + sn[1],
                    phi_k - sn[1],
                    nogo_on * (ca.cos(psi_k - dw) - cos_half) - sn[2],
                )
            )
            lbg.append(
                np.array([limits.u_min_mps, -np.inf, -limits.roll_max_rad, -np.inf, -np.inf])
            )
            ubg.append(np.array([np.inf, limits.u_max_mps, np.inf, limits.roll_max_rad, 0.0]))
        self.g = ca.vertcat(*g)
        self.lbg = np.concatenate(lbg)
        self.ubg = np.concatenate(ubg)
        self.n_g = self.g.shape[0]

        # ---- cost (Eq. 5, spec 4.2) as a Gauss-Newton residual + linear slack term ----
        sp = np.sqrt(np.array(settings.P))
        sq = np.sqrt(np.array(settings.Q))
        sr = np.sqrt(np.array(settings.R))
        res = []
        for k in range(1, n + 1):
            res.append(sp * (xk_list[k] - x_ref))
        for k in range(n):
            res.append(sq * uk_list[k])
        res.append(sr * (xk_list[n] - x_ref))
        pull_root_w, pull_to = p[Param.SAIL_PULL_ROOT_WEIGHT], p[Param.SAIL_PULL_TO]
        for k in range(1, n + 1):  # sail pull on every stage (a terminal one is put off)
            res.append(pull_root_w * (1.0 / math.sqrt(n)) * (xk_list[k][_IX_DS] - pull_to))
        rho1, rho2 = settings.slack_linear, settings.slack_quadratic
        for k in range(1, n + 1):
            res.append(math.sqrt(rho2) * sk_list[k])
        self.residual = ca.vertcat(*res)
        grad = np.zeros(offset)
        grad[idx_s[1:].ravel()] = rho1
        self.slack_gradient = grad
        self.objective = ca.sumsqr(self.residual) + ca.dot(ca.DM(grad), w)

        self.w, self.p = w, p
        # gather indices of the warm-start shifts: new[i] = old[src[i]]
        src = np.arange(offset)
        src[idx_x[:-1]], src[idx_u[:-1]], src[idx_s[1:-1]] = idx_x[1:], idx_u[1:], idx_s[2:]
        self._shift_src = src
        blk = nx + N_SOFT
        src_g = np.arange(self.n_g)
        src_g[nx : nx + blk * (n - 1)] += blk
        self._shift_src_g = src_g
        self._slack_x = idx_x[1:][:, [_IX_U, _IX_PHI, _IX_PSI]].T.copy()
        self._slack_w = idx_s[1:].T.copy()
        self.functions = ca.Function(
            "nmpc_fg", [w, p], [self.objective, self.g], ["w", "p"], ["f", "g"]
        )

    # ------------------------------------------------------------------ helpers
    def parameters(
        self,
        x0: np.ndarray,
        u_d: float,
        psi_ref: float,
        wind_speed: float,
        wind_from: float,
        nogo_on: float,
        sail_pull_weight: float = 0.0,
        sail_pull_to: float = 0.0,
        current: tuple[float, float] = (0.0, 0.0),
    ) -> np.ndarray:
        """Pack the parameter vector ``p`` (:class:`~.problem.NlpParameters`; SI, rad;
        ``current`` = (c_n, c_e), m/s)."""
        root_w = math.sqrt(sail_pull_weight)  # the NLP takes sqrt(w) (see Param)
        return NlpParameters(
            x0, u_d, psi_ref, wind_speed, wind_from, nogo_on, root_w, sail_pull_to, *current
        ).pack()

    def pack(self, xs: np.ndarray, us: np.ndarray, slacks: np.ndarray | None = None) -> np.ndarray:
        """Assemble ``w`` from states (N+1, 8), inputs (N, 2) and optional slacks (N, 3)."""
        w = np.zeros(self.n_w)
        w[self.idx_x] = np.asarray(xs, dtype=float).reshape(self.horizon + 1, N_CTRL_STATE)
        w[self.idx_u] = np.asarray(us, dtype=float).reshape(self.horizon, N_INPUT)
        if slacks is not None:
            w[self.idx_s[1:]] = np.asarray(slacks, dtype=float).reshape(self.horizon, N_SLACK)
        return w

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Split ``w`` into predicted states X (N+1, 8) and inputs U (N, 2)."""
        w = np.asarray(w, dtype=float).ravel()
        return w[self.idx_x].copy(), w[self.idx_u].copy()

    def slacks(self, w: np.ndarray) -> np.ndarray:
        """Slacks (N, 3) ``[xi_u, xi_phi, xi_nogo]`` of stages 1..N."""
        return np.asarray(w, dtype=float).ravel()[self.idx_s[1:]].copy()

    def initial_guess(self, p: np.ndarray, us: np.ndarray | None = None) -> np.ndarray:
        """Dynamically consistent guess: roll the prediction step out from ``x0`` under
        inputs ``us`` (N, 2; default zero rates), with slacks set to the violations."""
        p = np.asarray(p, dtype=float).ravel()
        n = self.horizon
        us = np.zeros((n, N_INPUT)) if us is None else np.asarray(us, dtype=float)
        xs = np.zeros((n + 1, N_CTRL_STATE))
        xs[0] = p[X0]
        for k in range(n):
            xs[k + 1] = self._propagate(xs[k], us[k], p)
        return self.with_feasible_slacks(self.pack(xs, us), p)

    def _propagate(self, x: np.ndarray, u: np.ndarray, p: np.ndarray) -> np.ndarray:
        """``F(x, u)`` (:attr:`step`) under the wind in ``p``, as a new array."""
        f = self._step_buf
        f.inputs[0][:] = x
        f.inputs[1][:] = u
        f.inputs[2][0] = p[Param.WIND_SPEED]
        f.inputs[3][0] = p[Param.WIND_FROM]
        f.inputs[4][0], f.inputs[4][1] = p[Param.CURRENT_NORTH], p[Param.CURRENT_EAST]
        f()
        return f.outputs[0].copy()

    def with_feasible_slacks(self, w: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Return a copy of ``w`` whose slacks are the smallest ones satisfying the soft
        constraints for its states (so only dynamics gaps remain infeasible)."""
        w = np.array(w, dtype=float).ravel()
        u, phi, psi = w[self._slack_x]
        lim = self.limits
        xi_u = np.maximum(np.maximum(0.0, lim.u_min_mps - u), u - lim.u_max_mps)
        xi_phi = np.maximum(0.0, np.abs(phi) - lim.roll_max_rad)
        nogo_on, wind_from = p[Param.NOGO_ON], p[Param.WIND_FROM]
        ng = nogo_on * (np.cos(psi - wind_from) - math.cos(self.no_go_half_rad))
        iu, iphi, ing = self._slack_w
        w[iu], w[iphi], w[ing] = xi_u, xi_phi, np.maximum(0.0, ng)
        return w

    def shift(self, w: np.ndarray) -> np.ndarray:
        """Shift a solution one sample forward (warm start): stage k takes stage k+1's
        values; the last state, slack and input are repeated (see :meth:`shift_propagated`)."""
        return np.asarray(w, dtype=float).ravel()[self._shift_src]

    def shift_propagated(self, w: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Like :meth:`shift` but the new terminal state is F(X_N, U_{N-1}) under the wind
        in ``p`` (dynamically consistent tail)."""
        out = self.shift(w)
        ix = self.idx_x[-1]
        out[ix] = self._propagate(out[ix], out[self.idx_u[-1]], p)
        return out

    def shift_multipliers(self, lam_g: np.ndarray) -> np.ndarray:
        """Shift constraint multipliers stage-wise, matching :meth:`shift`."""
        return np.asarray(lam_g, dtype=float).ravel()[self._shift_src_g]
