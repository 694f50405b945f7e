"""Figures readable at any length, checked on the data drawn (not the pixels): a 3000 s run
is drawn as bins (at most a few thousand points per line, means and min-max equal to the
samples'), a 60 s window at full resolution; the tack and corner close-ups are chosen from
the log as documented."""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.collections import PolyCollection

from sailnmpc.analysis import closeup, plots
from sailnmpc.analysis.formats import parse_window
from sailnmpc.scenarios.schema import ScenarioError
from sailnmpc.sim.log import COLUMN_NAMES, Result

DT = 0.1
RATE = math.radians(10.0)


def synthetic_comb(duration_s: float = 3000.0) -> Result:
    """A log shaped like the comb's: three legs, the middle one upwind with a tack every
    28 s, rates chattering at +-10 deg/s, a gusty wind; x_e peaks at t = 1500.5 s."""
    t = np.arange(int(round(duration_s / DT))) * DT
    data = np.zeros((len(t), len(COLUMN_NAMES)))
    col = {name: data[:, j] for j, name in enumerate(COLUMN_NAMES)}
    col["t_s"][:] = t
    upwind = (t >= 1000.0) & (t < 2000.0)
    col["mode"][:] = np.where(upwind, 2, 1)
    col["tack"][:] = np.where(upwind, np.where(((t - 1000.0) // 28.0) % 2 == 0, 1, -1), 0)
    col["u_mps"][:] = 1.0 + 0.3 * np.sin(2 * np.pi * t / 28.0) * upwind
    col["u_ref_mps"][:] = 1.0
    col["psi_rad"][:] = np.where(upwind, 0.8 * col["tack"], np.pi / 2)
    col["psi_ref_rad"][:] = col["psi_rad"]
    col["wind_speed_mps"][:] = 12.0 + 2.0 * np.sin(2.7 * t)
    col["wind_from_rad"][:] = math.radians(5.0) * np.sin(3.1 * t)
    sign = np.where(np.arange(len(t)) % 2 == 0, 1.0, -1.0)
    col["omega_s_radps"][:] = RATE * sign  # at the limit every sample
    col["omega_r_radps"][:] = 0.5 * RATE * sign  # never at the limit
    col["x_d_m"][:] = np.where(t < 1000.0, 0.0, np.minimum(t - 1000.0, 1000.0) * 0.5)
    col["y_d_m"][:] = np.minimum(t, 1000.0)
    col["x_m"][:], col["y_m"][:] = col["x_d_m"], col["y_d_m"]
    col["x_e_m"][:] = 0.1 * np.sin(t)
    col["x_e_m"][(t > 1000.0) & (t < 1010.0)] = 5.0  # the corner into the upwind leg
    col["x_e_m"][np.isclose(t, 1500.5)] = 3.0  # the largest settled |x_e|
    return Result(data=data, statuses=["ok"])


SPEC = closeup.FigureSpec(
    title="synthetic",
    corridor_m=10.0,
    corner_times_s=(1000.0, 2000.0),
    settle_s=100.0,
    rate_limits_radps=(RATE, RATE),
)


@pytest.fixture(scope="module")
def comb() -> Result:
    return synthetic_comb()


def _drawn(ax) -> tuple[list[int], list[int]]:
    """Points per line and vertices per filled band of one axes."""
    lines = [len(ln.get_xdata()) for ln in ax.get_lines()]
    bands = [
        sum(len(p.vertices) for p in c.get_paths())
        for c in ax.collections
        if isinstance(c, PolyCollection)
    ]
    return lines, bands


def test_a_3000_s_run_draws_at_most_a_few_thousand_points_per_line(comb: Result) -> None:
    fig = plots.states_plot(comb, "synthetic", rate_limits_radps=SPEC.rate_limits_radps)
    axes = fig.axes
    assert len(comb) == 30000
    for ax in axes:
        lines, bands = _drawn(ax)
        assert lines and max(lines) <= plots.LONG_RUN_BINS, (ax.get_title(), lines)
        assert all(n <= 2 * plots.LONG_RUN_BINS + 8 for n in bands), (ax.get_title(), bands)
    wind, rates = axes[4], axes[5]
    assert wind.get_title() == "(e) true wind" and rates.get_title().startswith("(f)")
    assert len(_drawn(wind)[1]) == 2  # speed and direction each with a min-max band
    # the bins are means of 60 samples (6 s) and the band their min-max
    (speed, _) = wind.get_lines()
    samples = comb["wind_speed_mps"].reshape(plots.LONG_RUN_BINS, -1)
    np.testing.assert_allclose(speed.get_ydata(), samples.mean(axis=1))
    np.testing.assert_allclose(speed.get_xdata(), comb.t_s.reshape(500, -1).mean(axis=1))
    band = wind.collections[0].get_paths()[0].vertices[:, 1]
    assert band.max() == pytest.approx(samples.max()) and band.min() == pytest.approx(samples.min())
    # the rates: mean |rate| per bin, the share of the time at the limit in the legend
    sail, rudder = rates.get_lines()
    np.testing.assert_allclose(sail.get_ydata(), 10.0)
    np.testing.assert_allclose(rudder.get_ydata(), 5.0)
    assert "limit 100% of the time" in sail.get_label()
    assert "limit 0% of the time" in rudder.get_label()
    assert "6 s bins" in fig.texts[0].get_text()  # the suptitle says what is drawn


def test_a_60_s_window_is_drawn_at_full_resolution(comb: Result) -> None:
    fig = plots.states_plot(comb, window=(1100.0, 1160.0), rate_limits_radps=(RATE, RATE))
    expected = comb.t_s[(comb.t_s >= 1100.0) & (comb.t_s <= 1160.0)]
    assert len(expected) == 601
    for ax in fig.axes:
        assert not [c for c in ax.collections if isinstance(c, PolyCollection)]
        for ln in ax.get_lines():
            np.testing.assert_array_equal(ln.get_xdata(), expected)
    sail = fig.axes[5].get_lines()[0]
    np.testing.assert_allclose(np.abs(sail.get_ydata()), 10.0)  # the rates as they are


def test_window_slice_and_parse_window() -> None:
    t = np.arange(10) * 0.5
    assert plots.window_slice(t, (1.0, 2.0)) == slice(2, 5)
    assert plots.window_slice(t, None) == slice(0, 10)
    with pytest.raises(ValueError, match="holds no sample"):
        plots.window_slice(t, (7.0, 9.0))
    assert parse_window("100:160") == (100.0, 160.0)
    assert parse_window(" 0.5 : 2 ") == (0.5, 2.0)
    for bad in ("160:100", "1:1", "a:b", "1", "1:2:3", "-1:5", "0:inf"):
        with pytest.raises(ScenarioError, match="--window"):
            parse_window(bad)


def test_closeups_are_chosen_from_the_log(comb: Result) -> None:
    settled = closeup.settled_mask(comb.t_s, SPEC.corner_times_s, SPEC.settle_s)
    t = comb.t_s
    assert not settled[(t < 100.0) | ((t >= 1000.0) & (t < 1100.0))].any()
    assert settled[(t >= 1100.0) & (t < 2000.0)].all()
    tacks = closeup.tack_times(comb)
    np.testing.assert_allclose(np.diff(tacks), 28.0, atol=DT)  # every 28 s, upwind only
    assert tacks.min() > 1000.0 and tacks.max() < 2000.0
    windows = closeup.choose_closeups(comb, SPEC)
    # the tack nearest the largest settled |x_e| (1500.5 s) is at 1000 + 18 * 28 = 1504 s
    assert windows["tack"] == pytest.approx((1474.0, 1534.0), abs=1.01 * DT)
    # the corner followed by the larger error (5 m at 1000 s, none after 2000 s)
    assert windows["corner"] == pytest.approx((985.0, 1045.0))
    short = synthetic_comb(100.0)
    assert closeup.choose_closeups(short, SPEC) == {}  # the whole run is a close-up


def test_figure_spec_from_an_expanded_scenario() -> None:
    scenario = {
        "scenario": {"name": "s"},
        "reference": {
            "kind": "trajectory",
            "legs": [{"duration_s": 10.0}, {"duration_s": 20.0}, {"duration_s": 5.0}],
        },
        "guidance": {"corridor_m": 4.0},
        "analysis": {"leg_settle_s": 7.0, "settle_s": 3.0},
        "limits": {"sail_rate_max_degps": 10.0, "rudder_rate_max_degps": 20.0},
    }
    spec = closeup.FigureSpec.from_scenario(scenario)
    assert spec.corner_times_s == (10.0, 30.0) and spec.corridor_m == 4.0
    assert spec.settle_s == 7.0
    assert spec.rate_limits_radps == pytest.approx((math.radians(10), math.radians(20)))
    scenario["reference"] = {"kind": "setpoints", "schedule": [{"t_s": 0.0}, {"t_s": 50.0}]}
    spec = closeup.FigureSpec.from_scenario(scenario)
    assert spec.corner_times_s == (50.0,) and spec.corridor_m is None and spec.settle_s == 3.0
