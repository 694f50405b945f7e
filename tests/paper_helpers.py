"""Helpers for tests that run (shortened) paper scenarios."""

from __future__ import annotations

import copy
import tomllib
from typing import Any

from sailnmpc.api import simulate_scenario, summarize
from sailnmpc.scenarios.build import shipped_scenarios
from sailnmpc.scenarios.schema import Scenario, parse_scenario


def scenario_dict(name: str) -> dict[str, Any]:
    """The decoded TOML of a shipped scenario (to edit in a test)."""
    return tomllib.loads(shipped_scenarios()[name].read_text())


def edited(name: str, **sections: dict[str, Any]) -> Scenario:
    """A shipped scenario with some tables updated (``scenario={"duration_s": 60}``...)."""
    data = copy.deepcopy(scenario_dict(name))
    for key, values in sections.items():
        if isinstance(values, dict) and isinstance(data.get(key), dict):
            data[key].update(values)
        else:
            data[key] = values
    return parse_scenario(data, name)


def run(scen: Scenario, controller: Any | None = None) -> tuple[Any, dict]:
    """Simulate and summarise; returns (result, metrics)."""
    result = simulate_scenario(scen, controller_section=controller)
    return result, summarize(scen, result, controller)["metrics"]
