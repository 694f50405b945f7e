"""sailnmpc: unmanned sailboat simulation and NMPC joint speed/heading control.

Three lines for a notebook::

    import sailnmpc
    scen, base = sailnmpc.load_scenario("paper-variable-wind")
    result = sailnmpc.simulate(scen, base)          # result["u_mps"], result.to_frame()

``import sailnmpc`` is light and has no side effects: the names below are imported on first
use (PEP 562), so CasADi, pydantic and matplotlib load only when something needs them.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__all__ = [
    "Outcome",
    "Result",
    "ScenarioError",
    "load_scenario",
    "simulate",
    "simulate_scenario",
    "summarize",
]


def _origin(name: str) -> tuple[str, str]:
    """Module and attribute behind a top-level name."""
    if name in ("Outcome", "Result"):
        return "sailnmpc.sim.log", name
    if name == "ScenarioError":
        return "sailnmpc.scenarios.schema", "ScenarioError"
    if name == "simulate":
        return "sailnmpc.api", "simulate_scenario"
    if name in ("load_scenario", "simulate_scenario", "summarize"):
        return "sailnmpc.api", name
    raise AttributeError(f"module 'sailnmpc' has no attribute {name!r}")


def __getattr__(name: str) -> Any:
    module, attr = _origin(name)
    return getattr(import_module(module), attr)


def __dir__() -> list[str]:
    return sorted(__all__)
