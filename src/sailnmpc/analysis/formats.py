"""Figure options of the command line: the image format (``--format``) and the time window
(``--window T0:T1``); light: no matplotlib import."""

from __future__ import annotations

import math
from enum import StrEnum

from sailnmpc.scenarios.schema import ScenarioError


class FigureFormat(StrEnum):
    """Image format of the figure files: the file suffix and matplotlib's ``savefig``
    format."""

    PNG = "png"
    SVG = "svg"


def parse_window(text: str) -> tuple[float, float]:
    """``"T0:T1"`` (s) as ``(t0, t1)``; raises a one-line ScenarioError naming ``--window``."""
    parts = text.split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        t0, t1 = float(parts[0]), float(parts[1])
    except ValueError:
        raise ScenarioError(
            f"--window: expected T0:T1 in seconds, e.g. 100:160 (got {text!r})"
        ) from None
    if not (math.isfinite(t0) and math.isfinite(t1) and 0.0 <= t0 < t1):
        raise ScenarioError(f"--window: expected 0 <= T0 < T1, both finite (got {text!r})")
    return t0, t1
