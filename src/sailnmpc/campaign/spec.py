"""Campaign description: what to vary, how, and the list of runs it expands to.

A campaign is a base scenario, a list of :class:`Variation` (each a named list of values)
and a list of wind seeds. Its runs are the cartesian product of the variations' values
times the seeds. Three kinds of variation:

``set``
    ``--vary wind.from_deg=0:360:45`` sets a dotted scenario field (plant *and* controller).
``rotate``
    ``--rotate 0:360:45`` turns the whole scenario by an angle (deg, clockwise): the mean
    wind direction, the trajectory legs' courses and start point, the set-point headings and
    the initial heading and position. The comb's upwind leg stays upwind.
``mismatch``
    ``--mismatch boat.sail_area_m2=0.8,1.0,1.2`` multiplies the *plant's* boat parameter by
    the factor; the controller (and the guidance's polar) keep the nominal boat.

Every run's scenario is re-validated with :func:`~sailnmpc.scenarios.schema.parse_scenario`
before anything runs, so a bad field is a one-line :class:`ScenarioError` naming it. Each
run's ``scenario.seed`` is its seed (and so the wind's: an explicit ``wind.seed`` is dropped).

Campaign files (strict like scenarios: an unknown key is a one-line error)::

    [campaign]
    scenario = "paper-comb"          # shipped name, or a path relative to this file
    seeds = 8                        # seeds seed_start .. seed_start + seeds - 1
    seed_start = 1
    rotate_deg = [0, 45, 90]         # optional
    capsize_deg = 60.0               # |roll| beyond this: the run failed (capsized)
    figures = false                  # each run's PNGs
    [campaign.set]                   # dotted overrides of the base scenario
    "scenario.duration_s" = 600.0
    [campaign.vary]                  # dotted field -> list of values
    "boat.mass_kg" = [200.0, 230.0]
    [campaign.mismatch]              # plant boat field -> list of factors
    "boat.sail_area_m2" = [0.8, 1.0, 1.2]
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, ValidationError

from sailnmpc.scenarios import schema
from sailnmpc.scenarios.schema import ScenarioError

VariationKind = Literal["set", "rotate", "mismatch"]


@dataclass(frozen=True)
class Variation:
    """One campaign axis: ``key`` names it in run ids and tables (``rotate``, ``wind.from_deg``,
    ``mismatch.boat.sail_area_m2``); ``path`` is the dotted scenario field it acts on."""

    kind: VariationKind
    path: str
    values: tuple[Any, ...]

    @property
    def key(self) -> str:
        if self.kind == "rotate":
            return "rotate"
        if self.kind == "mismatch":
            return f"mismatch.{self.path}"
        return self.path


@dataclass(frozen=True)
class RunSpec:
    """One run, self-contained and picklable (it travels to process-pool or Dask workers).

    ``scenario`` is the plant's scenario as a plain mapping (already validated);
    ``controller_boat`` is the nominal ``[boat]`` table the controller uses instead of the
    plant's, or ``None`` (no mismatch).
    """

    run_id: str
    values: dict[str, Any]
    seed: int
    scenario: dict[str, Any]
    base_dir: str
    controller_boat: dict[str, Any] | None = None
    figures: bool = False
    capsize_deg: float = 60.0

    def fingerprint(self) -> str:
        """Hash of what determines the run's result (to check a resumed campaign)."""
        blob = json.dumps([self.scenario, self.controller_boat], sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]


@dataclass
class CampaignSpec:
    """A campaign: base scenario (mapping, ``set`` overrides applied), axes and seeds."""

    name: str
    scenario: dict[str, Any]
    base_dir: Path
    variations: list[Variation] = field(default_factory=list)
    seeds: list[int] = field(default_factory=lambda: [1])
    figures: bool = False
    capsize_deg: float = 60.0
    description: str = ""

    def count(self) -> int:
        """Number of runs: product of the axes' lengths times the number of seeds."""
        return math.prod(len(v.values) for v in self.variations) * len(self.seeds)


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


def _is_int_text(text: str) -> bool:
    return re.fullmatch(r"\s*[+-]?\d+\s*", text) is not None


