"""Solver-independent multiple-shooting transcription of the paper's NMPC (spec 4.1-4.3).

The optimal-control problem of paper Section 3.2 (Eq. 4-6 and Table 1) is transcribed once
per ``(boat parameters, limits, settings)`` into a parametric NLP::

    min_w  J(w, p)   s.t.   lbw <= w <= ubw,   lbg <= g(w, p) <= ubg

and reused at every control sample, the per-sample values entering through ``p``.

Decision vector ``w`` (stage-wise ordering, convenient for structure-exploiting back-ends)::

    [X_0, U_0,  X_1, S_1, U_1,  ...,  X_{N-1}, S_{N-1}, U_{N-1},  X_N, S_N]

with ``X_k`` the 8-state ``[u, v, p, r, phi, psi, delta_s, delta_r]`` (m/s, m/s, rad/s,
rad/s, rad, rad, rad, rad), ``U_k = [omega_s, omega_r]`` (rad/s) and ``S_k = [xi_u, xi_phi,
xi_nogo] >= 0`` the slacks of the soft constraints of stage ``k`` (m/s, rad, and
dimensionless for the cosine no-go form).

Parameter vector ``p`` (13 entries, see :data:`PARAM_NAMES`)::

    [x0 (8), u_d (m/s), psi_ref (rad, already unwrapped near x0's psi, spec [A11]),
     wind_speed (m/s), wind_from (rad), nogo_on (0 or 1, spec [A13])]

Constraint vector ``g`` (stage-wise)::

    [X_0 - x0 (8),  for k = 0..N-1: (F(X_k, U_k) - X_{k+1} (8), soft(X_{k+1}, S_{k+1}) (5))]

where ``F`` is one explicit-Euler step (paper Section 3.2.3) or one RK4 step of the 8-state
model, and ``soft`` holds ``u + xi_u >= 0``, ``u - xi_u <= u_max``, ``phi + xi_phi >=
-phi_max``, ``phi - xi_phi <= phi_max`` and ``nogo_on (cos(psi - psi_tw) - cos(half)) -
xi_nogo <= 0`` (spec 4.3, smooth no-go form).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from sailnmpc.codegen import BufferedFunction
from sailnmpc.core.state import N_CTRL_STATE, N_INPUT
from sailnmpc.model.dynamics import casadi_rhs
from sailnmpc.model.params import BoatParams, Limits

#: names of the entries of the parameter vector ``p``
PARAM_NAMES = (
    "x0_u",
    "x0_v",
    "x0_p",
    "x0_r",
    "x0_phi",
    "x0_psi",
    "x0_delta_s",
    "x0_delta_r",
    "u_d",
    "psi_ref",
    "wind_speed",
    "wind_from",
    "nogo_on",
)
N_PARAM = len(PARAM_NAMES)
N_SLACK = 3  # xi_u, xi_phi, xi_nogo per stage k = 1..N
N_SOFT = 5  # soft-constraint rows per stage
_IX_DS = 6
_IX_DR = 7
_IX_U = 0
_IX_PHI = 4
_IX_PSI = 5


@dataclass(frozen=True)
class NmpcSettings:
    """NMPC tuning (SI units, rad).

    Parameters
    ----------
    horizon : int
        Prediction (and control) horizon N_p (paper: 30).
    sample_time_s : float
        Discretisation step T (s) of the prediction model (paper: 0.1 s).
    P, Q, R : tuple of float
        Diagonals of the stage-state, input-rate and terminal weights of Eq. (5)
        (defaults: paper Table 4, P = R = diag(5, 0, 0, 0, 5, 16, 0, 0), Q = diag(0, 1e-4)).
    integrator : str
        ``"euler"`` (paper Section 3.2.3) or ``"rk4"`` (one RK4 step per sample).
    slack_linear, slack_quadratic : float
        Exact-penalty weights rho1, rho2 of the soft constraints (spec [A12]).
    no_go_half_rad : float or None
        Half-width of the no-go zone (rad); ``None`` takes ``Limits.no_go_half_rad``.
    roll_hard_from_stage : int
        The roll bound |phi_k| <= 25 deg is hard (its slack is bounded to 0) for stages
        ``k >= roll_hard_from_stage`` and soft before. Stages 1 and 2 must stay soft: with
        the Euler model phi_1 and phi_2 are fixed by x0 alone, so a small plant overshoot
        would make them infeasible. ``horizon + 1`` gives the spec's fully soft bound
        ([A12]); back-ends retry with that bound when the primary solve fails. Default 3:
        with the soft bound and rho1 = 10 the initial turn of Scenario 1 heels to 27-31 deg.
    solver : str
        Back-end name (see :mod:`sailnmpc.control.nmpc.solvers`).
    warm_start_multipliers : bool
        Also warm-start the multipliers (IPOPT ``warm_start_init_point``). Fewer iterations
        on average (median 3 instead of 6 in Scenario 1) but rare long solves; off by default.
    max_iter : int
        Iteration cap of iterative back-ends.
    tol : float
        Convergence tolerance of iterative back-ends.
    rti_iterations : int
        SQP iterations per warm-started sample of the real-time back-ends (1 = pure RTI).
    nogo_resume : str
        When the no-go constraint comes back after a tack: ``"outside"`` (default) once the
        heading has left the zone, ``"crossing"`` as soon as the bow crosses the wind (spec
        [A13] as written; see :func:`sailnmpc.control.nmpc.controller.nogo_active`).
    """

    horizon: int = 30
    sample_time_s: float = 0.1
    P: tuple[float, ...] = (5.0, 0.0, 0.0, 0.0, 5.0, 16.0, 0.0, 0.0)
    Q: tuple[float, ...] = (0.0, 1e-4)
    R: tuple[float, ...] = (5.0, 0.0, 0.0, 0.0, 5.0, 16.0, 0.0, 0.0)
    integrator: str = "euler"
    slack_linear: float = 10.0
    slack_quadratic: float = 1e3
    no_go_half_rad: float | None = None
    roll_hard_from_stage: int = 3
    solver: str = "ipopt"
    warm_start_multipliers: bool = False
    max_iter: int = 150
    tol: float = 1e-8
    rti_iterations: int = 1
    nogo_resume: str = "outside"

    def __post_init__(self) -> None:
        if self.nogo_resume not in ("outside", "crossing"):
            raise ValueError("controller.nogo_resume: expected 'outside' or 'crossing'")
        if not isinstance(self.horizon, int) or self.horizon < 1:
            raise ValueError(f"controller.horizon: must be an integer >= 1, got {self.horizon!r}")
        if not self.sample_time_s > 0:
            raise ValueError("controller.sample_time_s: must be > 0")
        for name, n in (("P", N_CTRL_STATE), ("Q", N_INPUT), ("R", N_CTRL_STATE)):
            vals = tuple(float(v) for v in getattr(self, name))
            if len(vals) != n or any(not math.isfinite(v) or v < 0 for v in vals):
                raise ValueError(f"controller.{name}: expected {n} finite weights >= 0")
            object.__setattr__(self, name, vals)
        if self.integrator not in ("euler", "rk4"):
            raise ValueError("controller.integrator: expected 'euler' or 'rk4'")
        if self.slack_linear < 0 or self.slack_quadratic <= 0:
            raise ValueError("controller.slack_*: need slack_linear >= 0, slack_quadratic > 0")
        if not isinstance(self.roll_hard_from_stage, int) or self.roll_hard_from_stage < 1:
            raise ValueError("controller.roll_hard_from_stage: must be an integer >= 1")
        if self.rti_iterations < 1:
            raise ValueError("controller.rti_iterations: must be at least 1")
        if self.max_iter < 1 or not self.tol > 0:
            raise ValueError("controller.max_iter/tol: must be positive")


def discrete_step(
    f: ca.Function, x: ca.SX, w: ca.SX, vw: ca.SX, dw: ca.SX, dt: float, integrator: str
) -> ca.SX:
    """One prediction step X_{k+1} = F(X_k, U_k) of length ``dt`` (s).

    ``"euler"`` is the paper's X(k+1) = X(k) + T f(X(k), u(k)) (Section 3.2.3, spec 4.1);
    ``"rk4"`` is one classical Runge-Kutta step under a zero-order hold on ``w``.
    """
    if integrator == "euler":
        return x + dt * f(x, w, vw, dw)
    k1 = f(x, w, vw, dw)
    k2 = f(x + 0.5 * dt * k1, w, vw, dw)
    k3 = f(x + 0.5 * dt * k2, w, vw, dw)
    k4 = f(x + dt * k3, w, vw, dw)
    return x + (dt / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)


class Transcription:
    """The NMPC NLP of spec 4.1-4.3, built once.

    Parameters
    ----------
    boat : BoatParams
        Prediction-model parameters.
    limits : Limits
        Paper Table 1 (hard actuator bounds; soft u, phi and no-go bounds).
    settings : NmpcSettings
        Horizon, weights, integrator and slack penalties.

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
        ``F(x, w, wind_speed, wind_from) -> x_next``, the prediction step.
    """

    def __init__(self, boat: BoatParams, limits: Limits, settings: NmpcSettings) -> None:
        self.boat = boat
        self.limits = limits
        self.settings = settings
        n, nx, nu = settings.horizon, N_CTRL_STATE, N_INPUT
        self.horizon = n
        half = limits.no_go_half_rad if settings.no_go_half_rad is None else settings.no_go_half_rad
        self.no_go_half_rad = float(half)

        f = casadi_rhs(boat, control_state=True)
        xs, ws = ca.SX.sym("x", nx), ca.SX.sym("w", nu)
        vws, dws = ca.SX.sym("wind_speed"), ca.SX.sym("wind_from")
        x_next = discrete_step(f, xs, ws, vws, dws, settings.sample_time_s, settings.integrator)
        self.step = ca.Function("F", [xs, ws, vws, dws], [x_next])
        self._step_buf = BufferedFunction(self.step)  # the same Function, no per-call overhead

        p = ca.SX.sym("p", N_PARAM)
        x0, u_d, psi_ref, vw, dw, nogo_on = p[0:nx], p[8], p[9], p[10], p[11], p[12]
        x_ref = ca.vertcat(u_d, 0, 0, 0, 0, psi_ref, 0, 0)

        # ---- decision vector, stage-wise ----
        parts, offset = [], 0
        idx_x = np.zeros((n + 1, nx), dtype=int)
        idx_u = np.zeros((n, nu), dtype=int)
        idx_s = -np.ones((n + 1, N_SLACK), dtype=int)
        xk_list, uk_list, sk_list = [], [], [None]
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
            g.append(self.step(xk_list[k], uk_list[k], vw, dw) - xn)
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
    ) -> np.ndarray:
        """Pack the parameter vector ``p`` (see :data:`PARAM_NAMES`; SI, rad)."""
        x0 = np.asarray(x0, dtype=float).ravel()
        if x0.shape != (N_CTRL_STATE,):
            raise ValueError(f"x0: expected {N_CTRL_STATE} entries, got {x0.shape}")
        p = np.empty(N_PARAM)
        p[:N_CTRL_STATE] = x0
        p[N_CTRL_STATE:] = (u_d, psi_ref, wind_speed, wind_from, nogo_on)
        return p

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
        xs[0] = p[:N_CTRL_STATE]
        for k in range(n):
            xs[k + 1] = self._propagate(xs[k], us[k], p)
        return self.with_feasible_slacks(self.pack(xs, us), p)

    def _propagate(self, x: np.ndarray, u: np.ndarray, p: np.ndarray) -> np.ndarray:
        """``F(x, u)`` (:attr:`step`) under the wind in ``p``, as a new array."""
        f = self._step_buf
        f.inputs[0][:] = x
        f.inputs[1][:] = u
        f.inputs[2][0] = p[10]
        f.inputs[3][0] = p[11]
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
        ng = p[12] * (np.cos(psi - p[11]) - math.cos(self.no_go_half_rad))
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
