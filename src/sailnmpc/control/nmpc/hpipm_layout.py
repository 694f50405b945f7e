"""The QP data of the direct HPIPM driver: one CasADi Function and a typed memory layout.

The QP of :mod:`~sailnmpc.control.nmpc.hpipm_qp` (one SQP step of the NLP of
:class:`~sailnmpc.control.nmpc.transcription.Transcription`, ``X_0`` fixed to the measured
state; SI units, rad) is assembled stage by stage by :class:`_StageBuilder`: for stage ``k``
the dynamics blocks ``A, B, b`` (NLP block ``k``), the cost blocks ``[R S; S' Q], r, q``,
the bounds and, for ``k >= 1``, the soft rows (NLP block ``k - 1``) with their slacks. Every
block that depends on ``(w, p[, lam_g])`` becomes an output of ONE Function (column-major,
HPIPM's layout); constant blocks go to two arrays made once. :class:`QpLayout` records where
each block of each stage lives and how HPIPM's solution maps back to ``w`` and ``lam_g``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import casadi as ca
import numpy as np

from sailnmpc.control.nmpc.transcription import N_SOFT, Transcription
from sailnmpc.core.state import N_CTRL_STATE

#: (NLP soft row of the lower side, of the upper side, slack slot) of HPIPM rows 0, 1, 2
ROW_PAIRS = ((0, 1, 0), (2, 3, 1), (4, 4, 2))
#: fields of ``d_ocp_qp_set_all`` (before ``qp``) and ``d_ocp_qp_sol_get_all`` (after ``sol``)
QP_FIELDS = (
    "A", "B", "b", "Q", "S", "R", "q", "r", "idxbx", "lbx", "ubx", "idxbu", "lbu", "ubu",
    "C", "D", "lg", "ug", "Zl", "Zu", "zl", "zu", "idxs", "idxs_rev", "ls", "us",
)  # fmt: skip
SOL_FIELDS = (
    "u", "x", "ls", "us", "pi", "lam_lb", "lam_ub", "lam_lg", "lam_ug", "lam_ls", "lam_us",
)  # fmt: skip
#: HPIPM dimension arrays of ``d_ocp_qp_dim_set_all``, in its order
DIM_NAMES = ("nx", "nu", "nbx", "nbu", "ng", "ns")


class Buf(Enum):
    """Where a block lives: the Function's output, or one of the constant arrays."""

    BLOCKS = "blocks"  #: output 0 of the QP-data Function (doubles)
    CONST = "const"  #: constant doubles (also the lg / ug masks)
    INTS = "ints"  #: constant C ints (index arrays)


@dataclass
class Gather:
    """``target[dst] = source[src]`` (integer index arrays)."""

    dst: list[int] | np.ndarray = field(default_factory=list)
    src: list[int] | np.ndarray = field(default_factory=list)

    def add(self, dst: list[int], src: list[int]) -> None:
        assert isinstance(self.dst, list) and isinstance(self.src, list)
        self.dst += dst
        self.src += src

    def arrays(self) -> Gather:
        """The same gather with NumPy index arrays."""
        return Gather(np.array(self.dst, dtype=int), np.array(self.src, dtype=int))


@dataclass
class QpLayout:
    """Where every HPIPM block of every stage lives, and how the solution maps back.

    Attributes
    ----------
    dims : dict
        :data:`DIM_NAMES` -> per-stage dimension.
    off, buf : dict
        Block name -> per-stage element offset into the buffer ``buf[name]``.
    const, ints : numpy.ndarray
        The constant buffers.
    sol_off : dict
        :data:`SOL_FIELDS` -> per-stage offset into the solution buffer of ``sol_size``.
    step : Gather
        ``w_new[dst] += sol[src]``: the primal steps of ``[dU_k, dX_k]``.
    slack : Gather, slack_b : Gather
        ``w_new[dst] = max(sol[src], sol[slack_b.src])``: the NLP slacks (lower and upper
        HPIPM slack of one row; the same entry twice for a one-sided row).
    pi, lam_lo, lam_hi : Gather
        NLP multipliers from the dynamics ``pi`` and the soft rows (``-lam_lg``, ``lam_ug``).
    a0 : int
        Offset of ``A_0`` (row-major, i.e. ``A_0'`` read column-major) in the blocks output.
    """

    dims: dict[str, list[int]]
    off: dict[str, list[int]]
    buf: dict[str, Buf]
    const: np.ndarray
    ints: np.ndarray
    sol_off: dict[str, list[int]]
    sol_size: int
    step: Gather
    slack: Gather
    slack_b: Gather
    pi: Gather
    lam_lo: Gather
    lam_hi: Gather
    a0: int


