"""The least peak heel any controller can reach from a start: an optimal-control bound.

A start with the wing across the wind (beam-on, wing at 0) heels the boat within seconds,
before a rate-limited wing can ease (issue 14). Whether *some* control keeps the heel below a
bound is an optimal-control question: over the samples of a wind sequence, choose the wing
and rudder rates (zero-order hold over each control sample, as the plant applies them) that
minimise max_k |phi_k| subject to

* the plant's own discrete dynamics, the RK4 sample map of
  :func:`sailnmpc.model.plant.build_sample_map` (the single model of
  :mod:`sailnmpc.model.dynamics`, Eq. 1-3),
* the rate and angle limits of paper Table 1 (:class:`~sailnmpc.model.params.Limits`).

Written as an epigraph NLP (min s subject to -s <= phi_k <= s) and solved with IPOPT from
several initial guesses, each the open-loop move that slews both actuators at full rate to
given targets. IPOPT gives local optima: the starts all reaching the same value is the
evidence that it is the global one. The optimal rates are replayed through
:class:`~sailnmpc.model.plant.Plant`, which clips them to Table 1 again, as a check.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from sailnmpc.core.state import N_SIM_STATE, S
from sailnmpc.core.types import WindSample, rate_towards
from sailnmpc.model.params import BoatParams, Limits, PlantConfig
from sailnmpc.model.plant import Plant, build_sample_map

#: initial guesses: (wing target, rudder target) in rad, both slewed at full rate
EASES: tuple[tuple[float, float], ...] = tuple(
    (math.radians(s), math.radians(r)) for s in (90.0, -90.0) for r in (-30.0, 0.0, 30.0)
)


@dataclass(frozen=True)
class HeelBound:
    """The optimum of :func:`least_peak_roll`.

    ``peak_rad``: least max |roll| (rad) over the horizon; ``starts``: per initial guess its
    (wing target, rudder target) (rad), the value it converged to (rad) and IPOPT's return
    status; ``t_peak_s``: when the optimal run peaks, ``states`` its (n + 1, 10) states,
    ``rates`` its (n, 2) rates (rad/s); ``replay_peak_rad``: the peak of those rates
    replayed through the plant.
    """

    peak_rad: float
    starts: tuple[tuple[float, float, float, str], ...]
    t_peak_s: float
    states: np.ndarray
    rates: np.ndarray
    replay_peak_rad: float


def rollout(
    plant: Plant, x0: np.ndarray, rates: np.ndarray, winds: Sequence[WindSample]
) -> np.ndarray:
    """States (n + 1, 10) of ``plant`` from ``x0`` under ``rates`` (n, 2) (rad/s), one wind
    sample per control sample."""
    xs = [np.asarray(x0, dtype=float)]
    for w, wind in zip(rates, winds, strict=True):
        xs.append(plant.step(xs[-1], w, wind))
    return np.array(xs)


def ease_rates(
    plant: Plant, x0: np.ndarray, sail_rad: float, rudder_rad: float, winds: Sequence[WindSample]
) -> np.ndarray:
    """Rates (n, 2) (rad/s) of the open-loop move that slews the wing and the rudder at their
    full rate to ``sail_rad`` / ``rudder_rad`` (as the open-loop controller does)."""
    lim, dt = plant.limits, plant.config.sample_time_s
    x, out = np.asarray(x0, dtype=float), np.zeros((len(winds), 2))
    for k, wind in enumerate(winds):
        out[k, 0] = rate_towards(sail_rad, x[S.DS], lim.sail_rate_max_radps, dt)
        out[k, 1] = rate_towards(rudder_rad, x[S.DR], lim.rudder_rate_max_radps, dt)
        x = plant.step(x, out[k], wind)
    return out


def least_peak_roll(
    boat: BoatParams,
    limits: Limits,
    config: PlantConfig,
    x0: np.ndarray,
    winds: Sequence[WindSample],
    guesses: Sequence[tuple[float, float]] = EASES,
) -> HeelBound:
    """min over Table-1-feasible wing and rudder rates of max_k |phi_k| (module docstring).

    Parameters
    ----------
    boat, limits, config : BoatParams, Limits, PlantConfig
        The plant (its sample time and RK4 sub-step define the discrete dynamics; its capsize
        stop plays no part: the bound is on the whole roll history).
    x0 : array (10,)
        Initial simulation state (SI, rad).
    winds : sequence of WindSample
        The true wind over each control sample; the horizon is ``len(winds)`` samples.
    guesses : sequence of (float, float)
        (wing, rudder) targets (rad) of the open-loop moves used as initial guesses.

    Raises
    ------
    RuntimeError
        When no initial guess converges.
    """
    n = len(winds)
    plant = Plant(boat, limits, dataclasses.replace(config, capsize_rad=math.pi))
    step = build_sample_map(boat, config.sample_time_s, plant.substeps, config.method)
    opti = ca.Opti()
    xv, wv, peak = opti.variable(N_SIM_STATE, n + 1), opti.variable(2, n), opti.variable()
    opti.subject_to(xv[:, 0] == np.asarray(x0, dtype=float))
    zero2, zero3 = ca.DM.zeros(2), ca.DM.zeros(3)
    for k, wind in enumerate(winds):
        nxt = step(xv[:, k], wv[:, k], wind.speed_mps, wind.from_rad, zero2, zero3)
        opti.subject_to(xv[:, k + 1] == nxt)
    for row, amax in ((0, limits.sail_rate_max_radps), (1, limits.rudder_rate_max_radps)):
        opti.subject_to(opti.bounded(-amax, wv[row, :], amax))
    for idx, amax in ((S.DS, limits.sail_max_rad), (S.DR, limits.rudder_max_rad)):
        opti.subject_to(opti.bounded(-amax, xv[int(idx), :], amax))
    opti.subject_to(opti.bounded(-peak, xv[int(S.PHI), :], peak))
    # a tiny rate penalty picks one control among those with the same peak
    opti.minimize(peak + 1e-4 * ca.sumsqr(wv))
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "max_iter": 3000, "tol": 1e-8})
    starts, best = [], None
    for sail, rudder in guesses:
        guess = ease_rates(plant, x0, sail, rudder, winds)
        xs = rollout(plant, x0, guess, winds)
        opti.set_initial(xv, xs.T)
        opti.set_initial(wv, guess.T)
        opti.set_initial(peak, float(np.max(np.abs(xs[:, S.PHI]))))
        sol: ca.OptiSol | ca.OptiAdvanced
        try:
            sol, status = opti.solve(), "optimal"
        except RuntimeError:
            sol, status = opti.debug, str(opti.debug.stats()["return_status"])
        value = float(sol.value(peak))
        starts.append((sail, rudder, value, status))
        if status == "optimal" and (best is None or value < best[0]):
            best = (value, np.asarray(sol.value(xv)).T, np.asarray(sol.value(wv)).reshape(2, n).T)
    if best is None:
        raise RuntimeError("least_peak_roll: no initial guess converged")
    value, states, rates = best
    replay = rollout(plant, x0, rates, winds)
    return HeelBound(
        peak_rad=value,
        starts=tuple(starts),
        t_peak_s=int(np.argmax(np.abs(states[:, S.PHI]))) * config.sample_time_s,
        states=states,
        rates=rates,
        replay_peak_rad=float(np.max(np.abs(replay[:, S.PHI]))),
    )
