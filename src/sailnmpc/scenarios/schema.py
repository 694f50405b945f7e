"""Scenario schema: the TOML files people edit (degrees there, SI/radians everywhere else).

Strict: an unknown key, a wrong type (``true`` where a number belongs, ``1.5`` where an
integer belongs), a non-finite or out-of-range value is an error naming the field, and so is
a size beyond the limits below (they keep a typo from asking for petabytes or hours of
compilation). :func:`load_scenario` turns any such problem into :class:`ScenarioError`, whose
message is one line: ``FILE: FIELD: what was expected``.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    Field,
    ValidationError,
    create_model,
    field_validator,
    model_validator,
)

from sailnmpc.control.nmpc.options import SolverOptions, short_name_fields
from sailnmpc.control.nmpc.problem import NmpcProblem
from sailnmpc.control.nmpc.sailside_settings import SailSideSettings
from sailnmpc.control.offset import SpeedIntegral
from sailnmpc.control.settings import MpcSettings, PidGains
from sailnmpc.core.textfile import read_text
from sailnmpc.guidance.los import GuidanceParams
from sailnmpc.model.params import BoatParams, Limits, PlantConfig
from sailnmpc.scenarios.bounds import (
    MIN_SAMPLE_TIME_S,
    SafeName,
    WindSpeed,
    check_consistency,
)
from sailnmpc.scenarios.geo_schema import GeographySection, MissionSection, check_geography
from sailnmpc.scenarios.mission_schema import StationSection, WaypointsSection
from sailnmpc.scenarios.presets import apply_preset
from sailnmpc.scenarios.sea_schema import CurrentSection, WavesSection
from sailnmpc.scenarios.sections import (
    CheckedSection,
    GeneratedSection,
    SectionT,
    StrictModel,
    setting_key,
    settings_section,
)
from sailnmpc.scenarios.sensing_schema import SensorsSection

FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
PositiveFloat = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
NonNegFloat = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]


class ScenarioError(ValueError):
    """A scenario that cannot be used; ``str(err)`` is a one-line message."""


class ScenarioMeta(StrictModel):
    name: SafeName
    description: str = ""
    duration_s: PositiveFloat = 200.0
    sample_time_s: Annotated[float, Field(ge=MIN_SAMPLE_TIME_S, allow_inf_nan=False)] = 0.1
    seed: Annotated[int, Field(ge=0)] = 1
    preset: Literal["default", "paper"] = "default"  # "paper": the paper's tuning (presets.py)


def _boat_fields(stub: type[SectionT]) -> type[SectionT]:
    """``stub`` with a ``preset`` and an optional override of every :class:`BoatParams` field."""
    fields: dict[str, Any] = {"preset": (Literal["seagull"], "seagull")}
    for f in dataclasses.fields(BoatParams):
        fields[f.name] = (FiniteFloat | None, None)
    return create_model(stub.__name__, __base__=stub, **fields)


@_boat_fields
class BoatSection(GeneratedSection):
    pass


@settings_section(PlantConfig, exclude=("sample_time_s",))
class PlantSection(GeneratedSection):
    """Plant integration and the roll at which the boat has capsized (the run then stops;
    :class:`~sailnmpc.model.params.PlantConfig`)."""


class InitialSection(StrictModel):
    """Initial state; missing fields are 0 (paper X0 = [0.5, 0, ...] is ``u_mps = 0.5``)."""

    u_mps: FiniteFloat = 0.0
    v_mps: FiniteFloat = 0.0
    roll_rate_degps: FiniteFloat = 0.0
    yaw_rate_degps: FiniteFloat = 0.0
    roll_deg: FiniteFloat = 0.0
    heading_deg: FiniteFloat = 0.0
    x_m: FiniteFloat = 0.0
    y_m: FiniteFloat = 0.0
    sail_deg: FiniteFloat = 0.0
    rudder_deg: FiniteFloat = 0.0


@settings_section(Limits)
class LimitsSection(GeneratedSection):
    """Table 1 constraints (degrees in the file; :class:`~sailnmpc.model.params.Limits`)."""


class ConstantWindSection(StrictModel):
    kind: Literal["constant"]
    speed_mps: WindSpeed = 12.0
    from_deg: FiniteFloat = 0.0


class PaperWindSection(StrictModel):
    """The paper's variable wind (Table 4): speed + sine + U(-1,1) noise, direction noise."""

    kind: Literal["paper-variable"]
    speed_mps: WindSpeed = 12.0
    from_deg: FiniteFloat = 0.0
    sine_amplitude_mps: NonNegFloat = 1.0
    sine_frequency_hz: NonNegFloat = 0.1
    speed_noise_mps: NonNegFloat = 1.0
    direction_noise_deg: NonNegFloat = 5.0
    seed: Annotated[int, Field(ge=0)] | None = None