class _StageBuilder:
    """Collects the blocks of :func:`qp_data`, stage by stage (see the module docstring)."""

    def __init__(self, tr: Transcription, ubw: np.ndarray, eps: float, lin: tuple) -> None:
        self.tr, self.ubw, self.eps, self.n = tr, ubw, eps, tr.horizon
        self.w_lin, self.r, self.jr, self.gv, self.jg, self.hc = lin
        self.parts: list[ca.SX] = []
        self.store: dict[Buf, list[np.ndarray]] = {
            Buf.CONST: [np.zeros(8)],
            Buf.INTS: [np.zeros(1, dtype=np.intc)],
        }
        self.sizes = {Buf.BLOCKS: 0, Buf.CONST: 8, Buf.INTS: 1}
        self.off: dict[str, list[int]] = {}
        self.buf: dict[str, Buf] = {}
        self.dims: dict[str, list[int]] = {d: [] for d in DIM_NAMES}
        self.sol_off: dict[str, list[int]] = {f: [0] * (self.n + 1) for f in SOL_FIELDS}
        self.sol_size = 0
        self.maps = {k: Gather() for k in ("step", "slack", "slack_b", "pi", "lo", "hi")}
        self.a0 = ca.SX()

    def put(self, name: str, k: int, value: ca.SX | np.ndarray, where: Buf = Buf.BLOCKS) -> None:
        """Block ``name`` of stage ``k``."""
        if name not in self.off:
            self.off[name], self.buf[name] = [0] * (self.n + 1), where
        self.off[name][k] = self.sizes[where]
        if isinstance(value, np.ndarray) and where is not Buf.BLOCKS:
            self.store[where].append(value)
            self.sizes[where] += value.size
        else:
            block = ca.vec(ca.densify(value))
            self.parts.append(block)
            self.sizes[where] += block.numel()

    def stage(self, k: int) -> None:
        """Every block, dimension and gather of stage ``k``."""
        tr, ubw, n, nx = self.tr, self.ubw, self.n, N_CTRL_STATE
        xk = tr.idx_x[k].tolist() if k >= 1 else []
        uk = tr.idx_u[k].tolist() if k < n else []
        bx = [i for i in range(nx) if k >= 1 and np.isfinite(tr.lbw[tr.idx_x[k][i]])]
        slack = [tr.idx_s[k][slot] for _, _, slot in ROW_PAIRS]  # NLP slack of each row
        soft = [row for row, i in enumerate(slack) if k >= 1 and ubw[i] > 0.0]
        if any(ubw[slack[row]] != np.inf for row in soft):
            raise ValueError("HpipmQp: a slack must be fixed to 0 or unbounded above")
        ng, ns, nb = (len(ROW_PAIRS) if k >= 1 else 0), len(soft), len(bx) + len(uk)
        for name, v in zip(DIM_NAMES, (len(xk), len(uk), len(bx), len(uk), ng, ns), strict=True):
            self.dims[name].append(v)
        if k < n:
            self._dynamics(k, xk, uk)
        self._cost(k, xk, uk)
        self._bounds(k, xk, uk, bx, ng)
        if k >= 1:
            self._soft_rows(k, xk, soft, nb, ng, ns)
        self._solution(k, xk, uk, soft, nb, ng, ns)

    def _dynamics(self, k: int, xk: list[int], uk: list[int]) -> None:
        """Rows F(X_k, U_k) - X_{k+1} of NLP block ``k``: A_k, B_k and the gap b_k."""
        gap = self._block_rows(k)[:N_CTRL_STATE]
        self.put("A", k, self.jg[gap, xk])
        self.put("B", k, self.jg[gap, uk])
        self.put("b", k, self.gv[gap])
        if k == 0:
            self.a0 = self.jg[gap, self.tr.idx_x[0].tolist()]

    def _cost(self, k: int, xk: list[int], uk: list[int]) -> None:
        """Stage block [R S; S' Q] of [dU_k, dX_k] (2 J_r' J_r + curvature + eps I), r, q."""
        jr, r, nu = self.jr, self.r, len(uk)
        ju, jx, jk = jr[:, uk], jr[:, xk], jr[:, uk + xk]
        eye = ca.SX.eye(nu + len(xk))
        hk = 2 * ca.mtimes(jk.T, jk) + self.hc[uk + xk, uk + xk] + self.eps * eye
        self.put("Q", k, hk[nu:, nu:])
        self.put("S", k, hk[:nu, nu:])
        self.put("R", k, hk[:nu, :nu])
        self.put("q", k, 2 * ca.mtimes(jx.T, r))
        self.put("r", k, 2 * ca.mtimes(ju.T, r))

    def _bounds(self, k: int, xk: list[int], uk: list[int], bx: list[int], ng: int) -> None:
        """Hard bounds: the actuator angles of X_k and the rates U_k (Table 1)."""
        tr, ubw, w_lin = self.tr, self.ubw, self.w_lin
        ib = [xk[i] for i in bx]
        self.put("lbx", k, ca.DM(tr.lbw[ib]) - w_lin[ib])
        self.put("ubx", k, ca.DM(ubw[ib]) - w_lin[ib])
        self.put("lbu", k, ca.DM(tr.lbw[uk]) - w_lin[uk])
        self.put("ubu", k, ca.DM(ubw[uk]) - w_lin[uk])
        self.put("idxbx", k, np.array(bx, dtype=np.intc), Buf.INTS)
        self.put("idxbu", k, np.arange(len(uk), dtype=np.intc), Buf.INTS)
        self.put("D", k, np.zeros(ng * len(uk)), Buf.CONST)

    def _soft_rows(self, k: int, xk: list[int], soft: list[int], nb: int, ng: int, ns: int) -> None:
        """Soft rows of stage ``k`` (NLP block ``k - 1``) without their slack terms, as
        HPIPM rows with native slacks (penalty ``rho2 xi^2 + rho1 xi``)."""
        tr, gv, jg, pb = self.tr, self.gv, self.jg, self.tr.problem
        sr = self._block_rows(k - 1)[N_CTRL_STATE:]
        sk = tr.idx_s[k].tolist()
        c = gv[sr] - ca.mtimes(jg[sr, sk], self.w_lin[sk])
        for a, b, _ in ROW_PAIRS:
            if not ca.simplify(jg[sr[a], xk] - jg[sr[b], xk]).is_zero():
                raise ValueError("HpipmQp: paired soft rows differ in their state part")
        lg, ug = [], []
        for a, b, _ in ROW_PAIRS:  # a masked (infinite) side gets a finite dummy value
            lo, hi = tr.lbg[sr[a]], tr.ubg[sr[b]]
            ug.append(hi - c[b] if np.isfinite(hi) else lo - c[a] + 10.0)
            lg.append(lo - c[a] if np.isfinite(lo) else ug[-1] - 10.0)
        self.put("lg", k, ca.vertcat(*lg))
        self.put("ug", k, ca.vertcat(*ug))
        self.put("C", k, jg[[sr[a] for a, _, _ in ROW_PAIRS], xk])
        lo_rows, hi_rows = [sr[a] for a, _, _ in ROW_PAIRS], [sr[b] for _, b, _ in ROW_PAIRS]
        self.put("lg_mask", k, np.isfinite(tr.lbg[lo_rows]) * 1.0, Buf.CONST)
        self.put("ug_mask", k, np.isfinite(tr.ubg[hi_rows]) * 1.0, Buf.CONST)
        idxs = np.array([nb + row for row in soft], dtype=np.intc)
        rev = np.full(nb + ng, -1, dtype=np.intc)
        rev[idxs] = np.arange(ns, dtype=np.intc)
        self.put("idxs", k, idxs, Buf.INTS)
        self.put("idxs_rev", k, rev, Buf.INTS)
        for name, v in (("Zl", 2 * pb.slack_quadratic), ("zl", pb.slack_linear)):
            self.put(name, k, np.full(ns, float(v)), Buf.CONST)
            self.put(name.replace("l", "u"), k, np.full(ns, float(v)), Buf.CONST)
        self.put("ls", k, np.zeros(ns), Buf.CONST)
        self.put("us", k, np.zeros(ns), Buf.CONST)

    def _solution(
        self, k: int, xk: list[int], uk: list[int], soft: list[int], nb: int, ng: int, ns: int
    ) -> None:
        """Solution buffer of stage ``k``, and where its pieces go in ``w`` and ``lam_g``."""
        n, nx, o, m = self.n, N_CTRL_STATE, self.sol_off, self.maps
        sizes = (len(uk), len(xk), ns, ns, nx * (k < n), nb, nb, ng, ng, ns, ns)
        for f, size in zip(SOL_FIELDS, sizes, strict=True):
            o[f][k] = self.sol_size
            self.sol_size += size
        m["step"].add(uk + xk, list(range(o["u"][k], o["u"][k] + len(uk) + len(xk))))
        for j, row in enumerate(soft):
            a, b, slot = ROW_PAIRS[row]
            m["slack"].add([self.tr.idx_s[k][slot]], [(o["ls"] if a != b else o["us"])[k] + j])
            m["slack_b"].add([self.tr.idx_s[k][slot]], [o["us"][k] + j])
        if k < n:
            m["pi"].add(self._block_rows(k)[:nx], list(range(o["pi"][k], o["pi"][k] + nx)))
        for row, (a, b, _) in enumerate(ROW_PAIRS if k >= 1 else ()):
            rows = self._block_rows(k - 1)[nx:]
            if a != b:
                m["lo"].add([rows[a]], [o["lam_lg"][k] + row])
            m["hi"].add([rows[b]], [o["lam_ug"][k] + row])

    @staticmethod
    def _block_rows(j: int) -> list[int]:
        """NLP rows of block ``j``: 8 dynamics rows, then the 5 soft rows of stage j + 1."""
        blk = N_CTRL_STATE + N_SOFT
        return (N_CTRL_STATE + blk * j + np.arange(blk)).tolist()

    def layout(self) -> QpLayout:
        m = self.maps
        return QpLayout(
            dims=self.dims,
            off=self.off,
            buf=self.buf,
            const=np.concatenate(self.store[Buf.CONST]),
            ints=np.concatenate(self.store[Buf.INTS]),
            sol_off=self.sol_off,
            sol_size=self.sol_size,
            step=m["step"].arrays(),
            slack=m["slack"].arrays(),
            slack_b=m["slack_b"].arrays(),
            pi=m["pi"].arrays(),
            lam_lo=m["lo"].arrays(),
            lam_hi=m["hi"].arrays(),
            a0=self.sizes[Buf.BLOCKS],
        )


