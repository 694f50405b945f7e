"""Small typed interfaces shared by the model, the loop, the guidance and every controller.

The simulation loop (:func:`sailnmpc.sim.loop.simulate`) calls, at every control sample::

    wind = wind_model.at(t)                      -> WindSample
    current = current_model.at(t)                -> CurrentSample (None: no current)
    ref = reference(t, state, wind, current)     -> Reference
    cmd = controller(t, state, ref, wind, current) -> Command

Every controller (open-loop, PID, linear MPC, NMPC) satisfies :class:`Controller`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from sailnmpc.core.status import SolveStatus, status_word


@dataclass(frozen=True)
class WindSample:
    """True wind at one instant: speed (m/s) and the direction it blows *from*
    (rad, clockwise from north, meteorological convention)."""

    speed_mps: float
    from_rad: float


@dataclass(frozen=True)
class CurrentSample:
    """Water current at one instant: its velocity over ground (m/s) towards north and east
    (the oceanographic convention: the direction the water flows *to*)."""

    north_mps: float = 0.0
    east_mps: float = 0.0

    @property
    def speed_mps(self) -> float:
        """Current speed (m/s)."""
        return math.hypot(self.north_mps, self.east_mps)

    def along(self, direction_rad: float) -> float:
        """Component (m/s) along ``direction_rad`` (clockwise from north)."""
        return self.north_mps * math.cos(direction_rad) + self.east_mps * math.sin(direction_rad)


@dataclass(frozen=True)
class WaveLoads:
    """First-order wave loads on the boat over one sample: sway force (N), roll and yaw
    moments (N m), body frame (:mod:`sailnmpc.environment.waves`)."""

    sway_n: float = 0.0
    roll_nm: float = 0.0
    yaw_nm: float = 0.0


@dataclass(frozen=True)
class Reference:
    """What the controller should achieve at this sample.

    ``u_mps`` is the desired surge speed u_d, ``psi_rad`` the desired heading psi_d
    (rad, clockwise from north; any branch, controllers wrap the error). The remaining fields
    are filled by trajectory guidance (paper Section 4) and logged; they are NaN otherwise.
    ``mode`` is 0 for set-points, 1 for LOS, 2 for the upwind zigzag; ``tack`` is the zigzag
    side sigma (+1 / -1, 0 outside zigzag). ``course_rad`` is the course psi_A of the path
    (x_e, y_e) refer to (rad, trajectory guidance; NaN otherwise): with it the errors of
    another position follow (:meth:`errors_at`).
    """

    u_mps: float
    psi_rad: float
    x_d_m: float = math.nan
    y_d_m: float = math.nan
    x_e_m: float = math.nan
    y_e_m: float = math.nan
    mode: int = 0
    tack: int = 0
    course_rad: float = math.nan

    def errors_at(self, dx_m: float, dy_m: float) -> tuple[float, float]:
        """``(x_e, y_e)`` (m) of a position ``(dx_m, dy_m)`` north / east of the one these
        errors were computed for (the path-frame rotation by ``course_rad``, spec 5.1)."""
        c, s = math.cos(self.course_rad), math.sin(self.course_rad)
        return self.x_e_m + c * dx_m + s * dy_m, self.y_e_m - s * dx_m + c * dy_m


@dataclass(frozen=True)
class Command:
    """Actuator-rate command for one sample plus solver diagnostics.

    ``rates_radps`` is ``[omega_s, omega_r]`` (rad/s), held over the sample (zero-order hold).
    ``status`` says whether the solve is usable (:class:`~sailnmpc.core.status.SolveStatus`);
    ``detail`` names the failed attempts of a :attr:`~SolveStatus.FALLBACK` (e.g.
    ``"maxiter+infeasible"``); :attr:`word` is what the log records.
    """

    rates_radps: np.ndarray
    status: SolveStatus = SolveStatus.OK
    solve_time_s: float = 0.0
    iterations: int = 0
    cost: float = math.nan
    detail: str = ""

    @property
    def word(self) -> str:
        """The logged status word, e.g. ``"ok"`` or ``"fallback:maxiter+infeasible"``."""
        return status_word(self.status, self.detail)


@runtime_checkable
class Controller(Protocol):
    """A feedback law from the measured state to actuator rates."""

    def reset(self) -> None:
        """Forget all internal state (warm starts, integrators) before a new run."""

    def __call__(
        self,
        t: float,
        state: np.ndarray,
        ref: Reference,
        wind: WindSample,
        current: CurrentSample | None = None,
    ) -> Command:
        """Return the command for the sample starting at ``t`` (s) from the 10-entry state
        (``u, v`` relative to the water, ``x, y`` over ground) and the current (None: none)."""


@runtime_checkable
class ReferenceSource(Protocol):
    """Set-point schedule or trajectory guidance."""

    def reset(self) -> None:
        """Forget internal state (zigzag latch, tack side...)."""

    def __call__(
        self, t: float, state: np.ndarray, wind: WindSample, current: CurrentSample | None = None
    ) -> Reference:
        """Return the reference for the sample starting at ``t`` (current None: none)."""


def rate_towards(target: float, current: float, rate_max: float, dt: float) -> float:
    """Rate (rad/s) that moves ``current`` to ``target`` within one sample, limited to
    ``+-rate_max``: how angle-commanding controllers (open loop, PID) drive the actuators."""
    return float(np.clip((target - current) / dt, -rate_max, rate_max))
