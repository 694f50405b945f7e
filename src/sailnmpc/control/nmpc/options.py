"""Typed configuration of the NMPC solvers (apart from the problem, :mod:`~.problem`).

:class:`SolverOptions` chooses the back-end and carries the options of every solver it may
use: :class:`RtiOptions` (real-time iteration, :mod:`~.rti`), :class:`IpoptOptions` (the
reference, also the RTI's rescue) and :class:`HpipmOptions` (the interior-point QP solver of
the RTI, :mod:`~.hpipm_qp`). Every field is reachable from a scenario file
(``[controller.solver]``, ``[controller.solver.rti]``, ``.ipopt``, ``.hpipm``; radians appear
there in degrees) and validated once, by the schema generated from these declarations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

from sailnmpc.core.settings import setting


class Backend(StrEnum):
    """NLP solver: CasADi + IPOPT to convergence (the paper's setup, the reference) or the
    real-time iteration of :mod:`~.rti`."""

    IPOPT = "ipopt"
    RTI = "rti"


class Hessian(StrEnum):
    """Hessian of the RTI's QP: Gauss-Newton ``2 J_r' J_r``, or the exact Hessian of the
    Lagrangian (indefinite stage blocks made positive definite in compiled C,
    :class:`Convexification`, :mod:`~.convexify`)."""

    GAUSS_NEWTON = "gauss-newton"
    EXACT = "exact"


class Convexification(StrEnum):
    """How the exact Hessian's indefinite stage blocks are made positive definite
    (:mod:`~.convexify`): the modified Cholesky factorisation of Gill, Murray and Wright
    (a diagonal shift, one pivoted factorisation per block), or eigenvalue clipping
    ``V diag(max(lambda, margin)) V'`` (the nearest matrix, an eigen-decomposition per block)."""

    MODIFIED_CHOLESKY = "modified-cholesky"
    EIGEN_CLIP = "eigen-clip"


class QpSolver(StrEnum):
    """QP solver of the RTI: HPIPM driven directly (:mod:`~.hpipm_qp`), HPIPM through CasADi's
    ``conic``, or another ``conic`` plugin (:mod:`~.conic_qp`; for comparison, slower)."""

    HPIPM = "hpipm"
    CONIC_HPIPM = "conic-hpipm"
    QRQP = "qrqp"
    OSQP = "osqp"
    QPOASES = "qpoases"
    PIQP = "piqp"
    PROXQP = "proxqp"
    DAQP = "daqp"
    HIGHS = "highs"


class Fallback(StrEnum):
    """What replaces a rejected RTI step: ``ipopt``, one IPOPT solve on the fully soft retry
    (spec [A12]) only; ``ipopt-always``, also on the primary problem; ``none``, never."""

    IPOPT = "ipopt"
    IPOPT_ALWAYS = "ipopt-always"
    NONE = "none"


class HpipmMode(StrEnum):
    """HPIPM's option preset (``enum hpipm_mode``)."""

    SPEED_ABS = "speed_abs"
    SPEED = "speed"
    BALANCE = "balance"
    ROBUST = "robust"


@dataclass(frozen=True)
class IpoptOptions:
    """IPOPT (:class:`~.solvers.IpoptSolver`).

    Parameters
    ----------
    max_iter : int
        IPOPT ``max_iter``.
    tol : float
        IPOPT ``tol`` (``acceptable_tol`` is ``1e3 * tol``).
    warm_start_multipliers : bool
        Also warm-start the multipliers (IPOPT ``warm_start_init_point``). Fewer iterations
        on average (median 3 instead of 6 in Scenario 1) but rare long solves. The RTI's
        rescue starts without multipliers and so without this.
    """

    max_iter: int = setting(150, ge=1)
    tol: float = setting(1e-8, gt=0.0)
    warm_start_multipliers: bool = setting(False)


@dataclass(frozen=True)
class HpipmOptions:
    """HPIPM's interior-point options (:class:`~.hpipm_qp.HpipmQp`; the direct driver only).

    ``mode`` is applied first, then every option below that is set; None keeps the preset's
    value. Names are those of HPIPM's ``d_ocp_qp_ipm_arg_set_<name>``.

    Parameters
    ----------
    mode : HpipmMode
        Preset.
    mu0 : float
        Initial complementarity of a cold start (units of the cost).
    tol_comp : float
        Exit tolerance on the mean complementarity (the only exit test of ``speed_abs``).
        5e-6 rather than 1e-5: at 1e-5 the first turn of the paper scenario grazes the hard
        roll bound and needs the soft retry.
    iter_max : int
        IPM iteration cap.
    warm_start : bool
        Start each IPM from the previous solution of the same QP (HPIPM ``warm_start = 2``);
        after a failed QP, and the first time, cold (``mu0``).
    tol_stat, tol_eq, tol_ineq, tol_dual_gap, alpha_min, reg_prim, lam_min, t_min : float
        Further tolerances, the minimal step length, the primal regularisation and the
        floors of the multipliers and slacks.
    pred_corr, cond_pred_corr, ric_alg, split_step, t0_init, comp_dual_sol_eq, comp_res_exit
        Integer switches (0 / 1) of the IPM.
    """

    mode: HpipmMode = setting(HpipmMode.SPEED_ABS)
    mu0: float = setting(1.0, gt=0.0)
    tol_comp: float = setting(5e-6, gt=0.0)
    iter_max: int = setting(40, ge=1)
    warm_start: bool = setting(True)
    tol_stat: float | None = setting(None, gt=0.0)
    tol_eq: float | None = setting(None, gt=0.0)
    tol_ineq: float | None = setting(None, gt=0.0)
    tol_dual_gap: float | None = setting(None, gt=0.0)
    alpha_min: float | None = setting(None, gt=0.0, le=1.0)
    reg_prim: float | None = setting(None, ge=0.0)
    lam_min: float | None = setting(None, ge=0.0)
    t_min: float | None = setting(None, ge=0.0)
    pred_corr: int | None = setting(None, ge=0, le=1)
    cond_pred_corr: int | None = setting(None, ge=0, le=1)
    ric_alg: int | None = setting(None, ge=0, le=1)
    split_step: int | None = setting(None, ge=0, le=1)
    t0_init: int | None = setting(None, ge=0, le=1)
    comp_dual_sol_eq: int | None = setting(None, ge=0, le=1)
    comp_res_exit: int | None = setting(None, ge=0, le=1)

    def ipm_args(self) -> dict[str, float]:
        """The options set after the preset (``warm_start`` apart: the driver sets it)."""
        skip = ("mode", "warm_start")
        names = [f for f in self.__dataclass_fields__ if f not in skip]
        return {f: getattr(self, f) for f in names if getattr(self, f) is not None}


@dataclass(frozen=True)
class RtiOptions:
    """The real-time iteration (:class:`~.rti.RtiSolver`).

    Parameters
    ----------
    hessian : Hessian
        Gauss-Newton ignores the curvature of the sail force in the sail angle: where the
        optimum is the thrust maximum (close-hauled, paper-comb leg 2; a set-point speed
        beyond the polar) its iterates cycle and it settles off IPOPT's speed; the exact
        Hessian sails as IPOPT does and needs ``qp_solver = hpipm``. Gauss-Newton stays the
        default: with the exact Hessian (as with IPOPT) paper-comb misses the paper's leg-3
        maximum (README, "Exact Hessian at real-time speed").
    convexification : Convexification
        How the exact Hessian's indefinite stage blocks are made positive definite (unused
        with Gauss-Newton): the modified Cholesky factorisation (one pivoted factorisation
        per block) or eigenvalue clipping (an eigen-decomposition per block); see
        :mod:`~.convexify`.
    qp_solver : QpSolver
        The QP solver.
    iterations : int
        SQP iterations per warm-started sample (1 = pure RTI).
    cold_iterations : int
        Iteration cap without a warm start (first sample, after a failed sample) or after a
        reference jump.
    regularization : float
        ``eps`` of the proximal term ``eps |dz|^2 / 2`` (dimensionless); it vanishes at a
        fixed point, so it does not bias the converged solution.
    step_tol : float
        Cold-start iterations stop once ``|dw|_inf`` is below this (SI units, rad).
    warm_step_tol : float
        A warm-started sample stops before ``iterations`` once a step ``|dw|_inf`` is below
        this (SI, rad); 0 always makes ``iterations`` iterations.
    defect_tol : float
        A warm-started sample takes one more iteration while the largest dynamics gap
        ``|F(X_k, U_k) - X_{k+1}|_inf`` after the step exceeds this (mixed SI units).
    defect_fail : float
        A final step with a larger gap is rejected (fallback).
    ref_jump_psi_rad, ref_jump_u_mps : float
        Changes of ``psi_ref`` (rad) / ``u_d`` (m/s) between samples treated like a cold start.
    fallback : Fallback
        What replaces a rejected step (a rejected primary step with ``ipopt`` returns
        ``qpfail`` at once: a hard-roll QP that fails is nearly always infeasible).
    codegen : bool
        Compile the QP-data Functions to C (cached by :func:`sailnmpc.codegen.compiled`).
    """

    hessian: Hessian = setting(Hessian.GAUSS_NEWTON)
    convexification: Convexification = setting(Convexification.MODIFIED_CHOLESKY)
    qp_solver: QpSolver = setting(QpSolver.HPIPM)
    iterations: int = setting(1, ge=1, le=20)
    cold_iterations: int = setting(10, ge=1)
    regularization: float = setting(1e-6, ge=0.0)
    step_tol: float = setting(1e-6, ge=0.0)
    warm_step_tol: float = setting(0.0, ge=0.0)
    defect_tol: float = setting(1e-2, ge=0.0)
    defect_fail: float = setting(0.5, gt=0.0)
    ref_jump_psi_rad: float = setting(math.radians(20.0), ge=0.0)
    ref_jump_u_mps: float = setting(0.3, ge=0.0)
    fallback: Fallback = setting(Fallback.IPOPT)
    codegen: bool = setting(True)

    def __post_init__(self) -> None:
        kinds: tuple[tuple[str, type[StrEnum]], ...] = (
            ("hessian", Hessian),
            ("convexification", Convexification),
            ("qp_solver", QpSolver),
            ("fallback", Fallback),
        )
        for name, kind in kinds:
            object.__setattr__(self, name, kind(getattr(self, name)))
        if self.hessian is Hessian.EXACT and self.qp_solver is not QpSolver.HPIPM:
            raise ValueError("hessian = 'exact' needs qp_solver = 'hpipm'")


@dataclass(frozen=True)
class SolverOptions:
    """How the NMPC problem is solved: the back-end and the options of each solver."""

    backend: Backend = setting(Backend.RTI)
    rti: RtiOptions = setting(RtiOptions())
    ipopt: IpoptOptions = setting(IpoptOptions())
    hpipm: HpipmOptions = setting(HpipmOptions())

    def __post_init__(self) -> None:
        object.__setattr__(self, "backend", Backend(self.backend))

    @classmethod
    def named(cls, name: str) -> SolverOptions:
        """The options of a short back-end name (:data:`SHORT_NAMES`)."""
        fields = short_name_fields(name)
        return cls(backend=Backend(fields["backend"]), rti=RtiOptions(**fields.get("rti", {})))

    @property
    def name(self) -> str:
        """Short name of the back-end (``"ipopt"``, ``"rti"`` or ``"rti-exact"``)."""
        if self.backend is Backend.RTI and self.rti.hessian is Hessian.EXACT:
            return "rti-exact"
        return self.backend.value


#: short back-end names (``controller.solver = "rti"``): ``rti-exact`` is the RTI with the
#: exact Hessian
SHORT_NAMES = ("ipopt", "rti", "rti-exact")


def short_name_fields(name: str) -> dict:
    """The ``[controller.solver]`` table a short name stands for (a new dict).

    Raises
    ------
    ValueError
        If ``name`` is not one of :data:`SHORT_NAMES`.
    """
    if name not in SHORT_NAMES:
        raise ValueError(f"expected one of {', '.join(SHORT_NAMES)} or a table")
    if name == "rti-exact":
        return {"backend": "rti", "rti": {"hessian": "exact"}}
    return {"backend": name}
