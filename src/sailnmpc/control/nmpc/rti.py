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

HPIPM's OCP form wants stage-wise variables ``[x_k, u_k]`` with constraints in ``(x_k, u_k)``
only. The QP stage ``k`` therefore holds ``x_k = dX_k`` (none at ``k = 0``) and
``u_k = [dU_k, dS_{k+1}]``, and the soft rows of stage ``k + 1`` are rewritten with the
linearised dynamics, ``C dX_{k+1} = C (A_k dX_k + B_k dU_k + b_k)``.

All QP data come out of ONE compiled CasADi Function per iteration (:mod:`sailnmpc.codegen`),
written zero-copy into the arrays bound to the QP solver's inputs.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from sailnmpc.codegen import BufferedFunction, compiled
from sailnmpc.control.nmpc.solvers import SUCCESS_WORDS, IpoptSolver, SolveResult
from sailnmpc.control.nmpc.transcription import N_SOFT, Transcription
from sailnmpc.model.dynamics import N_CTRL_STATE, N_INPUT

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
        CasADi ``conic`` plugin: ``"hpipm"`` (OCP structure, default) or a general sparse QP
        solver such as ``"qrqp"``, ``"osqp"`` or ``"piqp"`` (for comparison; slower).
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
    qp_options : dict or None
        Extra options of the ``conic`` plugin.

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
        defect_tol: float = 1e-2,
        defect_fail: float = 0.5,
        ref_jump_psi_rad: float = math.radians(20.0),
        ref_jump_u_mps: float = 0.3,
        fallback: str = "ipopt",
        codegen: bool = True,
        qp_options: dict | None = None,
    ) -> None:
        if fallback not in ("ipopt", "ipopt-always", "none"):
            raise ValueError("RtiSolver.fallback: expected 'ipopt', 'ipopt-always' or 'none'")
        self.fallback = fallback
        self.tr = tr
        self.max_iter, self.cold_iter = int(max_iter), int(cold_iter)
        self.step_tol, self.defect_tol, self.defect_fail = step_tol, defect_tol, defect_fail
        self.ref_jump_psi_rad, self.ref_jump_u_mps = ref_jump_psi_rad, ref_jump_u_mps
        self._qp_args = (qp_solver, regularization, codegen, qp_options)
        self._qps = {
            soft: _GaussNewtonQp(tr, ub, *self._qp_args)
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

    def _qp(self, soft: bool) -> _GaussNewtonQp:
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
        while iters < cap:
            ok, w_new = qp.step(w, p)
            self.last_qp_stats = qp.stats
            iters += 1
            if not ok:
                break
            w_new = np.clip(w_new, tr.lbw, qp.ubw)
            step = float(np.max(np.abs(w_new - w)))
            w = w_new
            cost, defect = self._evaluate(w, p)
            if cold and step < self.step_tol:
                break
            if not cold and iters >= self.max_iter and defect <= self.defect_tol:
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


class _GaussNewtonQp:
    """The QP of one bound set (``ubw``): compiled data Function + conic solver, bound
    zero-copy. Slacks fixed by ``lbw == ubw == 0`` (hard roll bound) are left out."""

    def __init__(
        self,
        tr: Transcription,
        ubw: np.ndarray,
        qp_solver: str,
        eps: float,
        codegen: bool,
        qp_options: dict | None,
    ) -> None:
        self.ubw = np.asarray(ubw, dtype=float).copy()
        fun, h_sp, a_sp, self.perm, self.a_rows, nu = _qp_data_function(tr, self.ubw, eps)
        self.data = BufferedFunction(compiled(fun) if codegen else fun)
        opts = _conic_options(tr.horizon, nu, qp_solver, qp_options)
        self.conic = ca.conic("nmpc_rti_qp", qp_solver, {"h": h_sp, "a": a_sp}, opts)
        c = self.conic
        src = dict(
            zip(("h", "g", "a", "lba", "uba", "lbx", "ubx"), self.data.outputs[:7], strict=True)
        )
        self.q_in = [src.get(c.name_in(i), np.zeros(c.nnz_in(i))) for i in range(c.n_in())]
        self.q_out = [np.zeros(c.nnz_out(j)) for j in range(c.n_out())]
        self._lam_a = self.q_out[[c.name_out(j) for j in range(c.n_out())].index("lam_a")]
        self._buf, self._eval = c.buffer()
        self._bind = [(self._buf.set_arg, i, memoryview(a)) for i, a in enumerate(self.q_in)]
        self._bind += [(self._buf.set_res, j, memoryview(a)) for j, a in enumerate(self.q_out)]
        self.stats: dict = {}

    def step(self, w: np.ndarray, p: np.ndarray) -> tuple[bool, np.ndarray]:
        """One Gauss-Newton SQP step from ``w``; returns (QP success, new iterate)."""
        d = self.data
        d.inputs[0][:] = w
        d.inputs[1][:] = p
        d()
        # (re)bind every call (views made once): CasADi 3.8 conic buffers drop their result
        # pointers after an evaluation, so later calls would silently leave the outputs unchanged
        for bind, i, view in self._bind:
            bind(i, view)
        try:
            self._eval()
            self.stats = self._buf.stats()
            ok = bool(self.stats.get("success", False))
        except RuntimeError:
            ok = False
        dz = self.q_out[0]
        w_new = d.outputs[7].copy()  # the linearisation point (X_0 = x0)
        w_new[self.perm] += dz
        return ok and bool(np.isfinite(dz).all()), w_new

    def multipliers(self, n_g: int) -> np.ndarray:
        """QP row multipliers placed on their NLP rows (warm-start information only)."""
        lam = np.zeros(n_g)
        lam[self.a_rows] = self._lam_a
        return lam


def _conic_options(n: int, nu: list[int], qp_solver: str, extra: dict | None) -> dict:
    """Options of the QP plugin; for HPIPM the OCP structure of the module docstring."""
    if qp_solver == "hpipm":
        opts: dict = {
            "N": n,
            "nx": [0] + [N_CTRL_STATE] * n,
            "nu": [*nu, 0],
            "ng": [N_SOFT] * n + [0],
            "hpipm": {"mode": "speed_abs", "iter_max": 40},
        }
    elif qp_solver == "qrqp":
        opts = {"print_iter": False, "print_header": False}
    else:
        opts = {}
    opts["error_on_fail"] = False
    opts.update(extra or {})
    return opts


def _qp_data_function(
    tr: Transcription, ubw: np.ndarray, eps: float
) -> tuple[ca.Function, ca.Sparsity, ca.Sparsity, np.ndarray, np.ndarray, list[int]]:
    """The Function ``(w, p) -> (h, g, a, lba, uba, lbx, ubx, w_lin)`` of the QP.

    ``h`` and ``a`` are the nonzeros of H and A (their sparsities are returned too) and
    ``w_lin`` the linearisation point (``w`` with ``X_0 = x0``). Also returns ``perm`` (QP
    variable ``i`` is ``w[perm[i]]``), ``a_rows`` (QP row ``j`` is NLP row ``a_rows[j]``)
    and the number of QP controls per stage.
    """
    n, nx = tr.horizon, N_CTRL_STATE
    wb, pb = ca.SX.sym("w", tr.n_w), ca.SX.sym("p", tr.p.numel())
    w_lin = ca.SX(wb)
    w_lin[tr.idx_x[0].tolist()] = pb[:nx]
    free = ~((tr.lbw == 0.0) & (ubw == 0.0))  # fixed slacks stay at 0

    # QP stage k = [dX_k (k >= 1), dU_k, free dS_{k+1}], then dX_N
    stages, nu = [], []
    for k in range(n):
        s_k = [i for i in tr.idx_s[k + 1] if free[i]]
        stages.append(([] if k == 0 else tr.idx_x[k].tolist()) + tr.idx_u[k].tolist() + s_k)
        nu.append(N_INPUT + len(s_k))
    plist = [i for st in stages for i in st] + tr.idx_x[n].tolist()
    perm = np.array(plist, dtype=int)

    jac_r = ca.jacobian(tr.residual, tr.w)
    jac_g = ca.jacobian(tr.g, tr.w)
    lin = ca.Function("lin", [tr.w, tr.p], [tr.residual, jac_r, tr.g, jac_g])
    r, jr, gv, jg = lin(w_lin, pb)
    jr_z = jr[:, plist]
    hess = 2 * ca.mtimes(jr_z.T, jr_z) + eps * ca.SX.eye(len(plist))
    grad = 2 * ca.mtimes(jr_z.T, r) + ca.DM(tr.slack_gradient[perm])

    # NLP rows: 8 initial-value rows, then per stage 8 gap rows and 5 soft rows
    blk = nx + N_SOFT
    a_rows, a_parts, lb_parts, ub_parts = [], [], [], []
    for k in range(n):
        gap = (nx + blk * k + np.arange(nx)).tolist()
        soft = (nx + blk * k + nx + np.arange(N_SOFT)).tolist()
        cols = tr.idx_x[k].tolist() + tr.idx_u[k].tolist()
        jg_gap, jg_soft = jg[gap, :], jg[soft, :]
        c_next = jg_soft[:, tr.idx_x[k + 1].tolist()]
        # A_k dX_k + B_k dU_k - dX_{k+1} = -b_k  (dX_0 = 0 drops A_0)
        a_parts.append(jg_gap)
        lb_parts.append(-gv[gap])
        ub_parts.append(-gv[gap])
        # soft rows in stage-k variables: C (A_k dX_k + B_k dU_k + b_k) + E dS_{k+1}
        sub = ca.SX(N_SOFT, tr.n_w)
        sub[:, cols] = ca.mtimes(c_next, jg_gap[:, cols])
        s_cols = tr.idx_s[k + 1].tolist()
        sub[:, s_cols] = jg_soft[:, s_cols]
        a_parts.append(sub)
        shift = gv[soft] + ca.mtimes(c_next, gv[gap])
        lb_parts.append(ca.DM(tr.lbg[soft]) - shift)
        ub_parts.append(ca.DM(tr.ubg[soft]) - shift)
        a_rows += gap + soft
    a_mat = ca.vertcat(*a_parts)[:, plist]
    outs = [
        ca.vertcat(*hess.nonzeros()),
        grad,
        ca.vertcat(*a_mat.nonzeros()),
        ca.vertcat(*lb_parts),
        ca.vertcat(*ub_parts),
        ca.DM(tr.lbw[perm]) - w_lin[plist],
        ca.DM(ubw[perm]) - w_lin[plist],
        w_lin,
    ]
    names = ["h", "g", "a", "lba", "uba", "lbx", "ubx", "w_lin"]
    fun = ca.Function("nmpc_rti_qp", [wb, pb], outs, ["w", "p"], names)
    return fun, hess.sparsity(), a_mat.sparsity(), perm, np.array(a_rows, dtype=int), nu
