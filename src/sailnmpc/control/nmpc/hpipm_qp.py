"""Direct ``ctypes`` driver of HPIPM for the Gauss-Newton QP of the RTI back-end.

The QP of :mod:`~sailnmpc.control.nmpc.rti` (one Gauss-Newton SQP step of the NLP of
:class:`~sailnmpc.control.nmpc.transcription.Transcription`, ``X_0`` fixed to the measured
state; units those of ``w``: SI, rad) goes to HPIPM's OCP solver in its standard form,
without CasADi's ``conic`` wrapper (whose fixed cost per call was that of 2 IPM iterations)::

    stage k:  x_k = dX_k (none at k = 0),  u_k = dU_k (none at k = N)
    min   sum_k 1/2 [u;x]' [R S; S' Q] [u;x] + r'u + q'x           (H = 2 J_r' J_r + eps I,
                + 1/2 Zl sl^2 + zl sl + 1/2 Zu su^2 + zu su         [r; q] = 2 J_r' r)
    s.t.  x_{k+1} = A_k x_k + B_k u_k + b_k                        (linearised F, b = gap)
          lbu - U_k <= u_k <= ubu - U_k,  angle bounds on x_k[6:8]  (Table 1, hard)
          lg - sl <= C_k x_k <= ug + su,  sl, su >= 0               (soft rows, k >= 1)

Each pair of NLP soft rows sharing one slack (``u + xi_u >= u_min`` / ``u - xi_u <= u_max``,
the two roll rows) is ONE two-sided HPIPM row and the no-go row a one-sided row (infinite
lower side masked), so ``ng_k = 3``. HPIPM's native slacks carry the NLP slacks themselves
(not steps): ``Zl = Zu = 2 rho2`` and ``zl = zu = rho1`` give ``rho2 xi^2 + rho1 xi``, the
slack term of the NLP objective. HPIPM's lower and upper slacks are separate while the NLP
shares one ``xi`` per row pair; with positive penalties and ``u_min < u_max`` at most one of
them is positive at the optimum (the other's lower bound is negative, so it sits at 0), and
the optima coincide with ``xi = max(sl, su)``. A slack whose NLP upper bound is 0 (the hard
roll bound of stages ``>= roll_hard_from_stage`` in the primary problem) leaves its row
hard. The one difference to the NLP's QP: no proximal term ``eps dS^2 / 2`` on the slacks.

All memory is created once. Per QP: one compiled CasADi Function (:mod:`sailnmpc.codegen`)
writes every block, in HPIPM's column-major layout, into the buffer whose pointers were given
once to ``d_ocp_qp_set_all``; then ``set_all``, ``ipm_solve``, ``sol_get_all``, status and
iteration count (5 C calls). Each IPM starts from the previous solution of the same QP (in
the closed loop's steady state one IPM iteration then suffices). Signatures: the HPIPM
headers shipped with CasADi (``casadi/include/hpipm_d_ocp_qp*.h``, HPIPM 0.1.x).
"""

from __future__ import annotations

import ctypes
import os

import casadi as ca
import numpy as np

from sailnmpc.codegen import BufferedFunction, compiled
from sailnmpc.control.nmpc.convexify import StageBlocks
from sailnmpc.control.nmpc.transcription import N_SOFT, Transcription
from sailnmpc.core.state import N_CTRL_STATE

