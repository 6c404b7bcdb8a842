"""GET /v1/formats: the machine-readable catalogue."""

from __future__ import annotations

from typing import Any

import pytest

import core
from service.settings import BINARY_BYTES_PER_ITEM, Settings
from v1_helpers import Api, api, serve

#: What the catalogue must say of each format: dimension, value fields, and each convention's values and default.
EXPECTED = {
    "angle_2d": (2, {"angle"}, {"unit": (["rad", "deg"], "rad")}),
    "complex_2d": (2, {"complex"}, {}),
    "spinor_2d": (2, {"spinor"}, {}),
    "matrix_2d": (2, {"matrix"}, {"convention": (["column_vectors", "row_vectors"], "column_vectors")}),
    "quaternion": (3, {"quaternion"}, {"order": (["wxyz", "xyzw"], "wxyz")}),
    "matrix": (3, {"matrix"}, {"convention": (["column_vectors", "row_vectors"], "column_vectors")}),
    "euler": (
        3,
        {"angles"},
        {
            "sequence": (["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ"], None),
            "frame": (["intrinsic", "extrinsic"], None),
            "unit": (["rad", "deg"], "rad"),
        },
    ),
    "axis_angle": (3, {"axis", "angle"}, {"unit": (["rad", "deg"], "rad")}),
    "rotation_vector": (3, {"rotation_vector"}, {"unit": (["rad", "deg"], "rad")}),
    "mrp": (3, {"mrp"}, {}),
}


@pytest.fixture(scope="module")
def catalogue(api: Api) -> dict[str, Any]:
    response = api.get("/v1/formats")
    assert response.status_code == 200, response.text
    assert response.headers["content-type"].startswith("application/json")
    return response.json()


def test_top_level_keys(catalogue: dict[str, Any]) -> None:
    assert set(catalogue) == {
        "formats",
        "presets",
        "frame_letters",
        "interpolation_methods",
        "limits",
        "kernels",
        "kernel_threads",
    }


def test_the_catalogue_names_the_kernels_in_use(catalogue: dict[str, Any]) -> None:
    assert catalogue["kernels"] == core.KERNELS == "c"
    assert catalogue["kernel_threads"] == core.KERNEL_THREADS >= 1


def test_the_limits_are_the_servers_settings(catalogue: dict[str, Any]) -> None:
    settings = Settings()
    assert catalogue["limits"] == {
        "max_batch": settings.max_batch,
        "max_body_bytes": settings.max_body_bytes,
        "max_binary_body_bytes": settings.max_batch * BINARY_BYTES_PER_ITEM,
        "tolerance": settings.tolerance,
    }


def test_the_limits_follow_other_settings() -> None:
    settings = Settings(max_batch=10, max_body_bytes=5000, tolerance=1e-9)
    with serve(settings) as small:
        limits = small.get("/v1/formats").json()["limits"]
    assert limits == {"max_batch": 10, "max_body_bytes": 5000, "max_binary_body_bytes": 1600, "tolerance": 1e-9}
    with serve(Settings(max_binary_body_bytes=123)) as explicit:
        assert explicit.get("/v1/formats").json()["limits"]["max_binary_body_bytes"] == 123