def parse_values(text: str, what: str) -> list[Any]:
    """Values of a ``--vary``/``--rotate`` text.

    Parameters
    ----------
    text : str
        ``a:b:step`` (end-exclusive like ``range``, floats allowed, ``a:b`` means step 1;
        integers stay integers) or a comma list ``v1,v2,...`` (numbers, true/false, words).
    what : str
        The option, for the error message.

    Returns
    -------
    list
        The values, in order.
    """
    if ":" in text:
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


# ----------------------------------------------------------------- scenario editing


def _path_parts(path: str) -> list[str]:
    return [p for p in re.sub(r"\[(\d+)\]", r".\1", path).split(".") if p != ""]


def set_path(data: dict[str, Any], path: str, value: Any, source: str) -> None:
    """Set the dotted ``path`` (list items by index: ``reference.legs.0.duration_s`` or
    ``reference.legs[0].duration_s``) in ``data`` in place; missing tables are created."""
    parts = _path_parts(path)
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
    """Turn the scenario (in place) by ``angle_deg`` clockwise about the origin."""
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
    initial = data.setdefault("initial", {})
    initial["heading_deg"] = _wrap_deg(initial.get("heading_deg", 0.0) + angle_deg)
    turn_xy(initial, "x_m", "y_m")
    ref = data.get("reference") or {}
    for leg in ref.get("legs", []) if ref.get("kind") == "trajectory" else []:
        leg["course_deg"] = _wrap_deg(leg["course_deg"] + angle_deg)
    if ref.get("kind") == "trajectory":
        turn_xy(ref, "start_x_m", "start_y_m")
    for entry in ref.get("schedule", []) if ref.get("kind") == "setpoints" else []:
        entry["heading_deg"] = _wrap_deg(entry["heading_deg"] + angle_deg)


def _fmt(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:g}"
    return re.sub(r"[^A-Za-z0-9._+-]", "-", str(value))


def run_id(values: dict[str, Any], seed: int) -> str:
    """Stable, readable run name: ``rotate=45_seed=3``."""
    return "_".join([f"{k}={_fmt(v)}" for k, v in values.items()] + [f"seed={seed}"])


def _clean(data: dict[str, Any]) -> dict[str, Any]:
    """Drop ``None`` entries (defaults), as in a TOML file, so the mapping re-validates."""
    out: dict[str, Any] = {}
    for k, v in data.items():
        if v is None:
            continue
        if isinstance(v, dict):
            out[k] = _clean(v)
        elif isinstance(v, list):
            out[k] = [_clean(x) if isinstance(x, dict) else x for x in v]
        else:
            out[k] = v
    return out


# ------------------------------------------------------------------ campaign files


class CampaignSection(schema._Strict):
    """The ``[campaign]`` table of a campaign file (format in the module docstring)."""

    name: str = Field(default="", description="defaults to the file's stem")
    description: str = ""
    scenario: str = Field(min_length=1)
    seeds: Annotated[int, Field(ge=1, le=100_000)] = 1
    seed_start: Annotated[int, Field(ge=0)] = 1
    rotate_deg: list[schema.FiniteFloat] | None = Field(default=None, min_length=1)
    vary: dict[str, Any] = Field(default_factory=dict)
    mismatch: dict[str, Any] = Field(default_factory=dict)
    set: dict[str, Any] = Field(default_factory=dict)
    figures: bool = False
    capsize_deg: Annotated[float, Field(gt=0.0, le=180.0, allow_inf_nan=False)] = 60.0


class CampaignFile(schema._Strict):
    campaign: CampaignSection


