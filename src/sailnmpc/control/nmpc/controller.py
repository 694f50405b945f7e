"""The NMPC velocity/heading joint controller (paper Section 3.2; spec 4).

At every control sample the controller

1. extracts the 8-state ``[u, v, p, r, phi, psi, delta_s, delta_r]`` from the 10-entry
   simulation state,
2. unwraps the heading reference near the current heading,
   ``psi_ref = psi + wrap(psi_d - psi)`` (spec [A11]),
3. suspends the no-go constraint while the boat crosses to the commanded side of the wind,
   i.e. ``nogo_on = 0`` iff ``sign(wrap(psi - psi_tw)) != sign(wrap(psi_ref - psi_tw))``
   (tacking, spec [A13]),
4. freezes the current wind sample over the horizon (spec 4.1), solves the NLP of Eq. (4)-(6)
   warm-started from the shifted previous solution and applies the first input, clipped to
   the rate bounds of Table 1.

Command status (:class:`~sailnmpc.core.status.SolveStatus`): the back-end's usable status
(``OK``, ``ACCEPTABLE``, ``RESCUED``) when the primary problem (roll bound hard from stage
``roll_hard_from_stage``) is solved; ``SOFT`` when it failed and the retry with every soft
constraint relaxed (spec [A12]) succeeded. Solver failures never raise: when both fail, the
command carries the next input of the shifted previous plan (zero rates if there is none),
``status = FALLBACK`` and ``detail = "<primary>+<retry>"`` (logged as
``"fallback:maxiter+infeasible"``); the shifted plan becomes the new plan, so consecutive
failures walk along the last good plan.
"""

from __future__ import annotations

import math

import numpy as np

from sailnmpc.control.nmpc.options import Backend, SolverOptions
from sailnmpc.control.nmpc.problem import NmpcProblem, NogoResume
from sailnmpc.control.nmpc.rti import RtiSolver
from sailnmpc.control.nmpc.sail_steady import apparent_wind_angle
from sailnmpc.control.nmpc.sailside import IDLE, SailSide
from sailnmpc.control.nmpc.sailside_settings import SailSideSettings
from sailnmpc.control.nmpc.solvers import IpoptSolver, NmpcSolver, SolveResult
from sailnmpc.control.nmpc.transcription import Transcription
from sailnmpc.core.angles import heading_reference, in_no_go, wrap_angle
from sailnmpc.core.state import CONTROL_STATE, N_INPUT, S, control_index
from sailnmpc.core.status import SolveStatus
from sailnmpc.core.types import Command, CurrentSample, Reference, WindSample
from sailnmpc.model.params import BoatParams, Limits


def _sign(x: float) -> float:
    """``numpy.sign`` of one float (NaN stays NaN)."""
    return float(x > 0.0) - float(x < 0.0) if x == x else x


def nogo_active(psi: float, psi_ref: float, wind_from: float, half_rad: float = 0.0) -> float:
    """1.0 if the no-go constraint applies, 0.0 while crossing the wind (spec [A13]).

    The constraint is suspended while the current heading and the commanded heading lie on
    different sides of the wind direction (``sign`` of ``wrap(. - psi_tw)``), so that a tack
    through the no-go zone is possible, and (a refinement of [A13]) until the heading has
    left the zone, ``|wrap(psi - psi_tw)| >= half_rad``: re-enabled as soon as the bow crosses
    the wind, the penalty drove the NMPC to spin out of the zone as fast as it could, and the
    boat overshot the new tack by 40-50 deg (paper-comb leg 2). A boat that starts inside the
    zone (the paper's X0 heads into the wind) is likewise steered out by the heading cost.
    """
    side_now = _sign(wrap_angle(psi - wind_from))
    side_ref = _sign(wrap_angle(psi_ref - wind_from))
    if side_now != side_ref or in_no_go(psi, wind_from, half_rad):
        return 0.0
    return 1.0


