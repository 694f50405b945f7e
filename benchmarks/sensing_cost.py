"""Cost of the sensing chain per control sample, beside the plant's and the NMPC's.

Run: ``python benchmarks/sensing_cost.py``. Runs ``paper-comb`` for 200 s with
``[sensors] preset = "typical"`` and reports, from the same process, the wall time per sample
of (a) the sensing chain (sensors + EKF correction and prediction + true-wind filter), replayed
on the run's own logged states, (b) the compiled plant step on the same states, and (c) the
NMPC's median solve time of the run; the ratios are what the numbers mean on a shared machine.
"""

from __future__ import annotations

import time

import numpy as np

from sailnmpc.api import load_scenario, simulate_scenario
from sailnmpc.campaign.edit import apply_overrides
from sailnmpc.core.types import WindSample

STATE_COLUMNS = ("u_mps", "v_mps", "p_radps", "r_radps", "phi_rad", "psi_rad", "x_m", "y_m")
STATE_COLUMNS += ("delta_s_rad", "delta_r_rad")


def main() -> None:
    scen, base = load_scenario("paper-comb")
    sets = {"scenario.duration_s": 200.0, "sensors.preset": "typical"}
    scen = apply_overrides(scen, sets, "benchmark")
    result = simulate_scenario(scen, base)
    setup = result.extra["setup"]
    states = np.column_stack([result[c] for c in STATE_COLUMNS])
    rates = np.column_stack([result["omega_s_radps"], result["omega_r_radps"]])
    speeds, froms = result["wind_speed_mps"], result["wind_from_rad"]
    winds = [WindSample(v, d) for v, d in zip(speeds, froms, strict=True)]
    sensing = setup.sensing
    sensing.reset()
    start = time.perf_counter()
    for k, (x, w) in enumerate(zip(states, winds, strict=True)):
        meas = sensing.sensors.measure(k, x, w)
        x_hat = sensing.estimator.correct(meas, x[8], x[9])
        wind_hat = sensing.wind.update(meas, x_hat)
        sensing.estimator.predict(rates[k], wind_hat)
    chain = (time.perf_counter() - start) / len(states)
    start = time.perf_counter()
    for x, w, r in zip(states, winds, rates, strict=True):
        setup.plant.step(x, r, w)
    plant = (time.perf_counter() - start) / len(states)
    nmpc = float(np.median(result["solve_time_s"]))
    print(f"sensing chain: {1e6 * chain:7.1f} us per sample")
    print(f"plant step:    {1e6 * plant:7.1f} us per sample (chain / plant = {chain / plant:.1f})")
    print(f"NMPC solve:    {1e6 * nmpc:7.1f} us median (chain / NMPC = {chain / nmpc:.2f})")


if __name__ == "__main__":
    main()
