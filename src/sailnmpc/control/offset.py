"""Offset-free speed tracking: an integral correction of the speed reference.

Not in the paper (a documented deviation). With the paper's cost (Eq. 4: speed weight 5,
roll weight 5, roll reference 0) the optimum of the NMPC at a close-hauled set-point is
*not* u = u_d: giving up a little speed removes some heel, so the closed loop settles
about 0.03 m/s slow at psi_d = 50 deg (measured on paper-variable-wind, phase 3). This
wrapper adds the classic outer integral loop of offset-free MPC on the reference::

    u_ref = u_d + c,   c <- clip(c + k_i T (u_d - u), -c_max, c_max)

integrating only near steady state (``|u_d - u| < band``) so transients do not wind it
up, and resetting ``c`` when the set-point jumps. ``k_i = 0`` disables it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from sailnmpc.core.settings import setting
from sailnmpc.core.state import S
from sailnmpc.core.types import Command, Controller, CurrentSample, Reference, WindSample


@dataclasses.dataclass(frozen=True)
class SpeedIntegral:
    """Gain ``k_i`` (1/s; 0 disables the correction, the paper's loop), correction bound
    ``c_max`` (m/s), integration band (m/s) and the set-point jump (m/s) that resets the
    correction."""

    gain_per_s: float = setting(0.1, ge=0.0)
    max_correction_mps: float = setting(0.15, ge=0.0)
    band_mps: float = setting(0.1, gt=0.0)
    reset_jump_mps: float = setting(0.05, ge=0.0)


class OffsetFreeSpeed:
    """Wraps a controller; feeds it ``u_d + c`` instead of ``u_d`` (see module docstring)."""

    def __init__(self, inner: Controller, settings: SpeedIntegral, sample_time_s: float) -> None:
        self.inner = inner
        self.settings = settings
        self._dt = sample_time_s
        self.reset()

    def reset(self) -> None:
        self.correction_mps = 0.0
        self._last_ud = math.nan
        self.inner.reset()

    def __getattr__(self, name: str):  # noqa: ANN204 - delegate diagnostics (last_plan, ...)
        return getattr(self.inner, name)

    def __call__(
        self,
        t: float,
        state: np.ndarray,
        ref: Reference,
        wind: WindSample,
        current: CurrentSample | None = None,
    ) -> Command:
        s = self.settings
        u_d = ref.u_mps
        if math.isfinite(u_d):
            if not abs(u_d - self._last_ud) <= s.reset_jump_mps:
                self.correction_mps = 0.0
            self._last_ud = u_d
            err = u_d - float(state[S.U])
            if abs(err) < s.band_mps:
                c = self.correction_mps + s.gain_per_s * self._dt * err
                self.correction_mps = min(max(c, -s.max_correction_mps), s.max_correction_mps)
            ref = dataclasses.replace(ref, u_mps=u_d + self.correction_mps)
        return self.inner(t, state, ref, wind, current)