#: HPIPM ``enum hpipm_mode``
MODES = {"speed_abs": 0, "speed": 1, "balance": 2, "robust": 3}
#: HPIPM ``enum hpipm_status`` (index = code)
STATUS_WORDS = ("success", "max_iter", "min_step", "nan_sol", "incons_eq")
#: options with a setter ``d_ocp_qp_ipm_arg_set_<name>(value*, arg)``: True = int, False = double
ARG_SETTERS = {
    "mu0": False, "iter_max": True, "tol_stat": False, "tol_eq": False, "tol_ineq": False,
    "tol_comp": False, "tol_dual_gap": False, "alpha_min": False, "reg_prim": False,
    "warm_start": True, "pred_corr": True, "cond_pred_corr": True, "ric_alg": True,
    "split_step": True, "t0_init": True, "lam_min": False, "t_min": False,
    "comp_dual_sol_eq": True, "comp_res_exit": True,
}  # fmt: skip
#: (NLP soft row of the lower side, of the upper side, slack slot) of HPIPM rows 0, 1, 2
ROW_PAIRS = ((0, 1, 0), (2, 3, 1), (4, 4, 2))
#: fields of ``d_ocp_qp_set_all`` (before ``qp``) and ``d_ocp_qp_sol_get_all`` (after ``sol``)
QP_FIELDS = (
    "A", "B", "b", "Q", "S", "R", "q", "r", "idxbx", "lbx", "ubx", "idxbu", "lbu", "ubu",
    "C", "D", "lg", "ug", "Zl", "Zu", "zl", "zu", "idxs", "idxs_rev", "ls", "us",
)  # fmt: skip
SOL_FIELDS = (
    "u",
    "x",
    "ls",
    "us",
    "pi",
    "lam_lb",
    "lam_ub",
    "lam_lg",
    "lam_ug",
    "lam_ls",
    "lam_us",
)
_ALIGN = 64  # bytes
_VP, _SZ, _INT = ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int
#: name -> (restype, leading int arguments, pointer arguments)
_PROTOTYPES = {
    "d_ocp_qp_dim_strsize": (_SZ, 0, 0), "d_ocp_qp_dim_memsize": (_SZ, 1, 0),
    "d_ocp_qp_dim_create": (None, 1, 2), "d_ocp_qp_dim_set_all": (None, 0, 7),
    "d_ocp_qp_strsize": (_SZ, 0, 0), "d_ocp_qp_memsize": (_SZ, 0, 1),
    "d_ocp_qp_create": (None, 0, 3), "d_ocp_qp_set_all": (None, 0, 27),
    "d_ocp_qp_set_lg_mask": (None, 1, 2), "d_ocp_qp_set_ug_mask": (None, 1, 2),
    "d_ocp_qp_sol_strsize": (_SZ, 0, 0), "d_ocp_qp_sol_memsize": (_SZ, 0, 1),
    "d_ocp_qp_sol_create": (None, 0, 3), "d_ocp_qp_sol_get_all": (None, 0, 12),
    "d_ocp_qp_ipm_arg_strsize": (_SZ, 0, 0), "d_ocp_qp_ipm_arg_memsize": (_SZ, 0, 1),
    "d_ocp_qp_ipm_arg_create": (None, 0, 3), "d_ocp_qp_ipm_arg_set_default": (None, 1, 1),
    "d_ocp_qp_ipm_ws_strsize": (_SZ, 0, 0), "d_ocp_qp_ipm_ws_memsize": (_SZ, 0, 2),
    "d_ocp_qp_ipm_ws_create": (None, 0, 4), "d_ocp_qp_ipm_solve": (None, 0, 4),
    "d_ocp_qp_ipm_get_status": (None, 0, 2), "d_ocp_qp_ipm_get_iter": (None, 0, 2),
}  # fmt: skip


def load_hpipm() -> ctypes.CDLL:
    """HPIPM of the CasADi package folder (BLASFEO loaded first, ``RTLD_GLOBAL``), with the
    prototypes of the functions used here declared."""
    folder = os.path.dirname(ca.__file__)
    blasfeo = os.path.join(folder, "libblasfeo.so.0")  # the soname libhpipm.so asks for
    if not os.path.exists(blasfeo):
        blasfeo = os.path.join(folder, "libblasfeo.so")
    ctypes.CDLL(blasfeo, mode=ctypes.RTLD_GLOBAL)
    lib = ctypes.CDLL(os.path.join(folder, "libhpipm.so"))
    protos = dict(_PROTOTYPES)
    protos.update({f"d_ocp_qp_ipm_arg_set_{name}": (None, 0, 2) for name in ARG_SETTERS})
    for name, (res, n_int, n_ptr) in protos.items():
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = res, [_INT] * n_int + [_VP] * n_ptr
    return lib


