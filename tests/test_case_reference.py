"""docs/case_file.md: generated from the case schema, complete (every key, with a unit for
every number) and not stale."""

from __future__ import annotations

import typing
from pathlib import Path

import pytest
from pydantic import BaseModel
from pydantic.fields import FieldInfo

from particle_erosion import case_reference as ref
from particle_erosion.cli import main
from particle_erosion.config import CaseConfig
from particle_erosion.erosion.materials import TARGETS

DOC = Path(__file__).resolve().parents[1] / "docs" / "case_file.md"


def _walk_types(tp: object) -> typing.Iterator[object]:
    """Every type inside an annotation (unions, Annotated, tuples, lists), itself included."""
    yield tp
    for arg in typing.get_args(tp):
        if isinstance(arg, FieldInfo):
            continue
        yield from _walk_types(arg)


def _models(tp: object) -> list[type[BaseModel]]:
    return [t for t in _walk_types(tp) if isinstance(t, type) and issubclass(t, BaseModel)]


def _only_tables(tp: object) -> bool:
    """The field holds a table, a list of tables or a union of tables, nothing else."""
    leaves = [t for t in _walk_types(tp)
              if not typing.get_args(t) and not isinstance(t, FieldInfo)]
    return all(isinstance(t, type) and issubclass(t, BaseModel) for t in leaves)


def schema_fields() -> list[tuple[type[BaseModel], str, FieldInfo]]:
    """Every field of every model reachable from CaseConfig (found independently of
    case_reference)."""
    out, todo, seen = [], [CaseConfig], set()
    while todo:
        model = todo.pop(0)
        if model in seen:
            continue
        seen.add(model)
        for name, info in model.model_fields.items():
            out.append((model, name, info))
            todo.extend(_models(info.annotation))
    return out


def _numeric(tp: object) -> bool:
    return any(t in (int, float) for t in _walk_types(tp))


def test_docs_case_file_is_up_to_date():
    assert DOC.read_text(encoding="utf-8") == ref.reference_markdown(), (
        f"docs/case_file.md is stale: regenerate it with `{ref.COMMAND}`")


def test_every_key_of_the_schema_is_in_the_reference():
    keys = {(k.model, k.name): k for k in ref.keys()}
    tables = {s.model for s in ref.sections()}
    text = DOC.read_text(encoding="utf-8")
    fields = schema_fields()
    assert len(fields) > 90
    for model, name, info in fields:
        assert set(_models(info.annotation)) <= tables, (model.__name__, name)
        if _only_tables(info.annotation):
            continue   # a table: its keys are checked as fields of its model
        key = keys.get((model, name))
        assert key is not None, f"{model.__name__}.{name} is not in the reference"
        assert key.path.split(".")[-1].removesuffix("[]") == name
        assert f"| `{key.path}` |" in text, key.path
    assert {m for m, _, _ in fields} == tables | {CaseConfig}


def test_every_number_has_a_unit():
    for model, name, info in schema_fields():
        if _only_tables(info.annotation) or not _numeric(info.annotation):
            continue
        unit = (info.json_schema_extra or {}).get("unit")
        assert unit, (f"{model.__name__}.{name}: give its unit, Field(..., "
                      "json_schema_extra={'unit': ...}) ('1' if dimensionless)")
    for key in ref.keys():
        assert bool(key.unit) == key.numeric, key.path


def test_every_key_is_described():
    for key in ref.keys():
        assert key.description, f"{key.path}: give the field a docstring"


def _key(path: str, model_name: str | None = None) -> ref.Key:
    found = [k for k in ref.keys() if k.path == path
             and (model_name is None or k.model.__name__ == model_name)]
    assert len(found) == 1, path
    return found[0]


@pytest.mark.parametrize("path, model, column, expected", [
    ("injection.parcels", None, "type", "integer"),
    ("injection.parcels", None, "unit", "1"),
    ("injection.parcels", None, "default", "`2000`"),
    ("injection.parcels", None, "allowed", "> 0"),
    ("injection.mass_flow_rate", None, "unit", "kg/s"),
    ("injection.mass_flow_rate", None, "allowed", "finite, > 0"),
    ("injection.position", None, "default", "required with `kind = 'line'`"),
    ("injection.rms_speed", None, "default", "required with `kind = 'fill'`"),
    ("injection.rms_speed", None, "unit", "m/s"),
    ("injection.position", None, "type", "[number, number]"),
    ("injection.parcel_rate", None, "default", "unset"),
    ("contact.integrator", None, "allowed", "`exact`, `paper`, `verlet`"),
    ("contact.steps_per_contact", None, "allowed", ">= 1"),
    ("gas.flow.cells", None, "allowed", "each >= 2"),
    ("gas.viscosity", None, "unit", "Pa s"),
    ("particles.diameter.median", "LogNormalDiameter", "default", "required"),
    ("particles.diameter.max", "RosinRammlerDiameter", "default", "no limit"),
    ("erosion.target.poisson_ratio", None, "allowed", ">= 0, < 0.5"),
    ("erosion.target.vickers_hardness", None, "unit", "kgf/mm^2"),
    ("walls[].repeat.pitch", None, "unit", "m"),
    ("walls[].points", "PolylineWall", "type", "array of [number, number]"),
    ("walls[].points", "NacaWall", "allowed", ">= 5"),
])
def test_rows_carry_the_schema(path, model, column, expected):
    assert getattr(_key(path, model), column) == expected


def test_presets_are_listed():
    allowed = _key("erosion.target").allowed
    assert all(f"`{name}`" in allowed for name in TARGETS)


def test_command_prints_the_reference(capsys):
    assert main(["case-reference"]) == 0
    assert capsys.readouterr().out == ref.reference_markdown()
