"""The NMPC optimal-control problem, apart from any solver (paper Section 3.2; spec 4.1-4.3).

:class:`NmpcProblem` holds what the NLP *is* (horizon, sample time, the weights of Eq. 5, the
integrator, the constraint softening and the no-go rule); how it is solved is
:class:`~sailnmpc.control.nmpc.options.SolverOptions` (as acados separates ``AcadosOcp`` from
its solver options). :class:`NlpParameters` names the entries of the parameter vector ``p``
that carries the per-sample values into the NLP built once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum, StrEnum

import numpy as np

from sailnmpc.core.settings import setting
from sailnmpc.core.state import N_CTRL_STATE

#: paper Table 4 / 8 stage-state weights P of Eq. (5) (spec 4.2)
PAPER_P = (5.0, 0.0, 0.0, 0.0, 5.0, 16.0, 0.0, 0.0)
#: the default P: Table 4 plus the yaw-rate weight P[3] = 200 (a deviation: with the paper's 0
#: every tack overshoots the new heading by 40-50 deg; ``[scenario] preset = "paper"``: PAPER_P)
DEFAULT_P = (5.0, 0.0, 0.0, 200.0, 5.0, 16.0, 0.0, 0.0)
#: paper Table 4 / 8 input-rate weights Q
PAPER_Q = (0.0, 1e-4)


class Integrator(StrEnum):
    """Prediction step: the paper's explicit Euler (Section 3.2.3) or one RK4 step."""

    EULER = "euler"
    RK4 = "rk4"


class NogoResume(StrEnum):
    """When the no-go constraint comes back after a tack (spec [A13]): once the heading has
    left the zone (``outside``) or as soon as the bow crosses the wind (``crossing``, [A13]
    as written; see :func:`sailnmpc.control.nmpc.controller.nogo_active`)."""

    OUTSIDE = "outside"
    CROSSING = "crossing"


@dataclass(frozen=True)
class NmpcProblem:
    """The NMPC problem of Eq. (4)-(6) (SI units, rad).

    Parameters
    ----------
    horizon : int
        Prediction (and control) horizon N_p (paper: 30).
    sample_time_s : float
        Discretisation step T (s) of the prediction model (the scenario's sample time).
    P, Q : tuple of float
        Diagonals of the stage-state and input-rate weights of Eq. (5) (paper Table 4; P
        with the yaw-rate weight of :data:`DEFAULT_P`).
    R : tuple of float or None
        Diagonal of the terminal weight; None takes ``P`` (paper Table 4: R = P).
    integrator : Integrator
        The prediction step (:func:`~.transcription.discrete_step`).
    slack_linear, slack_quadratic : float
        Exact-penalty weights rho1, rho2 of the soft constraints (spec [A12]).
    no_go_half_rad : float or None
        Half-width of the no-go zone (rad); None takes ``Limits.no_go_half_rad``.
    roll_hard_from_stage : int
        The roll bound |phi_k| <= 25 deg is hard (its slack is bounded to 0) for stages
        ``k >= roll_hard_from_stage`` and soft before. Stages 1 and 2 must stay soft: with
        the Euler model phi_1 and phi_2 are fixed by x0 alone, so a small plant overshoot
        would make them infeasible. ``horizon + 1`` gives the spec's fully soft bound
        ([A12]); a failed primary solve is retried with that bound. Default 3: with the soft
        bound and rho1 = 10 the initial turn of Scenario 1 heels to 27-31 deg.
    nogo_resume : NogoResume
        When the no-go constraint comes back after a tack.
    start_ease_roll_max_rad : float
        Start-up ease (not in the paper; 0 turns it off). On the first solve, with the wing
        across the apparent wind (more than 60 deg from it) and not to leeward, the default
        warm start (zero rates) leads the NMPC to ease the wing to *windward*, which heels
        least in the first seconds (the boat drifts sideways and unloads) but leaves the wing
        on the side that does not drive, caught at the windward stop (the sail-side trap);
        the first solve is then warm-started with the wing eased to leeward at its full rate
        instead, if that guess's predicted |roll| stays within this bound (rad). Beam-on at
        12 m/s that heels to 46 instead of 42 deg but joins a beam-reach leg at once; at
        16 m/s the leeward ease would capsize and the bound keeps the windward one.
    """

    horizon: int = setting(30, ge=1, le=500)
    sample_time_s: float = setting(0.1, gt=0.0)
    P: tuple[float, ...] = setting(DEFAULT_P, length=N_CTRL_STATE, item_ge=0.0)
    Q: tuple[float, ...] = setting(PAPER_Q, length=2, item_ge=0.0)
    R: tuple[float, ...] | None = setting(None, length=N_CTRL_STATE, item_ge=0.0)
    integrator: Integrator = setting(Integrator.EULER)
    slack_linear: float = setting(10.0, ge=0.0)
    slack_quadratic: float = setting(1e3, gt=0.0)
    no_go_half_rad: float | None = setting(None, ge=0.0, lt=1.5707963267948966)
    roll_hard_from_stage: int = setting(3, ge=1)
    nogo_resume: NogoResume = setting(NogoResume.OUTSIDE)
    start_ease_roll_max_rad: float = setting(math.radians(50.0), ge=0.0, le=math.pi / 2)

    def __post_init__(self) -> None:
        for name in ("P", "Q", "R"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, tuple(float(v) for v in value))
        if self.R is None:
            object.__setattr__(self, "R", self.P)
        object.__setattr__(self, "integrator", Integrator(self.integrator))
        object.__setattr__(self, "nogo_resume", NogoResume(self.nogo_resume))


