"""Turn a validated :class:`~sailnmpc.scenarios.schema.Scenario` into a runnable Setup.

This is the only place where degrees from files become radians.
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from sailnmpc.control.settings import PidGains
from sailnmpc.core.state import N_SIM_STATE, S
from sailnmpc.core.types import Controller, CurrentSample, Reference, ReferenceSource, WindSample
from sailnmpc.environment.current import CurrentModel
from sailnmpc.environment.wind import ConstantWind, CsvWind, PaperVariableWind, WindModel
from sailnmpc.model.params import BoatParams, Limits, PlantConfig
from sailnmpc.model.plant import Plant
from sailnmpc.scenarios import bounds, schema, sea_schema, sections
from sailnmpc.sensing.suite import Sensing
from sailnmpc.sim.loop import Setup


def boat_params(section: Any) -> BoatParams:
    """Boat preset with the scenario's overrides applied."""
    try:
        return bounds.boat_of(section)
    except ValueError as err:
        raise schema.ScenarioError(str(err)) from None


def limits(section: schema.LimitsSection) -> Limits:
    """Table 1 limits in SI/rad."""
    try:
        return sections.build(Limits, section)
    except ValueError as err:
        raise schema.ScenarioError(str(err)) from None


def initial_state(section: schema.InitialSection) -> np.ndarray:
    """The 10-entry simulation state from the ``[initial]`` table."""
    x = np.zeros(N_SIM_STATE)
    r = math.radians
    x[S.U], x[S.V] = section.u_mps, section.v_mps
    x[S.P], x[S.R] = r(section.roll_rate_degps), r(section.yaw_rate_degps)
    x[S.PHI], x[S.PSI] = r(section.roll_deg), r(section.heading_deg)
    x[S.X], x[S.Y] = section.x_m, section.y_m
    x[S.DS], x[S.DR] = r(section.sail_deg), r(section.rudder_deg)
    return x


def wind_model(scen: schema.Scenario, base_dir: Path) -> WindModel:
    """The wind model of the ``[wind]`` table (seed: ``wind.seed`` or ``scenario.seed``)."""
    w = scen.wind
    if isinstance(w, schema.ConstantWindSection):
        return ConstantWind(w.speed_mps, math.radians(w.from_deg))
    if isinstance(w, schema.PaperWindSection):
        return PaperVariableWind(
            seed=scen.scenario.seed if w.seed is None else w.seed,
            speed_mps=w.speed_mps,
            from_rad=math.radians(w.from_deg),
            sample_time_s=scen.scenario.sample_time_s,
            sine_amplitude_mps=w.sine_amplitude_mps,
            sine_frequency_hz=w.sine_frequency_hz,
            speed_noise_mps=w.speed_noise_mps,
            direction_noise_rad=math.radians(w.direction_noise_deg),
        )
    path = Path(w.file)
    if not path.is_absolute():
        path = base_dir / path
    try:
        return CsvWind(path, bounds.MAX_WIND_SPEED_MPS)
    except ValueError as err:
        raise schema.ScenarioError(str(err)) from None


class _FixedReference:
    """Reference for open-loop runs: nothing to track (NaN set-points)."""

    def reset(self) -> None:
        """Stateless."""

    def __call__(
        self, t: float, state: np.ndarray, wind: WindSample, current: CurrentSample | None = None
    ) -> Reference:
        return Reference(math.nan, math.nan)


def reference_source(
    scen: schema.Scenario,
    boat: BoatParams,
    lim: Limits,
    wind: WindModel,
    current: CurrentModel | None = None,
) -> ReferenceSource:
    """Set-point schedule or trajectory guidance of the ``[reference]`` table (``wind`` and
    ``current``: the run's models, whose means decide what the boat can reach)."""
    ref = scen.reference
    if ref is None:
        return _FixedReference()
    from sailnmpc.scenarios.guidance_build import (
        mission_guidance,
        setpoint_schedule,
        trajectory_guidance,
    )

    if isinstance(ref, schema.SetpointsSection):
        return setpoint_schedule(scen, ref, lim, wind)
    if isinstance(ref, schema.WaypointsSection | schema.StationSection):
        return mission_guidance(scen, ref, boat, lim)
    return trajectory_guidance(scen, ref, boat, lim, wind, current)


