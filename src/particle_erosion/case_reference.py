"""The case-file reference (``docs/case_file.md``), generated from the validated schema.

Every key of a case file is a field of the pydantic models of :mod:`particle_erosion.config`;
this module walks them from :class:`~particle_erosion.config.CaseConfig` and writes, for each
key, its dotted path, type, unit, default, allowed values and description. The unit is the
field's ``json_schema_extra["unit"]``, the description its docstring, the allowed values its
``Literal`` choices and numeric constraints (plus the preset names the validators accept).

``particle-erosion case-reference > docs/case_file.md`` (or ``python -m
particle_erosion.case_reference``) regenerates the file.
"""

from __future__ import annotations

import inspect
import math
import re
import types
import typing
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import annotated_types
from pydantic import BaseModel
from pydantic.fields import FieldInfo

from particle_erosion.config import CaseConfig

DIMENSIONLESS = "1"
"""Unit of a ratio or a count."""

COMMAND = "particle-erosion case-reference > docs/case_file.md"
"""The command that regenerates the reference."""


def _target_presets() -> str:
    from particle_erosion.erosion.materials import TARGETS

    return "a preset: " + ", ".join(f"`{n}`" for n in TARGETS) + "; or an inline table"


def _particle_presets() -> str:
    from particle_erosion.erosion.materials import PARTICLES

    return "a preset: " + ", ".join(f"`{n}`" for n in PARTICLES) + "; or an inline table"


def _dnv_rows() -> str:
    from particle_erosion.erosion.dnv import MATERIALS

    return "a row of DNVGL-RP-O501 Table 3-1: " + ", ".join(f"`{n}`" for n in MATERIALS)


def _restitution_forms() -> str:
    return ("`grant-tabakoff`, `forder`, `EN[,ET]` (constants in (0, 1]), `table:FILE.csv`, or "
            "an inline table")


EXTRA_ALLOWED: dict[str, Callable[[], str]] = {
    "erosion.target": _target_presets,
    "erosion.particle": _particle_presets,
    "erosion.target.dnv_row": _dnv_rows,
    "contact.restitution": _restitution_forms,
    "walls[].code": lambda: "four digits `MPTT`",
}
"""Allowed values the types do not carry (checked by the validators), by dotted path."""


@dataclass(frozen=True)
class Key:
    """One key of a case file."""

    path: str
    """Dotted path, as ``--set`` takes it (``walls[]``: a wall by its index, ``walls.0``)."""
    model: type[BaseModel]
    """The model the key is a field of."""
    name: str
    """The field's name."""
    type: str
    unit: str
    """``""`` where the key is not a number."""
    default: str
    """A TOML value, ``required`` or ``unset``."""
    allowed: str
    description: str
    numeric: bool
    """The key holds numbers (its unit must be given)."""


@dataclass(frozen=True)
class Section:
    """A table of the case file: its keys, under a title."""

    title: str
    path: str
    model: type[BaseModel]
    intro: str
    keys: tuple[Key, ...]


# -- reading the annotations --------------------------------------------------------------------
def _is_model(tp: object) -> bool:
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def _union_args(tp: object) -> tuple | None:
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        return typing.get_args(tp)
    return None


def _strip(tp: object) -> tuple[object, list]:
    """``(type, constraints)`` of an ``Annotated`` type (its FieldInfo metadata flattened)."""
    meta: list = []
    while typing.get_origin(tp) is typing.Annotated:
        tp, *extra = typing.get_args(tp)
        for m in extra:
            meta.extend(m.metadata if isinstance(m, FieldInfo) else [m])
    return tp, meta


def _optional(tp: object) -> tuple[object, bool]:
    """The type without ``None``, and whether ``None`` was allowed."""
    args = _union_args(tp)
    if args is None or type(None) not in args:
        return tp, False
    rest = tuple(a for a in args if a is not type(None))
    return (rest[0] if len(rest) == 1 else typing.Union[rest]), True  # noqa: UP007


def _models_in(tp: object) -> list[type[BaseModel]]:
    """The models of a type (a model, or a union holding models), in order."""
    tp, _ = _strip(_optional(tp)[0])
    if _is_model(tp):
        return [tp]
    return [a for a in (_union_args(tp) or ()) if _is_model(_strip(a)[0])]


def _list_item(tp: object) -> object | None:
    tp, _ = _strip(_optional(tp)[0])
    return typing.get_args(tp)[0] if typing.get_origin(tp) is list else None


