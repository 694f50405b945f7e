"""The one place that orders a control sample: wind -> reference -> controller -> plant -> log."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sailnmpc.core.state import S
from sailnmpc.core.types import Controller, ReferenceSource
from sailnmpc.environment.wind import WindModel
from sailnmpc.model.plant import Plant
from sailnmpc.sim.log import Log, Outcome, Result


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
    rates, and the log records row ``k``. The run ends early when the new state is
    non-finite (:attr:`Outcome.DIVERGED`) or its roll exceeds the plant's ``capsize_rad``
    (:attr:`Outcome.CAPSIZED`); ``Result.outcome`` says which and ``Result.termination``
    gives the reason in words. ``progress(k, log)`` is called after each sample if given.
    """
    plant = setup.plant
    dt = setup.sample_time_s
    n = setup.steps
    capsize_rad = plant.config.capsize_rad
    log = Log(n)
    x = np.array(setup.initial_state, dtype=float)
    setup.reference.reset()
    setup.controller.reset()
    outcome, termination = Outcome.COMPLETED, "completed"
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
            outcome = Outcome.DIVERGED
            termination = f"diverged: non-finite state at t = {t + dt:.1f} s"
            break
        if abs(x[S.PHI]) > capsize_rad:
            outcome = Outcome.CAPSIZED
            termination = (
                f"capsized at t = {t + dt:.1f} s: |roll| {math.degrees(abs(x[S.PHI])):.1f} deg"
                f" > {math.degrees(capsize_rad):g} deg (plant.capsize_deg)"
            )
            break
    wall = time.perf_counter() - start
    return log.result(outcome=outcome, termination=termination, final_state=x, wall_time_s=wall)