class CsvWindSection(StrictModel):
    kind: Literal["csv"]
    file: str = Field(min_length=1)


WindSection = Annotated[
    ConstantWindSection | PaperWindSection | CsvWindSection, Field(discriminator="kind")
]


class OpenLoopStep(StrictModel):
    t_s: NonNegFloat
    sail_deg: FiniteFloat
    rudder_deg: FiniteFloat


class OpenLoopSection(StrictModel):
    kind: Literal["open-loop"]
    sail_deg: FiniteFloat = 0.0
    rudder_deg: FiniteFloat = 0.0
    schedule: list[OpenLoopStep] | None = None


@settings_section(SolverOptions)
class SolverSection(CheckedSection):
    """``[controller.solver]`` and its ``rti``, ``ipopt``, ``hpipm`` tables
    (:class:`~sailnmpc.control.nmpc.options.SolverOptions`), or a short name (``"rti"``,
    ``"rti-exact"``, ...)."""

    @model_validator(mode="before")
    @classmethod
    def _short_name(cls, data: Any) -> Any:
        return short_name_fields(data) if isinstance(data, str) else data


@settings_section(SailSideSettings)
class SailSideSection(CheckedSection):
    """``[controller.sail_side]``: the sail-side supervisor
    (:class:`~sailnmpc.control.nmpc.sailside_settings.SailSideSettings`; a deviation, issue
    14; ``enabled = false`` is the paper's controller)."""


@settings_section(
    NmpcProblem,
    kind="nmpc",
    exclude=("sample_time_s",),
    extra={
        "solver": (SolverSection, Field(default_factory=SolverSection)),
        "sail_side": (SailSideSection, Field(default_factory=SailSideSection)),
        # the offset-free speed gain (a deviation; 0 = the paper's loop)
        "speed_integral_per_s": setting_key(SpeedIntegral, "gain_per_s"),
    },
)
class NmpcSection(CheckedSection):
    """NMPC problem (:class:`~sailnmpc.control.nmpc.problem.NmpcProblem`; default weights:
    Table 4 plus a yaw-rate weight), its solver, the sail-side supervisor and the offset-free
    speed gain."""


@settings_section(PidGains, kind="pid")
class PidSection(GeneratedSection):
    """PID baseline (:class:`~sailnmpc.control.settings.PidGains`)."""


@settings_section(MpcSettings, kind="mpc", exclude=("sample_time_s",))
class MpcSection(GeneratedSection):
    """Linear MPC baseline (:class:`~sailnmpc.control.settings.MpcSettings`; the paper's
    Table 2 MPC weights by default)."""


ControllerSection = Annotated[
    OpenLoopSection | PidSection | NmpcSection | MpcSection,
    Field(discriminator="kind"),
]


class Setpoint(StrictModel):
    t_s: NonNegFloat
    u_mps: NonNegFloat
    heading_deg: FiniteFloat


class SetpointsSection(StrictModel):
    kind: Literal["setpoints"]
    schedule: list[Setpoint] = Field(min_length=1)

    @field_validator("schedule")
    @classmethod
    def _increasing(cls, v: list[Setpoint]) -> list[Setpoint]:
        for i in range(1, len(v)):
            if v[i].t_s <= v[i - 1].t_s:
                raise ValueError(f"schedule[{i}].t_s must be greater than schedule[{i - 1}].t_s")
        return v


class Leg(StrictModel):
    duration_s: PositiveFloat
    speed_mps: NonNegFloat
    course_deg: FiniteFloat


class TrajectorySection(StrictModel):
    kind: Literal["trajectory"]
    legs: list[Leg] = Field(min_length=1)
    start_x_m: FiniteFloat = 0.0
    start_y_m: FiniteFloat = 0.0


ReferenceSection = Annotated[
    SetpointsSection | TrajectorySection | WaypointsSection | StationSection,
    Field(discriminator="kind"),
]


@settings_section(
    GuidanceParams,
    exclude=("no_go_half_rad",),  # the no-go zone of [limits] (spec [A2])
    extra={"polar_margin": (Annotated[float, Field(gt=0.0, le=1.0)], 1.0)},  # [A15]: 0.9
)
class GuidanceSection(GeneratedSection):
    """Guidance (paper Table 8; spec 5): the fields of
    :class:`~sailnmpc.guidance.los.GuidanceParams`, angles in degrees, and ``polar_margin``,
    the fraction of the polar speed demanded at most (U_max = margin * polar, spec [A15])."""


