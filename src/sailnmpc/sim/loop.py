"""The one place that orders a control sample: wind -> reference -> controller -> plant -> log."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sailnmpc.core.types import Controller, ReferenceSource
from sailnmpc.environment.wind import WindModel
from sailnmpc.model.plant import Plant
from sailnmpc.sim.log import Log, Result


@dataclass
class Setup:
    """Everything one run needs (built from a scenario by :mod:`sailnmpc.scenarios.build`)."""

    plant: Plant
    wind: WindModel
    reference: ReferenceSource
    controller: Controller
    duration_s: float
    initial_state: np.ndarray

    @property
    def sample_time_s(self) -> float:
        return self.plant.config.sample_time_s

    @property
    def steps(self) -> int:
        return int(round(self.duration_s / self.sample_time_s))


def simulate(setup: Setup, progress: Callable[[int, Log], None] | None = None) -> Result:
    """Run the closed loop for ``setup.duration_s`` seconds.

    At each sample ``k`` (``t = k T``): ``wind.at(t)``, ``reference(t, x, wind)``,
    ``controller(t, x, ref, wind)``, then the plant integrates one sample with the limited
    rates, and the log records row ``k``. The run ends early (``Result.termination`` says
    why) only if the state becomes non-finite. ``progress(k, log)`` is called after each
    sample if given.
    """
    plant = setup.plant
    dt = setup.sample_time_s
    n = setup.steps
    log = Log(n)
    x = np.array(setup.initial_state, dtype=float)
    setup.reference.reset()
    setup.controller.reset()
    termination = "completed"
    start = time.perf_counter()
    for k in range(n):
        t = k * dt
        wind = setup.wind.at(t)
        ref = setup.reference(t, x, wind)
        cmd = setup.controller(t, x, ref, wind)
        rates = plant.limit_rates(x, cmd.rates_radps)
        log.record(k, t, x, rates, ref, wind, cmd)
        x = plant.step(x, rates, wind)
        if progress is not None:
            progress(k, log)
        if not np.isfinite(x).all():
            termination = f"non-finite state at t = {t + dt:.1f} s (the model diverged)"
            break
    wall = time.perf_counter() - start
    return log.result(termination=termination, final_state=x, wall_time_s=wall)
