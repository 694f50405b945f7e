"""How far a beam-on start with the wing at 0 heels, whatever the controller does.

The boat starts at u0 = 0.5 m/s, heading 90 deg, wind from the north, wing and rudder at 0.
Open loop, the wing is eased at its full 10 deg/s towards +90 or -90 deg with the rudder at
-30, 0 or +30 deg; the capsize stop is lifted (``plant.capsize_deg = 180``) so the whole roll
history shows. The smallest peak over these six moves is what any controller limited to the
paper's wing rate can hope for (issue 14: the beam-on starts of the acceptance grid)::

    python benchmarks/beam_on_start.py --wind-speed 12 16
"""

from __future__ import annotations

import argparse
import itertools
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from sailnmpc.api import simulate_scenario  # noqa: E402
from sailnmpc.scenarios.schema import parse_scenario  # noqa: E402


def peak_roll_deg(wind_speed: float, sail_deg: float, rudder_deg: float) -> tuple[float, float]:
    """Peak |roll| (deg) over 10 s and its time (s) for one open-loop ease."""
    data = {
        "scenario": {"name": "beam-on", "duration_s": 10.0},
        "initial": {"u_mps": 0.5, "heading_deg": 90.0},
        "wind": {"kind": "constant", "speed_mps": wind_speed, "from_deg": 0.0},
        "plant": {"capsize_deg": 180.0},
        "controller": {"kind": "open-loop", "sail_deg": sail_deg, "rudder_deg": rudder_deg},
    }
    res = simulate_scenario(parse_scenario(data, "beam-on"), Path("."))
    roll = np.degrees(np.abs(res["phi_rad"]))
    k = int(np.argmax(roll))
    return float(roll[k]), float(res["t_s"][k])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wind-speed", type=float, nargs="+", default=[12.0, 16.0])
    args = ap.parse_args()
    for ws in args.wind_speed:
        best = 180.0
        for sail, rudder in itertools.product((90.0, -90.0), (-30.0, 0.0, 30.0)):
            peak, t = peak_roll_deg(ws, sail, rudder)
            best = min(best, peak)
            print(
                f"wind {ws:4.1f} m/s, wing -> {sail:+5.0f}, rudder {rudder:+4.0f}: "
                f"peak |roll| {peak:5.1f} deg at t = {t:.1f} s"
            )
        print(f"wind {ws:4.1f} m/s: least peak |roll| over the six moves {best:.1f} deg")


if __name__ == "__main__":
    main()
