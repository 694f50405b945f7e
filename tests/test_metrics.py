"""Metrics on synthetic logs with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sailnmpc.analysis.metrics import constraint_violations, leg_metrics, nogo_violations
from sailnmpc.model.params import Limits
from sailnmpc.sim.log import COLUMN_NAMES, Result


def _result(n: int, **cols: np.ndarray) -> Result:
    data = np.zeros((n, len(COLUMN_NAMES)))
    data[:, COLUMN_NAMES.index("t_s")] = 0.1 * np.arange(n)
    for name, values in cols.items():
        data[:, COLUMN_NAMES.index(name)] = values
    return Result(data=data, statuses=["ok"])


def test_a_tack_through_the_wind_is_not_a_nogo_violation():
    psi = np.radians(np.linspace(50.0, -50.0, 101))  # bow crosses the wind from 0
    ref = np.radians(np.where(np.arange(101) < 5, 50.0, -50.0))
    res = _result(101, psi_rad=psi, psi_ref_rad=ref)
    assert nogo_violations(res, Limits()) == 0


def test_sailing_back_into_the_zone_counts_each_sample():
    deg = np.array([50.0] * 10 + [40.0] * 7 + [50.0] * 5)
    res = _result(len(deg), psi_rad=np.radians(deg), psi_ref_rad=np.radians(np.full(22, 50.0)))
    assert nogo_violations(res, Limits()) == 7
    # with a 5 deg tolerance (wind-direction noise) 40 deg is still a violation, 42 is not
    assert nogo_violations(res, Limits(), math.radians(5.0)) == 0
    deg[10:17] = 38.0
    res = _result(len(deg), psi_rad=np.radians(deg), psi_ref_rad=np.radians(np.full(22, 50.0)))
    assert nogo_violations(res, Limits(), math.radians(5.0)) == 7


def test_constraint_violations_count_samples_beyond_table1():
    n = 10
    phi = np.zeros(n)
    phi[3] = math.radians(25.5)
    rates = np.zeros(n)
    rates[[1, 2]] = math.radians(10.0) + 1e-6
    res = _result(n, phi_rad=phi, omega_s_radps=rates, u_mps=np.full(n, 1.0))
    v = constraint_violations(res, Limits())
    assert v["roll"] == 1 and v["sail_rate"] == 2 and v["rudder_rate"] == 0 and v["speed"] == 0


def test_leg_metrics_are_absolute_values_per_leg():
    n = 20
    x_e = np.where(np.arange(n) < 10, -3.0, 1.0)
    y_e = np.where(np.arange(n) < 10, 4.0, 0.0)
    res = _result(n, x_e_m=x_e, y_e_m=y_e)
    legs = leg_metrics(res, [0.95, 1.95])
    assert legs[0]["x_e_mean_m"] == 3.0 and legs[0]["D_max_m"] == 5.0
    assert legs[1]["y_e_max_m"] == 0.0 and legs[1]["D_mean_m"] == 1.0


def test_leg_metrics_settled_window_and_speed_made_good():
    # one 20 s leg at U_A = 0.5 m/s; x_e falls behind 0.1 m/s for 10 s, then holds at -1 m
    n = 201
    t = 0.1 * np.arange(n)
    x_e = np.where(t < 10.0, -0.1 * t, -1.0) + 0.0
    res = _result(n, x_e_m=x_e)
    leg = leg_metrics(res, [20.0], [0.5], settle_s=5.0)[0]
    settled = np.abs(x_e[t > 5.0 + 1e-9])
    assert leg["x_e_settled_max_m"] == 1.0
    assert leg["x_e_settled_mean_m"] == pytest.approx(settled.mean())
    # made good = U_A + (x_e(end) - x_e(start of window)) / window
    slope = (x_e[-1] - x_e[t > 5.0 + 1e-9][0]) / (t[-1] - t[t > 5.0 + 1e-9][0])
    assert leg["made_good_mps"] == pytest.approx(0.5 + slope)
    assert "made_good_mps" not in leg_metrics(res, [20.0], settle_s=5.0)[0]
    assert "x_e_settled_max_m" not in leg_metrics(res, [20.0], settle_s=30.0)[0]