class Param(IntEnum):
    """Indices of the scalar entries of the NLP parameter vector ``p`` (after ``x0``)."""

    U_D = N_CTRL_STATE  #: desired surge speed u_d (m/s)
    PSI_REF = N_CTRL_STATE + 1  #: heading reference, unwrapped near x0's psi (rad, [A11])
    WIND_SPEED = N_CTRL_STATE + 2  #: true wind speed (m/s), frozen over the horizon (4.1)
    WIND_FROM = N_CTRL_STATE + 3  #: direction the true wind blows from (rad)
    NOGO_ON = N_CTRL_STATE + 4  #: 1 when the no-go constraint applies, 0 in a tack ([A13])
    #: sqrt(w), w the weight of the sail pull w / N sum_k (delta_s_k - sail_pull_to)^2 (not in
    #: the paper: :mod:`~sailnmpc.control.nmpc.sailside`; 0 gives Eq. 5). The root, so that
    #: the residual is linear in it: a sqrt(w) inside the NLP has an infinite derivative at
    #: w = 0, and IPOPT's parametric multipliers came out NaN on every solve.
    SAIL_PULL_ROOT_WEIGHT = N_CTRL_STATE + 5
    SAIL_PULL_TO = N_CTRL_STATE + 6  #: the sail angle it pulls to (rad)
    #: the current's velocity over ground (m/s, towards north / east), frozen over the horizon
    #: like the wind; it enters the model through the apparent wind (0: no current)
    CURRENT_NORTH = N_CTRL_STATE + 7
    CURRENT_EAST = N_CTRL_STATE + 8


#: the measured 8-state x0 = [u, v, p, r, phi, psi, delta_s, delta_r] at the start of ``p``
X0 = slice(0, N_CTRL_STATE)
#: length of ``p``
N_PARAM = N_CTRL_STATE + len(Param)
#: names of the entries of ``p``
PARAM_NAMES = (
    *(f"x0_{n}" for n in ("u", "v", "p", "r", "phi", "psi", "delta_s", "delta_r")),
    *(m.name.lower() for m in Param),
)


@dataclass(frozen=True)
class NlpParameters:
    """The per-sample values of the NLP, packed into ``p`` by :meth:`pack` (SI, rad).

    Attributes
    ----------
    x0 : numpy.ndarray
        Measured 8-state (see :data:`X0`).
    u_d, psi_ref, wind_speed, wind_from, nogo_on, sail_pull_root_weight, sail_pull_to : float
        See :class:`Param` (no sail pull by default).
    current_north, current_east : float
        See :class:`Param` (no current by default).
    """

    x0: np.ndarray
    u_d: float
    psi_ref: float
    wind_speed: float
    wind_from: float
    nogo_on: float
    sail_pull_root_weight: float = 0.0
    sail_pull_to: float = 0.0
    current_north: float = 0.0
    current_east: float = 0.0

    def pack(self) -> np.ndarray:
        """The parameter vector ``p`` (length :data:`N_PARAM`)."""
        x0 = np.asarray(self.x0, dtype=float).ravel()
        if x0.shape != (N_CTRL_STATE,):
            raise ValueError(f"x0: expected {N_CTRL_STATE} entries, got {x0.shape}")
        p = np.empty(N_PARAM)
        p[X0] = x0
        p[Param.U_D], p[Param.PSI_REF] = self.u_d, self.psi_ref
        p[Param.WIND_SPEED], p[Param.WIND_FROM] = self.wind_speed, self.wind_from
        p[Param.NOGO_ON] = self.nogo_on
        p[Param.SAIL_PULL_ROOT_WEIGHT] = self.sail_pull_root_weight
        p[Param.SAIL_PULL_TO] = self.sail_pull_to
        p[Param.CURRENT_NORTH], p[Param.CURRENT_EAST] = self.current_north, self.current_east
        return p

    @classmethod
    def unpack(cls, p: np.ndarray) -> NlpParameters:
        """The named values of a parameter vector ``p``."""
        p = np.asarray(p, dtype=float).ravel()
        if p.shape != (N_PARAM,):
            raise ValueError(f"p: expected {N_PARAM} entries, got {p.shape}")
        return cls(
            x0=p[X0].copy(),
            u_d=float(p[Param.U_D]),
            psi_ref=float(p[Param.PSI_REF]),
            wind_speed=float(p[Param.WIND_SPEED]),
            wind_from=float(p[Param.WIND_FROM]),
            nogo_on=float(p[Param.NOGO_ON]),
            sail_pull_root_weight=float(p[Param.SAIL_PULL_ROOT_WEIGHT]),
            sail_pull_to=float(p[Param.SAIL_PULL_TO]),
            current_north=float(p[Param.CURRENT_NORTH]),
            current_east=float(p[Param.CURRENT_EAST]),
        )
