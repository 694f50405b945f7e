"""Settings presets: ``[scenario] preset = "paper"`` gives the paper's literal tuning.

Every setting has one default, in the section (or the settings dataclass) that owns it: the
configuration that works on scenarios nobody tuned for (README, "Deviations"). The paper's
literal values of the settings where the defaults deviate are this module's :data:`PAPER`
table, one entry per section; ``preset = "paper"`` fills them in for every key the file does
not give (an explicit key always wins). The deviations that apply under both presets
(offset-free speed, hard roll bound, the no-go constraint's resumption, the PID sheet) keep
their own settings and are not part of a preset.
"""

from __future__ import annotations

import copy
from typing import Any

#: the presets a scenario may name
PRESETS = ("default", "paper")

#: the paper's values of the settings whose defaults deviate (Tables 4 and 8, spec 5):
#: ``guidance`` is the ``[guidance]`` table, ``nmpc`` every ``kind = "nmpc"`` table
#: (``[controller]`` and ``[compare].controllers``); R follows P when omitted (Table 4)
PAPER: dict[str, dict[str, Any]] = {
    "guidance": {
        "k4": 0.05,
        "polar_margin": 0.9,
        "tack_lead_s": 0.0,
        "corner_tack_s": 0.0,
        "corner_lead_s": 0.0,
        "zigzag_speed_floor": 0.0,
        "zigzag_tack_speed_mps": 0.0,
        "los_lead_s": 0.0,
        "target_fraction": 0.0,
        "nogo_setpoints": "as-given",
        "leeward_tack": "none",
    },
    "nmpc": {"P": [5.0, 0.0, 0.0, 0.0, 5.0, 16.0, 0.0, 0.0], "start_ease_roll_max_deg": 0.0},
}


def _fill(table: Any, values: dict[str, Any]) -> None:
    if isinstance(table, dict):
        for key, value in values.items():
            table.setdefault(key, copy.deepcopy(value))


def apply_preset(data: Any) -> Any:
    """The decoded scenario mapping with its preset's values filled in for the keys it omits
    (a copy; the mapping itself for ``preset = "default"`` or anything not a mapping)."""
    if not isinstance(data, dict):
        return data
    meta = data.get("scenario")
    preset = meta.get("preset", "default") if isinstance(meta, dict) else "default"
    if preset != "paper":
        return data
    out = copy.deepcopy(data)
    out.setdefault("guidance", {})
    _fill(out["guidance"], PAPER["guidance"])
    tables = [out.get("controller")]
    compare = out.get("compare")
    if isinstance(compare, dict) and isinstance(compare.get("controllers"), list):
        tables += compare["controllers"]
    for table in tables:
        if isinstance(table, dict) and table.get("kind") == "nmpc":
            _fill(table, PAPER["nmpc"])
    return out
