"""Scenario sections of the sea (issue 17): ``[current]`` and ``[waves]``; both optional (no
table: still water, the paper). Degrees in the file, SI / radians in the models they build
(:mod:`sailnmpc.environment.current`, :mod:`sailnmpc.environment.waves`).

A current's direction is ``towards_deg``: where the water flows *to* (oceanographic), the
opposite sense of the wind's ``from_deg``; the waves come *from* ``from_deg`` like the wind.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field

from sailnmpc.environment.current import ConstantCurrent, CsvCurrent, CurrentModel, TidalCurrent
from sailnmpc.environment.waves import IrregularSea, SeaState
from sailnmpc.scenarios.sections import CheckedSection, StrictModel, build, settings_section

#: fastest current (m/s) a scenario accepts: beyond the strongest tidal races (~8 m/s)
MAX_CURRENT_MPS = 10.0

FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
CurrentSpeed = Annotated[float, Field(ge=0.0, le=MAX_CURRENT_MPS, allow_inf_nan=False)]


class ConstantCurrentSection(StrictModel):
    """A steady current of ``speed_mps`` flowing towards ``towards_deg``."""

    kind: Literal["constant"]
    speed_mps: CurrentSpeed = 0.0
    towards_deg: FiniteFloat = 0.0


class TidalCurrentSection(StrictModel):
    """A tidal stream: ``mean_mps + speed_mps cos(2 pi t / period_s + phase)`` towards
    ``towards_deg`` (negative: the ebb, flowing the other way); default period M2, 12.42 h."""

    kind: Literal["tidal"]
    speed_mps: CurrentSpeed = 0.0
    towards_deg: FiniteFloat = 0.0
    period_s: Annotated[float, Field(gt=0.0, allow_inf_nan=False)] = 44714.0
    phase_deg: FiniteFloat = 0.0
    mean_mps: Annotated[
        float, Field(ge=-MAX_CURRENT_MPS, le=MAX_CURRENT_MPS, allow_inf_nan=False)
    ] = 0.0


class CsvCurrentSection(StrictModel):
    """A current from a CSV file with columns ``t_s, speed_mps, towards_deg``."""

    kind: Literal["csv"]
    file: str = Field(min_length=1)


CurrentSection = Annotated[
    ConstantCurrentSection | TidalCurrentSection | CsvCurrentSection,
    Field(discriminator="kind"),
]


@settings_section(
    SeaState,
    extra={"seed": (Annotated[int, Field(ge=0)] | None, None)},  # None: the run's
)
class WavesSection(CheckedSection):
    """``[waves]``: a seeded irregular sea (:class:`~sailnmpc.environment.waves.SeaState`,
    ``from_deg`` where the waves come from) and ``seed`` (default: ``scenario.seed``)."""


def current_model(section: object, base_dir: Path) -> CurrentModel | None:
    """The current of a ``[current]`` table (None: no table). A CSV file is relative to the
    scenario's folder ``base_dir``; its errors name ``current.file``."""
    if section is None:
        return None
    if isinstance(section, ConstantCurrentSection):
        return ConstantCurrent(section.speed_mps, math.radians(section.towards_deg))
    if isinstance(section, TidalCurrentSection):
        return TidalCurrent(
            section.speed_mps,
            math.radians(section.towards_deg),
            section.period_s,
            math.radians(section.phase_deg),
            section.mean_mps,
        )
    assert isinstance(section, CsvCurrentSection)
    path = Path(section.file)
    if not path.is_absolute():
        path = base_dir / path
    return CsvCurrent(path, MAX_CURRENT_MPS)


def wave_model(section: WavesSection | None, seed: int, gravity_mps2: float) -> IrregularSea | None:
    """The irregular sea of a ``[waves]`` table (None: no table), seeded by its ``seed`` or
    else the run's ``seed``."""
    if section is None:
        return None
    sea = build(SeaState, section)
    return IrregularSea(sea, seed if section.seed is None else section.seed, gravity_mps2)
