"""Linear MPC baseline with successive linearisation (paper Section 5.1; spec 7.1).

At every sample the 8-state model ``f`` of spec 2.6 is linearised about the current state and
zero input, ``A = df/dX``, ``B = df/du``, ``c = f(X(k), 0) - A X(k)`` ([A22]), and the
prediction is the Euler-discretised affine model

    X_{i+1} = X_i + T (c + A X_i + B U_i),   i = 0..N-1.

The cost is that of Eq. (5) (spec 4.2) with the MPC weights of Table 2, the actuator angle
and rate bounds of Table 1 are hard, u and phi are soft (slacks, exact penalty rho1 xi +
rho2 xi^2) and the no-go constraint is dropped. The QP is built once with ``casadi.qpsol``
(A, B, c, x0, u_d, psi_ref enter as parameters) and solved with qpOASES (default) or OSQP.

The heading reference is unwrapped near the current heading (spec [A11]). The same status
words and failure handling as the NMPC are used: ``"ok"``; on a failed QP the next input of
the shifted previous plan is applied with ``status = "fallback:<word>"``.
"""

from __future__ import annotations

import math
import time
from typing import Any

import casadi as ca
import numpy as np

from sailnmpc.control.settings import MpcSettings
from sailnmpc.core.angles import heading_reference
from sailnmpc.core.state import CONTROL_STATE, N_CTRL_STATE, N_INPUT, S
from sailnmpc.core.status import SolveStatus
from sailnmpc.core.types import Command, CurrentSample, Reference, WindSample
from sailnmpc.model.dynamics import casadi_rhs
from sailnmpc.model.params import BoatParams, Limits

_NX, _NU, _NS = N_CTRL_STATE, N_INPUT, 2  # slacks per stage: xi_u, xi_phi


def _qp_options(name: str) -> dict[str, Any]:
    if name == "osqp":
        return {
            "error_on_fail": False,
            "osqp": {
                "verbose": False,
                "eps_abs": 1e-7,
                "eps_rel": 1e-7,
                "max_iter": 20000,
                "polish": True,
            },
        }
    return {"error_on_fail": False, "printLevel": "none", "sparse": True, "nWSR": 5000}


