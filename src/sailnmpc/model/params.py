"""Boat parameters (paper Table A1) and motion constraints (paper Table 1).

All values are SI units and radians. Degrees appear only in scenario files, which are
converted on load (see :mod:`sailnmpc.scenarios.schema`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal

from sailnmpc.core.settings import setting


@dataclass(frozen=True)
class BoatParams:
    """Parameters of the 4-DOF sailboat model (paper Appendix A, Table A1; spec section 2.8).

    Positions are body-frame coordinates (x forward, y starboard, z down, origin at the
    centre of gravity), so points above the CG have ``z < 0``. Added-mass derivatives use
    Fossen's sign (negative).
    """

    mass_kg: float = 230.0
    gm_t_m: float = 0.32
    sail_area_m2: float = 1.6
    rudder_area_m2: float = 0.048
    keel_area_m2: float = 0.127
    sail_x_m: float = 0.56
    sail_y_m: float = 0.0
    sail_z_m: float = -1.65
    rudder_x_m: float = -1.6
    rudder_y_m: float = 0.0
    rudder_z_m: float = -0.08
    keel_x_m: float = -0.09
    keel_y_m: float = 0.0
    keel_z_m: float = -0.25
    hull_x_m: float = 0.11
    hull_y_m: float = 0.0
    hull_z_m: float = -0.2
    mast_x_m: float = 0.29
    yaw_damping: float = 100.0
    roll_damping_linear: float = 117.72
    roll_damping_cubic: float = 10.93
    sail_coeff: float = 1.8
    rudder_coeff: float = 2.2
    keel_coeff: float = 1.5
    resistance_p1: float = 0.09721
    resistance_p2: float = 3.041
    resistance_correction: float = 6.23
    rho_air_kgpm3: float = 1.2
    rho_water_kgpm3: float = 1025.0
    gravity_mps2: float = 9.81
    inertia_xx_kgm2: float = 832.50
    inertia_zz_kgm2: float = 44.92
    added_mass_x_kg: float = -23.00
    added_mass_y_kg: float = -117.01
    added_inertia_roll_kgm2: float = -11.74
    added_inertia_yaw_kgm2: float = -172.91
    smoothing_mps: float = 1e-3

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, int | float) or not math.isfinite(value):
                raise ValueError(f"boat.{f.name}: expected a finite number, got {value!r}")
        positive = (
            "mass_kg",
            "sail_area_m2",
            "rudder_area_m2",
            "keel_area_m2",
            "rho_air_kgpm3",
            "rho_water_kgpm3",
            "gravity_mps2",
            "inertia_xx_kgm2",
            "inertia_zz_kgm2",
            "smoothing_mps",
        )
        for name in positive:
            if getattr(self, name) <= 0.0:
                raise ValueError(f"boat.{name}: must be > 0, got {getattr(self, name)!r}")
        nonnegative = (
            "gm_t_m",
            "yaw_damping",
            "roll_damping_linear",
            "roll_damping_cubic",
            "sail_coeff",
            "rudder_coeff",
            "keel_coeff",
            "resistance_p1",
            "resistance_p2",
            "resistance_correction",
        )
        for name in nonnegative:
            if getattr(self, name) < 0.0:
                raise ValueError(f"boat.{name}: must be >= 0, got {getattr(self, name)!r}")
        if self.mass_kg - self.added_mass_x_kg <= 0 or self.mass_kg - self.added_mass_y_kg <= 0:
            raise ValueError("boat.added_mass_x_kg/added_mass_y_kg: m - X_udot must be > 0")
        if self.inertia_xx_kgm2 - self.added_inertia_roll_kgm2 <= 0:
            raise ValueError("boat.added_inertia_roll_kgm2: I_xx - K_pdot must be > 0")
        if self.inertia_zz_kgm2 - self.added_inertia_yaw_kgm2 <= 0:
            raise ValueError("boat.added_inertia_yaw_kgm2: I_zz - N_rdot must be > 0")

    def replace(self, **overrides: float) -> BoatParams:
        """Return a copy with some fields overridden (unknown names raise ``ValueError``)."""
        names = {f.name for f in dataclasses.fields(self)}
        for key in overrides:
            if key not in names:
                raise ValueError(f"boat.{key}: unknown boat parameter")
        return dataclasses.replace(self, **overrides)


def seagull() -> BoatParams:
    """The "Seagull" unmanned sailboat of the paper (Table A1)."""
    return BoatParams()


BOAT_PRESETS = {"seagull": seagull}


@dataclass(frozen=True)
class Limits:
    """Motion constraints of paper Table 1 (radians, m/s, rad/s).

    ``no_go_half_rad`` is half of the no-go zone width psi_zone (spec [A2]): a heading is
    sailable iff ``|wrap(psi - psi_tw)| >= no_go_half_rad``.
    """

    u_min_mps: float = setting(0.0, ge=0.0)
    u_max_mps: float = setting(3.0, gt=0.0)
    roll_max_rad: float = setting(math.radians(25.0), gt=0.0, le=math.pi / 2)
    no_go_half_rad: float = setting(math.radians(45.0), ge=0.0, lt=math.pi / 2)
    sail_max_rad: float = setting(math.radians(90.0), gt=0.0, le=math.pi / 2)
    rudder_max_rad: float = setting(math.radians(30.0), gt=0.0, le=math.radians(60.0))
    sail_rate_max_radps: float = setting(math.radians(10.0), gt=0.0)
    rudder_rate_max_radps: float = setting(math.radians(10.0), gt=0.0)

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, int | float) or not math.isfinite(value) or value < 0.0:
                raise ValueError(f"limits.{f.name}: expected a finite value >= 0, got {value!r}")
        if self.u_max_mps <= self.u_min_mps:
            raise ValueError("limits.u_max_mps: must exceed u_min_mps")


#: shortest plant integration step (s) a scenario may ask for (with the limit on the steps per
#: sample in :mod:`sailnmpc.scenarios.bounds`, it keeps a typo from hours of compilation)
MIN_INTERNAL_STEP_S = 1e-4


@dataclass(frozen=True)
class PlantConfig:
    """Integration settings: control sample ``sample_time_s`` (s), RK4 sub-step (s), and
    the integrator (``"rk4"`` or ``"euler"``); ``capsize_rad``: the |roll| (rad) beyond which
    the boat has capsized, where the simulation stops (the 4-DOF model says nothing about a
    capsized boat)."""

    sample_time_s: float = 0.1
    internal_step_s: float = setting(0.01, ge=MIN_INTERNAL_STEP_S)
    method: Literal["rk4", "euler"] = "rk4"
    capsize_rad: float = setting(math.radians(60.0), gt=0.0, le=math.pi)

    def __post_init__(self) -> None:
        if not self.sample_time_s > 0:
            raise ValueError("scenario.sample_time_s: must be > 0")
        if not self.internal_step_s > 0:
            raise ValueError("plant.internal_step_s: must be > 0")
        if self.method not in ("rk4", "euler"):
            raise ValueError("plant.method: expected 'rk4' or 'euler'")
        if not 0.0 < self.capsize_rad <= math.pi:
            raise ValueError("plant.capsize_deg: expected 0 < angle <= 180 deg")