def _check_stagewise(tr: Transcription, jr: ca.SX, hc: ca.SX) -> None:
    """The residual rows and the constraint curvature must not couple stages."""
    stage = np.full(tr.n_w, -1)  # every residual row must touch one stage's [X_k, U_k]
    for k in range(tr.horizon + 1):
        stage[tr.idx_x[k]] = k
        stage[tr.idx_u[k] if k < tr.horizon else []] = k
    rows, cols = (np.asarray(v) for v in jr.sparsity().get_triplet())
    if any(len(set(stage[cols[rows == i]])) > 1 for i in set(rows.tolist())):
        raise ValueError("HpipmQp: the residual couples stages (no stage-wise Hessian)")
    rows, cols = (np.asarray(v) for v in hc.sparsity().get_triplet())
    if len(rows) and (np.any(stage[rows] != stage[cols]) or np.any(stage[rows] < 0)):
        raise ValueError("HpipmQp: the constraint curvature couples stages or slacks")


def qp_data(
    tr: Transcription, ubw: np.ndarray, eps: float, exact: bool = False
) -> tuple[ca.Function, QpLayout]:
    """The Function ``(w, p[, lam_g]) -> (blocks, w_lin)`` and its :class:`QpLayout`.

    ``blocks`` holds every stage block of :data:`QP_FIELDS` that depends on ``(w, p)``
    (column-major), then ``A_0``; ``w_lin`` is ``w`` with ``X_0 = x0``. ``eps`` is the
    proximal weight on ``[dX_k, dU_k]``; ``exact`` adds the curvature ``sum_i lam_i d2 g_i``.
    """
    wb, pb = ca.SX.sym("w", tr.n_w), ca.SX.sym("p", tr.p.numel())
    w_lin = ca.SX(wb)
    w_lin[tr.idx_x[0].tolist()] = pb[:N_CTRL_STATE]
    lb = ca.SX.sym("lam_g", tr.n_g)  # multipliers of the exact Hessian (unused otherwise)
    jac = [tr.residual, ca.jacobian(tr.residual, tr.w), tr.g, ca.jacobian(tr.g, tr.w)]
    jac.append(ca.hessian(ca.dot(lb, tr.g), tr.w)[0] if exact else ca.SX(tr.n_w, tr.n_w))
    r, jr, gv, jg, hc = ca.Function("lin", [tr.w, tr.p, lb], jac)(w_lin, pb, lb)
    _check_stagewise(tr, jr, hc)
    builder = _StageBuilder(tr, ubw, eps, (w_lin, r, jr, gv, jg, hc))
    for k in range(tr.horizon + 1):
        builder.stage(k)
    lay = builder.layout()
    builder.parts.append(ca.vec(ca.densify(builder.a0)))  # read back row-major: A_0'
    blocks = ca.vertcat(*builder.parts)
    ins, names = ([wb, pb, lb], ["w", "p", "lam_g"]) if exact else ([wb, pb], ["w", "p"])
    name = "nmpc_hpipm_qp_exact" if exact else "nmpc_hpipm_qp"
    fun = ca.Function(name, ins, [blocks, w_lin], names, ["blocks", "w_lin"])
    return fun, lay