_SCALARS = {bool: "boolean", int: "integer", float: "number", str: "string"}


def _type_name(tp: object) -> str:
    tp, _ = _strip(tp)
    tp, _opt = _optional(tp)
    tp, _ = _strip(tp)
    origin = typing.get_origin(tp)
    if origin is typing.Literal:
        return "string"
    if origin is tuple:
        return "[" + ", ".join(_type_name(a) for a in typing.get_args(tp)) + "]"
    if origin is list:
        item = _type_name(typing.get_args(tp)[0])
        return "array of " + (item + "s" if item in _SCALARS.values() else item)
    args = _union_args(tp)
    if args is not None:
        return " or ".join("inline table" if _is_model(_strip(a)[0]) else _type_name(a)
                           for a in args)
    if _is_model(tp):
        return "table"
    return _SCALARS.get(tp, str(tp))


def _is_numeric(tp: object) -> bool:
    tp, _ = _strip(tp)
    tp, _ = _optional(tp)
    tp, _ = _strip(tp)
    if typing.get_origin(tp) in (tuple, list):
        return all(_is_numeric(a) for a in typing.get_args(tp))
    return tp in (int, float)


def _bound(m) -> str | None:
    for cls, sign, attr in ((annotated_types.Gt, ">", "gt"), (annotated_types.Ge, ">=", "ge"),
                            (annotated_types.Lt, "<", "lt"), (annotated_types.Le, "<=", "le")):
        if isinstance(m, cls):
            return f"{sign} {_number(getattr(m, attr))}"
    if getattr(m, "allow_inf_nan", True) is False:
        return "finite"
    if isinstance(m, annotated_types.MinLen) and m.min_length:
        return f"at least {m.min_length} items"
    return None


def _constraints(meta: list) -> list[str]:
    out = [b for b in (_bound(m) for m in meta) if b is not None]
    return sorted(out, key=lambda b: b != "finite")


def _allowed(tp: object, meta: list) -> str:
    """Literal choices and numeric constraints of a field's type, in words."""
    tp, inner = _strip(tp)
    tp, _ = _optional(tp)
    tp, inner2 = _strip(tp)
    parts = _constraints(meta + inner + inner2)
    origin = typing.get_origin(tp)
    if origin is typing.Literal:
        return ", ".join(f"`{v}`" for v in typing.get_args(tp))
    if origin in (tuple, list):
        items = [", ".join(_constraints(_strip(a)[1])) for a in typing.get_args(tp)]
        if any(items) and len(set(items)) == 1:
            parts.append("each " + items[0])
        elif any(items):
            parts.append("; ".join(f"item {k}: {c}" for k, c in enumerate(items) if c))
    return ", ".join(parts)


# -- writing values -----------------------------------------------------------------------------
def _number(x: object) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    x = float(x)
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return format(x, "g") if x != int(x) or abs(x) >= 1e16 else f"{x:.1f}"


def _toml(value: object) -> str:
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return _number(value)


def _default(info: FieldInfo) -> str:
    extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
    if "required_with" in extra:  # required for one form of its table only
        return f"required with {extra['required_with']}"
    if info.is_required():
        return "required"
    if info.default is None:
        return "unset"
    if isinstance(info.default, float) and math.isinf(info.default):
        return "no limit"
    return f"`{_toml(info.default)}`"


_ROLE = re.compile(r":[a-z]+:`~?([^`]+)`")


def _text(doc: str | None) -> str:
    """A docstring as one Markdown paragraph (RST literals and roles as code)."""
    if not doc:
        return ""
    text = " ".join(inspect.cleandoc(doc).split())
    return _ROLE.sub(r"`\1`", text).replace("``", "`")


# -- walking the schema -------------------------------------------------------------------------
def _key(model: type[BaseModel], name: str, info: FieldInfo, path: str) -> Key:
    tp = info.annotation
    allowed = _allowed(tp, list(info.metadata))
    extra = EXTRA_ALLOWED.get(path)
    if extra is not None:
        allowed = "; ".join(p for p in (allowed, extra()) if p)
    unit = (info.json_schema_extra or {}).get("unit", "") if isinstance(
        info.json_schema_extra, dict) else ""
    return Key(path=path, model=model, name=name, type=_type_name(tp), unit=str(unit),
               default=_default(info), allowed=allowed, description=_text(info.description),
               numeric=_is_numeric(tp))