class AnalysisSection(StrictModel):
    """Windows for the paper's tables: Table 3 steady state, phase settling (spec [A25])."""

    steady_from_s: NonNegFloat | None = None
    settle_s: NonNegFloat = 20.0
    leg_settle_s: NonNegFloat = 100.0  # trajectory legs: the settled part (x_e_settled_*)


class CompareSection(StrictModel):
    """Controllers that ``sailnmpc compare`` runs side by side on this scenario."""

    controllers: list[ControllerSection] = Field(min_length=1)


class Scenario(StrictModel):
    """A whole validated scenario file."""

    scenario: ScenarioMeta
    boat: BoatSection = Field(default_factory=BoatSection)
    plant: PlantSection = Field(default_factory=PlantSection)
    initial: InitialSection = Field(default_factory=InitialSection)
    limits: LimitsSection = Field(default_factory=LimitsSection)
    wind: WindSection = Field(default_factory=lambda: ConstantWindSection(kind="constant"))
    current: CurrentSection | None = None  # [current], sea_schema.py (None: still water)
    waves: WavesSection | None = None  # [waves], sea_schema.py (None: flat water)
    controller: ControllerSection = Field(default_factory=lambda: OpenLoopSection(kind="open-loop"))
    reference: ReferenceSection | None = None
    guidance: GuidanceSection = Field(default_factory=GuidanceSection)
    analysis: AnalysisSection = Field(default_factory=AnalysisSection)
    compare: CompareSection | None = None
    geography: GeographySection | None = None  # the run on the earth (geo_schema.py)
    mission: MissionSection | None = None  # the WRSC task it is scored as
    sensors: SensorsSection | None = None  # sensors + estimator (sensing_schema.py)
    paper: dict[str, Any] = Field(default_factory=dict)


def _field_path(loc: tuple[Any, ...]) -> str:
    parts: list[str] = []
    for item in loc:
        if isinstance(item, int):
            parts.append(f"[{item}]")
        elif item in (
            "constant",
            "paper-variable",
            "csv",
            "tidal",
            "open-loop",
            "pid",
            "nmpc",
            "mpc",
            "setpoints",
            "trajectory",
            "waypoints",
            "station",
        ) or str(item).startswith("function-"):
            continue
        else:
            parts.append(("." if parts else "") + str(item))
    return "".join(parts) or "(top level)"


def format_validation_error(source: str, err: ValidationError) -> str:
    """First error of a pydantic ValidationError as ``SOURCE: FIELD: message`` (one line)."""
    first = err.errors()[0]
    path = _field_path(tuple(first["loc"]))
    msg = first["msg"].removeprefix("Value error, ")
    if first["type"] == "extra_forbidden":
        msg = "unknown key"
    got = first.get("input")
    detail = "" if first["type"] in ("extra_forbidden", "missing") else f" (got {got!r})"
    extra = f" (+{len(err.errors()) - 1} more)" if len(err.errors()) > 1 else ""
    return f"{source}: {path}: {msg}{detail}{extra}".replace("\n", " ")


def parse_scenario(data: dict[str, Any], source: str = "<scenario>") -> Scenario:
    """Validate a decoded TOML mapping; raises :class:`ScenarioError` (one line).

    Beyond the field types and ranges: every number finite, and the checks across fields
    of :func:`sailnmpc.scenarios.bounds.check_consistency` (sizes, gusts, boat, limits) and
    :func:`sailnmpc.scenarios.geo_schema.check_geography` (positions in degrees, missions).
    """
    try:
        scen = Scenario.model_validate(apply_preset(data))  # [scenario] preset (presets.py)
    except ValidationError as err:
        raise ScenarioError(format_validation_error(source, err)) from None
    _check_finite(data, source, "")
    try:
        check_consistency(scen)
        check_geography(scen)
    except ValueError as err:
        raise ScenarioError(f"{source}: {err}") from None
    return scen


def _check_finite(obj: Any, source: str, path: str) -> None:
    if isinstance(obj, float) and not math.isfinite(obj):
        raise ScenarioError(f"{source}: {path}: expected a finite number (got {obj!r})")
    if isinstance(obj, dict):
        for k, v in obj.items():
            _check_finite(v, source, f"{path}.{k}" if path else str(k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            _check_finite(v, source, f"{path}[{i}]")


def load_scenario_file(path: Path) -> Scenario:
    """Read and validate a scenario TOML file; raises :class:`ScenarioError` (one line)."""
    return parse_scenario(read_toml(path), str(path))


def read_toml(path: Path) -> dict[str, Any]:
    """Decode a UTF-8 TOML file; raises :class:`ScenarioError` (``FILE: what went wrong``)."""
    path = Path(path)
    try:
        text = read_text(path, str(path))
    except ValueError as err:
        raise ScenarioError(str(err)) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(f"{path}: TOML syntax error: {err}") from None
