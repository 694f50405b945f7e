"""Wind models: the paper's variable wind statistics, determinism, CSV interpolation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sailnmpc.environment.wind import ConstantWind, CsvWind, PaperVariableWind


def test_constant_wind_is_constant():
    w = ConstantWind(8.0, 1.0)
    assert w.at(0.0) == w.at(123.4)
    assert w.at(5.0).speed_mps == 8.0 and w.at(5.0).from_rad == 1.0


def test_paper_wind_bounds_and_mean():
    w = PaperVariableWind(seed=7, speed_mps=12.0, from_rad=0.0)
    samples = [w.at(0.1 * k) for k in range(20000)]
    speed = np.array([s.speed_mps for s in samples])
    dirs = np.degrees([s.from_rad for s in samples])
    t = 0.1 * np.arange(20000)
    residual = speed - 12.0 - np.sin(0.2 * np.pi * t)
    # noise is U(-1, 1): bounded by 1, mean 0, variance 1/3
    assert np.max(np.abs(residual)) <= 1.0 + 1e-12
    assert abs(np.mean(residual)) < 0.02
    assert abs(np.var(residual) - 1.0 / 3.0) < 0.02
    assert np.max(np.abs(dirs)) <= 5.0 + 1e-9
    assert abs(np.mean(dirs)) < 0.1


def test_paper_wind_is_held_over_a_sample_and_order_independent():
    a = PaperVariableWind(seed=3)
    b = PaperVariableWind(seed=3)
    late = b.at(1000.0)
    assert a.at(1000.0) == late
    assert a.at(1000.05) == late  # held within the 0.1 s sample
    assert PaperVariableWind(seed=4).at(1000.0) != late


def test_paper_wind_mean_direction_is_a_field():
    w = PaperVariableWind(
        seed=1,
        from_rad=math.radians(90.0),
        direction_noise_rad=0.0,
        speed_noise_mps=0.0,
        sine_amplitude_mps=0.0,
        speed_mps=8.0,
    )
    assert w.at(3.0).from_rad == pytest.approx(math.radians(90.0))
    assert w.at(3.0).speed_mps == pytest.approx(8.0)


def test_csv_wind_interpolates_through_north(tmp_path):
    f = tmp_path / "w.csv"
    f.write_text("t_s,speed_mps,from_deg\n0,10,350\n10,20,10\n")
    w = CsvWind(f)
    mid = w.at(5.0)
    assert mid.speed_mps == pytest.approx(15.0)
    assert mid.from_rad == pytest.approx(0.0, abs=1e-12)
    assert w.at(-5.0).speed_mps == 10.0 and w.at(50.0).speed_mps == 20.0


@pytest.mark.parametrize(
    ("body", "needle"),
    [
        ("0,10,0\n5,,0\n", "gap"),
        ("0,10,0\n5,10,0\n4,10,0\n", "strictly increasing"),
        ("0,10,0\n5,nan,0\n", "non-finite"),
        ("0,-1,0\n", "speed_mps must be >= 0"),
    ],
)
def test_csv_wind_rejects_bad_files(tmp_path, body, needle):
    f = tmp_path / "w.csv"
    f.write_text("t_s,speed_mps,from_deg\n" + body)
    with pytest.raises(ValueError, match=needle) as err:
        CsvWind(f)
    assert "\n" not in str(err.value) and "wind.file" in str(err.value)