def _discriminator(model: type[BaseModel]) -> tuple[str, str] | None:
    """``(field, value)`` of a union member's ``Literal`` tag (its first field)."""
    name, info = next(iter(model.model_fields.items()))
    tp = _strip(info.annotation)[0]
    if typing.get_origin(tp) is typing.Literal and len(typing.get_args(tp)) == 1:
        return name, typing.get_args(tp)[0]
    return None


def _sections(model: type[BaseModel], path: str, title: str) -> Iterator[Section]:
    """The section of ``model`` at ``path`` and, after it, those of its sub-tables."""
    keys: list[Key] = []
    later: list[tuple[type[BaseModel], str, str]] = []
    for name, info in model.model_fields.items():
        here = f"{path}.{name}" if path else name
        item = _list_item(info.annotation)
        models = _models_in(item if item is not None else info.annotation)
        if item is not None and models:
            here = f"{here}[]"
        whole = _strip(_optional(info.annotation)[0])[0]
        if not models or not (_is_model(whole) or item is not None
                              or all(_is_model(_strip(a)[0]) for a in _union_args(whole))):
            keys.append(_key(model, name, info, here))   # a value (or a value or a table)
        for sub in models:
            tag = _discriminator(sub) if len(models) > 1 else None
            label = f"`{here}`" + (f" with `{tag[0]} = \"{tag[1]}\"`" if tag else "")
            if not tag and not _is_model(whole) and item is None:
                label += " as an inline table"
            later.append((sub, here, label))
    yield Section(title, path, model, _text(model.__doc__), tuple(keys))
    for sub, here, label in later:
        yield from _sections(sub, here, label)


def sections() -> list[Section]:
    """Every table of a case file, in the order of the schema; a table shared by several
    parents (``walls[].repeat``, of every wall type) once, after the last of them."""
    found = list(_sections(CaseConfig, "", "Top level"))
    last = {(s.path, s.model): k for k, s in enumerate(found)}
    return [s for k, s in enumerate(found) if last[(s.path, s.model)] == k]


def keys() -> list[Key]:
    """Every key of a case file (one row of the reference each)."""
    return [k for s in sections() for k in s.keys]


# -- Markdown -----------------------------------------------------------------------------------
INTRO = f"""\
# Case-file reference

Generated from the validated schema (the pydantic models of `particle_erosion.config`) by
`{COMMAND}`; do not edit it by hand (a test fails when it is stale).

A case is a TOML file (see `src/particle_erosion/cases/cascade.toml`); `particle-erosion run
CASE.toml` validates it before anything runs, and refuses an unknown key, a wrong type or a
value out of range in one line naming the key and the value. Each key below is named by its
dotted path, the one that `--set` and `particle_erosion.run_case(overrides=...)` take:
`--set injection.parcels=500`, `--set contact.restitution=0.6,0.8`, a wall by its index
(`walls[]` below) `--set walls.0.chord=2e-3`. A section is a TOML table (`[gas.flow]`) or an
inline table (`diameter = {{distribution = "lognormal", median = 30e-6, sigma = 0.4}}`); where
a table has several forms, its tag key (`distribution`, `type`) chooses one.

Units are SI except where the unit column says otherwise; `1` is dimensionless (a ratio or a
count). Default `required`: the key must be given; `unset`: the key may be left out, and its
description says what that means.
"""

COLUMNS = ("key", "type", "unit", "default", "allowed", "description")


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def reference_markdown() -> str:
    """The whole reference, as the text of ``docs/case_file.md``."""
    lines = [INTRO]
    for s in sections():
        lines.append(f"## {s.title}\n")
        if s.intro:
            lines.append(s.intro + "\n")
        if not s.keys:
            continue
        lines.append("| " + " | ".join(COLUMNS) + " |")
        lines.append("|" + "---|" * len(COLUMNS))
        for k in s.keys:
            row = (f"`{k.path}`", k.type, k.unit, k.default, k.allowed, k.description)
            lines.append("| " + " | ".join(_cell(c) for c in row) + " |")
        lines.append("")
    return "\n".join(lines).rstrip("\n") + "\n"


def main() -> None:
    """Print the reference (``python -m particle_erosion.case_reference``)."""
    print(reference_markdown(), end="")


if __name__ == "__main__":  # pragma: no cover
    main()
