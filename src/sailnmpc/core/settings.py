"""Declaring a setting once: its default, its unit (in the name) and its valid range.

A settings dataclass may declare a field with :func:`setting`; the scenario schema
(:func:`sailnmpc.scenarios.sections.section_model`) generates its strict pydantic section from
the dataclass and takes the range from there, so the default and the range live in one place
and a scenario value is validated once, when the file is loaded. A field whose name ends in
``_rad`` appears in the TOML file in degrees (``_deg``), ``_radps`` in deg/s (``_degps``).
"""

from __future__ import annotations

import dataclasses
from typing import Any


def setting(
    default: Any,
    *,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    length: int | None = None,
    item_ge: float | None = None,
) -> Any:
    """A dataclass field with its default and valid range (see the module docstring).

    Parameters
    ----------
    default
        The one default of the setting (immutable: numbers, strings, enums, tuples, None).
    ge, gt, le, lt : float, optional
        Bounds of a number (``>=``, ``>``, ``<=``, ``<``).
    length : int, optional
        Exact length of a tuple.
    item_ge : float, optional
        Lower bound of every entry of a tuple.
    """
    bounds = dict(ge=ge, gt=gt, le=le, lt=lt, length=length, item_ge=item_ge)
    meta = {k: v for k, v in bounds.items() if v is not None}
    if dataclasses.is_dataclass(default):
        return dataclasses.field(default_factory=lambda: default, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)
