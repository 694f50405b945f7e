"""The one place that orders a control sample: wind, current -> reference -> controller ->
wave loads -> plant -> log.

With sensing (a ``[sensors]`` table): wind, current -> sensors -> estimator -> wind estimate
-> reference -> controller -> wave loads -> plant -> log -> estimator prediction; the
reference and the controller see only the estimates (``Episode.estimate``,
``Episode.wind_estimate``); the current is taken as known (from the scenario).

:class:`Episode` advances a run sample by sample (the wind, current and reference of a sample,
then the wave loads and the plant over it, then the checks that end a run early);
:func:`simulate` closes the loop with the scenario's controller, and the Gymnasium
environments (:mod:`sailnmpc.envs`) with an agent's action, so both see the same sequence.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from sailnmpc.core.state import S
from sailnmpc.core.types import (
    Command,
    Controller,
    CurrentSample,
    Reference,
    ReferenceSource,
    WindSample,
)
from sailnmpc.environment.current import CurrentModel
from sailnmpc.environment.waves import IrregularSea
from sailnmpc.environment.wind import WindModel
from sailnmpc.model.plant import Plant
from sailnmpc.sensing.suite import Sensing
from sailnmpc.sim.log import Log, Outcome, Result


@dataclass
class Setup:
    """Everything one run needs (built from a scenario by :mod:`sailnmpc.scenarios.build`).

    ``controller`` is None in the setup of an agent-driven run (:mod:`sailnmpc.envs`): the
    agent's rates go straight to :meth:`Episode.advance`."""

    plant: Plant
    wind: WindModel
    reference: ReferenceSource
    controller: Controller | None
    duration_s: float
    initial_state: np.ndarray
    current: CurrentModel | None = None
    waves: IrregularSea | None = None
    sensing: Sensing | None = None

    @property
    def sample_time_s(self) -> float:
        return self.plant.config.sample_time_s

    @property
    def steps(self) -> int:
        return int(round(self.duration_s / self.sample_time_s))


