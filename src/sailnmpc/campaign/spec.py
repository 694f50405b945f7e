"""Campaign description: what to vary, how, and the list of runs it expands to.

A campaign is a base scenario, a list of :class:`Variation` (each a named list of values)
and a list of wind seeds. Its runs are the cartesian product of the variations' values
times the seeds. Five kinds of variation:

``set``
    ``--vary wind.from_deg=0:360:45`` sets a dotted scenario field (plant *and* controller).
``rotate``
    ``--rotate 0:360:45`` turns the whole scenario by an angle (deg, clockwise): the mean
    wind direction, the trajectory legs' courses and start point, the set-point headings and
    the initial heading and position. The comb's upwind leg stays upwind.
``mismatch``
    ``--mismatch boat.sail_area_m2=0.8,1.0,1.2`` multiplies the *plant's* boat parameter by
    the factor; the controller (and the guidance's polar) keep the nominal boat.
``course``
    ``course_deg = [0, 30, ...]`` (campaign files) turns only the reference (set-point
    headings, leg courses) by the angle: with a base reference at 0 deg and the wind from 0,
    the value is the desired course off the wind.
``choice``
    ``[campaign.choices.reference]`` names alternative values of one field (e.g. a
    set-point table and a trajectory table); the run id carries the name.

Whatever the order of the axes in run ids, a run applies them as choice, set, course,
rotate, mismatch: ``--rotate`` turns the scenario the other axes made (an initial heading
set relative to the first leg turns with it).

Every run's scenario is re-validated with :func:`~sailnmpc.scenarios.schema.parse_scenario`
before anything runs, so a bad field is a one-line :class:`ScenarioError` naming it. Each
run's ``scenario.seed`` is its seed (and so the wind's: an explicit ``wind.seed`` is dropped).

Campaign files (strict like scenarios: an unknown key is a one-line error)::

    [campaign]
    scenario = "paper-comb"          # shipped name, or a path relative to this file
    seeds = 8                        # seeds seed_start .. seed_start + seeds - 1
    seed_start = 1
    rotate_deg = [0, 45, 90]         # optional
    figures = false                  # each run's PNGs
    report_metrics = ["legs.2.x_e_settled_max_m"]  # optional: a per-run table in the report
    course_deg = [0, 90, 180]        # optional: turn the reference only
    [campaign.set]                   # dotted overrides of the base scenario
    "scenario.duration_s" = 600.0
    [campaign.vary]                  # dotted field -> list of values
    "boat.mass_kg" = [200.0, 230.0]
    [campaign.mismatch]              # plant boat field -> list of factors
    "boat.sail_area_m2" = [0.8, 1.0, 1.2]
    [campaign.choices.reference]     # field -> named alternatives
    setpoint = { kind = "setpoints", schedule = [{ t_s = 0.0, u_mps = 1.0, heading_deg = 0.0 }] }
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, ValidationError

from sailnmpc.campaign.edit import drop_none, parse_assignment, parse_values, set_path
from sailnmpc.scenarios import schema
from sailnmpc.scenarios.bounds import SafeName
from sailnmpc.scenarios.schema import ScenarioError
from sailnmpc.scenarios.sections import StrictModel

VariationKind = Literal["set", "rotate", "mismatch", "course", "choice"]

#: the order in which a run applies its axes (see the module docstring)
APPLY_ORDER: dict[str, int] = {"choice": 0, "set": 1, "course": 2, "rotate": 3, "mismatch": 4}


class CampaignError(ScenarioError):
    """A campaign that cannot run (bad options, a folder holding another campaign)."""


@dataclass(frozen=True)
class Variation:
    """One campaign axis: ``key`` names it in run ids and tables (``rotate``, ``wind.from_deg``,
    ``mismatch.boat.sail_area_m2``); ``path`` is the dotted scenario field it acts on."""

    kind: VariationKind
    path: str
    values: tuple[Any, ...]
    options: dict[str, Any] = field(default_factory=dict)  # choice: name -> value

    @property
    def key(self) -> str:
        if self.kind in ("rotate", "course"):
            return self.kind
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
    description: str = ""
    report_metrics: list[str] = field(default_factory=list)

    def count(self) -> int:
        """Number of runs: product of the axes' lengths times the number of seeds."""
        return math.prod(len(v.values) for v in self.variations) * len(self.seeds)


