"""The service's models, catalogue and schema agree with the format table (core.FORMATS), row by row."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from pydantic import ValidationError

import core
from service import models
from service.routes.v1 import _CATALOGUE

OPENAPI = json.loads((Path(__file__).resolve().parents[2] / "openapi" / "openapi.json").read_text())
SCHEMAS = OPENAPI["components"]["schemas"]
ROWS = list(core.FORMATS.values())


@pytest.mark.parametrize("row", ROWS, ids=lambda r: r.name)
def test_each_rotation_model_has_the_rows_fields_and_conventions(row: core.Format) -> None:
    rotation, target = models.ROTATIONS[row.name], models.TARGETS[row.name]
    conventions = {c.name for c in row.conventions}
    options = {"continuous"} if row.continuous else set()
    assert set(target.model_fields) == {"format"} | conventions | options
    assert set(rotation.model_fields) == {"format", "normalize"} | conventions | options | set(row.field_names)
    for c in row.conventions:
        info = rotation.model_fields[c.name]
        # a preset fills in required conventions before validation, which still requires them
        assert info.is_required() == (c.default is None and not c.optional)
        if c.default is not None:
            assert info.default == c.default
        if c.check is None:
            assert [member.value for member in info.annotation] == list(c.values)  # type: ignore[union-attr]


@pytest.mark.parametrize("row", ROWS, ids=lambda r: r.name)
def test_the_rows_example_is_a_valid_request_rotation_and_decodes(row: core.Format) -> None:
    body = {"format": row.name, **row.example}
    model = models.ROTATIONS[row.name].model_validate(body)
    assert (
        model.conventions()
        == core.spec(row.name, {c.name: body[c.name] for c in row.conventions if c.name in body}).conventions
    )
    decoded = core.decode(model.spec(), model.values())
    assert decoded.dimension == row.dimension and decoded.single


@pytest.mark.parametrize("row", [r for r in ROWS if r.convention("sequence")], ids=lambda r: r.name)
def test_sequences_take_any_case_and_come_out_upper_case(row: core.Format) -> None:
    body = {"format": row.name, **row.example, "sequence": "zyX"}
    model = models.ROTATIONS[row.name].model_validate(body)
    assert model.spec()["sequence"] == "ZYX" == model.conventions()["sequence"]


@pytest.mark.parametrize("row", ROWS, ids=lambda r: r.name)
def test_a_value_outside_a_conventions_set_is_refused_by_the_model(row: core.Format) -> None:
    for c in row.conventions:
        body = {"format": row.name, **row.example, c.name: "nonsense"}
        with pytest.raises(ValidationError) as info:
            models.ROTATIONS[row.name].model_validate(body)
        assert info.value.errors()[0]["loc"][-1] == c.name


def test_the_catalogue_is_the_table() -> None:
    listed = {f["name"]: f for f in _CATALOGUE["formats"]}
    assert list(listed) == list(core.FORMATS)
    for row in ROWS:
        entry = listed[row.name]
        assert entry["dimension"] == row.dimension and entry["normalizable"] == row.normalizable
        assert list(entry["fields"]) == list(row.field_names)
        assert {n: c["values"] for n, c in entry["conventions"].items()} == {
            c.name: list(c.values) for c in row.conventions
        }
        assert {n for n, c in entry["conventions"].items() if c["optional"]} == {
            c.name for c in row.conventions if c.optional
        }
    assert _CATALOGUE["interpolation_methods"] == list(core.INTERPOLATION_METHODS)


def _enums(schema: Any, path: str = "") -> list[str]:
    """Paths of every inline string enum below ``schema``."""
    found = []
    if isinstance(schema, dict):
        if "enum" in schema and schema.get("type") == "string":
            found.append(path)
        for key, value in schema.items():
            found += _enums(value, f"{path}/{key}")
    elif isinstance(schema, list):
        for i, value in enumerate(schema):
            found += _enums(value, f"{path}/{i}")
    return found


def test_every_value_set_is_one_named_component() -> None:
    named = {name for name, schema in SCHEMAS.items() if "enum" in schema}
    kinds = {c.kind for row in ROWS for c in row.conventions if c.check is None}
    assert kinds <= named
    assert {"InterpolationMethod", "InterpolationPath", "WarningCode"} <= named
    inline = [p for name, schema in SCHEMAS.items() if name not in named for p in _enums(schema, name)]
    assert inline == [], "string enums not referenced from a component"
    for row in ROWS:
        for c in row.conventions:
            if c.check is None:
                assert SCHEMAS[c.kind]["enum"] == list(c.values)


def _unions(schema: Any, path: str = "") -> list[tuple[str, list[Any]]]:
    """Every oneOf/anyOf below ``schema``, by path, with its branches other than null."""
    found = []
    if isinstance(schema, dict):
        for key in ("oneOf", "anyOf"):
            if key in schema:
                found.append((f"{path}/{key}", [b for b in schema[key] if b.get("type") != "null"]))
        for key, value in schema.items():
            found += _unions(value, f"{path}/{key}")
    elif isinstance(schema, list):
        for i, value in enumerate(schema):
            found += _unions(value, f"{path}/{i}")
    return found


def test_every_union_branch_has_a_name() -> None:
    """A union of arrays, objects or unions (not `T | null`, not of scalars) titles each branch, for generators."""
    untitled = [
        f"{path}/{i}"
        for name, schema in SCHEMAS.items()
        for path, branches in _unions(schema, name)
        if len(branches) > 1
        for i, branch in enumerate(branches)
        if "title" not in branch and "$ref" not in branch and branch.get("type") not in ("string", "integer")
    ]
    assert untitled == []
    assert any(len(b) > 1 for _, b in _unions(SCHEMAS["Quaternion-Input"]))  # the check looks at real unions


@pytest.mark.parametrize("row", ROWS, ids=lambda r: r.name)
def test_requests_and_replies_have_their_own_schemas(row: core.Format) -> None:
    given, sent = SCHEMAS[f"{row.title}-Input"], SCHEMAS[f"{row.title}-Output"]
    # the schema requires no convention: a preset may give the required ones (validation still asks for them)
    assert set(given["required"]) == {"format", *row.field_names}
    assert "normalize" in given["properties"] and "normalize" not in sent["properties"]
    options = {"continuous"} if row.continuous else set()
    assert set(sent["properties"]) == {"format", *row.field_names, *(c.name for c in row.conventions), *options}
    # a reply always carries the values and the conventions with a default, the optional ones when they apply
    assert set(sent["required"]) == {"format", *row.field_names} | {c.name for c in row.conventions if not c.optional}


def _nullable_request_fields() -> list[tuple[type, str]]:
    found = []
    for model in (
        models.ConvertRequest,
        models.ComposeRequest,
        models.InverseRequest,
        models.ApplyRequest,
        models.DistanceRequest,
        models.FromVectorsRequest,
        models.MeanRequest,
        models.InterpolateRequest,
        models.Keyframe,
        *models.ROTATIONS.values(),
        *models.TARGETS.values(),
    ):
        schema = model.model_json_schema()
        for name, prop in schema["properties"].items():
            # keyframes, start and end: one pair is required, so null (absent) is tested on its own below
            nullable = any(branch.get("type") == "null" for branch in prop.get("anyOf", []))
            if nullable and not (model is models.InterpolateRequest and name in ("keyframes", "start", "end")):
                found.append((model, name))
    return found


@pytest.mark.parametrize("model, name", _nullable_request_fields(), ids=lambda v: getattr(v, "__name__", v))
def test_a_field_the_schema_lets_be_null_accepts_null(model: type, name: str) -> None:
    example = model.model_json_schema()["examples"][0]
    body = {**example, name: None}
    if name in ("samples", "times") and model is models.InterpolateRequest:
        body = {**example, "samples": None, "times": [0.0, 1.0]} if name == "samples" else {**example, "times": None}
    model.model_validate(body)


def test_null_keyframes_with_start_and_end_is_accepted() -> None:
    rotation = {"format": "quaternion", "quaternion": [1, 0, 0, 0]}
    models.InterpolateRequest.model_validate({"keyframes": None, "start": rotation, "end": rotation, "samples": 3})


def test_normalize_and_conventions_never_accept_null() -> None:
    for row in ROWS:
        for name in ("normalize", *(c.name for c in row.conventions)):
            with pytest.raises(ValidationError):
                models.ROTATIONS[row.name].model_validate({"format": row.name, **row.example, name: None})
            prop = SCHEMAS[f"{row.title}-Input"]["properties"][name]
            assert "anyOf" not in prop
