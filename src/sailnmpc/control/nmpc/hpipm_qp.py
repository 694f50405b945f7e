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

All memory is created once. Per QP: one compiled CasADi Function (:mod:`sailnmpc.codegen`;
assembled stage by stage over a typed layout in :mod:`~.hpipm_layout`) writes every block,
in HPIPM's column-major layout, into the buffer whose pointers were given once to
``d_ocp_qp_set_all``; then ``set_all``, ``ipm_solve``, ``sol_get_all``, status and
iteration count (5 C calls). Each IPM starts from the previous solution of the same QP (in
the closed loop's steady state one IPM iteration then suffices). Signatures: the HPIPM
headers shipped with CasADi (``casadi/include/hpipm_d_ocp_qp*.h``, HPIPM 0.1.x).
"""

from __future__ import annotations

import ctypes
import os
from typing import Any

import casadi as ca
import numpy as np

from sailnmpc.codegen import BufferedFunction, compiled
from sailnmpc.control.nmpc.convexify import StageBlocks
from sailnmpc.control.nmpc.hpipm_layout import DIM_NAMES, QP_FIELDS, SOL_FIELDS, Buf, qp_data
from sailnmpc.control.nmpc.options import Convexification, HpipmOptions, RtiOptions
from sailnmpc.control.nmpc.transcription import Transcription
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
    options : HpipmOptions
        The IPM options: the ``mode`` preset, then ``mu0``, ``tol_comp``, ``iter_max`` and
        every other option that is set; ``warm_start`` starts each IPM from the previous
        solution of this QP (HPIPM ``warm_start = 2``: its primal steps, multipliers and
        constraint slacks, the latter two floored at 0.1); after a failed QP, and the first
        time, cold (``mu0``).
    exact_hessian : bool
        Add the constraint curvature ``sum_i lam_i d2 g_i`` to the Gauss-Newton stage blocks
        (the exact Hessian of the Lagrangian, multipliers passed to :meth:`step`), made
        positive definite stage by stage (:class:`~.convexify.StageBlocks`, margin ``eps``).
        Sets ``comp_dual_sol_eq`` (unless given) so that the dynamics multipliers
        are computed.
    convexification : Convexification, optional
        How (modified Cholesky or eigenvalue clipping); None: the default of
        :class:`~.options.RtiOptions`.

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
        options: HpipmOptions | None = None,
        exact_hessian: bool = False,
        convexification: Convexification | None = None,
    ) -> None:
        opt = HpipmOptions() if options is None else options
        self.ubw = np.asarray(ubw, dtype=float).copy()
        fun, lay = qp_data(tr, self.ubw, eps, exact_hessian)
        self.data = BufferedFunction(compiled(fun) if codegen else fun)
        self._lay, n = lay, tr.horizon
        self._keep: list[object] = []  # the memory HPIPM points into, kept alive
        self.clipped = 0  # stages whose block the last step clipped
        self._blocks = (
            StageBlocks(
                lay.off,
                lay.dims["nu"],
                lay.dims["nx"],
                max(eps, 1e-9),
                method=convexification or RtiOptions().convexification,
            )
            if exact_hessian
            else None
        )
        ipm = opt.ipm_args()
        if exact_hessian:
            ipm = {"comp_dual_sol_eq": 1, **ipm}
        lib = self._lib = load_hpipm()
        dims = [np.asarray(lay.dims[name], dtype=np.intc) for name in DIM_NAMES]
        self._keep += dims
        dim = self._struct("d_ocp_qp_dim", [n], n)
        lib.d_ocp_qp_dim_set_all(*[a.ctypes.data for a in dims], dim)
        qp = self._struct("d_ocp_qp", [dim], dim)
        sol = self._struct("d_ocp_qp_sol", [dim], dim)
        args = []
        for warm in (0, 2 if opt.warm_start else 0):  # cold and warm-start options
            arg = self._struct("d_ocp_qp_ipm_arg", [dim], dim)
            lib.d_ocp_qp_ipm_arg_set_default(MODES[opt.mode.value], arg)
            for name, value in {**ipm, "warm_start": warm}.items():
                c_val = _INT(int(value)) if ARG_SETTERS[name] else ctypes.c_double(value)
                getattr(lib, f"d_ocp_qp_ipm_arg_set_{name}")(ctypes.addressof(c_val), arg)
            args.append(arg)
        ws = self._struct("d_ocp_qp_ipm_ws", [dim, args[0]], dim, args[0])
        bufs = {Buf.BLOCKS: self.data.outputs[0], Buf.CONST: lay.const, Buf.INTS: lay.ints}
        self._set_args: list[ctypes.Array[Any] | int]
        self._set_args = [self._ptrs(bufs[lay.buf[f]], lay.off[f]) for f in QP_FIELDS]
        self._set_args.append(qp)
        for k in range(1, n + 1):  # masks (infinite sides); set_all leaves them alone
            for name in ("lg_mask", "ug_mask"):
                ptr = lay.const.ctypes.data + 8 * lay.off[name][k]
                getattr(lib, f"d_ocp_qp_set_{name}")(k, ptr, qp)
        self.sol = np.zeros(lay.sol_size)
        self._get_args = [sol] + [self._ptrs(self.sol, lay.sol_off[f]) for f in SOL_FIELDS]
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
        w_new[lay.step.dst] += sol[lay.step.src]
        w_new[lay.slack.dst] = np.maximum(sol[lay.slack.src], sol[lay.slack_b.src])
        status = self._status.value
        ok = status == 0 and self.clipped >= 0 and bool(np.isfinite(w_new).all())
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
        lam[lay.pi.dst] = sol[lay.pi.src]
        lam[lay.lam_lo.dst] = -sol[lay.lam_lo.src]
        lam[lay.lam_hi.dst] = sol[lay.lam_hi.src]
        a0t = self.data.outputs[0][lay.a0 : lay.a0 + nx * nx].reshape(nx, nx)  # A_0'
        lam[:nx] = -a0t @ lam[lay.pi.dst[:nx]]
        return lam
