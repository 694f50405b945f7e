"""PID baseline: two independent loops (paper Section 5.1.1, Table 2; spec 7.2).

* Heading loop: ``delta_r_cmd = K_psi e_psi + K_i int(e_psi) + K_d de_psi/dt`` with
  ``e_psi = wrap(psi_d - psi)``, saturated to the rudder range and slewed at the rate limit.
* Speed loop on the sail. With the paper's gain (1e-4 rad per m/s) a *direct* sail angle
  stays near 0 and stalls the boat ([A23]), which contradicts Table 3. The default is
  therefore the sheet semantics of Xiao-Jouffroy: the speed loop sets the sheet bound
  ``bar_delta_s = sat_[0, pi/2](pi/2 + K_u e_u + ...)`` and the sail takes the apparent-wind
  angle clipped to it, ``delta_s = clip(alpha_aw, -bar, bar)``, slewed at the rate limit.
  ``sail_mode = "direct"`` applies ``delta_s_cmd = K_u e_u + ...`` instead.
"""

from __future__ import annotations

import math

import numpy as np

from sailnmpc.control.settings import PidGains
from sailnmpc.core.angles import wrap_angle
from sailnmpc.core.state import S
from sailnmpc.core.types import Command, CurrentSample, Reference, WindSample, rate_towards
from sailnmpc.model.dynamics import NumpyMath, apparent_wind
from sailnmpc.model.params import BoatParams, Limits


class PidController:
    """Two independent PID loops producing actuator rates (see module docstring)."""

    def __init__(
        self, gains: PidGains, boat: BoatParams, limits: Limits, sample_time_s: float
    ) -> None:
        self.gains = gains
        self._boat = boat
        self._limits = limits
        self._dt = sample_time_s
        self.reset()

    def reset(self) -> None:
        self._int_u = 0.0
        self._int_psi = 0.0
        self._prev_eu: float | None = None
        self._prev_epsi: float | None = None

    def _pid(
        self, e: float, prev: float | None, integral: float, kp: float, ki: float, kd: float
    ) -> float:
        de = 0.0 if prev is None else (e - prev) / self._dt
        return kp * e + ki * integral + kd * de

    def __call__(
        self,
        t: float,
        state: np.ndarray,
        ref: Reference,
        wind: WindSample,
        current: CurrentSample | None = None,
    ) -> Command:
        g, lim, dt = self.gains, self._limits, self._dt
        e_u = ref.u_mps - state[S.U]
        e_psi = wrap_angle(ref.psi_rad - state[S.PSI])
        self._int_u += e_u * dt
        self._int_psi += e_psi * dt
        rudder = self._pid(
            e_psi, self._prev_epsi, self._int_psi, g.kp_heading, g.ki_heading, g.kd_heading
        )
        speed_term = self._pid(e_u, self._prev_eu, self._int_u, g.kp_speed, g.ki_speed, g.kd_speed)
        self._prev_eu, self._prev_epsi = e_u, e_psi
        rudder = float(np.clip(rudder, -lim.rudder_max_rad, lim.rudder_max_rad))
        if g.sail_mode == "sheet":
            bound = float(np.clip(0.5 * math.pi + speed_term, 0.0, lim.sail_max_rad))
            nu = (state[S.U], state[S.V], state[S.P], state[S.R])
            cur = None if current is None else (current.north_mps, current.east_mps)
            a_x, a_y = apparent_wind(
                NumpyMath,
                nu,
                state[S.PHI],
                state[S.PSI],
                wind.speed_mps,
                wind.from_rad,
                self._boat,
                cur,
            )
            sail = float(np.clip(math.atan2(a_y, a_x), -bound, bound))
        else:
            sail = float(np.clip(speed_term, -lim.sail_max_rad, lim.sail_max_rad))
        rates = np.array(
            [
                rate_towards(sail, state[S.DS], lim.sail_rate_max_radps, dt),
                rate_towards(rudder, state[S.DR], lim.rudder_rate_max_radps, dt),
            ]
        )
        return Command(rates)
