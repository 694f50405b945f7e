"""Settings of the baseline controllers (paper Table 2; spec 7): plain frozen dataclasses, SI
units and radians, light to import (the schema builds its ``[controller]`` tables from them,
:mod:`sailnmpc.scenarios.sections`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from sailnmpc.core.settings import setting
from sailnmpc.core.state import N_CTRL_STATE, N_INPUT


@dataclass(frozen=True)
class PidGains:
    """Gains of the two loops (paper Table 2): speed in rad per m/s, heading in rad/rad."""

    kp_speed: float = 1e-4
    ki_speed: float = 0.0
    kd_speed: float = 0.0
    kp_heading: float = 0.6
    ki_heading: float = 0.0
    kd_heading: float = 0.0
    sail_mode: Literal["sheet", "direct"] = "sheet"

    def __post_init__(self) -> None:
        if self.sail_mode not in ("sheet", "direct"):
            raise ValueError("controller.sail_mode: expected 'sheet' or 'direct'")


@dataclass(frozen=True)
class MpcSettings:
    """Linear-MPC tuning (SI units, rad).

    Parameters
    ----------
    horizon : int
        Prediction horizon N (paper: 30).
    sample_time_s : float
        Discretisation step T (s).
    P, Q, R : tuple of float
        Diagonal weights of Eq. (5) (defaults: paper Table 2 MPC,
        P = diag(25, 10, 0, 0, 5, 10, 0, 10), Q = diag(0, 1e-4),
        R = diag(5, 0, 0, 0, 0, 10, 0, 10)).
    slack_linear, slack_quadratic : float
        Exact-penalty weights rho1, rho2 of the soft u and phi bounds (spec [A12]).
    qp_solver : {"qpoases", "osqp"}
        The QP solver (CasADi ``conic`` plugins).
    """

    horizon: int = setting(30, ge=1, le=500)
    sample_time_s: float = 0.1
    P: tuple[float, ...] = setting(
        (25.0, 10.0, 0.0, 0.0, 5.0, 10.0, 0.0, 10.0), length=N_CTRL_STATE, item_ge=0.0
    )
    Q: tuple[float, ...] = setting((0.0, 1e-4), length=N_INPUT, item_ge=0.0)
    R: tuple[float, ...] = setting(
        (5.0, 0.0, 0.0, 0.0, 0.0, 10.0, 0.0, 10.0), length=N_CTRL_STATE, item_ge=0.0
    )
    slack_linear: float = setting(10.0, ge=0.0)
    slack_quadratic: float = setting(1e3, gt=0.0)
    qp_solver: Literal["qpoases", "osqp"] = "qpoases"

    def __post_init__(self) -> None:
        if not isinstance(self.horizon, int) or self.horizon < 1:
            raise ValueError(f"controller.horizon: must be an integer >= 1, got {self.horizon!r}")
        if not self.sample_time_s > 0:
            raise ValueError("controller.sample_time_s: must be > 0")
        for name, n in (("P", N_CTRL_STATE), ("Q", N_INPUT), ("R", N_CTRL_STATE)):
            vals = tuple(float(v) for v in getattr(self, name))
            if len(vals) != n or any(not math.isfinite(v) or v < 0 for v in vals):
                raise ValueError(f"controller.{name}: expected {n} finite weights >= 0")
            object.__setattr__(self, name, vals)
        if self.slack_linear < 0 or self.slack_quadratic <= 0:
            raise ValueError("controller.slack_*: need slack_linear >= 0, slack_quadratic > 0")
        if self.qp_solver not in ("qpoases", "osqp"):
            raise ValueError("controller.qp_solver: expected 'qpoases' or 'osqp'")
