"""Real-time-iteration NMPC back-end: one Gauss-Newton SQP step per sample, QP by HPIPM.

At each sample the NLP of :class:`~sailnmpc.control.nmpc.transcription.Transcription`
(paper Eq. 4-6, spec 4.1-4.3) is linearised once at the warm start ``w0`` the controller
passes (the shifted previous solution), with ``X_0`` replaced by the measured state ``x0``
(initial-value embedding: the constraint ``X_0 = x0`` is then satisfied exactly and ``X_0``
drops out of the QP). In the step ``dz`` of the remaining variables the QP reads::

    min  1/2 dz' H dz + h' dz                      H = 2 J_r' J_r + eps I,
                                                   h = 2 J_r' r + slack_gradient
    s.t. dX_{k+1} = A_k dX_k + B_k dU_k + b_k      (linearised F, Section 3.2.3)
         lbg - c_k <= C_k dX_{k+1} + E_k dS_{k+1} <= ubg - c_k      (soft rows, spec 4.3)
         lbw - w <= dw <= ubw - w                  (Table 1 actuator bounds, slacks >= 0)

with ``r`` the Gauss-Newton residual of Eq. (5) (``objective = |r|^2 + slack_gradient' w``).
The residual is linear in ``w``, so ``2 J_r' J_r`` is the exact Hessian of the objective and
the only approximation is the neglected constraint curvature; ``eps`` is a proximal term on
the step, so the fixed points of the iteration are exactly the KKT points of the NLP.

The QP goes to HPIPM's OCP solver directly through ``ctypes`` (stage ``k``: ``x_k = dX_k``,
``u_k = dU_k``, soft rows as HPIPM's native soft constraints, see
:mod:`~sailnmpc.control.nmpc.hpipm_qp`); :mod:`~sailnmpc.control.nmpc.conic_qp` solves the
same QP through CasADi's ``conic`` (``"conic-hpipm"``, ``"qrqp"``, ...) for comparison. All
QP data come out of ONE compiled CasADi Function per iteration (:mod:`sailnmpc.codegen`),
written zero-copy into the arrays the QP solver reads.
"""

from __future__ import annotations

import dataclasses
import math
import time

import casadi as ca
import numpy as np

from sailnmpc.codegen import BufferedFunction, compiled
from sailnmpc.control.nmpc.conic_qp import ConicQp
from sailnmpc.control.nmpc.hpipm_qp import HpipmQp
from sailnmpc.control.nmpc.options import (
    Fallback,
    Hessian,
    HpipmOptions,
    IpoptOptions,
    QpSolver,
    RtiOptions,
)
from sailnmpc.control.nmpc.problem import Param
from sailnmpc.control.nmpc.solvers import IpoptSolver, SolveResult
from sailnmpc.control.nmpc.transcription import N_SOFT, Transcription
from sailnmpc.core.state import N_CTRL_STATE
from sailnmpc.core.status import SolveStatus


