"""The result of one NMPC solve and the IPOPT back-end (the reference).

A back-end is built once (spec 4.4) over a
:class:`~sailnmpc.control.nmpc.transcription.Transcription` and then called every sample
with the parameter vector ``p`` and a warm start (:class:`NmpcSolver`). The back-ends are
:class:`IpoptSolver` (CasADi ``nlpsol`` + IPOPT, as in the paper's MATLAB + CasADi setup)
and :class:`~sailnmpc.control.nmpc.rti.RtiSolver`; the controller picks one from its
:class:`~sailnmpc.control.nmpc.options.SolverOptions`
(:func:`sailnmpc.control.nmpc.controller.make_solver`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Protocol

import casadi as ca
import numpy as np

from sailnmpc.control.nmpc.options import IpoptOptions
from sailnmpc.control.nmpc.transcription import Transcription
from sailnmpc.core.status import SolveStatus

#: IPOPT return_status -> status (anything else is FAILED)
_IPOPT_STATUS = {
    "Solve_Succeeded": SolveStatus.OK,
    "Solved_To_Acceptable_Level": SolveStatus.ACCEPTABLE,
    "Maximum_Iterations_Exceeded": SolveStatus.MAXITER,
    "Maximum_CpuTime_Exceeded": SolveStatus.MAXTIME,
    "Maximum_WallTime_Exceeded": SolveStatus.MAXTIME,
    "Infeasible_Problem_Detected": SolveStatus.INFEASIBLE,
    "Restoration_Failed": SolveStatus.RESTORATION,
    "Search_Direction_Becomes_Too_Small": SolveStatus.TINYSTEP,
    "Error_In_Step_Computation": SolveStatus.STEPERROR,
    "Invalid_Number_Detected": SolveStatus.NAN,
}


@dataclass
class SolveResult:
    """Outcome of one solve.

    Attributes
    ----------
    w : numpy.ndarray
        Primal solution (the last iterate on failure).
    status : SolveStatus
        ``OK`` on success, ``ACCEPTABLE`` for IPOPT's acceptable-level termination,
        ``RESCUED`` for a real-time step replaced by IPOPT (all usable), otherwise the
        failure (``MAXITER``, ``INFEASIBLE``, ``QPFAIL``, ``FAILED``...).
    iterations : int
        Solver iterations.
    solve_time_s : float
        Wall time of the solver call (``time.perf_counter``), s.
    cost : float
        Objective J at ``w`` (Eq. 5 plus slack penalty).
    lam_g, lam_x : numpy.ndarray
        Constraint and bound multipliers (for multiplier warm starts).
    path : str
        Real-time back-end: ``"rti"`` (QP step accepted), ``"ipopt"`` (rescued by IPOPT) or
        ``"none"``; ``"ipopt"`` for IPOPT itself.
    defect : float
        Real-time back-end: largest dynamics gap ``|F(X_k, U_k) - X_{k+1}|_inf`` of ``w``
        (mixed SI units); NaN otherwise.
    """

    w: np.ndarray
    status: SolveStatus
    iterations: int
    solve_time_s: float
    cost: float
    lam_g: np.ndarray = field(default_factory=lambda: np.zeros(0))
    lam_x: np.ndarray = field(default_factory=lambda: np.zeros(0))
    path: str = "ipopt"
    defect: float = math.nan

    @property
    def success(self) -> bool:
        """True when ``w`` is a usable solution."""
        return self.status.usable


class NmpcSolver(Protocol):
    """What the controller needs from a back-end."""

    def solve(
        self,
        p: np.ndarray,
        w0: np.ndarray,
        lam_g0: np.ndarray | None = None,
        lam_x0: np.ndarray | None = None,
        soft: bool = False,
    ) -> SolveResult:
        """Solve the NLP for parameters ``p`` from the initial guess ``w0``; ``soft=True``
        relaxes every soft constraint (bounds ``Transcription.ubw_soft``)."""


class IpoptSolver:
    """CasADi ``nlpsol`` with IPOPT over the transcription, built once.

    The NLP is expanded to SX (``expand=True``). Options are tuned for repeated warm-started
    solves of a small NLP (about 400 variables for N_p = 30): no output, exact Hessian,
    ``mu_strategy = adaptive``, and a ``warm_start_init_point`` that reuses the shifted
    multipliers when they are supplied.

    Parameters
    ----------
    tr : Transcription
        The NLP pieces.
    options : IpoptOptions
        ``max_iter``, ``tol`` and whether the previous (shifted) multipliers are passed with
        IPOPT's warm-start init point.
    """

    def __init__(self, tr: Transcription, options: IpoptOptions | None = None) -> None:
        opt = IpoptOptions() if options is None else options
        self.tr = tr
        self.options = opt
        self.warm_start_multipliers = warm_start_multipliers = opt.warm_start_multipliers
        ipopt = {
            "print_level": 0,
            "sb": "yes",
            "max_iter": int(opt.max_iter),
            "tol": float(opt.tol),
            "acceptable_tol": 1e3 * float(opt.tol),
            "acceptable_iter": 5,
            "mu_strategy": "adaptive",
            "linear_solver": "mumps",
        }
        if warm_start_multipliers:
            ipopt.update(
                {
                    "warm_start_init_point": "yes",
                    "warm_start_bound_push": 1e-6,
                    "warm_start_mult_bound_push": 1e-6,
                    "mu_init": 1e-4,
                }
            )
        opts: dict[str, Any] = {"expand": True, "print_time": False, "ipopt": ipopt}
        nlp = {"x": tr.w, "p": tr.p, "f": tr.objective, "g": tr.g}
        self._solver = ca.nlpsol("nmpc_ipopt", "ipopt", nlp, opts)
        self._lbw, self._ubw = ca.DM(tr.lbw), ca.DM(tr.ubw)
        self._ubw_soft = ca.DM(tr.ubw_soft)
        self._lbg, self._ubg = ca.DM(tr.lbg), ca.DM(tr.ubg)

    def solve(
        self,
        p: np.ndarray,
        w0: np.ndarray,
        lam_g0: np.ndarray | None = None,
        lam_x0: np.ndarray | None = None,
        soft: bool = False,
    ) -> SolveResult:
        """One IPOPT solve; never raises on solver failure (a failure status instead).

        ``soft=True`` uses the fully soft bounds ``Transcription.ubw_soft`` (spec [A12]).
        """
        ubw = self.tr.ubw_soft if soft else self.tr.ubw
        w0 = np.clip(np.asarray(w0, dtype=float), self.tr.lbw, ubw)
        args: dict[str, Any] = {
            "x0": w0,
            "p": np.asarray(p, dtype=float),
            "lbx": self._lbw,
            "ubx": self._ubw_soft if soft else self._ubw,
            "lbg": self._lbg,
            "ubg": self._ubg,
        }
        if self.warm_start_multipliers and lam_g0 is not None and lam_x0 is not None:
            args["lam_g0"] = lam_g0
            args["lam_x0"] = lam_x0
        t0 = time.perf_counter()
        try:
            sol = self._solver(**args)
            error = False
        except RuntimeError:  # e.g. NaN in function evaluation at the initial point
            sol, error = None, True
        elapsed = time.perf_counter() - t0
        stats = self._solver.stats()
        iters = int(stats.get("iter_count", 0) or 0)
        if error or sol is None:
            return SolveResult(w0, SolveStatus.FAILED, iters, elapsed, math.nan)
        word = _IPOPT_STATUS.get(str(stats.get("return_status", "")), SolveStatus.FAILED)
        w = np.asarray(sol["x"]).ravel()
        if not np.all(np.isfinite(w)):
            word = SolveStatus.NAN
        return SolveResult(
            w=w,
            status=word,
            iterations=iters,
            solve_time_s=elapsed,
            cost=float(sol["f"]),
            lam_g=np.asarray(sol["lam_g"]).ravel(),
            lam_x=np.asarray(sol["lam_x"]).ravel(),
        )
