"""NMPC solver back-ends over a :class:`~sailnmpc.control.nmpc.transcription.Transcription`.

A back-end is built once (spec 4.4) and then called every sample with the parameter vector
``p`` and a warm start. Back-ends are registered by name in :func:`make_solver`; only
``"ipopt"`` (CasADi ``nlpsol`` + IPOPT, as in the paper's MATLAB + CasADi setup, the
reference), ``"rti"`` (real-time iteration with the Gauss-Newton Hessian, HPIPM; the
default) and ``"rti-exact"`` (the same with the exact Hessian of the Lagrangian), see
:mod:`~.rti`.
Other names can be added to :data:`_REGISTRY` without touching the transcription.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import casadi as ca
import numpy as np

from sailnmpc.control.nmpc.transcription import Transcription

#: IPOPT return_status -> short status word (anything else becomes "failed")
_IPOPT_STATUS = {
    "Solve_Succeeded": "ok",
    "Solved_To_Acceptable_Level": "acceptable",
    "Maximum_Iterations_Exceeded": "maxiter",
    "Maximum_CpuTime_Exceeded": "maxtime",
    "Maximum_WallTime_Exceeded": "maxtime",
    "Infeasible_Problem_Detected": "infeasible",
    "Restoration_Failed": "restoration",
    "Search_Direction_Becomes_Too_Small": "tinystep",
    "Error_In_Step_Computation": "steperror",
    "Invalid_Number_Detected": "nan",
}
#: status words whose iterate is a usable (locally optimal) solution
SUCCESS_WORDS = frozenset({"ok", "acceptable", "fallback-ipopt"})


@dataclass
class SolveResult:
    """Outcome of one solve.

    Attributes
    ----------
    w : numpy.ndarray
        Primal solution (the last iterate on failure).
    status : str
        ``"ok"`` on success, ``"acceptable"`` for IPOPT's acceptable-level termination (also a
        usable solution), otherwise a short word (``"maxiter"``, ``"infeasible"``,
        ``"failed"``...).
    iterations : int
        Solver iterations.
    solve_time_s : float
        Wall time of the solver call (``time.perf_counter``), s.
    cost : float
        Objective J at ``w`` (Eq. 5 plus slack penalty).
    lam_g, lam_x : numpy.ndarray
        Constraint and bound multipliers (for multiplier warm starts).
    """

    w: np.ndarray
    status: str
    iterations: int
    solve_time_s: float
    cost: float
    lam_g: np.ndarray = field(default_factory=lambda: np.zeros(0))
    lam_x: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def success(self) -> bool:
        """True when ``w`` is a usable solution."""
        return self.status in SUCCESS_WORDS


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
    max_iter : int
        IPOPT ``max_iter``.
    tol : float
        IPOPT ``tol`` (``acceptable_tol`` is ``1e3 * tol``).
    warm_start_multipliers : bool
        Pass the previous (shifted) multipliers and enable IPOPT's warm-start init point.
    extra_options : dict or None
        Additional IPOPT options (override the defaults).
    """

    def __init__(
        self,
        tr: Transcription,
        max_iter: int = 150,
        tol: float = 1e-8,
        warm_start_multipliers: bool = False,
        extra_options: dict | None = None,
    ) -> None:
        self.tr = tr
        self.warm_start_multipliers = warm_start_multipliers
        ipopt = {
            "print_level": 0,
            "sb": "yes",
            "max_iter": int(max_iter),
            "tol": float(tol),
            "acceptable_tol": 1e3 * float(tol),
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
        if extra_options:
            ipopt.update(extra_options)
        opts = {"expand": True, "print_time": False, "ipopt": ipopt}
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
        """One IPOPT solve; never raises on solver failure (status word instead).

        ``soft=True`` uses the fully soft bounds ``Transcription.ubw_soft`` (spec [A12]).
        """
        ubw = self.tr.ubw_soft if soft else self.tr.ubw
        w0 = np.clip(np.asarray(w0, dtype=float), self.tr.lbw, ubw)
        args = {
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
            return SolveResult(w0, "failed", iters, elapsed, math.nan)
        word = _IPOPT_STATUS.get(str(stats.get("return_status", "")), "failed")
        w = np.asarray(sol["x"]).ravel()
        if not np.all(np.isfinite(w)):
            word = "nan"
        return SolveResult(
            w=w,
            status=word,
            iterations=iters,
            solve_time_s=elapsed,
            cost=float(sol["f"]),
            lam_g=np.asarray(sol["lam_g"]).ravel(),
            lam_x=np.asarray(sol["lam_x"]).ravel(),
        )


def _make_ipopt(tr: Transcription) -> NmpcSolver:
    s = tr.settings
    return IpoptSolver(
        tr, max_iter=s.max_iter, tol=s.tol, warm_start_multipliers=s.warm_start_multipliers
    )


def _make_rti(tr: Transcription) -> NmpcSolver:
    from sailnmpc.control.nmpc.rti import RtiSolver  # rti imports this module

    return RtiSolver(tr, max_iter=tr.settings.rti_iterations, hessian="gauss-newton")


def _make_rti_exact(tr: Transcription) -> NmpcSolver:
    from sailnmpc.control.nmpc.rti import RtiSolver

    return RtiSolver(tr, max_iter=tr.settings.rti_iterations, hessian="exact")


_REGISTRY: dict[str, Callable[[Transcription], NmpcSolver]] = {
    "ipopt": _make_ipopt,
    "rti": _make_rti,
    "rti-exact": _make_rti_exact,
}


def available_solvers() -> tuple[str, ...]:
    """Names accepted by :func:`make_solver`."""
    return tuple(sorted(_REGISTRY))


def make_solver(name: str, tr: Transcription) -> NmpcSolver:
    """Build the back-end ``name`` for the transcription ``tr``.

    Raises
    ------
    ValueError
        If ``name`` is not a registered back-end (message names ``controller.solver``).
    """
    try:
        factory = _REGISTRY[name]
    except KeyError:
        raise ValueError(
            f"controller.solver: unknown NMPC solver {name!r}; expected one of "
            f"{', '.join(available_solvers())}"
        ) from None
    return factory(tr)
