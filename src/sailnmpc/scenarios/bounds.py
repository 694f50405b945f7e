"""Limits on a scenario beyond each field's type and range, and names safe as folder names.

The limits keep a typo from asking for petabytes of log or hours of compilation; every
message names the field and states the limit. :mod:`sailnmpc.scenarios.schema` applies them
when it validates a file (one-line :class:`~sailnmpc.scenarios.schema.ScenarioError`).
"""

from __future__ import annotations

import re
from typing import Annotated, Any

from pydantic import AfterValidator, Field

from sailnmpc.model.params import BOAT_PRESETS, BoatParams, Limits, PlantConfig
from sailnmpc.scenarios.sections import build

#: at most this many control samples per run (duration_s / sample_time_s): about 220 MB of log
MAX_SAMPLES = 1_000_000
#: shortest control sample (s); the shortest plant integration step is
#: :data:`sailnmpc.model.params.MIN_INTERNAL_STEP_S` (the range of ``PlantConfig.internal_step_s``)
MIN_SAMPLE_TIME_S = 1e-3
#: at most this many plant integration steps per control sample (the compiled step unrolls them)
MAX_SUBSTEPS = 1000
#: strongest wind (m/s) a run accepts, gusts included: far beyond hurricane force (32.7 m/s),
#: where a 4 m sailboat model means nothing
MAX_WIND_SPEED_MPS = 60.0
#: a scenario name is used as a folder name (``out/NAME``)
NAME_PATTERN = r"[A-Za-z0-9._-]+"


def check_name(value: str) -> str:
    """A name that is safe as one folder name: letters, digits, ``.``, ``_``, ``-``; not
    ``.`` or ``..``. Raises ``ValueError`` otherwise."""
    if not re.fullmatch(NAME_PATTERN, value) or value in (".", ".."):
        raise ValueError(
            "expected a folder name of letters, digits, '.', '_' or '-' "
            "(no '/', no spaces, not '.' or '..')"
        )
    return value


SafeName = Annotated[str, AfterValidator(check_name)]
WindSpeed = Annotated[float, Field(ge=0.0, le=MAX_WIND_SPEED_MPS, allow_inf_nan=False)]


def check_consistency(scen: Any) -> None:
    """Checks across the fields of a validated :class:`~sailnmpc.scenarios.schema.Scenario`:
    the number of samples (at least one, at most :data:`MAX_SAMPLES`), the integration steps
    per sample (:data:`MAX_SUBSTEPS`), the initial roll below the capsize angle, the paper
    wind's gusts (:data:`MAX_WIND_SPEED_MPS`), the limits, plant and boat settings' own
    checks; raises ``ValueError("FIELD: message")`` (one line)."""
    meta = scen.scenario
    samples = meta.duration_s / meta.sample_time_s
    if round(samples) < 1:
        raise ValueError(
            f"scenario.duration_s: {meta.duration_s:g} s is shorter than one sample "
            f"(scenario.sample_time_s = {meta.sample_time_s:g} s)"
        )
    if samples > MAX_SAMPLES:
        raise ValueError(
            f"scenario.duration_s: {samples:.3g} samples of {meta.sample_time_s:g} s exceed "
            f"the limit of {MAX_SAMPLES:,} samples per run"
        )
    if scen.plant.internal_step_s > meta.sample_time_s:
        raise ValueError(
            f"plant.internal_step_s: {scen.plant.internal_step_s:g} s exceeds "
            f"scenario.sample_time_s = {meta.sample_time_s:g} s"
        )
    substeps = meta.sample_time_s / scen.plant.internal_step_s
    if substeps > MAX_SUBSTEPS:
        raise ValueError(
            f"plant.internal_step_s: {substeps:.3g} integration steps per sample exceed the "
            f"limit of {MAX_SUBSTEPS} (scenario.sample_time_s / plant.internal_step_s)"
        )
    if abs(scen.initial.roll_deg) >= scen.plant.capsize_deg:
        raise ValueError(
            f"initial.roll_deg: {scen.initial.roll_deg:g} deg is capsized already "
            f"(plant.capsize_deg = {scen.plant.capsize_deg:g} deg)"
        )
    wind = scen.wind
    if wind.kind == "paper-variable":
        peak = wind.speed_mps + wind.sine_amplitude_mps + wind.speed_noise_mps
        if peak > MAX_WIND_SPEED_MPS:
            raise ValueError(
                f"wind: speed_mps + sine_amplitude_mps + speed_noise_mps = {peak:g} m/s exceeds "
                f"the limit of {MAX_WIND_SPEED_MPS:g} m/s"
            )
    build(Limits, scen.limits)  # the settings' own checks, e.g. u_max_mps > u_min_mps
    build(PlantConfig, scen.plant, sample_time_s=meta.sample_time_s)
    boat_of(scen.boat)


def boat_of(section: Any) -> BoatParams:
    """The ``[boat]`` table's preset with its overrides applied; ``ValueError("boat.FIELD:
    ...")`` if the result is not physical (see :class:`~sailnmpc.model.params.BoatParams`)."""
    overrides = {k: v for k, v in section.model_dump().items() if k != "preset" and v is not None}
    return BOAT_PRESETS[section.preset]().replace(**overrides)
