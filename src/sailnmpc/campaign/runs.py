"""Expand a campaign into its runs: the cartesian product of the variations times the seeds,
each run's scenario edited (``--vary``, ``--rotate``, ``--mismatch``) and validated by the
scenario schema (:mod:`sailnmpc.scenarios.schema`)."""

from __future__ import annotations

import itertools
import json
from typing import Any

from sailnmpc.campaign.edit import (
    drop_none,
    format_value,
    path_parts,
    rotate_data,
    run_id,
    set_path,
    turn_reference,
)
from sailnmpc.campaign.spec import APPLY_ORDER, CampaignError, CampaignSpec, RunSpec
from sailnmpc.scenarios import schema
from sailnmpc.scenarios.schema import ScenarioError


def boat_of(section: Any) -> Any:
    """The :class:`~sailnmpc.model.params.BoatParams` of a ``[boat]`` section."""
    from sailnmpc.scenarios.build import boat_params

    return boat_params(section)


def _apply_mismatch(
    data: dict[str, Any], nominal: schema.Scenario, path: str, factor: Any, src: str
) -> None:
    parts = path_parts(path)
    if len(parts) != 2 or parts[0] != "boat":
        raise ScenarioError(f"{src}: {path}: a mismatch names a boat field, e.g. boat.mass_kg")
    if not isinstance(factor, int | float) or isinstance(factor, bool):
        raise ScenarioError(f"{src}: {path}: the factor must be a number (got {factor!r})")
    boat = boat_of(nominal.boat)
    if not hasattr(boat, parts[1]):
        raise ScenarioError(f"{src}: {path}: unknown key")
    set_path(data, path, float(getattr(boat, parts[1])) * float(factor), src)


def _seed_data(data: dict[str, Any], seed: int) -> None:
    data.setdefault("scenario", {})["seed"] = seed
    wind = data.get("wind")
    if isinstance(wind, dict):
        wind.pop("seed", None)  # the campaign's seed drives the wind


def expand(spec: CampaignSpec) -> list[RunSpec]:
    """All runs of the campaign, each validated.

    Parameters
    ----------
    spec : CampaignSpec
        The campaign.

    Returns
    -------
    list of RunSpec
        The cartesian product of the variations' values (in order) times the seeds.

    Raises
    ------
    ScenarioError
        One line naming the option and the field, e.g. ``--vary wind.fromdeg=0:
        wind.fromdeg: unknown key``.
    """
    keys = [v.key for v in spec.variations]
    if len(set(keys)) != len(keys):
        raise CampaignError("campaign: the same variation is given twice")
    runs: list[RunSpec] = []
    seen: set[str] = set()
    for combo in itertools.product(*(v.values for v in spec.variations)):
        for seed in spec.seeds:
            run = _one_run(spec, dict(zip(keys, combo, strict=True)), combo, seed)
            if run.run_id in seen:
                raise CampaignError(f"campaign: two runs would be called {run.run_id}")
            seen.add(run.run_id)
            runs.append(run)
    return runs


def _one_run(spec: CampaignSpec, values: dict[str, Any], combo: tuple, seed: int) -> RunSpec:
    data = json.loads(json.dumps(spec.scenario))
    _seed_data(data, seed)
    pending = []
    axes = sorted(zip(spec.variations, combo, strict=True), key=lambda a: APPLY_ORDER[a[0].kind])
    for var, value in axes:
        src = f"--{'vary' if var.kind == 'set' else var.kind} {var.path}={format_value(value)}"
        if var.kind in ("rotate", "course"):
            src = f"--{var.kind} {format_value(value)}"
            if not isinstance(value, int | float) or isinstance(value, bool):
                raise ScenarioError(f"{src}: the angle must be a number (deg)")
            if var.kind == "rotate":
                rotate_data(data, float(value), src)
            else:
                turn_reference(data, float(value))
        elif var.kind == "choice":
            src = f"campaign.choices.{var.path}.{value}"
            set_path(data, var.path, json.loads(json.dumps(var.options[value])), src)
            schema.parse_scenario(drop_none(data), src)
        elif var.kind == "set":
            set_path(data, var.path, value, src)
            schema.parse_scenario(drop_none(data), src)
        else:
            pending.append((var, value, src))
    where = f"{spec.name}[{run_id(values, seed)}]"
    final = nominal = schema.parse_scenario(drop_none(data), where)
    controller_boat = None
    if pending:
        controller_boat = nominal.boat.model_dump(mode="json")
        for var, value, src in pending:
            _apply_mismatch(data, nominal, var.path, value, src)
            schema.parse_scenario(drop_none(data), src)
        final = schema.parse_scenario(drop_none(data), where)
    for scen in (nominal, final):
        try:
            boat_of(scen.boat)
        except ScenarioError as err:
            raise ScenarioError(f"{where}: {err}") from None
    return RunSpec(
        run_id=run_id(values, seed),
        values=values,
        seed=seed,
        scenario=drop_none(final.model_dump(mode="json")),
        base_dir=str(spec.base_dir),
        controller_boat=controller_boat,
        figures=spec.figures,
    )
