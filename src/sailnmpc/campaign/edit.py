"""Campaign value syntax (``--vary`` / ``--rotate`` / ``--set`` texts) and scenario editing:
dotted-path assignment, whole-scenario rotation, run ids. Used by :mod:`sailnmpc.campaign.spec`,
:mod:`sailnmpc.campaign.runner` and by ``sailnmpc run | compare | sweep --set``.
"""

from __future__ import annotations

import math
import re
from typing import Any

from sailnmpc.scenarios import schema
from sailnmpc.scenarios.schema import ScenarioError

# --------------------------------------------------------------------- value syntax


def _scalar(text: str) -> Any:
    t = text.strip()
    low = t.lower()
    if low in ("true", "false"):
        return low == "true"
    for conv in (int, float):
        try:
            return conv(t)
        except ValueError:
            pass
    return t


def numeric(v: Any) -> bool:
    """A finite int or float (not a bool)."""
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _is_int_text(text: str) -> bool:
    return re.fullmatch(r"\s*[+-]?\d+\s*", text) is not None


def _is_utc_times(text: str) -> bool:
    """Whether ``text`` is a comma list of ISO 8601 times (their colons are no range)."""
    stamp = r"\s*\d{4}-\d\d-\d\dT\d\d:\d\d(:\d\d)?(\.\d+)?(Z|[+-]\d\d:\d\d)?\s*"
    return all(re.fullmatch(stamp, item) for item in text.split(","))


def parse_values(text: str, what: str) -> list[Any]:
    """Values of a ``--vary``/``--rotate`` text.

    Parameters
    ----------
    text : str
        ``a:b:step`` (end-exclusive like ``range``, floats allowed, ``a:b`` means step 1;
        integers stay integers) or a comma list ``v1,v2,...`` (numbers, true/false, words,
        ISO 8601 times such as ``2019-08-25T10:00:00Z``).
    what : str
        The option, for the error message.

    Returns
    -------
    list
        The values, in order.
    """
    if ":" in text and not _is_utc_times(text):
        parts = text.split(":")
        if len(parts) not in (2, 3):
            raise ScenarioError(f"{what}: expected a:b:step or a comma list (got {text!r})")
        try:
            nums = [float(p) for p in parts]
        except ValueError:
            raise ScenarioError(f"{what}: range bounds must be numbers (got {text!r})") from None
        a, b = nums[0], nums[1]
        step = nums[2] if len(nums) == 3 else 1.0
        if not all(math.isfinite(x) for x in (a, b, step)) or step == 0.0:
            raise ScenarioError(f"{what}: range step must be finite and non-zero (got {text!r})")
        n = max(0, math.ceil((b - a) / step - 1e-9))
        if n == 0:
            raise ScenarioError(f"{what}: empty range {text!r}")
        if n > 100_000:
            raise ScenarioError(f"{what}: range {text!r} has too many values ({n})")
        as_int = all(_is_int_text(p) for p in parts)
        values = [round(a + i * step, 12) for i in range(n)]
        return [int(v) for v in values] if as_int else values
    items = [s for s in text.split(",")]
    if not text.strip() or any(not s.strip() for s in items):
        raise ScenarioError(f"{what}: empty value in {text!r}")
    return [_scalar(s) for s in items]


def parse_assignment(text: str, what: str) -> tuple[str, list[Any]]:
    """``PATH=VALUES`` (as for ``--vary``) -> (dotted path, values)."""
    path, sep, values = text.partition("=")
    path = path.strip()
    if not sep or not path:
        raise ScenarioError(f"{what} {text}: expected FIELD=VALUES, e.g. wind.from_deg=0:360:45")
    return path, parse_values(values, f"{what} {path}")


def parse_overrides(texts: list[str], what: str = "--set") -> dict[str, Any]:
    """``FIELD=VALUE`` texts (one value each, syntax of :func:`parse_values`) -> {path: value};
    a later text for the same path wins."""
    overrides: dict[str, Any] = {}
    for text in texts:
        path, values = parse_assignment(text, what)
        if len(values) != 1:
            raise ScenarioError(f"{what} {path}: expected one value (got {len(values)})")
        overrides[path] = values[0]
    return overrides


# ----------------------------------------------------------------- scenario editing


def path_parts(path: str) -> list[str]:
    """The keys of a dotted path, list indices as strings: ``a.b[0].c`` -> ``[a, b, 0, c]``."""
    return [p for p in re.sub(r"\[(\d+)\]", r".\1", path).split(".") if p != ""]


