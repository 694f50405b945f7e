"""The Gauss-Newton QP of :mod:`~sailnmpc.control.nmpc.rti` through CasADi's ``conic``.

Kept for comparison with the direct HPIPM driver (:mod:`~sailnmpc.control.nmpc.hpipm_qp`)
and for general sparse QP solvers (``"qrqp"``, ``"osqp"``, ...). The QP is the one of the
:mod:`~sailnmpc.control.nmpc.rti` docstring; for HPIPM's OCP form the QP stage ``k`` holds
``x_k = dX_k`` (none at ``k = 0``) and ``u_k = [dU_k, dS_{k+1}]`` (slacks as controls), and
the soft rows of stage ``k + 1`` are rewritten with the linearised dynamics,
``C dX_{k+1} = C (A_k dX_k + B_k dU_k + b_k)``. All QP data come out of one compiled CasADi
Function per iteration, written zero-copy into the arrays bound to the solver's inputs.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from sailnmpc.codegen import BufferedFunction, compiled, function_buffer
from sailnmpc.control.nmpc.transcription import N_SOFT, Transcription
from sailnmpc.core.state import N_CTRL_STATE, N_INPUT


class ConicQp:
    """The QP of one bound set (``ubw``): compiled data Function + conic solver, bound
    zero-copy. Slacks fixed by ``lbw == ubw == 0`` (hard roll bound) are left out."""

    def __init__(
        self,
        tr: Transcription,
        ubw: np.ndarray,
        qp_solver: str,
        eps: float,
        codegen: bool,
    ) -> None:
        self.ubw = np.asarray(ubw, dtype=float).copy()
        fun, h_sp, a_sp, self.perm, self.a_rows, nu = qp_data_function(tr, self.ubw, eps)
        self.data = BufferedFunction(compiled(fun) if codegen else fun)
        opts = conic_options(tr.horizon, nu, qp_solver)
        self.conic = ca.conic("nmpc_rti_qp", qp_solver, {"h": h_sp, "a": a_sp}, opts)
        c = self.conic
        src = dict(
            zip(("h", "g", "a", "lba", "uba", "lbx", "ubx"), self.data.outputs[:7], strict=True)
        )
        self.q_in = [src.get(c.name_in(i), np.zeros(c.nnz_in(i))) for i in range(c.n_in())]
        self.q_out = [np.zeros(c.nnz_out(j)) for j in range(c.n_out())]
        self._lam_a = self.q_out[[c.name_out(j) for j in range(c.n_out())].index("lam_a")]
        self._buf, self._eval = function_buffer(c)
        self._bind = [(self._buf.set_arg, i, a.data) for i, a in enumerate(self.q_in)]
        self._bind += [(self._buf.set_res, j, a.data) for j, a in enumerate(self.q_out)]
        self.stats: dict = {}

    def step(
        self, w: np.ndarray, p: np.ndarray, lam_g: np.ndarray | None = None
    ) -> tuple[bool, np.ndarray]:
        """One Gauss-Newton SQP step from ``w``; returns (QP success, new iterate).
        ``lam_g`` is ignored (the same signature as :meth:`.HpipmQp.step`)."""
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


def conic_options(n: int, nu: list[int], qp_solver: str) -> dict:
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
    elif qp_solver == "qpoases":
        opts = {"printLevel": "none"}
    else:
        opts = {}
    opts["error_on_fail"] = False
    return opts


def qp_data_function(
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
        hess.get_nz(False, ca.Slice()),  # the nonzeros as a column
        grad,
        a_mat.get_nz(False, ca.Slice()),
        ca.vertcat(*lb_parts),
        ca.vertcat(*ub_parts),
        ca.DM(tr.lbw[perm]) - w_lin[plist],
        ca.DM(ubw[perm]) - w_lin[plist],
        w_lin,
    ]
    names = ["h", "g", "a", "lba", "uba", "lbx", "ubx", "w_lin"]
    fun = ca.Function("nmpc_rti_qp", [wb, pb], outs, ["w", "p"], names)
    return fun, hess.sparsity(), a_mat.sparsity(), perm, np.array(a_rows, dtype=int), nu