def make_solver(tr: Transcription, options: SolverOptions) -> NmpcSolver:
    """The back-end of ``options`` over the transcription ``tr``, built once (spec 4.4)."""
    if options.backend is Backend.IPOPT:
        return IpoptSolver(tr, options.ipopt)
    return RtiSolver(tr, rti=options.rti, hpipm=options.hpipm, ipopt=options.ipopt)


class NmpcController:
    """NMPC joint speed/heading controller implementing the ``Controller`` protocol.

    Parameters
    ----------
    boat : BoatParams
        Prediction-model parameters.
    limits : Limits
        Paper Table 1.
    problem : NmpcProblem or None
        Horizon, sample time, weights (Eq. 5), integrator, softening, no-go rule (default:
        the paper's Table 4 problem).
    options : SolverOptions or None
        The back-end and its options (default: ``SolverOptions()``).
    solver : NmpcSolver or None
        An already built back-end for the same transcription (overrides ``options``).
    sail_side : SailSideSettings or None
        The sail-side supervisor (:mod:`~sailnmpc.control.nmpc.sailside`, not in the paper;
        default: on); ``SailSideSettings(enabled=False)`` is the paper's controller.

    Attributes
    ----------
    transcription : Transcription
        The NLP, built once.
    last_plan : tuple of numpy.ndarray or None
        Predicted states X (N+1, 8) and inputs U (N, 2) of the last applied plan.
    last_result : SolveResult or None
        Raw result of the last solve.
    """

    def __init__(
        self,
        boat: BoatParams,
        limits: Limits,
        problem: NmpcProblem | None = None,
        options: SolverOptions | None = None,
        solver: NmpcSolver | None = None,
        sail_side: SailSideSettings | None = None,
    ) -> None:
        self.problem = NmpcProblem() if problem is None else problem
        self.options = SolverOptions() if options is None else options
        self.limits = limits
        self.transcription = Transcription(boat, limits, self.problem)
        # OUTSIDE: suspended until the heading leaves the zone; CROSSING: spec [A13] as written
        outside = self.problem.nogo_resume is NogoResume.OUTSIDE
        self._nogo_half = self.transcription.no_go_half_rad if outside else 0.0
        self.solver = make_solver(self.transcription, self.options) if solver is None else solver
        dt = self.problem.sample_time_s
        self.sail_side = SailSide(boat, limits.sail_max_rad, dt, sail_side)
        self._boat = boat
        self.sail_plan = IDLE
        self._rate_max = self.transcription.rate_max
        self._rate_min = -self._rate_max
        self._plan: np.ndarray | None = None
        self._lam_g: np.ndarray | None = None
        self._lam_x: np.ndarray | None = None
        self.last_plan: tuple[np.ndarray, np.ndarray] | None = None
        self.last_result: SolveResult | None = None
        self.last_nogo_on = math.nan

    def reset(self) -> None:
        """Forget the warm start and the last plan."""
        self._plan = None
        self._lam_g = None
        self._lam_x = None
        self.last_plan = None
        self.last_result = None
        self.last_nogo_on = math.nan
        self.sail_side.reset()
        self.sail_plan = IDLE

    def _start_guess(
        self,
        state: np.ndarray,
        wind: WindSample,
        p: np.ndarray,
        current: CurrentSample | None,
    ) -> np.ndarray:
        """The first solve's warm start: the zero-rate rollout, or with the wing eased to
        leeward at its full rate (``NmpcProblem.start_ease_roll_max_rad``)."""
        tr = self.transcription
        bound = self.problem.start_ease_roll_max_rad
        if bound <= 0.0:
            return tr.initial_guess(p)
        beta = apparent_wind_angle(state, wind.speed_mps, wind.from_rad, self._boat, current)
        ds0 = float(state[S.DS])
        across = abs(math.sin(beta - ds0)) >= math.sin(math.radians(60.0))
        if not across or ds0 * beta > 0.0:  # wing near the wind's line, or already to leeward
            return tr.initial_guess(p)
        rate = math.copysign(float(self._rate_max[0]), beta)  # leeward: the side beta is on
        step = rate * self.problem.sample_time_s
        k = np.arange(1, tr.horizon + 1)
        us = np.zeros((tr.horizon, N_INPUT))
        us[:, 0] = np.where(np.abs(ds0 + step * k) <= self.limits.sail_max_rad, rate, 0.0)
        guess = tr.initial_guess(p, us)
        phi = tr.unpack(guess)[0][:, control_index(S.PHI)]
        return guess if float(np.max(np.abs(phi))) <= bound else tr.initial_guess(p)

    def parameters(
        self,
        state: np.ndarray,
        ref: Reference,
        wind: WindSample,
        current: CurrentSample | None = None,
    ) -> np.ndarray:
        """The NLP parameter vector ``p`` for one sample (spec [A11], [A13], 4.1); the
        current (None: none) is frozen over the horizon like the wind."""
        state = np.asarray(state, dtype=float).ravel()
        x0 = state[list(CONTROL_STATE)]
        psi = float(state[S.PSI])
        plan = self.sail_plan  # the sail-side supervisor's run-off heading, if any
        psi_d = ref.psi_rad if math.isnan(plan.heading_rad) else plan.heading_rad
        psi_ref = heading_reference(psi, psi_d)
        half = self._nogo_half
        nogo_on = nogo_active(psi, psi_ref, wind.from_rad, half)
        self.last_nogo_on = nogo_on
        return self.transcription.parameters(
            x0,
            ref.u_mps,
            psi_ref,
            wind.speed_mps,
            wind.from_rad,
            nogo_on,
            plan.weight,
            plan.target_rad,
            (0.0, 0.0) if current is None else (current.north_mps, current.east_mps),
        )

    def __call__(
        self,
        t: float,
        state: np.ndarray,
        ref: Reference,
        wind: WindSample,
        current: CurrentSample | None = None,
    ) -> Command:
        """Solve the NMPC for the sample starting at ``t`` (s); returns rates (rad/s)."""
        tr = self.transcription
        if self.last_plan is None:
            planned = (float(state[S.DS]), float(state[S.U]))
        else:  # terminal sail angle and surge speed of the last plan
            end = self.last_plan[0][-1]
            planned = (float(end[control_index(S.DS)]), float(end[control_index(S.U)]))
        self.sail_plan = self.sail_side(
            state, ref, wind.speed_mps, wind.from_rad, *planned, current=current
        )
        p = self.parameters(state, ref, wind, current)
        if self._plan is None:
            guess = self._start_guess(state, wind, p, current)
            lam_g = lam_x = None
        else:
            guess = tr.with_feasible_slacks(tr.shift_propagated(self._plan, p), p)
            lam_g = tr.shift_multipliers(self._lam_g) if self._lam_g is not None else None
            lam_x = tr.shift(self._lam_x) if self._lam_x is not None else None

        result = self.solver.solve(p, guess, lam_g, lam_x)
        status, detail = result.status, ""
        if not result.success:  # retry with every soft constraint relaxed (spec [A12])
            retry = self.solver.solve(p, guess, soft=True)
            retry.solve_time_s += result.solve_time_s
            retry.iterations += result.iterations
            result = retry
            if retry.success:
                status = SolveStatus.SOFT
            else:
                detail = f"{status.value}+{retry.status.value}"
        self.last_result = result
        plan: np.ndarray | None
        if result.success:
            plan = result.w
            self._lam_g, self._lam_x = result.lam_g, result.lam_x
        else:  # the shifted previous plan (None on the first sample)
            plan = None if self._plan is None else tr.shift(self._plan)
            self._lam_g = self._lam_x = None
            status = SolveStatus.FALLBACK

        if plan is None:  # first sample failed: no plan to fall back on
            rates = np.zeros(N_INPUT)
            self._plan = None
            self.last_plan = None
        else:
            self._plan = plan
            self.last_plan = tr.unpack(plan)
            rates = self.last_plan[1][0]
        rates = np.minimum(np.maximum(rates, self._rate_min), self._rate_max)
        return Command(
            rates_radps=rates,
            status=status,
            detail=detail,
            solve_time_s=result.solve_time_s,
            iterations=result.iterations,
            cost=result.cost,
        )
