"""Nonlinear MPC for joint speed and heading control (paper Section 3.2; spec 4).

:class:`NmpcProblem` is the optimal-control problem and :class:`SolverOptions` how it is
solved (back-end, Hessian, QP solver, fallback, iterations, tolerances);
:class:`Transcription` turns the problem into the multiple-shooting NLP, built once;
:mod:`~sailnmpc.control.nmpc.solvers` and :mod:`~sailnmpc.control.nmpc.rti` hold the
back-ends; :class:`NmpcController` is the closed-loop controller.
"""

from sailnmpc.control.nmpc.controller import NmpcController, make_solver, nogo_active
from sailnmpc.control.nmpc.options import (
    Backend,
    Fallback,
    Hessian,
    HpipmMode,
    HpipmOptions,
    IpoptOptions,
    QpSolver,
    RtiOptions,
    SolverOptions,
)
from sailnmpc.control.nmpc.problem import (
    Integrator,
    NlpParameters,
    NmpcProblem,
    NogoResume,
    Param,
)
from sailnmpc.control.nmpc.solvers import IpoptSolver, SolveResult
from sailnmpc.control.nmpc.transcription import Transcription

__all__ = [
    "Backend",
    "Fallback",
    "Hessian",
    "HpipmMode",
    "HpipmOptions",
    "Integrator",
    "IpoptOptions",
    "IpoptSolver",
    "NlpParameters",
    "NmpcController",
    "NmpcProblem",
    "NogoResume",
    "Param",
    "QpSolver",
    "RtiOptions",
    "SolveResult",
    "SolverOptions",
    "Transcription",
    "make_solver",
    "nogo_active",
]
