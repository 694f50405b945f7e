"""Build the model-predictive controllers of a scenario (kept apart so that importing the
schema does not import the NLP machinery)."""

from __future__ import annotations

from sailnmpc.control.settings import MpcSettings
from sailnmpc.core.types import Controller
from sailnmpc.model.params import BoatParams, Limits
from sailnmpc.scenarios import schema, sections
from sailnmpc.scenarios.schema import ScenarioError
from sailnmpc.scenarios.sections import CheckedSection


def nmpc_controller(
    section: CheckedSection, boat: BoatParams, lim: Limits, dt: float
) -> Controller:
    """The NMPC of a ``kind = "nmpc"`` table: its problem (paper Table 4 weights unless
    given; sample time ``dt`` s) and its ``[controller.solver]`` options, wrapped in the
    offset-free speed loop unless ``speed_integral_per_s = 0``."""
    from sailnmpc.control.nmpc.controller import NmpcController
    from sailnmpc.control.nmpc.options import SolverOptions
    from sailnmpc.control.nmpc.problem import NmpcProblem
    from sailnmpc.control.nmpc.sailside_settings import SailSideSettings

    problem = sections.build(NmpcProblem, section, sample_time_s=dt)
    options = sections.build(SolverOptions, section.solver)
    side = sections.build(SailSideSettings, section.sail_side)
    nmpc = NmpcController(boat, lim, problem, options, sail_side=side)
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
