"""Scenario sections generated from the settings dataclasses they build: one source for every
setting's name, default and unit.

A settings dataclass (SI units, radians) is the source. Its schema section has the same keys,
except that an angle ``NAME_rad`` / rate ``NAME_radps`` appears in the file as ``NAME_deg`` /
``NAME_degps`` (degrees are for people, spec conventions); the section's defaults are the
dataclass defaults (shown in degrees), and :func:`build` converts the validated section back
into the dataclass (``math.radians`` of every degree field, lists to tuples). The dataclass's
own ``__post_init__`` remains the final check; the section checks a file at load time against
the range each field declares with :func:`sailnmpc.core.settings.setting` (the one place a
setting's range is written), so that a bad value is reported with the file and the field.
Enum fields take their values' strings, ``Literal`` fields their listed values, ``X | None``
fields may be omitted, and a field whose type is itself a settings dataclass becomes a
sub-table (``[controller.solver.rti]``).
A section on :class:`CheckedSection` also runs the dataclass's ``__post_init__`` at load time
(cross-field rules), so that its error names the table. A module declares a section as a class
decorated with :func:`settings_section` (name, docstring and validators from the class; fields
from the dataclass), which a type checker sees as a class like any other.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import types
import typing
from collections.abc import Callable
from typing import TYPE_CHECKING, Annotated, Any, ClassVar, Literal, TypeVar

from pydantic import BaseModel, ConfigDict, Field, create_model, model_validator

#: (code suffix, file suffix) of the quantities the files give in degrees
_ANGLE_SUFFIXES = (("_radps", "_degps"), ("_rad", "_deg"))


class StrictModel(BaseModel):
    """Base of every scenario section: unknown keys are errors, instances are frozen, and
    types are strict (no ``true`` for a number, no ``1.5`` for an integer, no text for
    either)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class GeneratedSection(StrictModel):
    """Base of a section generated from a settings dataclass: its fields exist at run time
    only, so a type checker takes any attribute to be ``Any``."""

    if TYPE_CHECKING:  # the generated fields

        def __getattr__(self, name: str) -> Any: ...


SectionT = TypeVar("SectionT", bound=GeneratedSection)


class CheckedSection(GeneratedSection):
    """A generated section whose dataclass rules (``__post_init__``) run at load time."""

    settings_class: ClassVar[Any] = None

    @model_validator(mode="after")
    def _dataclass_rules(self) -> CheckedSection:
        if self.settings_class is not None:
            build(self.settings_class, self)
        return self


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


_BOUNDS = ("ge", "gt", "le", "lt")


def _bound(value: float, degrees: bool) -> float:
    """A bound in file units: radians shown in degrees (to 1e-9 deg, so that ``radians(60)``
    is the bound 60 deg)."""
    return round(math.degrees(value), 9) if degrees else float(value)


def _bounded(hint: Any, meta: typing.Mapping[str, Any], degrees: bool) -> Any:
    """A number type with the bounds of a :func:`~sailnmpc.core.settings.setting` (in file
    units); floats are finite."""
    ge, gt, le, lt = (_bound(meta[k], degrees) if k in meta else None for k in _BOUNDS)
    if hint is float:
        return Annotated[float, Field(ge=ge, gt=gt, le=le, lt=lt, allow_inf_nan=False)]
    if any(k in meta for k in _BOUNDS):
        return Annotated[hint, Field(ge=ge, gt=gt, le=le, lt=lt)]
    return hint


def _annotation(hint: Any, meta: typing.Mapping[str, Any], degrees: bool) -> Any:
    """Pydantic type of a settings field: its type with the range of its ``setting``."""
    args = typing.get_args(hint)
    if isinstance(hint, types.UnionType) and type(None) in args:
        (inner,) = [a for a in args if a is not type(None)]
        return _annotation(inner, meta, degrees) | None
    if hint is float or hint is int:
        return _bounded(hint, meta, degrees)
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        return Annotated[hint, Field(strict=False)]  # the file gives the value's string
    if hint is str or hint is bool:
        return hint
    if typing.get_origin(hint) is Literal:
        return hint
    if typing.get_origin(hint) is tuple:
        item = _bounded(float, {"ge": meta.get("item_ge", 0.0)}, False)
        items = types.GenericAlias(list, (item,))
        n = meta.get("length")
        return Annotated[items, Field(min_length=n, max_length=n)] if n else items
    raise TypeError(f"no schema type for {hint!r}")