class LinearMpcController:
    """Successive-linearisation MPC implementing the ``Controller`` protocol (spec 7.1).

    Parameters
    ----------
    boat : BoatParams
        Prediction-model parameters.
    limits : Limits
        Paper Table 1 (hard actuator bounds; soft u and phi bounds).
    settings : MpcSettings or None
        Horizon, weights and QP solver.

    Attributes
    ----------
    last_plan : tuple of numpy.ndarray or None
        Predicted states X (N+1, 8) and inputs U (N, 2) of the last applied plan (linear
        prediction).
    last_linearisation : tuple of numpy.ndarray or None
        ``(A, B, c)`` of the last sample.
    """

    def __init__(
        self, boat: BoatParams, limits: Limits, settings: MpcSettings | None = None
    ) -> None:
        self.settings = MpcSettings() if settings is None else settings
        self.limits = limits
        s = self.settings
        n, dt = s.horizon, s.sample_time_s
        self.horizon = n

        # Jacobians of the 8-state model at (x, w = 0): f, A, B (spec 7.1)
        f = casadi_rhs(boat, control_state=True, current=True)
        xs, ws = ca.SX.sym("x", _NX), ca.SX.sym("w", _NU)
        vw, dw = ca.SX.sym("wind_speed"), ca.SX.sym("wind_from")
        cur = ca.SX.sym("current", 2)
        fx = f(xs, ws, vw, dw, cur)
        self._lin = ca.Function(
            "mpc_lin",
            [xs, vw, dw, cur],
            [
                ca.substitute(e, ws, ca.DM.zeros(_NU))
                for e in (fx, ca.jacobian(fx, xs), ca.jacobian(fx, ws))
            ],
        )

        # QP variables: X_0..X_N, U_0..U_{N-1}, slacks of stages 1..N
        xv = ca.SX.sym("X", _NX, n + 1)
        uv = ca.SX.sym("U", _NU, n)
        sv = ca.SX.sym("S", _NS, n)
        w = ca.vertcat(ca.vec(xv), ca.vec(uv), ca.vec(sv))
        a_p = ca.SX.sym("A", _NX, _NX)
        b_p = ca.SX.sym("B", _NX, _NU)
        c_p = ca.SX.sym("c", _NX)
        x0_p = ca.SX.sym("x0", _NX)
        ud_p, psi_p = ca.SX.sym("u_d"), ca.SX.sym("psi_ref")
        p = ca.vertcat(ca.vec(a_p), ca.vec(b_p), c_p, x0_p, ud_p, psi_p)
        x_ref = ca.vertcat(ud_p, 0, 0, 0, 0, psi_p, 0, 0)

        pw, qw, rw = (ca.DM(np.array(v)) for v in (s.P, s.Q, s.R))
        cost = ca.SX(0)
        g, lbg, ubg = [xv[:, 0] - x0_p], [np.zeros(_NX)], [np.zeros(_NX)]
        for k in range(n):
            xk, uk, xn = xv[:, k], uv[:, k], xv[:, k + 1]
            g.append(xk + dt * (c_p + ca.mtimes(a_p, xk) + ca.mtimes(b_p, uk)) - xn)
            lbg.append(np.zeros(_NX))
            ubg.append(np.zeros(_NX))
            sk = sv[:, k]
            g.append(ca.vertcat(xn[0] + sk[0], xn[0] - sk[0], xn[4] + sk[1], xn[4] - sk[1]))
            lbg.append(np.array([limits.u_min_mps, -np.inf, -limits.roll_max_rad, -np.inf]))
            ubg.append(np.array([np.inf, limits.u_max_mps, np.inf, limits.roll_max_rad]))
            e = xn - x_ref
            cost += ca.dot(pw * e, e) + ca.dot(qw * uk, uk)
            cost += s.slack_linear * ca.sum1(sk) + s.slack_quadratic * ca.sumsqr(sk)
        e_n = xv[:, n] - x_ref
        cost += ca.dot(rw * e_n, e_n)

        lbw = -np.inf * np.ones(w.shape[0])
        ubw = np.inf * np.ones(w.shape[0])
        nxv = _NX * (n + 1)
        for k in range(1, n + 1):  # hard actuator angles of Table 1
            lbw[k * _NX + 6], ubw[k * _NX + 6] = -limits.sail_max_rad, limits.sail_max_rad
            lbw[k * _NX + 7], ubw[k * _NX + 7] = -limits.rudder_max_rad, limits.rudder_max_rad
        rate_max = np.array([limits.sail_rate_max_radps, limits.rudder_rate_max_radps])
        lbw[nxv : nxv + _NU * n] = np.tile(-rate_max, n)
        ubw[nxv : nxv + _NU * n] = np.tile(rate_max, n)
        lbw[nxv + _NU * n :] = 0.0
        self._rate_max = rate_max
        self._bounds = {
            "lbx": lbw,
            "ubx": ubw,
            "lbg": np.concatenate(lbg),
            "ubg": np.concatenate(ubg),
        }
        qp = {"x": w, "p": p, "f": cost, "g": ca.vertcat(*g)}
        self._qp = ca.qpsol("lin_mpc", s.qp_solver, qp, _qp_options(s.qp_solver))
        self._nxv, self._n_w = nxv, w.shape[0]
        self._plan: np.ndarray | None = None
        self.last_plan: tuple[np.ndarray, np.ndarray] | None = None
        self.last_linearisation: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def reset(self) -> None:
        """Forget the previous plan."""
        self._plan = None
        self.last_plan = None
        self.last_linearisation = None

    def linearise(
        self, x8: np.ndarray, wind: WindSample, current: CurrentSample | None = None
    ) -> tuple[np.ndarray, ...]:
        """``(A, B, c)`` of the affine model about ``(x8, w = 0)`` (spec 7.1; SI, rad) in the
        wind and the current (``(c_n, c_e)``, none: zero)."""
        cur = [0.0, 0.0] if current is None else [current.north_mps, current.east_mps]
        f0, a, b = (np.asarray(v) for v in self._lin(x8, wind.speed_mps, wind.from_rad, cur))
        return a, b, f0.ravel() - a @ np.asarray(x8, dtype=float)

    def _unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n, nxv = self.horizon, self._nxv
        xs = w[:nxv].reshape(n + 1, _NX)
        us = w[nxv : nxv + _NU * n].reshape(n, _NU)
        return xs.copy(), us.copy()

    def _shift(self, w: np.ndarray) -> np.ndarray:
        xs, us = self._unpack(w)
        sl = w[self._nxv + _NU * self.horizon :].reshape(self.horizon, _NS)
        xs = np.vstack([xs[1:], xs[-1:]])
        us = np.vstack([us[1:], us[-1:]])
        sl = np.vstack([sl[1:], sl[-1:]])
        return np.concatenate([xs.ravel(), us.ravel(), sl.ravel()])

    def __call__(
        self,
        t: float,
        state: np.ndarray,
        ref: Reference,
        wind: WindSample,
        current: CurrentSample | None = None,
    ) -> Command:
        """Linearise, solve the QP and return the first input (rad/s)."""
        state = np.asarray(state, dtype=float).ravel()
        x8 = state[list(CONTROL_STATE)]
        a, b, c = self.linearise(x8, wind, current)
        self.last_linearisation = (a, b, c)
        psi_ref = heading_reference(float(state[S.PSI]), ref.psi_rad)
        p = np.concatenate([a.ravel(order="F"), b.ravel(order="F"), c, x8, [ref.u_mps, psi_ref]])
        fallback = None if self._plan is None else self._shift(self._plan)
        x_init = np.zeros(self._n_w) if fallback is None else fallback
        t0 = time.perf_counter()
        try:
            sol = self._qp(x0=x_init, p=p, **self._bounds)
            stats = self._qp.stats()
            ok = bool(stats.get("success", False))
            word = "ok" if ok else str(stats.get("return_status", "failed")).split()[0][:24]
        except RuntimeError:
            sol, ok, word, stats = None, False, "failed", {}
        elapsed = time.perf_counter() - t0
        iters = int(stats.get("iter_count", 0) or 0) if stats else 0
        w = np.asarray(sol["x"]).ravel() if sol is not None else None
        plan: np.ndarray | None
        if ok and sol is not None and w is not None and np.all(np.isfinite(w)):
            plan, status, detail, cost = w, SolveStatus.OK, "", float(sol["f"])
        else:
            plan, status, cost = fallback, SolveStatus.FALLBACK, math.nan
            detail = word if word != "ok" else "nan"
        if plan is None:
            rates = np.zeros(_NU)
            self._plan, self.last_plan = None, None
        else:
            self._plan = plan
            self.last_plan = self._unpack(plan)
            rates = self.last_plan[1][0]
        rates = np.clip(rates, -self._rate_max, self._rate_max)
        return Command(
            rates_radps=rates,
            status=status,
            detail=detail,
            solve_time_s=elapsed,
            iterations=iters,
            cost=cost,
        )