class HpipmQp:
    """The QP of one bound set ``ubw``, solved by HPIPM through ``ctypes``.

    Parameters
    ----------
    tr : Transcription
        The NLP (residual form, constraints, bounds).
    ubw : numpy.ndarray
        Upper bounds of ``w``: ``tr.ubw`` (hard roll bound from ``roll_hard_from_stage``) or
        ``tr.ubw_soft`` (every slack free).
    eps : float
        Proximal weight on ``[dX_k, dU_k]`` (dimensionless).
    codegen : bool
        Compile the QP-data Function to C.
    mode : str
        HPIPM preset (:data:`MODES`); the options below are applied after it.
    mu0 : float
        Initial complementarity of a cold start (units of the cost).
    tol_comp : float
        Exit tolerance on the mean complementarity (``res_m_max``; the only exit test of
        ``speed_abs``). 5e-6 rather than the 1e-5 of the ``conic`` path, whose QP averages
        over more constraints: at 1e-5 the first turn of the paper scenario grazes the hard
        roll bound and needs the soft retry.
    iter_max : int
        IPM iteration cap.
    warm_start : bool
        Start each IPM from the previous solution of this QP (HPIPM ``warm_start = 2``: its
        primal steps, multipliers and constraint slacks, the latter two floored at 0.1);
        after a failed QP, and the first time, cold (``mu0``).
    exact_hessian : bool
        Add the constraint curvature ``sum_i lam_i d2 g_i`` to the Gauss-Newton stage blocks
        (the exact Hessian of the Lagrangian, multipliers passed to :meth:`step`), clipped
        stage by stage to positive definite (:class:`~.convexify.StageBlocks`, margin
        ``eps``). Sets ``comp_dual_sol_eq`` so that the dynamics multipliers are computed.
    **options
        Further IPM options (:data:`ARG_SETTERS`), e.g. ``comp_dual_sol_eq=1`` for the
        dynamics multipliers (zero otherwise in the ``speed_abs`` mode).

    Attributes
    ----------
    stats : dict
        Last solve: ``success``, ``iter_count``, ``status`` (HPIPM code), ``return_status``.
    """

    def __init__(
        self,
        tr: Transcription,
        ubw: np.ndarray,
        eps: float = 1e-6,
        codegen: bool = True,
        mode: str = "speed_abs",
        mu0: float = 1.0,
        tol_comp: float = 5e-6,
        iter_max: int = 40,
        warm_start: bool = True,
        exact_hessian: bool = False,
        **options: float,
    ) -> None:
        self.ubw = np.asarray(ubw, dtype=float).copy()
        fun, lay = _qp_data(tr, self.ubw, eps, exact_hessian)
        self.data = BufferedFunction(compiled(fun) if codegen else fun)
        self._lay, self._keep, n = lay, [], tr.horizon
        self.clipped = 0  # stages whose block the last step clipped
        self._blocks = (
            StageBlocks(lay["off"], lay["dims"][1], lay["dims"][0], margin=max(eps, 1e-9))
            if exact_hessian
            else None
        )
        if exact_hessian:
            options = {"comp_dual_sol_eq": 1, **options}
        lib = self._lib = load_hpipm()
        dims = [np.asarray(lay["dims"][k], dtype=np.intc) for k in range(6)]
        self._keep += dims
        dim = self._struct("d_ocp_qp_dim", [n], n)
        lib.d_ocp_qp_dim_set_all(*[a.ctypes.data for a in dims], dim)
        qp = self._struct("d_ocp_qp", [dim], dim)
        sol = self._struct("d_ocp_qp_sol", [dim], dim)
        args = []
        for warm in (0, 2 if warm_start else 0):  # cold and warm-start options
            arg = self._struct("d_ocp_qp_ipm_arg", [dim], dim)
            lib.d_ocp_qp_ipm_arg_set_default(MODES[mode], arg)
            opts = {"mu0": mu0, "tol_comp": tol_comp, "iter_max": iter_max, **options}
            for name, value in {**opts, "warm_start": warm}.items():
                c_val = (_INT if ARG_SETTERS[name] else ctypes.c_double)(value)
                getattr(lib, f"d_ocp_qp_ipm_arg_set_{name}")(ctypes.addressof(c_val), arg)
            args.append(arg)
        ws = self._struct("d_ocp_qp_ipm_ws", [dim, args[0]], dim, args[0])
        bufs = {"blocks": self.data.outputs[0], "const": lay["const"], "ints": lay["ints"]}
        self._set_args = [self._ptrs(bufs[lay["src"][f]], lay["off"][f]) for f in QP_FIELDS]
        self._set_args.append(qp)
        for k in range(1, n + 1):  # masks (infinite sides); set_all leaves them alone
            for name in ("lg_mask", "ug_mask"):
                ptr = lay["const"].ctypes.data + 8 * lay["off"][name][k]
                getattr(lib, f"d_ocp_qp_set_{name}")(k, ptr, qp)
        self.sol = np.zeros(lay["sol_size"])
        self._get_args = [sol] + [self._ptrs(self.sol, lay["sol_off"][f]) for f in SOL_FIELDS]
        self._status, self._iter = _INT(0), _INT(0)
        self._solve_args = [(qp, sol, arg, ws) for arg in args]
        self._st_args = (ws, ctypes.addressof(self._status))
        self._it_args = (ws, ctypes.addressof(self._iter))
        self._set_all, self._ipm = lib.d_ocp_qp_set_all, lib.d_ocp_qp_ipm_solve
        self._get_all, self._get_status = lib.d_ocp_qp_sol_get_all, lib.d_ocp_qp_ipm_get_status
        self._get_iter, self._warm = lib.d_ocp_qp_ipm_get_iter, 0
        self.stats: dict = {}

    def _struct(self, kind: str, size_args: list, *create_args: int) -> int:
        """Create one HPIPM struct with its memory (64-byte aligned, kept alive); its address."""
        lib, addr = self._lib, []
        for size in (
            getattr(lib, f"{kind}_strsize")(),
            getattr(lib, f"{kind}_memsize")(*size_args),
        ):
            raw = ctypes.create_string_buffer(int(size) + 2 * _ALIGN)
            self._keep.append(raw)
            addr.append((ctypes.addressof(raw) + _ALIGN - 1) // _ALIGN * _ALIGN)
        getattr(lib, f"{kind}_create")(*create_args, *addr)
        return addr[0]

    def _ptrs(self, buf: np.ndarray, offsets: list[int]) -> ctypes.Array:
        """A ``T**`` array: one pointer per stage into ``buf`` (element offsets)."""
        arr = (_VP * len(offsets))(*[buf.ctypes.data + buf.itemsize * o for o in offsets])
        self._keep.append(arr)
        return arr

    def step(
        self, w: np.ndarray, p: np.ndarray, lam_g: np.ndarray | None = None
    ) -> tuple[bool, np.ndarray]:
        """One SQP step from ``w``; returns (QP success, new iterate). ``lam_g``: multipliers
        of the NLP rows (CasADi signs) for the exact Hessian (None: zero, i.e. Gauss-Newton);
        ignored unless ``exact_hessian``."""
        d, lay, sol = self.data, self._lay, self.sol
        d.inputs[0][:] = w
        d.inputs[1][:] = p
        if self._blocks is not None:
            d.inputs[2][:] = 0.0 if lam_g is None else lam_g
        d()
        if self._blocks is not None:
            self.clipped = self._blocks.clip(d.outputs[0])
        self._set_all(*self._set_args)
        self._ipm(*self._solve_args[self._warm])
        self._get_all(*self._get_args)
        self._get_status(*self._st_args)
        self._get_iter(*self._it_args)
        w_new = d.outputs[1].copy()  # the linearisation point (X_0 = x0)
        w_new[lay["dst_step"]] += sol[lay["src_step"]]
        w_new[lay["dst_s"]] = np.maximum(sol[lay["src_sa"]], sol[lay["src_sb"]])
        status = self._status.value
        ok = status == 0 and bool(np.isfinite(w_new).all())
        self._warm = int(ok)  # never warm-start from a failed (possibly NaN) solution
        word = STATUS_WORDS[status] if 0 <= status < len(STATUS_WORDS) else str(status)
        self.stats = dict(
            success=ok, iter_count=self._iter.value, status=status, return_status=word
        )
        return ok, w_new

    def multipliers(self, n_g: int) -> np.ndarray:
        """Multipliers of the NLP rows from the last QP (CasADi signs): soft rows
        ``lam_ug - lam_lg``; dynamics ``pi`` and initial-value rows ``-A_0' pi_0``
        (zero unless ``comp_dual_sol_eq`` or a mode other than ``speed_abs``)."""
        lay, sol, nx = self._lay, self.sol, N_CTRL_STATE
        lam = np.zeros(n_g)
        lam[lay["dst_pi"]] = sol[lay["src_pi"]]
        lam[lay["dst_lo"]] = -sol[lay["src_lo"]]
        lam[lay["dst_hi"]] = sol[lay["src_hi"]]
        a0t = self.data.outputs[0][lay["a0"] : lay["a0"] + nx * nx].reshape(nx, nx)  # A_0'
        lam[:nx] = -a0t @ lam[lay["dst_pi"][:nx]]
        return lam


def _qp_data(
    tr: Transcription, ubw: np.ndarray, eps: float, exact: bool = False
) -> tuple[ca.Function, dict]:
    """The Function ``(w, p[, lam_g]) -> (blocks, w_lin)`` and the layout of :class:`HpipmQp`.

    ``blocks`` holds every stage block of :data:`QP_FIELDS` that depends on ``(w, p)``
    (column-major), then ``A_0``; ``w_lin`` is ``w`` with ``X_0 = x0``. The layout holds the
    stage dimensions, the constant blocks (``const``, ``ints``), the offsets ``off[field][k]``
    into the buffer ``src[field]``, the solution offsets and the gather maps to ``w``/``lam_g``.
    """
    n, nx, s = tr.horizon, N_CTRL_STATE, tr.settings
    blk = nx + N_SOFT
    wb, pb = ca.SX.sym("w", tr.n_w), ca.SX.sym("p", tr.p.numel())
    w_lin = ca.SX(wb)
    w_lin[tr.idx_x[0].tolist()] = pb[:nx]
    lb = ca.SX.sym("lam_g", tr.n_g)  # multipliers of the exact Hessian (unused otherwise)
    jac = [tr.residual, ca.jacobian(tr.residual, tr.w), tr.g, ca.jacobian(tr.g, tr.w)]
    jac.append(ca.hessian(ca.dot(lb, tr.g), tr.w)[0] if exact else ca.SX(tr.n_w, tr.n_w))
    r, jr, gv, jg, hc = ca.Function("lin", [tr.w, tr.p, lb], jac)(w_lin, pb, lb)
    stage = np.full(tr.n_w, -1)  # every residual row must touch one stage's [X_k, U_k]
    for k in range(n + 1):
        stage[tr.idx_x[k]] = k
        stage[tr.idx_u[k] if k < n else []] = k
    rows, cols = (np.asarray(v) for v in jr.sparsity().get_triplet())
    if any(len(set(stage[cols[rows == i]])) > 1 for i in set(rows.tolist())):
        raise ValueError("HpipmQp: the residual couples stages (no stage-wise Hessian)")
    rows, cols = (np.asarray(v) for v in hc.sparsity().get_triplet())
    if len(rows) and (np.any(stage[rows] != stage[cols]) or np.any(stage[rows] < 0)):
        raise ValueError("HpipmQp: the constraint curvature couples stages or slacks")
    lay: dict = {"dims": [[] for _ in range(6)], "off": {}, "src": {}, "sol_off": {}}
    parts, const, ints = [], [np.zeros(8)], [np.zeros(1, dtype=np.intc)]
    maps: dict = {k: [] for k in ("dst_step", "src_step", "dst_s", "src_sa", "src_sb")}
    maps.update({k: [] for k in ("dst_pi", "src_pi", "dst_lo", "src_lo", "dst_hi", "src_hi")})
    sizes = {"blocks": 0, "const": 8, "ints": 1, "sol": 0}

    def put(field: str, k: int, value: ca.SX | np.ndarray, where: str = "blocks") -> None:
        if field not in lay["off"]:
            lay["off"][field], lay["src"][field] = [0] * (n + 1), where
        lay["off"][field][k] = sizes[where]
        if where == "blocks":
            value = ca.vec(ca.densify(value))
            parts.append(value)
        else:
            (const if where == "const" else ints).append(value)
        sizes[where] += value.numel() if where == "blocks" else value.size

    for k in range(n + 1):
        xk = tr.idx_x[k].tolist() if k >= 1 else []
        uk = tr.idx_u[k].tolist() if k < n else []
        bx = [i for i in range(nx) if k >= 1 and np.isfinite(tr.lbw[tr.idx_x[k][i]])]
        slack = [tr.idx_s[k][slot] for _, _, slot in ROW_PAIRS]  # NLP slack of each row
        soft = [row for row, i in enumerate(slack) if k >= 1 and ubw[i] > 0.0]
        if any(ubw[slack[row]] != np.inf for row in soft):
            raise ValueError("HpipmQp: a slack must be fixed to 0 or unbounded above")
        ng, ns, nb = (len(ROW_PAIRS) if k >= 1 else 0), len(soft), len(bx) + len(uk)
        for i, v in enumerate((len(xk), len(uk), len(bx), len(uk), ng, ns)):
            lay["dims"][i].append(v)
        if k < n:  # dynamics rows F(X_k, U_k) - X_{k+1} of block k
            gap = (nx + blk * k + np.arange(nx)).tolist()
            put("A", k, jg[gap, xk])
            put("B", k, jg[gap, uk])
            put("b", k, gv[gap])
            if k == 0:
                a0 = jg[gap, tr.idx_x[0].tolist()]
        ju, jx = jr[:, uk], jr[:, xk]
        nu_k, jk = len(uk), jr[:, uk + xk]  # stage block [R S; S' Q] of [dU_k, dX_k]
        hk = 2 * ca.mtimes(jk.T, jk) + hc[uk + xk, uk + xk] + eps * ca.SX.eye(nu_k + len(xk))
        put("Q", k, hk[nu_k:, nu_k:])
        put("S", k, hk[:nu_k, nu_k:])
        put("R", k, hk[:nu_k, :nu_k])
        put("q", k, 2 * ca.mtimes(jx.T, r))
        put("r", k, 2 * ca.mtimes(ju.T, r))
        ib = [xk[i] for i in bx]
        put("lbx", k, ca.DM(tr.lbw[ib]) - w_lin[ib])
        put("ubx", k, ca.DM(ubw[ib]) - w_lin[ib])
        put("lbu", k, ca.DM(tr.lbw[uk]) - w_lin[uk])
        put("ubu", k, ca.DM(ubw[uk]) - w_lin[uk])
        put("idxbx", k, np.array(bx, dtype=np.intc), "ints")
        put("idxbu", k, np.arange(len(uk), dtype=np.intc), "ints")
        put("D", k, np.zeros(ng * len(uk)), "const")
        if k >= 1:  # soft rows of stage k (NLP block k - 1) without their slack terms
            sr = (nx + blk * (k - 1) + nx + np.arange(N_SOFT)).tolist()
            sk = tr.idx_s[k].tolist()
            c = gv[sr] - ca.mtimes(jg[sr, sk], w_lin[sk])
            for a, b, _ in ROW_PAIRS:
                if not ca.simplify(jg[sr[a], xk] - jg[sr[b], xk]).is_zero():
                    raise ValueError("HpipmQp: paired soft rows differ in their state part")
            lg, ug = [], []
            for a, b, _ in ROW_PAIRS:  # a masked (infinite) side gets a finite dummy value
                lo, hi = tr.lbg[sr[a]], tr.ubg[sr[b]]
                ug.append(hi - c[b] if np.isfinite(hi) else lo - c[a] + 10.0)
                lg.append(lo - c[a] if np.isfinite(lo) else ug[-1] - 10.0)
            put("lg", k, ca.vertcat(*lg))
            put("ug", k, ca.vertcat(*ug))
            put("C", k, jg[[sr[a] for a, _, _ in ROW_PAIRS], xk])
            put("lg_mask", k, np.isfinite(tr.lbg[sr][[a for a, _, _ in ROW_PAIRS]]) * 1.0, "const")
            put("ug_mask", k, np.isfinite(tr.ubg[sr][[b for _, b, _ in ROW_PAIRS]]) * 1.0, "const")
            idxs = np.array([nb + row for row in soft], dtype=np.intc)
            rev = np.full(nb + ng, -1, dtype=np.intc)
            rev[idxs] = np.arange(ns, dtype=np.intc)
            put("idxs", k, idxs, "ints")
            put("idxs_rev", k, rev, "ints")
            for field, v in (("Zl", 2 * s.slack_quadratic), ("zl", s.slack_linear)):
                put(field, k, np.full(ns, float(v)), "const")
                put(field.replace("l", "u"), k, np.full(ns, float(v)), "const")
            put("ls", k, np.zeros(ns), "const")
            put("us", k, np.zeros(ns), "const")
        # solution buffer of stage k, and where its pieces go in w and lam_g
        o = lay["sol_off"]
        sol_sizes = (len(uk), len(xk), ns, ns, nx * (k < n), nb, nb, ng, ng, ns, ns)
        for f, m in zip(SOL_FIELDS, sol_sizes, strict=True):
            o.setdefault(f, [0] * (n + 1))[k] = sizes["sol"]
            sizes["sol"] += m
        maps["dst_step"] += uk + xk
        maps["src_step"] += list(range(o["u"][k], o["u"][k] + len(uk) + len(xk)))
        for j, row in enumerate(soft):
            a, b, slot = ROW_PAIRS[row]
            maps["dst_s"].append(tr.idx_s[k][slot])
            maps["src_sa"].append((o["ls"] if a != b else o["us"])[k] + j)
            maps["src_sb"].append(o["us"][k] + j)
        if k < n:
            maps["dst_pi"] += (nx + blk * k + np.arange(nx)).tolist()
            maps["src_pi"] += list(range(o["pi"][k], o["pi"][k] + nx))
        for row, (a, b, _) in enumerate(ROW_PAIRS if k >= 1 else ()):
            if a != b:
                maps["dst_lo"].append(nx + blk * (k - 1) + nx + a)
                maps["src_lo"].append(o["lam_lg"][k] + row)
            maps["dst_hi"].append(nx + blk * (k - 1) + nx + b)
            maps["src_hi"].append(o["lam_ug"][k] + row)
    lay["a0"] = sizes["blocks"]
    parts.append(ca.vec(ca.densify(a0)))  # read back row-major: A_0'
    blocks = ca.vertcat(*parts)
    ins, names = ([wb, pb, lb], ["w", "p", "lam_g"]) if exact else ([wb, pb], ["w", "p"])
    name = "nmpc_hpipm_qp_exact" if exact else "nmpc_hpipm_qp"
    fun = ca.Function(name, ins, [blocks, w_lin], names, ["blocks", "w_lin"])
    lay.update({k: np.array(v, dtype=int) for k, v in maps.items()})
    lay.update(const=np.concatenate(const), ints=np.concatenate(ints), sol_size=sizes["sol"])
    return fun, lay
