"""Speed polar of the Seagull at 12 m/s true wind: print the table and a few key points.

Run: ``python examples/polar.py`` (about 2 s).
"""

from __future__ import annotations

import math

from sailnmpc.analysis.polar_output import print_polar_table
from sailnmpc.model.params import Limits, seagull
from sailnmpc.model.polar import compute_polar


def main() -> None:
    polar = compute_polar(seagull(), Limits(), wind_speed_mps=12.0)
    print(print_polar_table(polar))
    nogo = math.degrees(polar.no_go_half_rad)
    print(f"no-go half-angle: {nogo:.1f} deg")
    for label, twa_deg in (("close-hauled", nogo), ("beam reach", 90.0), ("broad reach", 135.0)):
        twa = math.radians(twa_deg)
        print(
            f"{label} (TWA {twa_deg:.0f} deg): speed {polar.speed_at(twa):.2f} m/s, "
            f"sail {math.degrees(polar.sail_at(twa)):.1f} deg, "
            f"roll {math.degrees(polar.roll_at(twa)):.1f} deg"
        )


if __name__ == "__main__":
    main()
