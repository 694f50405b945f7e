"""Scenario sections generated from the settings dataclasses they build: one source for every
setting's name, default and unit.

A settings dataclass (SI units, radians) is the source. Its schema section has the same keys,
except that an angle ``NAME_rad`` / rate ``NAME_radps`` appears in the file as ``NAME_deg`` /
``NAME_degps`` (degrees are for people, spec conventions); the section's defaults are the
dataclass defaults (shown in degrees), and :func:`build` converts the validated section back
into the dataclass (``math.radians`` of every degree field, lists to tuples). The dataclass's
own ``__post_init__`` remains the final check; the section adds the range constraints a file
is checked against at load time (``constraints``), so that a bad value is reported with the
file and the field.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, create_model

FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
NonNegFloat = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]

#: (code suffix, file suffix) of the quantities the files give in degrees
_ANGLE_SUFFIXES = (("_radps", "_degps"), ("_rad", "_deg"))


class StrictModel(BaseModel):
    """Base of every scenario section: unknown keys are errors, instances are frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


def file_key(name: str) -> tuple[str, bool]:
    """The key of dataclass field ``name`` in a scenario file, and whether it is in degrees
    there (``overshoot_rad`` -> ``("overshoot_deg", True)``)."""
    for code, file in _ANGLE_SUFFIXES:
        if name.endswith(code):
            return name[: -len(code)] + file, True
    return name, False


def _in_degrees(value: float, where: str) -> float:
    """A radian default shown in degrees; exact: ``math.radians`` of it gives ``value`` back."""
    deg = round(math.degrees(value), 9)
    if math.radians(deg) != value:
        raise TypeError(f"{where}: default {value!r} rad has no exact degree form")
    return deg


def _default(f: dataclasses.Field[Any]) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    raise TypeError(f"{f.name}: a settings field needs a default")


def _annotation(hint: Any, floats: Any) -> Any:
    """Pydantic type of a settings field without an explicit constraint."""
    if hint is float:
        return floats
    if hint is int or hint is str or hint is bool:
        return hint
    if typing.get_origin(hint) is tuple:
        return list[NonNegFloat]
    raise TypeError(f"no schema type for {hint!r}")


def section_model(
    cls: type,
    name: str,
    *,
    kind: str | None = None,
    exclude: tuple[str, ...] = (),
    constraints: dict[str, Any] | None = None,
    floats: Any = FiniteFloat,
    extra: dict[str, tuple[Any, Any]] | None = None,
    doc: str | None = None,
) -> type[StrictModel]:
    """The pydantic section of settings dataclass ``cls``.

    Parameters
    ----------
    cls : dataclass type
        The source: field names, types and defaults (SI, radians).
    name : str
        Name of the generated model (``"GuidanceSection"``).
    kind : str, optional
        Value of a required ``kind`` discriminator (controller tables).
    exclude : tuple of str
        Dataclass fields set elsewhere (e.g. ``sample_time_s`` from ``[scenario]``).
    constraints : dict, optional
        File key -> pydantic type with range constraints (default: ``floats`` for floats,
        the field's type otherwise).
    floats : type, optional
        Pydantic type of the unconstrained float fields (default: any finite number).
    extra : dict, optional
        File key -> ``(type, default)`` of section keys that are not dataclass fields.
    doc : str, optional
        Docstring of the section.
    """
    hints = typing.get_type_hints(cls)
    given = dict(constraints or {})
    fields: dict[str, Any] = {}
    if kind is not None:
        fields["kind"] = (Literal[kind], ...)
    for f in dataclasses.fields(cls):
        if f.name in exclude:
            continue
        key, degrees = file_key(f.name)
        default = _default(f)
        if degrees:
            default = _in_degrees(default, f"{cls.__name__}.{f.name}")
        fields[key] = (given.pop(key, None) or _annotation(hints[f.name], floats), default)
    if given:
        raise TypeError(f"{name}: constraints for unknown keys {sorted(given)}")
    fields.update(extra or {})
    model = create_model(name, __base__=StrictModel, **fields)
    model.__doc__ = doc or f"Settings of :class:`{cls.__module__}.{cls.__name__}`."
    return model


def build(cls: type, section: BaseModel, **fixed: Any) -> Any:
    """The dataclass ``cls`` from its validated ``section`` (degrees -> radians, lists ->
    tuples); ``fixed`` gives the excluded fields (e.g. ``sample_time_s=dt``)."""
    present = type(section).model_fields
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        key, degrees = file_key(f.name)
        if f.name in fixed or key not in present:
            continue
        value = getattr(section, key)
        if degrees:
            value = math.radians(value)
        elif isinstance(value, list):
            value = tuple(value)
        kwargs[f.name] = value
    return cls(**kwargs, **fixed)