class RtiSolver:
    """Gauss-Newton real-time iteration with a structure-exploiting QP (HPIPM).

    Parameters
    ----------
    tr : Transcription
        The NLP pieces (residual form of Eq. 5, constraints, bounds).
    rti : RtiOptions
        Hessian, QP solver, iteration counts, step and defect tolerances, reference-jump
        thresholds and the fallback (see :class:`~.options.RtiOptions`). A rejected step is
        replaced, with ``fallback = ipopt``, on the fully soft retry (``soft=True``, the
        controller's last attempt, spec [A12]) by one full IPOPT solve (solver built once
        here), reported as ``RESCUED``; a rejected primary (hard-roll) step returns
        ``QPFAIL`` at once, so the controller moves straight on to the soft retry.
        ``ipopt-always`` uses IPOPT also for the primary problem, ``none`` never. The exact
        Hessian adds the constraint curvature ``sum_i lam_i d2 g_i`` at the multipliers of
        the warm start (then of the last QP), made positive definite stage by stage
        (:class:`~.convexify.StageBlocks`, ``rti.convexification``); where the optimum is
        the thrust maximum (close-hauled, paper-comb leg 2) Gauss-Newton iterates cycle
        while exact-Hessian SQP reaches IPOPT's solution (``benchmarks/hessian_check.py``).
    hpipm : HpipmOptions
        The interior-point options of the direct HPIPM driver (:class:`~.hpipm_qp.HpipmQp`).
    ipopt : IpoptOptions
        The rescue's IPOPT (always without multiplier warm start).

    Attributes
    ----------
    counters : dict
        ``samples``, ``qp_solves``, ``rejected`` (RTI steps rejected) and ``rescued``.
    """

    def __init__(
        self,
        tr: Transcription,
        rti: RtiOptions | None = None,
        hpipm: HpipmOptions | None = None,
        ipopt: IpoptOptions | None = None,
    ) -> None:
        opt = self.options = RtiOptions() if rti is None else rti
        self.exact = opt.hessian is Hessian.EXACT
        self.fallback = opt.fallback
        self.tr = tr
        self.max_iter, self.cold_iter = opt.iterations, opt.cold_iterations
        hp = HpipmOptions() if hpipm is None else hpipm
        self._qps = {
            soft: _make_qp(tr, ub, opt, hp) for soft, ub in ((False, tr.ubw), (True, tr.ubw_soft))
        }
        n, nx = tr.horizon, N_CTRL_STATE
        gap_rows = (nx + (nx + N_SOFT) * np.arange(n)[:, None] + np.arange(nx)).ravel()
        gaps = tr.g[gap_rows.tolist()]
        post = ca.Function(  # J(w), max |gap| and the first gap (F(X_0, U_0) - X_1)
            "nmpc_rti_post", [tr.w, tr.p], [tr.objective, ca.norm_inf(gaps), gaps[:nx]]
        )
        self._post = BufferedFunction(compiled(post) if opt.codegen else post)
        self._tol = tol = 1e-6  # of the first-input / first-state check
        ix, iu = tr.idx_x[1], tr.idx_u[0]
        if np.any(np.diff(ix) != 1) or np.any(np.diff(iu) != 1):
            raise ValueError("RtiSolver: X_1 and U_0 must be contiguous in w")
        self._x1, self._u0 = slice(ix[0], ix[-1] + 1), slice(iu[0], iu[-1] + 1)
        self._u0_max, self._x1_lb = tr.rate_max + tol, tr.lbw[ix] - tol
        self._x1_ub = {soft: qp.ubw[ix] + tol for soft, qp in self._qps.items()}
        self._last_ref: tuple[float, float] | None = None
        self.counters = {"samples": 0, "qp_solves": 0, "rejected": 0, "rescued": 0}
        self.last_qp_stats: dict = {}
        rescue = dataclasses.replace(ipopt or IpoptOptions(), warm_start_multipliers=False)
        self._ipopt = IpoptSolver(tr, rescue) if opt.fallback is not Fallback.NONE else None

    def _qp(self, soft: bool) -> HpipmQp | ConicQp:
        """The QP of the hard (primary) or fully soft (retry, spec [A12]) bound set."""
        return self._qps[bool(soft)]

    def _evaluate(self, w: np.ndarray, p: np.ndarray) -> tuple[float, float]:
        """Objective J(w) (Eq. 5 + slack penalty) and the largest dynamics gap of ``w``."""
        post = self._post
        post.inputs[0][:] = w
        post.inputs[1][:] = p
        post()
        return float(post.outputs[0][0]), float(post.outputs[1][0])

    def _first_input_ok(self, w: np.ndarray, soft: bool) -> bool:
        """The applied input and the predicted first state F(x0, U_0) respect their hard
        bounds (Table 1 rate and angle limits, 1e-6 tolerance) of the hard (primary) or
        soft bound set; uses the last :meth:`_evaluate` (``F(X_0, U_0) = X_1 + gap_0`` with
        ``X_0 = x0``)."""
        if not np.isfinite(w).all() or (abs(w[self._u0]) > self._u0_max).any():
            return False
        x1 = w[self._x1] + self._post.outputs[2]
        return bool(((x1 >= self._x1_lb) & (x1 <= self._x1_ub[bool(soft)])).all())

    def solve(
        self,
        p: np.ndarray,
        w0: np.ndarray,
        lam_g0: np.ndarray | None = None,
        lam_x0: np.ndarray | None = None,
        soft: bool = False,
    ) -> SolveResult:
        """One RTI sample for parameters ``p`` (:class:`~.problem.Param`) from warm start ``w0``.

        Status ``OK``: the RTI step was accepted; ``RESCUED``: it was rejected (QP failure,
        non-finite values, dynamics gap above ``defect_fail`` or a violated first input /
        first-state bound) and replaced by a full IPOPT solve; otherwise IPOPT's failure, or
        ``QPFAIL`` when IPOPT is not used (see ``fallback``). Never raises on failure.
        ``lam_g0`` gives the multipliers of the first exact-Hessian step (None: zero);
        ``lam_x0`` is unused (interior-point QP, no dual warm start).
        """
        t0 = time.perf_counter()
        tr = self.tr
        p = np.asarray(p, dtype=float).ravel()
        qp = self._qp(soft)
        lbw, ubw = tr.lbw, qp.ubw
        w = np.minimum(np.maximum(np.asarray(w0, dtype=float).ravel(), lbw), ubw)  # = np.clip
        ref = (float(p[Param.U_D]), float(p[Param.PSI_REF]))
        last, self._last_ref = self._last_ref, ref
        opt = self.options
        jump = last is not None and (
            abs(ref[1] - last[1]) > opt.ref_jump_psi_rad
            or abs(ref[0] - last[0]) > opt.ref_jump_u_mps
        )
        # no warm start (first sample) or a reference jump; the soft retry (which also comes
        # without multipliers) still starts from the good shifted plan
        cold = (lam_g0 is None and not soft) or jump
        cap = self.cold_iter if cold else self.max_iter + 1
        self.counters["samples"] += 1

        ok, iters, cost, defect = True, 0, math.nan, math.nan
        lam = lam_g0 if self.exact else None  # first exact step: the shifted multipliers
        while iters < cap:
            ok, w_new = qp.step(w, p, lam)
            self.last_qp_stats = qp.stats
            iters += 1
            if not ok:
                break
            w_new = np.minimum(np.maximum(w_new, lbw, out=w_new), ubw, out=w_new)
            step = float(abs(w_new - w).max())
            w = w_new
            cost, defect = self._evaluate(w, p)
            if self.exact:
                lam = qp.multipliers(tr.n_g)
            if cold and step < opt.step_tol:
                break
            if not cold and defect <= opt.defect_tol:
                if iters >= self.max_iter or step < opt.warm_step_tol:
                    break
        self.counters["qp_solves"] += iters
        if ok and defect <= opt.defect_fail and self._first_input_ok(w, soft):
            return SolveResult(
                w=w,
                status=SolveStatus.OK,
                iterations=iters,
                solve_time_s=time.perf_counter() - t0,
                cost=cost,
                lam_g=lam if lam is not None else qp.multipliers(tr.n_g),
                lam_x=np.zeros(tr.n_w),
                path="rti",
                defect=defect,
            )
        self.counters["rejected"] += 1
        return self._rescue(p, w0, soft, iters, t0)

    def _rescue(
        self, p: np.ndarray, w0: np.ndarray, soft: bool, iters: int, t0: float
    ) -> SolveResult:
        """Replace a rejected RTI step by one IPOPT solve from the warm start ``w0``."""
        tr = self.tr
        if self._ipopt is None or (self.fallback is Fallback.IPOPT and not soft):
            w = np.asarray(w0, dtype=float).ravel()
            return SolveResult(
                w,
                SolveStatus.QPFAIL,
                iters,
                time.perf_counter() - t0,
                math.nan,
                np.zeros(tr.n_g),
                np.zeros(tr.n_w),
                path="none",
            )
        res = self._ipopt.solve(p, w0, soft=soft)
        if res.success:
            self.counters["rescued"] += 1
        ubw = self._qp(soft).ubw
        return SolveResult(
            w=np.clip(res.w, tr.lbw, ubw),  # IPOPT may sit 1e-8 outside (bound relaxation)
            status=SolveStatus.RESCUED if res.success else res.status,
            iterations=iters + res.iterations,
            solve_time_s=time.perf_counter() - t0,
            cost=res.cost,
            lam_g=res.lam_g if res.lam_g.size == tr.n_g else np.zeros(tr.n_g),
            lam_x=res.lam_x if res.lam_x.size == tr.n_w else np.zeros(tr.n_w),
            path="ipopt",
        )


def _make_qp(
    tr: Transcription, ubw: np.ndarray, rti: RtiOptions, hpipm: HpipmOptions
) -> HpipmQp | ConicQp:
    """The QP of one bound set: ``step(w, p) -> (ok, w_new)``, ``multipliers(n_g)``,
    ``stats`` and ``ubw`` (see ``RtiOptions.qp_solver``)."""
    eps, exact = rti.regularization, rti.hessian is Hessian.EXACT
    if rti.qp_solver is QpSolver.HPIPM:
        return HpipmQp(tr, ubw, eps, rti.codegen, hpipm, exact, rti.convexification)
    plugin = "hpipm" if rti.qp_solver is QpSolver.CONIC_HPIPM else rti.qp_solver.value
    return ConicQp(tr, ubw, plugin, eps, rti.codegen)