def controller(section: Any, scen: schema.Scenario, boat: BoatParams, lim: Limits) -> Controller:
    """The controller of a ``[controller]`` table (or one of ``[compare].controllers``)."""
    dt = scen.scenario.sample_time_s
    if isinstance(section, schema.OpenLoopSection):
        from sailnmpc.control.openloop import OpenLoopController

        if section.schedule:
            sched = [
                (e.t_s, math.radians(e.sail_deg), math.radians(e.rudder_deg))
                for e in section.schedule
            ]
        else:
            sched = [(0.0, math.radians(section.sail_deg), math.radians(section.rudder_deg))]
        return OpenLoopController(sched, lim, dt)
    if isinstance(section, schema.PidSection):
        from sailnmpc.control.pid import PidController

        return PidController(sections.build(PidGains, section), boat, lim, dt)
    if isinstance(section, schema.NmpcSection):
        from sailnmpc.scenarios.controller_build import nmpc_controller

        return nmpc_controller(section, boat, lim, dt)
    from sailnmpc.scenarios.controller_build import mpc_controller

    return mpc_controller(section, boat, lim, dt)


def build_setup(
    scen: schema.Scenario,
    base_dir: Path = Path("."),
    controller_section: Any | None = None,
    controller_boat: BoatParams | None = None,
    agent_driven: bool = False,
) -> Setup:
    """Everything :func:`sailnmpc.sim.loop.simulate` needs, built once.

    ``controller_section`` replaces the scenario's ``[controller]`` (used by ``compare``);
    ``controller_boat`` gives the controller a different boat model than the plant
    (model-mismatch studies); ``agent_driven`` builds no controller (``Setup.controller``
    None: an agent acts, :mod:`sailnmpc.envs`).
    """
    boat = boat_params(scen.boat)
    lim = limits(scen.limits)
    try:
        plant = Plant(
            boat,
            lim,
            sections.build(PlantConfig, scen.plant, sample_time_s=scen.scenario.sample_time_s),
        )
    except ValueError as err:
        raise schema.ScenarioError(str(err)) from None
    ctrl_boat = controller_boat or boat
    section = controller_section or scen.controller
    wind = wind_model(scen, base_dir)
    x0 = initial_state(scen.initial)
    try:
        current = sea_schema.current_model(scen.current, base_dir)
    except ValueError as err:
        raise schema.ScenarioError(str(err)) from None
    waves = sea_schema.wave_model(scen.waves, scen.scenario.seed, boat.gravity_mps2)
    return Setup(
        plant=plant,
        wind=wind,
        reference=reference_source(scen, ctrl_boat, lim, wind, current),
        controller=None if agent_driven else controller(section, scen, ctrl_boat, lim),
        duration_s=scen.scenario.duration_s,
        initial_state=x0,
        current=current,
        waves=waves,
        sensing=sensing(scen, boat, ctrl_boat, x0),
    )


def sensing(
    scen: schema.Scenario, real_boat: BoatParams, model_boat: BoatParams, x0: np.ndarray
) -> Sensing | None:
    """The sensors and estimators of the ``[sensors]`` table (None without one); the noise
    seed is ``sensors.seed`` or ``scenario.seed``."""
    if scen.sensors is None:
        return None
    from sailnmpc.sensing.settings import SensorSettings
    from sailnmpc.sensing.suite import build_sensing

    settings = sections.build(SensorSettings, scen.sensors)
    seed = scen.scenario.seed if settings.seed is None else settings.seed
    dt = scen.scenario.sample_time_s
    return build_sensing(settings, real_boat, model_boat, dt, x0, seed)


def shipped_scenarios() -> dict[str, Path]:
    """Names and paths of the scenarios shipped with the package."""
    root = resources.files("sailnmpc.scenarios")
    found: dict[str, Path] = {}
    for sub in ("paper", "examples"):
        folder = Path(str(root.joinpath(sub)))
        if folder.is_dir():
            for p in sorted(folder.glob("*.toml")):
                found[p.stem] = p
    return found


def resolve_scenario(name_or_path: str) -> Path:
    """A scenario file path from a path or a shipped scenario's name.

    An existing file wins; otherwise a shipped name, so that a folder of the same name in
    the current directory (``out``-style results, say) does not hide a shipped scenario.
    """
    path = Path(name_or_path)
    if path.is_file():
        return path
    shipped = shipped_scenarios()
    if path.suffix != ".toml" and name_or_path in shipped:
        return shipped[name_or_path]
    if path.suffix == ".toml" or path.exists():
        raise schema.ScenarioError(f"{name_or_path}: no such scenario file")
    names = ", ".join(sorted(shipped)) or "(none)"
    raise schema.ScenarioError(f"{name_or_path}: unknown scenario name; shipped: {names}")


def load_scenario(name_or_path: str | Path) -> tuple[schema.Scenario, Path]:
    """Load and validate a scenario by path or shipped name; returns it and its folder."""
    path = resolve_scenario(str(name_or_path))
    return schema.load_scenario_file(path), path.parent
