"""The ``[sensors]`` table (and its ``[sensors.estimator]`` sub-table): generated from
:class:`~sailnmpc.sensing.settings.SensorSettings`, degrees in the file.

``preset = "typical"`` (the default) is the dataclass defaults, the figures of
docs/sensing.md; ``preset = "ideal"`` fills in zero noise and zero latency
(:data:`~sailnmpc.sensing.settings.IDEAL`) for every key the table does not give. Present at
all, the table puts the sensors and the estimator between the plant and the guidance.
"""

from __future__ import annotations

import copy
from typing import Any, Literal

from pydantic import model_validator

from sailnmpc.scenarios.sections import CheckedSection, settings_section
from sailnmpc.sensing.settings import IDEAL, SensorSettings

#: the presets a ``[sensors]`` table may name
SENSOR_PRESETS = ("typical", "ideal")


@settings_section(SensorSettings, extra={"preset": (Literal["typical", "ideal"], "typical")})
class SensorsSection(CheckedSection):
    """``[sensors]``: noise, rate and latency of each sensor, the noise seed and the
    estimator's tuning (:class:`~sailnmpc.sensing.settings.SensorSettings`)."""

    @model_validator(mode="before")
    @classmethod
    def _preset(cls, data: Any) -> Any:
        if isinstance(data, dict) and data.get("preset") == "ideal":
            data = copy.copy(data)
            for key, value in IDEAL.items():
                data.setdefault(key, value)
        return data
