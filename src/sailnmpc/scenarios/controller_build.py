"""Build the model-predictive controllers of a scenario (kept apart so that importing the
schema does not import the NLP machinery)."""

from __future__ import annotations

from sailnmpc.control.settings import MpcSettings
from sailnmpc.core.types import Controller
from sailnmpc.model.params import BoatParams, Limits
from sailnmpc.scenarios import schema, sections
from sailnmpc.scenarios.schema import ScenarioError

#: paper Table 4 / 8 NMPC weights (spec 4.2), used when a scenario omits them
PAPER_NMPC_P = (5.0, 0.0, 0.0, 0.0, 5.0, 16.0, 0.0, 0.0)
PAPER_NMPC_Q = (0.0, 1e-4)


def nmpc_controller(
    section: schema.NmpcSection, boat: BoatParams, lim: Limits, dt: float
) -> Controller:
    """The NMPC of a ``kind = "nmpc"`` table (paper Table 4 weights unless given)."""
    from sailnmpc.control.nmpc.controller import NmpcController
    from sailnmpc.control.nmpc.transcription import NmpcSettings

    p = tuple(section.P) if section.P is not None else PAPER_NMPC_P
    try:
        settings = NmpcSettings(
            horizon=section.horizon,
            sample_time_s=dt,
            P=p,
            Q=tuple(section.Q) if section.Q is not None else PAPER_NMPC_Q,
            R=tuple(section.R) if section.R is not None else p,
            integrator=section.integrator,
            solver=section.solver,
            rti_iterations=section.rti_iterations,
            nogo_resume=section.nogo_resume,
        )
        nmpc = NmpcController(boat, lim, settings)
    except ValueError as err:
        raise ScenarioError(str(err).splitlines()[0]) from None
    if section.speed_integral_per_s > 0.0:
        from sailnmpc.control.offset import OffsetFreeSpeed, SpeedIntegral

        return OffsetFreeSpeed(nmpc, SpeedIntegral(gain_per_s=section.speed_integral_per_s), dt)
    return nmpc


def mpc_controller(
    section: schema.MpcSection, boat: BoatParams, lim: Limits, dt: float
) -> Controller:
    """The linear-MPC baseline of a ``kind = "mpc"`` table (Table 2 MPC weights by default,
    :class:`~sailnmpc.control.settings.MpcSettings`)."""
    from sailnmpc.control.mpc import LinearMpcController

    try:
        settings = sections.build(MpcSettings, section, sample_time_s=dt)
        return LinearMpcController(boat, lim, settings)
    except ValueError as err:
        raise ScenarioError(str(err).splitlines()[0]) from None
