"""Nonlinear MPC for joint speed and heading control (paper Section 3.2; spec 4).

:class:`NmpcSettings` and :class:`Transcription` define the multiple-shooting NLP, built once;
:mod:`~sailnmpc.control.nmpc.solvers` holds the back-ends (``"ipopt"``);
:class:`NmpcController` is the closed-loop controller.
"""

from sailnmpc.control.nmpc.controller import NmpcController, nogo_active
from sailnmpc.control.nmpc.solvers import IpoptSolver, SolveResult, available_solvers, make_solver
from sailnmpc.control.nmpc.transcription import NmpcSettings, Transcription

__all__ = [
    "IpoptSolver",
    "NmpcController",
    "NmpcSettings",
    "SolveResult",
    "Transcription",
    "available_solvers",
    "make_solver",
    "nogo_active",
]
