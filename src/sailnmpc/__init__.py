"""sailnmpc: unmanned sailboat simulation and NMPC joint speed/heading control.

Three lines for a notebook::

    import sailnmpc
    scen, base = sailnmpc.load_scenario("paper-variable-wind")
    result = sailnmpc.simulate(scen, base)          # result["u_mps"], result.to_frame()
"""

from sailnmpc.api import load_scenario, simulate_scenario, summarize
from sailnmpc.sim.log import Result

simulate = simulate_scenario

__all__ = ["Result", "load_scenario", "simulate", "simulate_scenario", "summarize"]
