"""Errors of the v1 endpoints: every 422 and 413 is problem+json whose `errors[0].loc` is the JSON path of the
offending value in the request, as the client wrote it (no pydantic union tags such as a format name or
``single``/``batch``), with the batch index appended for one item of a batch."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from v1_helpers import (
    BATCH_TOO_LARGE,
    INVALID_ROTATION,
    VALIDATION_ERROR,
    Api,
    api,
    assert_problem,
    small_batch_api,
)

TO_QUATERNION = {"format": "quaternion"}
IDENTITY = {"format": "quaternion", "quaternion": [1, 0, 0, 0]}
EULER = {"format": "euler", "angles": [1, 2, 3], "sequence": "ZYX", "frame": "intrinsic"}
S = math.sqrt(0.5)


# Core errors: the mathematics refuses the values. Message "Expected ..., got ...".

CORE_ERRORS = [
    (
        "zero-quaternion",
        {"format": "quaternion", "quaternion": [0, 0, 0, 0]},
        ["quaternion"],
        "Expected a non-zero quaternion, got |quaternion| = 0",
    ),
    (
        "zero-quaternion-in-batch",
        {"format": "quaternion", "quaternion": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 0]]},
        ["quaternion", 2],
        "Expected a non-zero quaternion, got |quaternion| = 0",
    ),
    (
        "non-unit-quaternion",
        {"format": "quaternion", "quaternion": [1, 1, 0, 0]},
        ["quaternion"],
        "Expected a unit quaternion (|quaternion| = 1 ± 1e-06), got |quaternion| = 1.4142135623730951",
    ),
    (
        "non-unit-xyzw-in-batch",
        {"format": "quaternion", "quaternion": [[0, 0, 0, 1], [0, 0, 0, 1.01]], "order": "xyzw"},
        ["quaternion", 1],
        "Expected a unit quaternion",
    ),
    (
        "reflection",
        {"format": "matrix", "matrix": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]},
        ["matrix"],
        "Expected a rotation matrix with det = +1, got det = -1 (a reflection)",
    ),
    (
        "reflection-normalize",
        {"format": "matrix", "matrix": [[1, 0, 0], [0, 1, 0], [0, 0, -1]], "normalize": True},
        ["matrix"],
        "Expected a rotation matrix with det = +1, got det = -1 (a reflection)",
    ),
    (
        "non-orthogonal",
        {"format": "matrix", "matrix": [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]},
        ["matrix"],
        "Expected an orthogonal matrix (|M^T M - I| <= 1e-06), got |M^T M - I| = 0.1417744687875782",
    ),
    (
        "singular",
        {"format": "matrix", "matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 0]]},
        ["matrix"],
        "Expected a rotation matrix with det = +1, got det = 0 (a singular matrix)",
    ),
    (
        "singular-in-batch",
        {"format": "matrix", "matrix": [[[1, 0, 0], [0, 1, 0], [0, 0, 1]], [[1, 0, 0], [0, 1, 0], [0, 0, 0]]]},
        ["matrix", 1],
        "Expected a rotation matrix with det = +1, got det = 0 (a singular matrix)",
    ),
    (
        "row-vector-reflection",
        {"format": "matrix", "matrix": [[0, 1, 0], [1, 0, 0], [0, 0, 1]], "convention": "row_vectors"},
        ["matrix"],
        "Expected a rotation matrix with det = +1",
    ),
    (
        "matrix-2d-reflection",
        {"format": "matrix_2d", "matrix": [[1, 0], [0, -1]]},
        ["matrix"],
        "Expected a rotation matrix with det = +1, got det = -1 (a reflection)",
    ),
    (
        "matrix-2d-non-orthogonal",
        {"format": "matrix_2d", "matrix": [[1, 0.5], [0, 1]]},
        ["matrix"],
        "Expected an orthogonal matrix",
    ),
    (
        "zero-complex",
        {"format": "complex_2d", "complex": [0, 0]},
        ["complex"],
        "Expected a non-zero complex number, got |complex| = 0",
    ),
    (
        "non-unit-complex",
        {"format": "complex_2d", "complex": [[1, 0], [0, 2]]},
        ["complex", 1],
        "Expected a unit complex number",
    ),
    (
        "zero-spinor-in-batch",
        {"format": "spinor_2d", "spinor": [[1, 0], [0, 0]]},
        ["spinor", 1],
        "Expected a non-zero spinor, got |spinor| = 0",
    ),
    (
        "zero-axis",
        {"format": "axis_angle", "axis": [0, 0, 0], "angle": 1},
        ["axis"],
        "Expected a non-zero axis, got |axis| = 0",
    ),
    (
        "non-unit-axis",
        {"format": "axis_angle", "axis": [0, 0, 2], "angle": 1},
        ["axis"],
        "Expected a unit axis (|axis| = 1 ± 1e-06), got |axis| = 2",
    ),
]


@pytest.mark.parametrize(("rotation", "loc", "detail"), [c[1:] for c in CORE_ERRORS], ids=[c[0] for c in CORE_ERRORS])
def test_invalid_rotation_is_422(api: Api, rotation: dict[str, Any], loc: list[Any], detail: str) -> None:
    body = assert_problem(
        api.post("/v1/convert", {"rotation": rotation, "to": TO_QUATERNION}),
        422,
        ["body", "rotation", *loc],
        problem_type=INVALID_ROTATION,
    )
    assert body["detail"].startswith(detail), body["detail"]
    assert body["errors"][0]["message"] == body["detail"]
    assert body["instance"] == "/v1/convert"


#: Batches whose lengths do not pair up: the request's shape is wrong, not its rotations.
LENGTH_ERRORS = [
    (
        "two-axes-one-angle",
        {"format": "axis_angle", "axis": [[0, 0, 1], [1, 0, 0]], "angle": 1},
        ["angle"],
        "Expected `axis` and `angle` to hold the same number of rotations, got 2 axes and one angle",
    ),
    (
        "one-axis-two-angles",
        {"format": "axis_angle", "axis": [0, 0, 1], "angle": [1, 2]},
        ["angle"],
        "Expected `axis` and `angle` to hold the same number of rotations, got one axis and 2 angles",
    ),
    (
        "two-axes-three-angles",
        {"format": "axis_angle", "axis": [[0, 0, 1], [1, 0, 0]], "angle": [1, 2, 3]},
        ["angle"],
        "Expected `axis` and `angle` to hold the same number of rotations, got 2 axes and 3 angles",
    ),
]


@pytest.mark.parametrize(
    ("rotation", "loc", "detail"), [c[1:] for c in LENGTH_ERRORS], ids=[c[0] for c in LENGTH_ERRORS]
)
def test_lengths_that_do_not_pair_up_are_a_validation_error(
    api: Api, rotation: dict[str, Any], loc: list[Any], detail: str
) -> None:
    body = assert_problem(
        api.post("/v1/convert", {"rotation": rotation, "to": TO_QUATERNION}),
        422,
        ["body", "rotation", *loc],
        problem_type=VALIDATION_ERROR,
    )
    assert body["detail"] == detail


@pytest.mark.parametrize(
    ("path", "body", "loc"),
    [
        (
            "/v1/inverse",
            {"rotation": {"format": "quaternion", "quaternion": [0, 0, 0, 0]}},
            ["body", "rotation", "quaternion"],
        ),
        (
            "/v1/apply",
            {"rotation": {"format": "quaternion", "quaternion": [[1, 0, 0, 0], [0, 0, 0, 0]]}, "vectors": [1, 0, 0]},
            ["body", "rotation", "quaternion", 1],
        ),
        (
            "/v1/distance",
            {"a": {"format": "quaternion", "quaternion": [0, 0, 0, 0]}, "b": IDENTITY},
            ["body", "a", "quaternion"],
        ),
        (
            "/v1/mean",
            {
                "rotation": {
                    "format": "matrix",
                    "matrix": [[[1, 0, 0], [0, 1, 0], [0, 0, 1]], [[-1, 0, 0], [0, 1, 0], [0, 0, 1]]],
                }
            },
            ["body", "rotation", "matrix", 1],
        ),
        (
            "/v1/compose",
            {"rotations": [IDENTITY, {"format": "axis_angle", "axis": [0, 0, 0], "angle": 1}]},
            ["body", "rotations", 1, "axis"],
        ),
    ],
    ids=["inverse", "apply", "distance", "mean", "compose"],
)
def test_invalid_rotation_is_located_on_every_endpoint(
    api: Api, path: str, body: dict[str, Any], loc: list[Any]
) -> None:
    assert_problem(api.post(path, body), 422, loc, problem_type=INVALID_ROTATION)


# Schema errors: shape, type, conventions and unknown fields, before any mathematics.

SCHEMA_ERRORS = [
    # Conventions
    ("bad-sequence", {"rotation": {**EULER, "sequence": "XXY"}, "to": TO_QUATERNION}, ["body", "rotation", "sequence"]),
    (
        "two-letter-sequence",
        {"rotation": {**EULER, "sequence": "XY"}, "to": TO_QUATERNION},
        ["body", "rotation", "sequence"],
    ),
    ("frame-local", {"rotation": {**EULER, "frame": "local"}, "to": TO_QUATERNION}, ["body", "rotation", "frame"]),
    (
        "frame-capitalised",
        {"rotation": {**EULER, "frame": "Intrinsic"}, "to": TO_QUATERNION},
        ["body", "rotation", "frame"],
    ),
    ("unit-grad", {"rotation": {**EULER, "unit": "grad"}, "to": TO_QUATERNION}, ["body", "rotation", "unit"]),
    ("unit-grad-in-to", {"rotation": IDENTITY, "to": {"format": "axis_angle", "unit": "grad"}}, ["body", "to", "unit"]),
    ("order-zyxw", {"rotation": {**IDENTITY, "order": "zyxw"}, "to": TO_QUATERNION}, ["body", "rotation", "order"]),
    (
        "convention-rows",
        {"rotation": {"format": "matrix", "matrix": np.eye(3).tolist(), "convention": "rows"}, "to": TO_QUATERNION},
        ["body", "rotation", "convention"],
    ),
    (
        "missing-frame",
        {"rotation": {k: v for k, v in EULER.items() if k != "frame"}, "to": TO_QUATERNION},
        ["body", "rotation", "frame"],
    ),
    (
        "missing-sequence",
        {"rotation": {k: v for k, v in EULER.items() if k != "sequence"}, "to": TO_QUATERNION},
        ["body", "rotation", "sequence"],
    ),
    (
        "missing-frame-in-to",
        {"rotation": IDENTITY, "to": {"format": "euler", "sequence": "zyx"}},
        ["body", "to", "frame"],
    ),
    (
        "sequence-a-number",
        {"rotation": {**EULER, "sequence": 5}, "to": TO_QUATERNION},
        ["body", "rotation", "sequence"],
    ),
    # Unknown fields
    (
        "unknown-field-in-rotation",
        {"rotation": {**IDENTITY, "extra": 1}, "to": TO_QUATERNION},
        ["body", "rotation", "extra"],
    ),
    (
        "unit-on-a-quaternion",
        {"rotation": {**IDENTITY, "unit": "deg"}, "to": TO_QUATERNION},
        ["body", "rotation", "unit"],
    ),
    ("unknown-field-in-to", {"rotation": IDENTITY, "to": {"format": "quaternion", "foo": 2}}, ["body", "to", "foo"]),
    ("values-in-to", {"rotation": IDENTITY, "to": IDENTITY}, ["body", "to", "quaternion"]),
    ("unknown-top-level-field", {"rotation": IDENTITY, "to": TO_QUATERNION, "x": 1}, ["body", "x"]),
    (
        "unknown-format",
        {"rotation": {"format": "bogus", "quaternion": [1, 0, 0, 0]}, "to": TO_QUATERNION},
        ["body", "rotation", "format"],
    ),
    ("missing-format", {"rotation": {"quaternion": [1, 0, 0, 0]}, "to": TO_QUATERNION}, ["body", "rotation", "format"]),
    # Types
    (
        "string-component",
        {"rotation": {"format": "quaternion", "quaternion": [1, "0", 0, 0]}, "to": TO_QUATERNION},
        ["body", "rotation", "quaternion", 1],
    ),
    (
        "string-component-in-batch",
        {"rotation": {"format": "quaternion", "quaternion": [[1, 0, 0, 0], [0, "1", 0, 0]]}, "to": TO_QUATERNION},
        ["body", "rotation", "quaternion", 1, 1],
    ),
    (
        "boolean-component",
        {"rotation": {"format": "quaternion", "quaternion": [True, 0, 0, 0]}, "to": TO_QUATERNION},
        ["body", "rotation", "quaternion", 0],
    ),
    (
        "string-angle",
        {"rotation": {"format": "angle_2d", "angle": "30"}, "to": TO_QUATERNION},
        ["body", "rotation", "angle"],
    ),
    (
        "boolean-angle",
        {"rotation": {"format": "axis_angle", "axis": [0, 0, 1], "angle": False}, "to": TO_QUATERNION},
        ["body", "rotation", "angle"],
    ),
    (
        "string-euler-angle",
        {"rotation": {**EULER, "angles": [1, 2, "3"]}, "to": TO_QUATERNION},
        ["body", "rotation", "angles", 2],
    ),
    (
        "null-component",
        {"rotation": {"format": "mrp", "mrp": [0, None, 0]}, "to": TO_QUATERNION},
        ["body", "rotation", "mrp", 1],
    ),
    (
        "null-value",
        {"rotation": {"format": "quaternion", "quaternion": None}, "to": TO_QUATERNION},
        ["body", "rotation", "quaternion"],
    ),
    ("rotation-a-list", {"rotation": [1, 0, 0, 0], "to": TO_QUATERNION}, ["body", "rotation"]),
    # Shapes
    (
        "three-components",
        {"rotation": {"format": "quaternion", "quaternion": [1, 0, 0]}, "to": TO_QUATERNION},
        ["body", "rotation", "quaternion"],
    ),
    (
        "scalar-quaternion",
        {"rotation": {"format": "quaternion", "quaternion": 1}, "to": TO_QUATERNION},
        ["body", "rotation", "quaternion"],
    ),
    (
        "nested-too-deep",
        {"rotation": {"format": "quaternion", "quaternion": [[[1, 0, 0, 0]]]}, "to": TO_QUATERNION},
        ["body", "rotation", "quaternion", 0, 0],
    ),
    (
        "matrix-too-deep",
        {"rotation": {"format": "matrix", "matrix": [[[np.eye(3).tolist()]]]}, "to": TO_QUATERNION},
        ["body", "rotation", "matrix", 0, 0, 0],
    ),
    (
        "matrix-flat",
        {"rotation": {"format": "matrix", "matrix": [1, 0, 0, 0, 1, 0, 0, 0, 1]}, "to": TO_QUATERNION},
        ["body", "rotation", "matrix"],
    ),
    (
        "ragged-matrix",
        {"rotation": {"format": "matrix", "matrix": [[1, 0, 0], [0, 1], [0, 0, 1]]}, "to": TO_QUATERNION},
        ["body", "rotation", "matrix", 1],
    ),
    (
        "ragged-batch",
        {"rotation": {"format": "quaternion", "quaternion": [[1, 0, 0, 0], [1, 0, 0]]}, "to": TO_QUATERNION},
        ["body", "rotation", "quaternion", 1],
    ),
    (
        "empty-batch",
        {"rotation": {"format": "quaternion", "quaternion": []}, "to": TO_QUATERNION},
        ["body", "rotation", "quaternion"],
    ),
    (
        "empty-angle-batch",
        {"rotation": {"format": "angle_2d", "angle": []}, "to": TO_QUATERNION},
        ["body", "rotation", "angle"],
    ),
    (
        "empty-axis-angle-batch",
        {"rotation": {"format": "axis_angle", "axis": [], "angle": []}, "to": TO_QUATERNION},
        ["body", "rotation", "axis"],
    ),
    (
        "missing-value-field",
        {"rotation": {"format": "axis_angle", "axis": [0, 0, 1]}, "to": TO_QUATERNION},
        ["body", "rotation", "angle"],
    ),
    ("missing-to", {"rotation": IDENTITY}, ["body", "to"]),
    ("missing-rotation", {"to": TO_QUATERNION}, ["body", "rotation"]),
]


@pytest.mark.parametrize(("body", "loc"), [c[1:] for c in SCHEMA_ERRORS], ids=[c[0] for c in SCHEMA_ERRORS])
def test_schema_error_is_422_at_the_field(api: Api, body: dict[str, Any], loc: list[Any]) -> None:
    problem = assert_problem(api.post("/v1/convert", body), 422, loc, message_start=None, problem_type=VALIDATION_ERROR)
    assert problem["errors"][0]["message"]


@pytest.mark.parametrize(
    ("path", "body", "loc"),
    [
        ("/v1/compose", {"rotations": [IDENTITY, {**EULER, "frame": "local"}]}, ["body", "rotations", 1, "frame"]),
        ("/v1/compose", {"rotations": []}, ["body", "rotations"]),
        ("/v1/compose", {"rotations": IDENTITY}, ["body", "rotations"]),
        (
            "/v1/inverse",
            {"rotation": IDENTITY, "to": {"format": "euler", "sequence": "XXY", "frame": "intrinsic"}},
            ["body", "to", "sequence"],
        ),
        ("/v1/apply", {"rotation": IDENTITY, "vectors": [1, "0", 0]}, ["body", "vectors", 1]),
        ("/v1/apply", {"rotation": IDENTITY, "vectors": [[1, 0, 0], [1, 0]]}, ["body", "vectors", 1]),
        ("/v1/apply", {"rotation": IDENTITY, "vectors": []}, ["body", "vectors"]),
        ("/v1/apply", {"rotation": IDENTITY, "vectors": 5}, ["body", "vectors"]),
        ("/v1/apply", {"rotation": IDENTITY, "vectors": None}, ["body", "vectors"]),
        ("/v1/apply", {"rotation": IDENTITY}, ["body", "vectors"]),
        ("/v1/distance", {"a": IDENTITY, "b": IDENTITY, "unit": "grad"}, ["body", "unit"]),
        (
            "/v1/distance",
            {"a": IDENTITY, "b": {**IDENTITY, "quaternion": [1, 0, 0, True]}},
            ["body", "b", "quaternion", 3],
        ),
        ("/v1/from-vectors", {"source": [1, 0, 0], "target": [0, True, 0]}, ["body", "target", 1]),
        ("/v1/from-vectors", {"source": 5, "target": [0, 1, 0]}, ["body", "source"]),
        (
            "/v1/from-vectors",
            {"source": [1, 0, 0], "target": [0, 1, 0], "to": {"format": "quaternion", "order": 1}},
            ["body", "to", "order"],
        ),
        ("/v1/mean", {"rotation": IDENTITY, "weights": []}, ["body", "weights"]),
        ("/v1/mean", {"rotation": IDENTITY, "weights": ["1"]}, ["body", "weights", 0]),
        ("/v1/mean", {"rotation": IDENTITY, "weights": 1}, ["body", "weights"]),
    ],
    ids=lambda v: v if isinstance(v, str) else None,
)
def test_schema_error_is_located_on_every_endpoint(api: Api, path: str, body: dict[str, Any], loc: list[Any]) -> None:
    assert_problem(api.post(path, body), 422, loc, message_start=None, problem_type=VALIDATION_ERROR)


def test_every_error_is_listed(api: Api) -> None:
    body = assert_problem(
        api.post(
            "/v1/convert",
            {"rotation": {**EULER, "frame": "local", "unit": "grad"}, "to": {"format": "quaternion", "foo": 1}},
        ),
        422,
        None,
    )
    assert sorted(e["loc"] for e in body["errors"]) == [
        ["body", "rotation", "frame"],
        ["body", "rotation", "unit"],
        ["body", "to", "foo"],
    ]


def test_messages_quote_short_inputs(api: Api) -> None:
    body = assert_problem(
        api.post("/v1/convert", {"rotation": {**EULER, "frame": "local"}, "to": TO_QUATERNION}),
        422,
        ["body", "rotation", "frame"],
        message_start=None,
    )
    assert body["errors"][0]["message"] == "Expected one of 'intrinsic', 'extrinsic', got 'local'"


# 413: a batch above MAX_BATCH (3 here), on every batch dimension.


def _quaternions(n: int) -> dict[str, Any]:
    return {"format": "quaternion", "quaternion": [[1, 0, 0, 0]] * n}


BATCH_LIMITS = [
    ("convert", "/v1/convert", lambda n: {"rotation": _quaternions(n), "to": TO_QUATERNION}, ["body", "rotation"]),
    (
        "convert-axis-angle",
        "/v1/convert",
        lambda n: {
            "rotation": {"format": "axis_angle", "axis": [[0, 0, 1]] * n, "angle": [1] * n},
            "to": TO_QUATERNION,
        },
        ["body", "rotation"],
    ),
    ("compose", "/v1/compose", lambda n: {"rotations": [IDENTITY, _quaternions(n)]}, ["body", "rotations", 1]),
    ("inverse", "/v1/inverse", lambda n: {"rotation": _quaternions(n)}, ["body", "rotation"]),
    (
        "apply-rotations",
        "/v1/apply",
        lambda n: {"rotation": _quaternions(n), "vectors": [1, 0, 0]},
        ["body", "rotation"],
    ),
    ("apply-vectors", "/v1/apply", lambda n: {"rotation": IDENTITY, "vectors": [[1, 0, 0]] * n}, ["body", "vectors"]),
    ("distance", "/v1/distance", lambda n: {"a": IDENTITY, "b": _quaternions(n)}, ["body", "b"]),
    (
        "from-vectors-source",
        "/v1/from-vectors",
        lambda n: {"source": [[1, 0, 0]] * n, "target": [0, 1, 0]},
        ["body", "source"],
    ),
    (
        "from-vectors-target",
        "/v1/from-vectors",
        lambda n: {"source": [1, 0, 0], "target": [[0, 1, 0]] * n},
        ["body", "target"],
    ),
    ("mean", "/v1/mean", lambda n: {"rotation": _quaternions(n)}, ["body", "rotation"]),
    ("random", "/v1/random", lambda n: {"count": n}, ["body", "count"]),
]


@pytest.mark.parametrize(("path", "make", "loc"), [c[1:] for c in BATCH_LIMITS], ids=[c[0] for c in BATCH_LIMITS])
def test_batch_above_max_batch_is_413(small_batch_api: Api, path: str, make: Any, loc: list[Any]) -> None:
    assert small_batch_api.post(path, make(3)).status_code == 200
    body = assert_problem(small_batch_api.post(path, make(4)), 413, loc, problem_type=BATCH_TOO_LARGE)
    assert body["detail"] == "Expected at most 3 items (MAX_BATCH), got 4"
    assert body["title"] == "Batch too large"


# Huge but finite numbers: never a 500, never a null or NaN, never a wrong rotation.
# RuntimeWarnings are ignored here as in production, so the response is what a client would get.


def _finite(value: Any) -> bool:
    return all(v is not None and math.isfinite(v) for v in np.ravel(np.asarray(value, dtype=object)))


def _about(axis: list[float], angle: float) -> list[float]:
    axis_unit = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return [math.cos(angle / 2), *(math.sin(angle / 2) * axis_unit)]


HUGE = [
    ("quaternion", {"format": "quaternion", "quaternion": [1e200, 1e200, 0, 0], "normalize": True}, [S, S, 0, 0]),
    ("quaternion-1e308", {"format": "quaternion", "quaternion": [1e308, 1e308, 0, 0], "normalize": True}, [S, S, 0, 0]),
    ("complex", {"format": "complex_2d", "complex": [1e308, 1e308], "normalize": True}, _about([0, 0, 1], np.pi / 4)),
    ("spinor", {"format": "spinor_2d", "spinor": [1e308, 1e308], "normalize": True}, _about([0, 0, 1], np.pi / 2)),
    (
        "axis",
        {"format": "axis_angle", "axis": [1e308, 1e308, 0], "angle": 1, "normalize": True},
        _about([1, 1, 0], 1.0),
    ),
    (
        "matrix",
        {"format": "matrix", "matrix": [[0, -1e308, 0], [1e308, 0, 0], [0, 0, 1e308]], "normalize": True},
        _about([0, 0, 1], np.pi / 2),
    ),
    (
        "matrix-1e200",
        {"format": "matrix", "matrix": [[0, -1e200, 0], [1e200, 0, 0], [0, 0, 1e200]], "normalize": True},
        _about([0, 0, 1], np.pi / 2),
    ),
    (
        "matrix-2d-1e200",
        {"format": "matrix_2d", "matrix": [[0, -1e200], [1e200, 0]], "normalize": True},
        _about([0, 0, 1], np.pi / 2),
    ),
    (
        "matrix-2d",
        {"format": "matrix_2d", "matrix": [[0, -1e308], [1e308, 0]], "normalize": True},
        _about([0, 0, 1], np.pi / 2),
    ),
    ("mrp", {"format": "mrp", "mrp": [1e200, 0, 0]}, [1, 0, 0, 0]),
    ("mrp-1e308", {"format": "mrp", "mrp": [1e308, 1e308, 0]}, [1, 0, 0, 0]),
    ("rotation-vector", {"format": "rotation_vector", "rotation_vector": [1e200, 0, 0]}, None),
    ("rotation-vector-1e308", {"format": "rotation_vector", "rotation_vector": [1e308, 1e308, 0]}, None),
    ("rotation-vector-deg", {"format": "rotation_vector", "rotation_vector": [1e308, 0, 0], "unit": "deg"}, None),
    ("axis-angle-angle", {"format": "axis_angle", "axis": [1, 0, 0], "angle": 1e308}, None),
    ("euler", {**EULER, "angles": [1e308, -1e308, 1e308], "unit": "deg"}, None),
    ("angle-2d", {"format": "angle_2d", "angle": 1e308, "unit": "deg"}, None),
]


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize(("rotation", "expected"), [c[1:] for c in HUGE], ids=[c[0] for c in HUGE])
def test_huge_values_give_a_rotation_or_a_422(api: Api, rotation: dict[str, Any], expected: list[float] | None) -> None:
    response = api.post("/v1/convert", {"rotation": rotation, "to": TO_QUATERNION})
    if response.status_code == 422:
        body = assert_problem(response, 422, None, problem_type=INVALID_ROTATION)
        assert body["errors"][0]["loc"][:2] == ["body", "rotation"], body
        assert body["detail"].startswith("Expected"), body
        return
    assert response.status_code == 200, response.text
    q = response.json()["rotation"]["quaternion"]
    assert _finite(q), response.text
    assert abs(np.linalg.norm(q) - 1) < 1e-12, q
    if expected is not None:
        assert abs(abs(np.dot(q, expected)) - 1) < 1e-9, (q, expected)


def test_huge_value_without_normalize_is_refused(api: Api) -> None:
    body = assert_problem(
        api.post(
            "/v1/convert",
            {"rotation": {"format": "quaternion", "quaternion": [1e308, 1e308, 0, 0]}, "to": TO_QUATERNION},
        ),
        422,
        ["body", "rotation", "quaternion"],
    )
    assert body["detail"].startswith("Expected a unit quaternion"), body["detail"]
