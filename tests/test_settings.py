"""One source per setting: every scenario section is generated from the settings dataclass it
builds, so an empty section builds exactly the dataclass defaults, file keys in degrees become
the dataclass's radians, and a value set in a file reaches the dataclass unchanged."""

from __future__ import annotations

import dataclasses
import math

import pytest

from sailnmpc.control.settings import MpcSettings, PidGains
from sailnmpc.guidance.los import GuidanceParams
from sailnmpc.model.params import Limits, PlantConfig
from sailnmpc.scenarios import schema, sections

CASES = [
    (GuidanceParams, schema.GuidanceSection, {}, {"no_go_half_rad": Limits().no_go_half_rad}),
    (Limits, schema.LimitsSection, {}, {}),
    (PlantConfig, schema.PlantSection, {}, {"sample_time_s": 0.1}),
    (PidGains, schema.PidSection, {"kind": "pid"}, {}),
    (MpcSettings, schema.MpcSection, {"kind": "mpc"}, {"sample_time_s": 0.1}),
]


@pytest.mark.parametrize(("cls", "section", "kind", "fixed"), CASES)
def test_empty_section_builds_the_dataclass_defaults(cls, section, kind, fixed):
    assert sections.build(cls, section(**kind), **fixed) == cls()


@pytest.mark.parametrize(("cls", "section", "kind", "fixed"), CASES)
def test_every_dataclass_field_is_reachable_from_a_file(cls, section, kind, fixed):
    keys = set(section.model_fields)
    for f in dataclasses.fields(cls):
        if f.name not in fixed:
            assert sections.file_key(f.name)[0] in keys, f.name


def test_degrees_in_the_file_are_radians_in_the_dataclass():
    g = schema.GuidanceSection(overshoot_deg=7.5, beta_max_deg=12.0, k4=0.3)
    params = sections.build(GuidanceParams, g, no_go_half_rad=math.radians(40.0))
    assert params.overshoot_rad == math.radians(7.5)
    assert params.beta_max_rad == math.radians(12.0)
    assert params.k4 == 0.3
    lim = sections.build(Limits, schema.LimitsSection(sail_rate_max_degps=20.0))
    assert lim.sail_rate_max_radps == math.radians(20.0)
    mpc = sections.build(
        MpcSettings, schema.MpcSection(kind="mpc", Q=[0.0, 1.0]), sample_time_s=0.2
    )
    assert mpc.Q == (0.0, 1.0) and mpc.sample_time_s == 0.2