def test_every_core_format_is_listed_once(catalogue: dict[str, Any]) -> None:
    names = [f["name"] for f in catalogue["formats"]]
    assert sorted(names) == sorted(core.FORMATS)
    assert sorted(names) == sorted(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_format_entry(catalogue: dict[str, Any], name: str) -> None:
    (entry,) = [f for f in catalogue["formats"] if f["name"] == name]
    dimension, fields, conventions = EXPECTED[name]
    assert set(entry) == {
        "name",
        "dimension",
        "description",
        "fields",
        "value_shapes",
        "conventions",
        "output_ranges",
        "normalizable",
    }
    assert entry["dimension"] == dimension
    assert set(entry["fields"]) == fields
    assert entry["value_shapes"] == {f.name: list(f.shape) for f in core.FORMATS[name].fields}
    assert all(isinstance(v, str) and v for v in entry["fields"].values())
    stated = {k: (c["values"], c["default"]) for k, c in entry["conventions"].items() if not c["optional"]}
    assert stated == conventions
    # the optional conventions: every format takes a preset, 3D ones a frame, Euler angles their signs
    optional = {k for k, c in entry["conventions"].items() if c["optional"]}
    assert optional == {"preset"} | ({"axes"} if dimension == 3 else set()) | ({"signs"} if name == "euler" else set())
    assert entry["conventions"]["preset"]["values"] == list(core.PRESETS)
    assert all(
        set(c) == {"values", "default", "optional", "description"} and c["description"]
        for c in entry["conventions"].values()
    )
    assert isinstance(entry["description"], str) and entry["description"]
    assert entry["output_ranges"] and all(isinstance(v, str) for v in entry["output_ranges"].values())
    assert entry["normalizable"] is (name not in {"angle_2d", "euler", "rotation_vector", "mrp"})


@pytest.mark.parametrize(
    ("name", "field"), [("axis_angle", "axis"), ("rotation_vector", "rotation_vector"), ("mrp", "mrp")]
)
def test_the_catalogue_states_the_sign_rule_at_a_half_turn(catalogue: dict[str, Any], name: str, field: str) -> None:
    (entry,) = [f for f in catalogue["formats"] if f["name"] == name]
    tolerance = f"{core.HALF_TURN_TOLERANCE:g}"
    assert f"within {tolerance} rad of a half turn" in " ".join(entry["output_ranges"].values())
    assert f"first component beyond +-{tolerance} positive" in entry["output_ranges"][field]


def test_interpolation_methods(catalogue: dict[str, Any]) -> None:
    methods = catalogue["interpolation_methods"]
    assert isinstance(methods, list)
    assert methods and all(isinstance(m, str) for m in methods)
    assert len(set(methods)) == len(methods)
    assert {"slerp", "nlerp"} <= set(methods)


@pytest.mark.parametrize(
    ("name", "shapes"),
    [("quaternion", {"quaternion": [4]}), ("matrix", {"matrix": [3, 3]}), ("axis_angle", {"axis": [3], "angle": []})],
)
def test_value_shapes_are_those_of_one_rotation(catalogue: dict[str, Any], name: str, shapes: dict[str, Any]) -> None:
    (entry,) = [f for f in catalogue["formats"] if f["name"] == name]
    assert entry["value_shapes"] == shapes


def test_every_listed_format_converts(api: Api, catalogue: dict[str, Any]) -> None:
    """A target built from the catalogue alone (defaults, and the first value of a required convention) works."""
    for entry in catalogue["formats"]:
        stated = {k: c for k, c in entry["conventions"].items() if not c["optional"]}
        to = {"format": entry["name"], **{k: c["default"] or c["values"][0] for k, c in stated.items()}}
        body = api.ok("/v1/convert", {"rotation": {"format": "angle_2d", "angle": 0.5}, "to": to})
        assert set(body["rotation"]) == {"format", *entry["fields"], *stated}, body


def test_formats_is_get_only(api: Api) -> None:
    assert api.post("/v1/formats", {}).status_code == 405


def test_the_shared_test_specs_cover_every_format_and_convention_value() -> None:
    """The per-format test helpers (v1_helpers) know every format of the table: a new format cannot go untested."""
    from v1_helpers import CONVENTIONS, SPECS_2D, SPECS_3D, VALUE_FIELDS

    specs = SPECS_2D + SPECS_3D
    assert {s["format"] for s in specs} == set(core.FORMATS)
    assert set(CONVENTIONS) == set(VALUE_FIELDS) == set(core.FORMATS)
    for name, fmt in core.FORMATS.items():
        stated = {c.name for c in fmt.conventions if not c.optional}
        assert VALUE_FIELDS[name] == set(fmt.field_names) and CONVENTIONS[name] == stated
        for c in fmt.conventions:
            if c.optional:  # axes, preset and signs: tests/service/test_v1_frames.py
                continue
            given = {
                s[c.name].upper() if c.kind == "EulerSequence" else s[c.name]
                for s in specs
                if s["format"] == name and c.name in s
            }
            if c.kind != "EulerSequence":  # the 12 sequences are covered by their own tests
                assert given == set(c.values), (name, c.name)