# ------------------------------------------------------------------ campaign files


class CampaignSection(StrictModel):
    """The ``[campaign]`` table of a campaign file (format in the module docstring)."""

    name: SafeName | Literal[""] = Field(default="", description="defaults to the file's stem")
    description: str = ""
    scenario: str = Field(min_length=1)
    seeds: Annotated[int, Field(ge=1, le=100_000)] = 1
    seed_start: Annotated[int, Field(ge=0)] = 1
    rotate_deg: list[schema.FiniteFloat] | None = Field(default=None, min_length=1)
    vary: dict[str, Any] = Field(default_factory=dict)
    mismatch: dict[str, Any] = Field(default_factory=dict)
    set: dict[str, Any] = Field(default_factory=dict)
    figures: bool = False
    report_metrics: list[Annotated[str, Field(pattern=r"^[A-Za-z0-9_]+(\.[A-Za-z0-9_]+)*$")]] = (
        Field(default_factory=list, description="flattened metric names printed per run")
    )
    course_deg: list[schema.FiniteFloat] | None = Field(default=None, min_length=1)
    choices: dict[str, dict[str, Any]] = Field(default_factory=dict)


class CampaignFile(StrictModel):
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
        return "campaign" in schema.read_toml(Path(path))
    except ScenarioError:
        return False


def load_campaign_file(path: Path) -> tuple[CampaignSection, Path]:
    """Read and validate a campaign file; returns its section and folder (one-line errors)."""
    path = Path(path)
    data = schema.read_toml(path)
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
    vary: Sequence[str] = (),
    rotate: str | None = None,
    mismatch: Sequence[str] = (),
    figures: bool | None = None,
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

    Returns
    -------
    CampaignSpec
        Validated base scenario (``[campaign.set]`` applied) and axes; the runs themselves are
        validated by :func:`sailnmpc.campaign.runs.expand`.
    """
    from sailnmpc.scenarios.build import load_scenario

    sec = file_section
    name_or_path = sec.scenario if sec else scenario
    if sec and file_dir is not None and Path(name_or_path).suffix == ".toml":
        name_or_path = str(file_dir / name_or_path)
    scen, base = load_scenario(name_or_path)
    data = drop_none(scen.model_dump(mode="json"))
    variations: list[Variation] = []
    if sec:
        for key, value in _flatten(sec.set).items():
            set_path(data, key, value, f"campaign.set.{key}")
        for key, named in sec.choices.items():
            if not named:
                raise ScenarioError(f"{name_or_path}: campaign.choices.{key}: no alternatives")
            variations.append(Variation("choice", key, tuple(named), dict(named)))
        if sec.rotate_deg is not None and rotate is None:
            variations.append(Variation("rotate", "rotate", tuple(sec.rotate_deg)))
        if sec.course_deg is not None:
            variations.append(Variation("course", "course", tuple(sec.course_deg)))
        variations += [Variation("set", k, tuple(v)) for k, v in _flatten(sec.vary).items()]
        variations += [
            Variation("mismatch", k, tuple(v)) for k, v in _flatten(sec.mismatch).items()
        ]
    name = (sec.name if sec else "") or scen.scenario.name
    src = f"{name}[campaign.set]" if sec else name
    data = drop_none(schema.parse_scenario(data, src).model_dump(mode="json"))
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
        description=sec.description if sec else scen.scenario.description,
        report_metrics=list(sec.report_metrics) if sec else [],
    )


def _axis(text: str, what: str) -> tuple[str, tuple[Any, ...]]:
    path, values = parse_assignment(text, what)
    return path, tuple(values)