class Episode:
    """One run of a :class:`Setup` advanced one control sample at a time.

    After :meth:`reset` (and after each :meth:`advance` that did not end the run) ``state``
    is the 10-entry state at ``t = k T`` and ``wind`` / ``current`` / ``ref`` are that
    sample's ``wind.at(t)``, ``current.at(t)`` (None without a current) and
    ``reference(t, state, wind, current)``. :meth:`advance` clips the commanded
    rates (rad/s) with the plant's limits (``rates`` keeps them), records the sample into
    ``log`` if one is given, integrates the plant over the sample (with the wave loads at the
    boat's position, none without waves: the plant's input only) and checks the new state:
    non-finite (:attr:`Outcome.DIVERGED`) or ``|roll| > plant.capsize_rad``
    (:attr:`Outcome.CAPSIZED`) ends the run (``outcome``, ``termination``); ``done`` is also
    true after the last of ``setup.steps`` samples. The next sample's wind and reference are
    read only when the run goes on.

    With ``setup.sensing`` each sample first has the sensors read ``state`` and ``wind``,
    the estimator correct its estimate with the readings (the sail and rudder angles from
    the encoders) and the wind estimator turn the apparent wind into the true wind:
    ``estimate`` and ``wind_estimate`` are what the reference got and what the controller
    is given (``state`` and ``wind`` themselves without sensing). :meth:`advance` then logs
    the true state, wind and path errors beside the readings and estimates, and has the
    estimator predict the next sample with the applied rates.
    """

    def __init__(self, setup: Setup, log: Log | None = None) -> None:
        self.setup = setup
        self.log = log
        self.steps = setup.steps
        self._dt = setup.sample_time_s
        self._capsize_rad = setup.plant.config.capsize_rad
        self.reset()

    def reset(self) -> None:
        """Back to the initial state at ``t = 0`` (the reference source is reset)."""
        self.k = 0
        self.state = np.array(self.setup.initial_state, dtype=float)
        self.rates = np.zeros(2)
        self.outcome = Outcome.COMPLETED
        self.termination = "completed"
        self.done = self.steps <= 0
        self.setup.reference.reset()
        if self.setup.sensing is not None:
            self.setup.sensing.reset()
        self._sense()

    @property
    def t(self) -> float:
        """Time of the current sample (s), ``k T``."""
        return self.k * self._dt

    def _sense(self) -> None:
        t = self.k * self._dt
        self.wind: WindSample = self.setup.wind.at(t)
        sea = self.setup.current
        self.current: CurrentSample | None = None if sea is None else sea.at(t)
        sensing = self.setup.sensing
        if sensing is None:
            self.estimate, self.wind_estimate = self.state, self.wind
        else:
            x = self.state
            self.readings = sensing.sensors.measure(self.k, x, self.wind, self.current)
            self.estimate = sensing.estimator.correct(self.readings, x[S.DS], x[S.DR])
            self.wind_estimate = sensing.wind.update(self.readings, self.estimate, self.current)
        self.ref: Reference = self.setup.reference(
            t, self.estimate, self.wind_estimate, self.current
        )

    def advance(self, rates_radps: np.ndarray, cmd: Command | None = None) -> None:
        """Apply ``rates_radps`` ``[omega_s, omega_r]`` over the current sample (``cmd``:
        the controller's diagnostics for the log; default a plain command of the rates)."""
        plant, x, t = self.setup.plant, self.state, self.k * self._dt
        rates = plant.limit_rates(x, rates_radps)
        self.rates = rates
        sensing = self.setup.sensing
        if self.log is not None:
            ref = self.ref
            if sensing is not None:  # the log's path errors are the true position's
                dx, dy = x[S.X] - self.estimate[S.X], x[S.Y] - self.estimate[S.Y]
                x_e, y_e = ref.errors_at(dx, dy)
                ref = replace(ref, x_e_m=x_e, y_e_m=y_e)
            self.log.record(self.k, t, x, rates, ref, self.wind, cmd or Command(rates))
            if sensing is not None:
                self.log.record_sensing(
                    self.k,
                    self.readings,
                    sensing.sensors.true_apparent,
                    self.estimate,
                    self.wind_estimate,
                    sensing.wind.raw,
                    self.ref,
                )
        if sensing is not None:
            sensing.estimator.predict(rates, self.wind_estimate, self.current)
        waves = self.setup.waves
        loads = None if waves is None else waves.loads(t, x[S.X], x[S.Y], x[S.PSI], plant.boat)
        x = plant.step(x, rates, self.wind, self.current, loads)
        self.state = x
        self.k += 1
        if not np.isfinite(x).all():
            self.outcome = Outcome.DIVERGED
            self.termination = f"diverged: non-finite state at t = {t + self._dt:.1f} s"
        elif abs(x[S.PHI]) > self._capsize_rad:
            self.outcome = Outcome.CAPSIZED
            self.termination = (
                f"capsized at t = {t + self._dt:.1f} s: |roll| "
                f"{math.degrees(abs(x[S.PHI])):.1f} deg"
                f" > {math.degrees(self._capsize_rad):g} deg (plant.capsize_deg)"
            )
        self.done = self.outcome is not Outcome.COMPLETED or self.k >= self.steps
        if not self.done:
            self._sense()


def simulate(setup: Setup, progress: Callable[[int, Log], None] | None = None) -> Result:
    """Run the closed loop for ``setup.duration_s`` seconds.

    At each sample ``k`` (``t = k T``): ``wind.at(t)``, ``current.at(t)``,
    ``reference(t, x, wind, current)``, ``controller(t, x, ref, wind, current)``, then the
    plant integrates one sample with the limited rates (and the wave loads), and the log
    records row ``k`` (:class:`Episode`; with sensing the reference and the controller get
    the estimated state and wind instead). The run ends early when the new state is
    non-finite (:attr:`Outcome.DIVERGED`) or its roll exceeds the plant's ``capsize_rad``
    (:attr:`Outcome.CAPSIZED`); ``Result.outcome`` says which and ``Result.termination``
    gives the reason in words. ``progress(k, log)`` is called after each sample if given.
    """
    controller = setup.controller
    if controller is None:
        raise ValueError("simulate: the setup has no controller (an agent-driven setup)")
    log = Log(setup.steps, sensing=setup.sensing is not None)
    episode = Episode(setup, log)
    controller.reset()
    start = time.perf_counter()
    while not episode.done:
        k = episode.k
        cmd = controller(
            episode.t, episode.estimate, episode.ref, episode.wind_estimate, episode.current
        )
        episode.advance(cmd.rates_radps, cmd)
        if progress is not None:
            progress(k, log)
    wall = time.perf_counter() - start
    return log.result(
        outcome=episode.outcome,
        termination=episode.termination,
        final_state=episode.state,
        wall_time_s=wall,
    )
