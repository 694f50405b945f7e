"""A scenario built in code: PID holding u = 1 m/s and a 130 deg heading for 20 s, then the
run folder, its HTML report and a short animation.

Run: ``python examples/custom_scenario.py [OUT]`` (a few seconds; writes ``OUT``, default
``out/custom-pid``).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from sailnmpc.analysis.animate import animate
from sailnmpc.analysis.report import write_report
from sailnmpc.api import run_to_dir
from sailnmpc.scenarios.schema import parse_scenario

SCENARIO = {
    "scenario": {
        "name": "custom-pid",
        "description": "PID, u_d = 1 m/s, psi_d = 130 deg, wind 12 m/s from north",
        "duration_s": 20.0,
        "sample_time_s": 0.1,
        "seed": 7,
    },
    "initial": {"u_mps": 0.5, "heading_deg": 90.0},
    "wind": {"kind": "constant", "speed_mps": 12.0, "from_deg": 0.0},
    "reference": {
        "kind": "setpoints",
        "schedule": [{"t_s": 0.0, "u_mps": 1.0, "heading_deg": 130.0}],
    },
    "controller": {"kind": "pid", "kp_speed": 1e-4, "kp_heading": 0.6},
}


def main(out: Path) -> None:
    scen = parse_scenario(SCENARIO, source="custom_scenario.py")
    result, summary = run_to_dir(scen, Path("."), out, force=True)  # rerun: replace
    m = summary["metrics"]
    heading = math.degrees(result["psi_rad"][-1]) % 360.0
    print(f"simulated {result.t_s[-1]:.1f} s with {scen.controller.kind}: {m['termination']}")
    print(f"final speed u: {result['u_mps'][-1]:.3f} m/s (reference 1.000)")
    print(f"final heading: {heading:.1f} deg (reference 130.0)")
    print(f"max |roll|: {m['max_abs_roll_deg']:.2f} deg")
    print(f"report: {write_report(out)}")
    for path in animate(out, fps=10.0, max_frames=30):
        print(f"animation: {path}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out/custom-pid"))