def setting_key(cls: type, name: str) -> tuple[Any, Any]:
    """``(type, default)`` of field ``name`` of settings dataclass ``cls`` for a section that
    carries it as an ``extra`` key (same range and default as in ``cls``'s own section)."""
    (f,) = [f for f in dataclasses.fields(cls) if f.name == name]
    _, degrees = file_key(name)
    default = _default(f)
    if degrees and default is not None:
        default = _in_degrees(default, f"{cls.__name__}.{name}")
    return _annotation(typing.get_type_hints(cls)[name], f.metadata, degrees), default


def section_model(
    cls: type,
    name: str,
    *,
    kind: str | None = None,
    exclude: tuple[str, ...] = (),
    extra: dict[str, tuple[Any, Any]] | None = None,
    doc: str | None = None,
    base: type[GeneratedSection] = GeneratedSection,
) -> type[GeneratedSection]:
    """The pydantic section of settings dataclass ``cls``.

    Parameters
    ----------
    cls : dataclass type
        The source: field names, types, defaults (SI, radians) and the ranges declared with
        :func:`~sailnmpc.core.settings.setting`.
    name : str
        Name of the generated model (``"GuidanceSection"``).
    kind : str, optional
        Value of a required ``kind`` discriminator (controller tables).
    exclude : tuple of str
        Dataclass fields set elsewhere (e.g. ``sample_time_s`` from ``[scenario]``).
    extra : dict, optional
        File key -> ``(type, default)`` of section keys that are not dataclass fields.
    doc : str, optional
        Docstring of the section.
    base : type, optional
        Base of the model: :class:`GeneratedSection`, or :class:`CheckedSection` (or a subclass
        adding validators) to run the dataclass's rules at load time; sub-tables of nested
        settings dataclasses are generated on the same kind of base.
    """
    hints = typing.get_type_hints(cls)
    fields: dict[str, Any] = {}
    if kind is not None:
        fields["kind"] = (Literal[kind], ...)
    nested_base = CheckedSection if issubclass(base, CheckedSection) else GeneratedSection
    for f in dataclasses.fields(cls):
        if f.name in exclude:
            continue
        key, degrees = file_key(f.name)
        hint = hints[f.name]
        if dataclasses.is_dataclass(hint):  # a sub-table
            sub = section_model(typing.cast(type, hint), f"{name}.{key}", base=nested_base)
            fields[key] = (sub, Field(default_factory=sub))
            continue
        default = _default(f)
        if degrees and default is not None:
            default = _in_degrees(default, f"{cls.__name__}.{f.name}")
        if isinstance(default, tuple):  # the file's (and the dump's) form
            default = list(default)
        fields[key] = (_annotation(hint, f.metadata, degrees), default)
    fields.update(extra or {})
    model = create_model(name, __base__=base, **fields)
    model.__doc__ = doc or f"Settings of :class:`{cls.__module__}.{cls.__name__}`."
    if issubclass(model, CheckedSection):
        model.settings_class = cls
    return model


def settings_section(
    cls: type,
    *,
    kind: str | None = None,
    exclude: tuple[str, ...] = (),
    extra: dict[str, tuple[Any, Any]] | None = None,
) -> Callable[[type[SectionT]], type[SectionT]]:
    """Class decorator: the :func:`section_model` of settings dataclass ``cls``, generated on
    the decorated class (a :class:`GeneratedSection` or :class:`CheckedSection` subclass, with
    the section's name, docstring and any validators of its own) as base.
    (``@settings_section(PlantConfig, exclude=("sample_time_s",))`` over
    ``class PlantSection(GeneratedSection)``).
    """

    def generate(stub: type[SectionT]) -> type[SectionT]:
        model = section_model(
            cls,
            stub.__name__,
            kind=kind,
            exclude=exclude,
            extra=extra,
            doc=stub.__doc__,
            base=stub,
        )
        return typing.cast(type[SectionT], model)  # generated on ``stub``: a subclass of it

    return generate


def build(cls: type, section: BaseModel, **fixed: Any) -> Any:
    """The dataclass ``cls`` from its validated ``section`` (degrees -> radians, lists ->
    tuples); ``fixed`` gives the excluded fields (e.g. ``sample_time_s=dt``)."""
    present = type(section).model_fields
    hints = typing.get_type_hints(cls)
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        key, degrees = file_key(f.name)
        if f.name in fixed or key not in present:
            continue
        value = getattr(section, key)
        if isinstance(value, BaseModel):  # the sub-table of a nested settings dataclass
            value = build(hints[f.name], value)
        elif degrees and value is not None:
            value = math.radians(value)
        elif isinstance(value, list):
            value = tuple(value)
        kwargs[f.name] = value
    return cls(**kwargs, **fixed)
