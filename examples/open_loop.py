"""Open loop: load the shipped ``open-loop-beam-reach`` scenario, simulate it, print the result.

Run: ``python examples/open_loop.py`` (well under a second of simulation).
"""

from __future__ import annotations

import math

import numpy as np

from sailnmpc.api import load_scenario, simulate_scenario


def main() -> None:
    scen, base = load_scenario("open-loop-beam-reach")
    result = simulate_scenario(scen, base)
    t = result.t_s
    print(f"scenario: {scen.scenario.name} ({scen.scenario.description})")
    print(f"samples: {len(result)}, termination: {result.termination}")
    print(f"final time: {t[-1]:.1f} s")
    print(f"final speed u: {result['u_mps'][-1]:.3f} m/s")
    print(f"final heading: {math.degrees(result['psi_rad'][-1]) % 360.0:.1f} deg")
    print(f"max |roll|: {np.degrees(np.max(np.abs(result['phi_rad']))):.1f} deg")
    print(f"position: x north {result['x_m'][-1]:.1f} m, y east {result['y_m'][-1]:.1f} m")


if __name__ == "__main__":
    main()
