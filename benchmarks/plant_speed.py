"""Plant speed: RK4 control samples per second and the wall time of a 3000 s open-loop run.

Run: ``python benchmarks/plant_speed.py``. Reports, in one process, the compiled plant
(default) beside the interpreted CasADi SX plant (``SAILNMPC_NO_CODEGEN`` path), as a ratio.
"""

from __future__ import annotations

import time

import numpy as np

from sailnmpc.codegen import BufferedFunction
from sailnmpc.core.types import WindSample
from sailnmpc.environment.wind import PaperVariableWind
from sailnmpc.model.params import Limits, PlantConfig, seagull
from sailnmpc.model.plant import Plant, build_sample_map


def samples_per_second(step, n: int = 20000) -> float:
    x = np.zeros(10)
    x[0], x[5] = 0.5, 1.5
    wind = WindSample(12.0, 0.0)
    rates = np.array([0.1, 0.0])
    start = time.perf_counter()
    for _ in range(n):
        x = step(x, rates, wind)
    return n / (time.perf_counter() - start)


def main() -> None:
    bp, lim = seagull(), Limits()
    plant = Plant(bp, lim, PlantConfig())
    interp = Plant(bp, lim, PlantConfig())
    interp._step = BufferedFunction(build_sample_map(bp, 0.1, 10))
    fast = samples_per_second(plant.step)
    slow = samples_per_second(interp.step)
    print(
        f"compiled plant:    {fast:10.0f} samples/s ({1e6 / fast:6.1f} us per 0.1 s sample, "
        f"10 RK4 sub-steps)"
    )
    print(
        f"interpreted plant: {slow:10.0f} samples/s ({1e6 / slow:6.1f} us) ratio {fast / slow:.1f}x"
    )

    from sailnmpc.control.openloop import OpenLoopController
    from sailnmpc.guidance.setpoints import SetpointSchedule
    from sailnmpc.sim.loop import Setup, simulate

    x0 = np.zeros(10)
    x0[0], x0[5] = 0.5, np.pi / 2
    setup = Setup(
        plant=plant,
        wind=PaperVariableWind(seed=1),
        reference=SetpointSchedule([(0.0, 1.0, np.pi / 2)]),
        controller=OpenLoopController([(0.0, np.radians(40.0), 0.0)], lim, 0.1),
        duration_s=3000.0,
        initial_state=x0,
    )
    res = simulate(setup)

    from sailnmpc.guidance.tracking import TrajectoryGuidance
    from sailnmpc.guidance.trajectory import StraightLegTrajectory
    from sailnmpc.model.polar import compute_polar

    start = time.perf_counter()
    polar = compute_polar(bp, lim, 12.0)
    t_polar = time.perf_counter() - start
    legs = [(1000.0, 1.0, np.pi / 2), (1000.0, 0.5, 0.0), (1000.0, 1.0, -np.pi / 2)]
    guid = TrajectoryGuidance(StraightLegTrajectory(legs), speed_limit=polar.u_max)
    state = np.array([1.0, 0.05, 0, 0, 0.1, 1.5, 3.0, 500.0, 0.3, 0.0])
    wind = WindSample(12.0, 0.02)
    n = 20000
    start = time.perf_counter()
    for k in range(n):
        guid(500.0 + 0.1 * k, state, wind)
    t_guid = (time.perf_counter() - start) / n
    print(
        f"speed polar at 12 m/s (37 angles): {t_polar:.2f} s; trajectory guidance with the "
        f"polar's U_max: {t_guid * 1e6:.1f} us per call"
    )
    print(
        f"3000 s open-loop run (30 000 samples, wind + loop + plant + log): "
        f"{res.wall_time_s:.2f} s wall ({res.wall_time_s / len(res) * 1e6:.1f} us per sample)"
    )


if __name__ == "__main__":
    main()
