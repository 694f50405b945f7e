"""Shared fixtures: small scenario files written into a temporary folder."""

from __future__ import annotations

from pathlib import Path

import pytest

OPEN_LOOP = """
[scenario]
name = "t-open-loop"
duration_s = 20.0
sample_time_s = 0.1
seed = 3
[initial]
u_mps = 0.5
heading_deg = 90.0
[wind]
kind = "paper-variable"
[controller]
kind = "open-loop"
sail_deg = 40.0
rudder_deg = 2.0
"""


@pytest.fixture
def scenario_file(tmp_path: Path):
    """Write TOML text to a scenario file and return its path."""

    def make(text: str = OPEN_LOOP, name: str = "scenario.toml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return make
