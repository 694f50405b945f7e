"""The two tasks of the environments and the scenario each one is built from.

A task is a kind of reference: :attr:`Task.COURSE_KEEPING` holds the set-points of a
``kind = "setpoints"`` schedule (speed and heading), :attr:`Task.LINE_FOLLOWING` tracks the
straight legs of a ``kind = "trajectory"`` reference (LOS guidance, the upwind zigzag in its
corridor; paper Section 4). The scenario is a shipped name, a TOML path or a validated
:class:`~sailnmpc.scenarios.schema.Scenario`; any key can be overridden with the dotted paths
of ``sailnmpc run --set`` (:func:`sailnmpc.campaign.edit.apply_overrides`). Nothing here
imports Gymnasium.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from enum import StrEnum
from pathlib import Path
from typing import Any

from sailnmpc.campaign.edit import apply_overrides, parse_overrides
from sailnmpc.scenarios import schema
from sailnmpc.scenarios.build import load_scenario


class Task(StrEnum):
    """What the agent is asked to do (the scenario's ``[reference]`` kind)."""

    COURSE_KEEPING = "course-keeping"
    LINE_FOLLOWING = "line-following"

    @property
    def default_scenario(self) -> str:
        """The shipped scenario an environment of this task uses by default: the paper's
        constant-wind set-point (Section 5.1.1) or its comb trajectory (Section 5.2)."""
        return "paper-constant-wind" if self is Task.COURSE_KEEPING else "paper-comb"

    @property
    def reference_kind(self) -> str:
        """The ``reference.kind`` the task needs."""
        return "setpoints" if self is Task.COURSE_KEEPING else "trajectory"


Overrides = Mapping[str, Any] | Sequence[str] | None


def task_scenario(
    task: Task | str,
    scenario: str | Path | schema.Scenario | None = None,
    overrides: Overrides = None,
    base_dir: Path | None = None,
) -> tuple[schema.Scenario, Path]:
    """The validated scenario of an environment and the folder its relative paths start in.

    Parameters
    ----------
    task : Task or str
        The task; its reference kind is checked.
    scenario : str, Path, Scenario or None
        Shipped name, TOML path or a loaded scenario (default: :attr:`Task.default_scenario`).
    overrides : mapping or sequence of str, optional
        ``{"scenario.duration_s": 300.0}`` or ``["scenario.duration_s=300"]`` (the text form
        of ``--set``); validated again by the scenario schema.
    base_dir : Path, optional
        Folder for relative paths (a CSV wind) of a ``Scenario`` given as an object
        (default: the scenario file's folder, or the current folder).

    Raises
    ------
    ScenarioError
        One line naming the source and the field.
    """
    task = Task(task)
    if isinstance(scenario, schema.Scenario):
        scen, base, source = scenario, base_dir or Path("."), scenario.scenario.name
    else:
        name = task.default_scenario if scenario is None else scenario
        scen, base = load_scenario(name)
        source = str(name)
        base = base_dir or base
    if overrides:
        edits = (
            dict(overrides) if isinstance(overrides, Mapping) else parse_overrides(list(overrides))
        )
        scen = apply_overrides(scen, edits, source)
    kind = getattr(scen.reference, "kind", None)
    if kind != task.reference_kind:
        raise schema.ScenarioError(
            f"{source}: reference.kind: the {task.value} task needs a "
            f"{task.reference_kind!r} reference (got {kind!r})"
        )
    return scen, base