def _flatten(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested TOML tables (``wind.from_deg = ...`` under ``[campaign.set]``) -> dotted paths."""
    out: dict[str, Any] = {}
    for k, v in table.items():
        path = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, dict):
            out.update(_flatten(v, path))
        else:
            out[path] = v
    return out


def is_campaign_file(path: Path) -> bool:
    """Whether a TOML file is a campaign (has a ``[campaign]`` table)."""
    try:
        return "campaign" in tomllib.loads(Path(path).read_text())
    except (OSError, tomllib.TOMLDecodeError):
        return False


def load_campaign_file(path: Path) -> tuple[CampaignSection, Path]:
    """Read and validate a campaign file; returns its section and folder (one-line errors)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except OSError as err:
        raise ScenarioError(f"{path}: cannot read: {err.strerror}") from None
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(f"{path}: TOML syntax error: {err}") from None
    try:
        section = CampaignFile.model_validate(data).campaign
    except ValidationError as err:
        raise ScenarioError(schema.format_validation_error(str(path), err)) from None
    for table, what in ((section.vary, "vary"), (section.mismatch, "mismatch")):
        for key, values in _flatten(table).items():
            if not isinstance(values, list) or not values:
                raise ScenarioError(f"{path}: campaign.{what}.{key}: expected a non-empty list")
    if not section.name:
        section = section.model_copy(update={"name": path.stem})
    return section, path.parent


def build_campaign(
    scenario: str,
    *,
    file_section: CampaignSection | None = None,
    file_dir: Path | None = None,
    seeds: int | None = None,
    seed_start: int | None = None,
    vary: list[str] = (),
    rotate: str | None = None,
    mismatch: list[str] = (),
    figures: bool | None = None,
    capsize_deg: float | None = None,
) -> CampaignSpec:
    """The campaign of a scenario (or of a campaign file's section) plus options.

    Parameters
    ----------
    scenario : str
        Scenario file or shipped name (ignored when ``file_section`` is given).
    file_section, file_dir : CampaignSection, Path, optional
        A campaign file's ``[campaign]`` table and folder (relative scenario paths).
    seeds, seed_start : int, optional
        Number of seeds and the first seed (default: the file's, else 1 and 1).
    vary, mismatch : list of str
        ``FIELD=VALUES`` texts, added to the file's.
    rotate : str, optional
        ``VALUES`` of the rotation in deg; replaces the file's ``rotate_deg``.
    figures : bool, optional
        Write each run's figures (default: the file's, else off).
    capsize_deg : float, optional
        |roll| beyond which a run counts as capsized (default 60).

    Returns
    -------
    CampaignSpec
        Validated base scenario (``[campaign.set]`` applied) and axes; the runs themselves are
        validated by :func:`sailnmpc.campaign.runner.expand`.
    """
    from sailnmpc.scenarios.build import load_scenario

    sec = file_section
    name_or_path = sec.scenario if sec else scenario
    if sec and file_dir is not None and Path(name_or_path).suffix == ".toml":
        name_or_path = str(file_dir / name_or_path)
    scen, base = load_scenario(name_or_path)
    data = _clean(scen.model_dump(mode="json"))
    variations: list[Variation] = []
    if sec:
        for key, value in _flatten(sec.set).items():
            set_path(data, key, value, f"campaign.set.{key}")
        if sec.rotate_deg is not None and rotate is None:
            variations.append(Variation("rotate", "rotate", tuple(sec.rotate_deg)))
        variations += [Variation("set", k, tuple(v)) for k, v in _flatten(sec.vary).items()]
        variations += [
            Variation("mismatch", k, tuple(v)) for k, v in _flatten(sec.mismatch).items()
        ]
    name = (sec.name if sec else "") or scen.scenario.name
    src = f"{name}[campaign.set]" if sec else name
    data = _clean(schema.parse_scenario(data, src).model_dump(mode="json"))
    if rotate is not None:
        variations.insert(0, Variation("rotate", "rotate", tuple(parse_values(rotate, "--rotate"))))
    variations += [Variation("set", *_axis(text, "--vary")) for text in vary]
    variations += [Variation("mismatch", *_axis(text, "--mismatch")) for text in mismatch]
    n_seeds = seeds if seeds is not None else (sec.seeds if sec else 1)
    start = seed_start if seed_start is not None else (sec.seed_start if sec else 1)
    if n_seeds < 1 or start < 0:
        raise ScenarioError("--seeds: expected N >= 1 (and --seed-start >= 0)")
    return CampaignSpec(
        name=name,
        scenario=data,
        base_dir=base,
        variations=variations,
        seeds=list(range(start, start + n_seeds)),
        figures=figures if figures is not None else bool(sec and sec.figures),
        capsize_deg=capsize_deg if capsize_deg is not None else (sec.capsize_deg if sec else 60.0),
        description=sec.description if sec else scen.scenario.description,
    )


def _axis(text: str, what: str) -> tuple[str, tuple[Any, ...]]:
    path, values = parse_assignment(text, what)
    return path, tuple(values)
