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

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from sailnmpc.codegen import BufferedFunction, compiled
from sailnmpc.control.nmpc.conic_qp import ConicQp
from sailnmpc.control.nmpc.hpipm_qp import HpipmQp
from sailnmpc.control.nmpc.solvers import SUCCESS_WORDS, IpoptSolver, SolveResult
from sailnmpc.control.nmpc.transcription import N_SOFT, Transcription
from sailnmpc.core.state import N_CTRL_STATE

#: status word of a sample whose RTI step was rejected and replaced by a full IPOPT solve
RESCUED = "fallback-ipopt"


@dataclass
class RtiResult(SolveResult):
    """A :class:`SolveResult` whose ``success`` also accepts the IPOPT rescue word.

    Attributes
    ----------
    path : str
        ``"rti"`` (QP step accepted), ``"ipopt"`` (rescued by IPOPT) or ``"none"``.
    defect : float
        Largest dynamics gap ``|F(X_k, U_k) - X_{k+1}|_inf`` of ``w`` (mixed SI units).
    """

    path: str = "rti"
    defect: float = math.nan

    @property
    def success(self) -> bool:
        """True when ``w`` is usable (RTI step or IPOPT rescue)."""
        return self.status in SUCCESS_WORDS or self.status == RESCUED


class RtiSolver:
    """Gauss-Newton real-time iteration with a structure-exploiting QP (HPIPM).

    Parameters
    ----------
    tr : Transcription
        The NLP pieces (residual form of Eq. 5, constraints, bounds).
    qp_solver : str
        ``"hpipm"`` (default): HPIPM driven directly (:class:`~.hpipm_qp.HpipmQp`);
        ``"conic-hpipm"``: HPIPM through CasADi's ``conic``; any other name: that ``conic``
        plugin, e.g. a general sparse QP solver ``"qrqp"``, ``"osqp"`` or ``"piqp"``
        (:class:`~.conic_qp.ConicQp`; for comparison, slower).
    regularization : float
        ``eps`` of the proximal term ``eps |dz|^2 / 2`` (dimensionless); it vanishes at a
        fixed point, so it does not bias the converged solution.
    max_iter : int
        SQP iterations per warm-started sample (1 = pure RTI).
    cold_iter : int
        Iteration cap when no warm start is available (``lam_g0 is None`` on a primary solve:
        first sample, or after a failed sample) or when the reference jumps (``ref_jump_*``).
    step_tol : float
        Cold-start iterations stop once ``|dw|_inf`` is below this (SI units, rad).
    warm_step_tol : float
        A warm-started sample stops before ``max_iter`` once a step ``|dw|_inf`` is below
        this (SI units, rad); 0 always makes ``max_iter`` iterations.
    defect_tol : float
        A warm-started sample takes one more iteration while the largest dynamics gap
        ``|F(X_k, U_k) - X_{k+1}|_inf`` after the step exceeds this (mixed SI units).
    defect_fail : float
        A final step with a larger gap is rejected (fallback).
    ref_jump_psi_rad, ref_jump_u_mps : float
        Changes of ``psi_ref`` (rad) / ``u_d`` (m/s) between samples treated like a cold start.
    fallback : str
        What replaces a rejected step. ``"ipopt"`` (default): on the fully soft retry
        (``soft=True``, the controller's last attempt, spec [A12]) one full IPOPT solve
        (solver built once here), reported as ``"fallback-ipopt"``; a rejected primary
        (hard-roll) step returns ``"qpfail"`` at once, so the controller moves straight on to
        the soft retry (a hard-roll QP that fails is nearly always infeasible, and IPOPT then
        fails too, slowly). ``"ipopt-always"``: IPOPT also for the primary problem.
        ``"none"``: never IPOPT; ``"qpfail"`` and the controller's shifted-plan fallback.
    codegen : bool
        Compile the QP-data Function to C (cached on disk by :func:`sailnmpc.codegen.compiled`).
    hessian : str
        ``"gauss-newton"`` (default): ``2 J_r' J_r`` only. ``"exact"``: plus the constraint
        curvature ``sum_i lam_i d2 g_i`` at the multipliers of the warm start (then of the
        last QP), eigenvalue-clipped to positive definite stage by stage
        (:class:`~.convexify.StageBlocks`); needs ``qp_solver = "hpipm"``. Gauss-Newton ignores
        the curvature of the sail force in the sail angle: where the optimum is the thrust
        maximum (close-hauled, speed below its reference, paper-comb leg 2) its iterates
        cycle and the sail trim lags the optimum, while exact-Hessian SQP reaches IPOPT's
        solution (``benchmarks/hessian_check.py``).
    qp_options : dict or None
        For ``"hpipm"`` keyword arguments of :class:`~.hpipm_qp.HpipmQp` (``mode``, ``mu0``,
        ``tol_comp``, ``iter_max``, further IPM options); otherwise extra options of the
        ``conic`` plugin.

    Attributes
    ----------
    counters : dict
        ``samples``, ``qp_solves``, ``rejected`` (RTI steps rejected) and ``rescued``.
    """

    def __init__(
        self,
        tr: Transcription,
        qp_solver: str = "hpipm",
        regularization: float = 1e-6,
        max_iter: int = 1,
        cold_iter: int = 10,
        step_tol: float = 1e-6,
        warm_step_tol: float = 0.0,
        defect_tol: float = 1e-2,
        defect_fail: float = 0.5,
        ref_jump_psi_rad: float = math.radians(20.0),
        ref_jump_u_mps: float = 0.3,
        fallback: str = "ipopt",
        codegen: bool = True,
        qp_options: dict | None = None,
        hessian: str = "gauss-newton",
    ) -> None:
        if fallback not in ("ipopt", "ipopt-always", "none"):
            raise ValueError("RtiSolver.fallback: expected 'ipopt', 'ipopt-always' or 'none'")
        if hessian not in ("exact", "gauss-newton"):
            raise ValueError("RtiSolver.hessian: expected 'exact' or 'gauss-newton'")
        self.exact = hessian == "exact"
        if self.exact and qp_solver != "hpipm":
            raise ValueError("RtiSolver.hessian = 'exact' needs qp_solver = 'hpipm'")
        self.fallback = fallback
        self.tr = tr
        self.max_iter, self.cold_iter = int(max_iter), int(cold_iter)
        self.warm_step_tol = float(warm_step_tol)
        self.step_tol, self.defect_tol, self.defect_fail = step_tol, defect_tol, defect_fail
        self.ref_jump_psi_rad, self.ref_jump_u_mps = ref_jump_psi_rad, ref_jump_u_mps
        self._qp_args = (qp_solver, regularization, codegen, qp_options, self.exact)
        self._qps = {
            soft: _make_qp(tr, ub, *self._qp_args)
            for soft, ub in ((False, tr.ubw), (True, tr.ubw_soft))
        }
        post = ca.Function("nmpc_rti_post", [tr.w, tr.p], [tr.objective, tr.g])
        self._post = BufferedFunction(compiled(post) if codegen else post)
        n, nx = tr.horizon, N_CTRL_STATE
        self._gap_rows = (nx + (nx + N_SOFT) * np.arange(n)[:, None] + np.arange(nx)).ravel()
        self._tol = tol = 1e-6  # of the first-input / first-state check
        self._u0_max, self._x1_lb = tr.rate_max + tol, tr.lbw[tr.idx_x[1]] - tol
        self._last_ref: tuple[float, float] | None = None
        self.counters = {"samples": 0, "qp_solves": 0, "rejected": 0, "rescued": 0}
        self.last_qp_stats: dict = {}
        self._ipopt = (
            IpoptSolver(tr, max_iter=tr.settings.max_iter, tol=tr.settings.tol)
            if fallback != "none"
            else None
        )

    def _qp(self, soft: bool) -> HpipmQp | ConicQp:
        """The QP of the hard (primary) or fully soft (retry, spec [A12]) bound set."""
        return self._qps[bool(soft)]

    def _evaluate(self, w: np.ndarray, p: np.ndarray) -> tuple[float, float]:
        """Objective J(w) (Eq. 5 + slack penalty) and the largest dynamics gap of ``w``."""
        post = self._post
        post.inputs[0][:] = w
        post.inputs[1][:] = p
        post()
        return float(post.outputs[0][0]), float(np.max(np.abs(post.outputs[1][self._gap_rows])))

    def _first_input_ok(self, w: np.ndarray, ubw: np.ndarray) -> bool:
        """The applied input and the predicted first state F(x0, U_0) respect their hard
        bounds (Table 1 rate and angle limits, 1e-6 tolerance); uses the last
        :meth:`_evaluate` (``F(X_0, U_0) = X_1 + gap_0`` with ``X_0 = x0``)."""
        tr = self.tr
        if not np.isfinite(w).all() or (np.abs(w[tr.idx_u[0]]) > self._u0_max).any():
            return False
        ix = tr.idx_x[1]
        x1 = w[ix] + self._post.outputs[1][self._gap_rows[:N_CTRL_STATE]]
        return bool(((x1 >= self._x1_lb) & (x1 <= ubw[ix] + self._tol)).all())

    def solve(
        self,
        p: np.ndarray,
        w0: np.ndarray,
        lam_g0: np.ndarray | None = None,
        lam_x0: np.ndarray | None = None,
        soft: bool = False,
    ) -> SolveResult:
        """One RTI sample for parameters ``p`` (see ``PARAM_NAMES``) from the warm start ``w0``.

        Status ``"ok"``: the RTI step was accepted; ``"fallback-ipopt"``: it was rejected (QP
        failure, non-finite values, dynamics gap above ``defect_fail`` or a violated first
        input / first-state bound) and replaced by a full IPOPT solve; otherwise IPOPT's
        failure word, or ``"qpfail"`` when IPOPT is not used (see ``fallback``). Never raises
        on failure.
        ``lam_g0`` gives the multipliers of the first exact-Hessian step (None: zero);
        ``lam_x0`` is unused (interior-point QP, no dual warm start).
        """
        t0 = time.perf_counter()
        tr = self.tr
        p = np.asarray(p, dtype=float).ravel()
        qp = self._qp(soft)
        w = np.clip(np.asarray(w0, dtype=float).ravel(), tr.lbw, qp.ubw)
        ref = (float(p[8]), float(p[9]))  # (u_d, psi_ref)
        last, self._last_ref = self._last_ref, ref
        jump = last is not None and (
            abs(ref[1] - last[1]) > self.ref_jump_psi_rad
            or abs(ref[0] - last[0]) > self.ref_jump_u_mps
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
            w_new = np.clip(w_new, tr.lbw, qp.ubw)
            step = float(np.max(np.abs(w_new - w)))
            w = w_new
            cost, defect = self._evaluate(w, p)
            if self.exact:
                lam = qp.multipliers(tr.n_g)
            if cold and step < self.step_tol:
                break
            if not cold and defect <= self.defect_tol:
                if iters >= self.max_iter or step < self.warm_step_tol:
                    break
        self.counters["qp_solves"] += iters
        if ok and defect <= self.defect_fail and self._first_input_ok(w, qp.ubw):
            return RtiResult(
                w=w,
                status="ok",
                iterations=iters,
                solve_time_s=time.perf_counter() - t0,
                cost=cost,
                lam_g=qp.multipliers(tr.n_g),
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
        if self._ipopt is None or (self.fallback == "ipopt" and not soft):
            w = np.asarray(w0, dtype=float).ravel()
            return RtiResult(
                w,
                "qpfail",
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
        return RtiResult(
            w=np.clip(res.w, tr.lbw, ubw),  # IPOPT may sit 1e-8 outside (bound relaxation)
            status=RESCUED if res.success else res.status,
            iterations=iters + res.iterations,
            solve_time_s=time.perf_counter() - t0,
            cost=res.cost,
            lam_g=res.lam_g if res.lam_g.size == tr.n_g else np.zeros(tr.n_g),
            lam_x=res.lam_x if res.lam_x.size == tr.n_w else np.zeros(tr.n_w),
            path="ipopt",
        )


def _make_qp(
    tr: Transcription,
    ubw: np.ndarray,
    qp_solver: str,
    eps: float,
    codegen: bool,
    qp_options: dict | None,
    exact: bool = False,
) -> HpipmQp | ConicQp:
    """The QP of one bound set: ``step(w, p) -> (ok, w_new)``, ``multipliers(n_g)``,
    ``stats`` and ``ubw`` (see ``RtiSolver.qp_solver``)."""
    if qp_solver == "hpipm":
        return HpipmQp(tr, ubw, eps, codegen, exact_hessian=exact, **(qp_options or {}))
    plugin = "hpipm" if qp_solver == "conic-hpipm" else qp_solver
    return ConicQp(tr, ubw, plugin, eps, codegen, qp_options)