def set_path(data: dict[str, Any], path: str, value: Any, source: str) -> None:
    """Set the dotted ``path`` (list items by index: ``reference.legs.0.duration_s`` or
    ``reference.legs[0].duration_s``) in ``data`` in place; missing tables are created."""
    parts = path_parts(path)
    if not parts:
        raise ScenarioError(f"{source}: empty field name")
    node: Any = data
    for i, part in enumerate(parts[:-1]):
        where = ".".join(parts[: i + 1])
        if isinstance(node, list):
            node = node[_index(part, len(node), where, source)]
            continue
        if not isinstance(node, dict):
            raise ScenarioError(f"{source}: {where}: not a table, cannot set {path}")
        if node.get(part) is None:
            node[part] = {}
        node = node[part]
    last = parts[-1]
    if isinstance(node, list):
        node[_index(last, len(node), path, source)] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise ScenarioError(f"{source}: {'.'.join(parts[:-1])}: not a table, cannot set {path}")


def _index(part: str, n: int, where: str, source: str) -> int:
    if not part.isdigit() or int(part) >= n:
        raise ScenarioError(f"{source}: {where}: expected a list index below {n}")
    return int(part)


def _wrap_deg(a: float) -> float:
    return (a + 180.0) % 360.0 - 180.0


def rotate_data(data: dict[str, Any], angle_deg: float, source: str) -> None:
    """Turn the scenario (in place) by ``angle_deg`` clockwise about the origin (the wind, a
    current and the waves with it)."""
    if angle_deg % 360.0 == 0.0:
        return
    c, s = math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))

    def turn_xy(table: dict[str, Any], kx: str, ky: str) -> None:
        x, y = table.get(kx, 0.0), table.get(ky, 0.0)
        table[kx], table[ky] = round(c * x - s * y, 9), round(s * x + c * y, 9)

    wind = data.get("wind") or {"kind": "constant"}
    if wind.get("kind") == "csv":
        raise ScenarioError(f"{source}: wind: a csv wind cannot be rotated")
    wind["from_deg"] = _wrap_deg(wind.get("from_deg", 0.0) + angle_deg)
    data["wind"] = wind
    current = data.get("current")
    if current is not None:  # where the water flows to turns with the rest
        if current.get("kind") == "csv":
            raise ScenarioError(f"{source}: current: a csv current cannot be rotated")
        current["towards_deg"] = _wrap_deg(current.get("towards_deg", 0.0) + angle_deg)
    if data.get("waves") is not None:
        data["waves"]["from_deg"] = _wrap_deg(data["waves"].get("from_deg", 0.0) + angle_deg)
    initial = data.setdefault("initial", {})
    initial["heading_deg"] = _wrap_deg(initial.get("heading_deg", 0.0) + angle_deg)
    turn_xy(initial, "x_m", "y_m")
    turn_reference(data, angle_deg)
    ref = data.get("reference") or {}
    if ref.get("kind") == "trajectory":
        turn_xy(ref, "start_x_m", "start_y_m")


def turn_reference(data: dict[str, Any], angle_deg: float) -> None:
    """Turn only what the boat is asked to sail (in place): every set-point heading and every
    trajectory leg's course by ``angle_deg`` clockwise (the start point, the wind and the
    initial state stay). A campaign's ``course_deg`` axis: with a base reference heading 0
    and the wind from 0 the value is the course off the wind."""
    ref = data.get("reference") or {}
    for leg in ref.get("legs", []) if ref.get("kind") == "trajectory" else []:
        leg["course_deg"] = _wrap_deg(leg["course_deg"] + angle_deg)
    for entry in ref.get("schedule", []) if ref.get("kind") == "setpoints" else []:
        entry["heading_deg"] = _wrap_deg(entry["heading_deg"] + angle_deg)


def format_value(value: Any) -> str:
    """A value as it appears in run ids and option echoes (``0.5``, ``true``, ``rk4``)."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:g}"
    return re.sub(r"[^A-Za-z0-9._+-]", "-", str(value))


def run_id(values: dict[str, Any], seed: int) -> str:
    """Stable, readable run name: ``rotate=45_seed=3``."""
    return "_".join([f"{k}={format_value(v)}" for k, v in values.items()] + [f"seed={seed}"])


def drop_none(data: dict[str, Any]) -> dict[str, Any]:
    """Drop ``None`` entries (defaults), as in a TOML file, so the mapping re-validates."""
    out: dict[str, Any] = {}
    for k, v in data.items():
        if v is None:
            continue
        if isinstance(v, dict):
            out[k] = drop_none(v)
        elif isinstance(v, list):
            out[k] = [drop_none(x) if isinstance(x, dict) else x for x in v]
        else:
            out[k] = v
    return out


def apply_overrides(
    scen: schema.Scenario, overrides: dict[str, Any], source: str
) -> schema.Scenario:
    """The scenario with the dotted-path ``overrides`` set, validated again by the one schema
    (an unknown key or a bad value raises :class:`ScenarioError` naming ``source`` and the
    field). No overrides: the scenario itself."""
    if not overrides:
        return scen
    data = drop_none(scen.model_dump(mode="json"))
    for path, value in overrides.items():
        set_path(data, path, value, source)
    return schema.parse_scenario(data, source)
