"""The sensing chain of one run: sensors, state estimator and wind estimator, built together
(the loop, :func:`sailnmpc.sim.loop.simulate`, orders their calls)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sailnmpc.model.params import BoatParams
from sailnmpc.sensing.estimator import StateEstimator
from sailnmpc.sensing.sensors import Sensors
from sailnmpc.sensing.settings import SensorSettings
from sailnmpc.sensing.wind_estimate import WindEstimator


@dataclass
class Sensing:
    """The three roles between the plant and the guidance when ``[sensors]`` is present."""

    sensors: Sensors
    estimator: StateEstimator
    wind: WindEstimator

    def reset(self) -> None:
        """Start every part again (same noise, same initial estimate)."""
        self.sensors.reset()
        self.estimator.reset()
        self.wind.reset()


def build_sensing(
    settings: SensorSettings,
    real_boat: BoatParams,
    model_boat: BoatParams,
    dt: float,
    initial_state: np.ndarray,
    seed: int,
) -> Sensing:
    """The sensing chain: sensors on the ``real_boat`` (the plant's), estimators on the
    ``model_boat`` (the controller's: what the robot knows); ``seed`` seeds the noise."""
    return Sensing(
        sensors=Sensors(settings, real_boat, dt, seed),
        estimator=StateEstimator(settings, model_boat, dt, initial_state),
        wind=WindEstimator(settings.estimator, model_boat, dt),
    )
