"""POST /v1/apply and /v1/from-vectors: rotating vectors, and the smallest rotation between two directions."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as ScipyRotation

from v1_helpers import (
    SPECS_2D,
    SPECS_3D,
    Api,
    api,
    assert_close,
    assert_problem,
    assert_same_rotations,
    conventions_of,
    planar_object,
    rotation_object,
    spec_id,
)

S = math.sqrt(0.5)
Z90 = {"format": "axis_angle", "axis": [0, 0, 1], "angle": 90, "unit": "deg"}
IDENTITY = {"format": "quaternion", "quaternion": [1, 0, 0, 0]}


def apply(api: Api, rotation: dict[str, Any], vectors: Any) -> Any:
    return api.ok("/v1/apply", {"rotation": rotation, "vectors": vectors})["vectors"]


def random_3d(seed: int, count: int) -> ScipyRotation:
    return ScipyRotation.random(count, rng=np.random.default_rng(seed))


def random_vectors(seed: int, count: int, dimension: int = 3) -> np.ndarray:
    return np.random.default_rng(seed).normal(size=(count, dimension)) * 3


# apply


@pytest.mark.parametrize("source", SPECS_3D, ids=spec_id)
def test_apply_matches_scipy_one_to_n_n_to_n_n_to_one(api: Api, source: dict[str, str]) -> None:
    rotations = random_3d(1, 4)
    vectors = random_vectors(2, 4)
    batch = rotation_object(rotations, source["format"], **conventions_of(source))
    single = rotation_object(rotations, source["format"], single=True, **conventions_of(source))
    assert_close(apply(api, batch, vectors.tolist()), rotations.apply(vectors))
    assert_close(apply(api, single, vectors.tolist()), rotations[0].apply(vectors))
    assert_close(apply(api, batch, vectors[0].tolist()), rotations.apply(vectors[0]))
    assert_close(apply(api, single, vectors[0].tolist()), rotations[0].apply(vectors[0]))


def test_apply_shapes_mirror_the_request(api: Api) -> None:
    batch = {"format": "quaternion", "quaternion": [[1, 0, 0, 0], [0, 1, 0, 0]]}
    assert apply(api, IDENTITY, [1, 2, 3]) == [1, 2, 3]
    assert apply(api, IDENTITY, [[1, 2, 3]]) == [[1, 2, 3]]
    assert_close(apply(api, batch, [1, 2, 3]), [[1, 2, 3], [1, -2, -3]])
    assert_close(apply(api, batch, [[1, 2, 3]]), [[1, 2, 3], [1, -2, -3]])
    assert_close(apply(api, batch, [[1, 2, 3], [4, 5, 6]]), [[1, 2, 3], [4, -5, -6]])


def test_quarter_turn_about_z(api: Api) -> None:
    assert_close(
        api.ok("/v1/apply", {"rotation": Z90, "vectors": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}),
        {"vectors": [[0, 1, 0], [-1, 0, 0], [0, 0, 1]], "warnings": []},
        atol=1e-12,
    )


def test_row_vector_matrix_is_applied_as_v_times_m(api: Api) -> None:
    m = ScipyRotation.from_euler("ZYX", [30, 20, 10], degrees=True).as_matrix()
    v = np.array([1.0, 2.0, 3.0])
    rotated = apply(api, {"format": "matrix", "matrix": m.T.tolist(), "convention": "row_vectors"}, v.tolist())
    assert_close(rotated, v @ m.T)
    assert_close(rotated, m @ v)


@pytest.mark.parametrize("source", SPECS_2D, ids=spec_id)
def test_apply_2d(api: Api, source: dict[str, str]) -> None:
    angles = np.deg2rad([90.0, -30.0, 180.0])
    rotations = planar_object(angles, source["format"], **conventions_of(source))
    vectors = random_vectors(3, 3, 2)
    c, s = np.cos(angles), np.sin(angles)
    expected = np.stack([c * vectors[:, 0] - s * vectors[:, 1], s * vectors[:, 0] + c * vectors[:, 1]], axis=1)
    assert_close(apply(api, rotations, vectors.tolist()), expected)
    single = planar_object(angles, source["format"], single=True, **conventions_of(source))
    assert_close(apply(api, single, [1, 0]), [0, 1], atol=1e-12)


@pytest.mark.parametrize(
    ("rotation", "vectors", "detail"),
    [
        (Z90, [1, 0], "Expected `vectors` to have shape (3,) or (N, 3), got (2,)"),
        (Z90, [[1, 0], [0, 1]], "Expected `vectors` to have shape (3,) or (N, 3), got (2, 2)"),
        ({"format": "angle_2d", "angle": 1}, [1, 0, 0], "Expected `vectors` to have shape (2,) or (N, 2), got (3,)"),
        (
            {"format": "angle_2d", "angle": 1},
            [[1, 0, 0]],
            "Expected `vectors` to have shape (2,) or (N, 2), got (1, 3)",
        ),
    ],
    ids=["2d-vector-3d-rotation", "2d-vectors-3d-rotation", "3d-vector-2d-rotation", "3d-vectors-2d-rotation"],
)
def test_apply_wrong_dimension_is_422(api: Api, rotation: dict[str, Any], vectors: Any, detail: str) -> None:
    body = assert_problem(api.post("/v1/apply", {"rotation": rotation, "vectors": vectors}), 422, ["body", "vectors"])
    assert body["detail"] == detail


def test_apply_mismatched_lengths_is_422(api: Api) -> None:
    body = assert_problem(
        api.post(
            "/v1/apply",
            {
                "rotation": {"format": "quaternion", "quaternion": [[1, 0, 0, 0], [0, 1, 0, 0]]},
                "vectors": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
            },
        ),
        422,
        ["body", "vectors"],
    )
    assert body["detail"] == (
        "Expected `rotation` and `vectors` to hold the same number of items or one of them a single item, got 2 and 3"
    )


@pytest.mark.parametrize(
    "vectors",
    [None, 5, 2.5, True, "abc", {}, [], [[]], [[1, 0, 0], [1, 0]]],
    ids=["null", "int", "float", "bool", "string", "object", "empty", "empty-row", "ragged"],
)
def test_apply_vectors_that_are_not_vectors_are_422(api: Api, vectors: Any) -> None:
    response = api.post("/v1/apply", {"rotation": Z90, "vectors": vectors})
    body = assert_problem(response, 422, None)
    assert body["errors"][0]["loc"][:2] == ["body", "vectors"], body


# from-vectors


def from_vectors(api: Api, source: Any, target: Any, to: dict[str, Any] | None = None) -> dict[str, Any]:
    body = {"source": source, "target": target}
    return api.ok("/v1/from-vectors", body if to is None else {**body, "to": to})


def test_x_onto_y_is_a_quarter_turn_about_z(api: Api) -> None:
    assert_close(
        from_vectors(api, [1, 0, 0], [0, 1, 0]),
        {"rotation": {"format": "quaternion", "quaternion": [S, 0, 0, S], "order": "wxyz"}, "warnings": []},
    )
    assert_close(
        from_vectors(api, [2, 0, 0], [0, 5, 0], {"format": "axis_angle", "unit": "deg"}),
        {"rotation": {"format": "axis_angle", "axis": [0, 0, 1], "angle": 90, "unit": "deg"}, "warnings": []},
    )


def test_2d_vectors_give_a_2d_rotation(api: Api) -> None:
    assert_close(
        from_vectors(api, [1, 0], [0, 3]), {"rotation": {"format": "complex_2d", "complex": [0, 1]}, "warnings": []}
    )
    assert_close(
        from_vectors(api, [1, 0], [-1, 0]), {"rotation": {"format": "complex_2d", "complex": [-1, 0]}, "warnings": []}
    )
    assert_close(
        from_vectors(api, [[1, 0], [0, 1]], [1, 1], {"format": "angle_2d", "unit": "deg"}),
        {"rotation": {"format": "angle_2d", "angle": [45, -45], "unit": "deg"}, "warnings": []},
    )
    assert_close(
        from_vectors(api, [1, 0], [0, 1], {"format": "quaternion"}),
        {"rotation": {"format": "quaternion", "quaternion": [S, 0, 0, S], "order": "wxyz"}, "warnings": []},
    )


def _smallest_rotation(u: np.ndarray, v: np.ndarray) -> ScipyRotation:
    u = u / np.linalg.norm(u, axis=-1, keepdims=True)
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    axis = np.cross(u, v)
    angle = np.arctan2(np.linalg.norm(axis, axis=-1), np.einsum("...i,...i", u, v))
    return ScipyRotation.from_rotvec(axis / np.linalg.norm(axis, axis=-1, keepdims=True) * angle[..., None])


def test_a_batch_of_pairs_is_the_smallest_rotation_of_each(api: Api) -> None:
    source, target = random_vectors(4, 6), random_vectors(5, 6)
    body = from_vectors(api, source.tolist(), target.tolist())
    assert body["warnings"] == []
    assert_same_rotations(
        body["rotation"], rotation_object(_smallest_rotation(source, target), "quaternion"), atol=1e-12
    )
    rotated = np.array(apply(api, body["rotation"], source.tolist()))
    unit = target / np.linalg.norm(target, axis=1, keepdims=True)
    assert_close((rotated / np.linalg.norm(rotated, axis=1, keepdims=True)).tolist(), unit, atol=1e-12)


def test_one_source_broadcasts_over_targets(api: Api) -> None:
    target = random_vectors(6, 3)
    body = from_vectors(api, [0, 0, 1], target.tolist(), {"format": "matrix"})
    expected = _smallest_rotation(np.array([0.0, 0.0, 1.0]), target)
    assert_close(
        body, {"rotation": rotation_object(expected, "matrix", convention="column_vectors"), "warnings": []}, atol=1e-12
    )


def test_parallel_vectors_give_the_identity(api: Api) -> None:
    assert_close(
        from_vectors(api, [1, 2, 3], [2, 4, 6]),
        {"rotation": {"format": "quaternion", "quaternion": [1, 0, 0, 0], "order": "wxyz"}, "warnings": []},
    )


@pytest.mark.parametrize(("source", "axis"), [([1, 0, 0], [0, 0, 1]), ([0, 0, 2], [0, 1, 0]), ([1, 1, 1], None)])
def test_antiparallel_vectors_give_a_half_turn_about_a_perpendicular_axis(
    api: Api, source: list[float], axis: list[float] | None
) -> None:
    body = from_vectors(api, source, [-3 * c for c in source])
    w, *xyz = body["rotation"]["quaternion"]
    assert abs(w) < 1e-15
    assert abs(np.dot(xyz, source)) < 1e-12
    assert abs(np.linalg.norm(xyz) - 1) < 1e-12
    if axis is not None:  # the documented choice: source x e_k, e_k the axis along which source is smallest
        assert_close(np.abs(xyz).tolist(), axis, atol=1e-15)


def test_nearly_antiparallel_keeps_full_precision(api: Api) -> None:
    """1e-9 from antiparallel: a turn of pi - 1e-9 about +z, w = sin(5e-10)."""
    body = from_vectors(api, [1, 0, 0], [-1, 1e-9, 0])
    w, x, y, z = body["rotation"]["quaternion"]
    assert abs(w - math.sin(5e-10)) < 1e-20
    assert_close([x, y, z], [0, 0, 1], atol=1e-15)
    rotated = apply(api, body["rotation"], [1, 0, 0])
    assert_close(rotated, [-1, 1e-9, 0], atol=1e-16)


@pytest.mark.parametrize(
    ("body", "loc", "detail"),
    [
        (
            {"source": [0, 0, 0], "target": [1, 0, 0]},
            ["body", "source"],
            "Expected a non-zero `source` vector, got |source| = 0",
        ),
        (
            {"source": [1, 0, 0], "target": [0, 0, 0]},
            ["body", "target"],
            "Expected a non-zero `target` vector, got |target| = 0",
        ),
        (
            {"source": [[1, 0, 0], [0, 0, 0]], "target": [1, 0, 0]},
            ["body", "source", 1],
            "Expected a non-zero `source` vector, got |source| = 0",
        ),
        (
            {"source": [0, 0], "target": [1, 0]},
            ["body", "source"],
            "Expected a non-zero `source` vector, got |source| = 0",
        ),
    ],
    ids=["zero-source", "zero-target", "zero-source-in-batch", "zero-2d"],
)
def test_zero_vectors_are_422(api: Api, body: dict[str, Any], loc: list[Any], detail: str) -> None:
    problem = assert_problem(api.post("/v1/from-vectors", body), 422, loc)
    assert problem["detail"] == detail


def test_from_vectors_mismatches_are_422(api: Api) -> None:
    body = assert_problem(
        api.post("/v1/from-vectors", {"source": [1, 0, 0], "target": [0, 1]}), 422, ["body", "target"]
    )
    assert body["detail"] == "Expected `source` and `target` of one dimension, got 3 and 2"
    body = assert_problem(
        api.post("/v1/from-vectors", {"source": [[1, 0, 0]] * 2, "target": [[0, 1, 0]] * 3}), 422, ["body", "target"]
    )
    assert body["detail"] == (
        "Expected `source` and `target` to hold the same number of items or one of them a single item, got 2 and 3"
    )
    body = assert_problem(
        api.post("/v1/from-vectors", {"source": [1, 0, 0], "target": [0, 0, 1], "to": {"format": "angle_2d"}}),
        422,
        ["body", "to"],
    )
    assert body["detail"].startswith("Expected a rotation about the z axis"), body["detail"]


@pytest.mark.parametrize("field", ["source", "target"])
@pytest.mark.parametrize("value", [None, 5, True, "abc", []], ids=["null", "int", "bool", "string", "empty"])
def test_from_vectors_values_that_are_not_vectors_are_422(api: Api, field: str, value: Any) -> None:
    body = {"source": [1, 0, 0], "target": [0, 1, 0], field: value}
    problem = assert_problem(api.post("/v1/from-vectors", body), 422, None)
    assert problem["errors"][0]["loc"][:2] == ["body", field], problem


# Huge but finite inputs: the answer is a rotation or a 422, never NaN, null or a wrong rotation.


def _finite(value: Any) -> bool:
    return all(v is not None and math.isfinite(v) for v in np.ravel(np.asarray(value, dtype=object)))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize(
    ("source", "target", "expected"),
    [
        ([1e300, 1e300, 1e300], [1, 0, 0], _smallest_rotation(np.ones(3), np.array([1.0, 0, 0]))),
        ([1e200, 0, 0], [0, 1, 0], ScipyRotation.from_rotvec([0, 0, np.pi / 2])),
    ],
    ids=["1e300", "1e200"],
)
def test_from_huge_vectors(api: Api, source: list[float], target: list[float], expected: ScipyRotation) -> None:
    response = api.post("/v1/from-vectors", {"source": source, "target": target})
    if response.status_code == 422:
        assert_problem(response, 422, ["body", "source"])
        return
    assert response.status_code == 200, response.text
    rotation = response.json()["rotation"]
    assert _finite(rotation["quaternion"]), rotation
    assert_same_rotations(
        rotation, rotation_object(ScipyRotation.from_quat(np.atleast_2d(expected.as_quat())), "quaternion")
    )


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_from_huge_2d_vectors(api: Api) -> None:
    response = api.post("/v1/from-vectors", {"source": [1e308, 1e308], "target": [1, 0]})
    if response.status_code == 422:
        assert_problem(response, 422, ["body", "source"])
        return
    assert response.status_code == 200, response.text
    assert_close(response.json()["rotation"], {"format": "complex_2d", "complex": [S, -S]})


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_apply_never_answers_null(api: Api) -> None:
    """The rotated vector's y is sqrt(2) * 1.7e308, beyond a double: a 422, not a null in a 200."""
    response = api.post(
        "/v1/apply", {"rotation": {"format": "angle_2d", "angle": 45, "unit": "deg"}, "vectors": [1.7e308, 1.7e308]}
    )
    if response.status_code == 200:
        assert _finite(response.json()["vectors"]), response.text
    else:
        assert_problem(response, 422, ["body", "vectors"])


EIGHTH_TURN_Z = {"format": "axis_angle", "axis": [0, 0, 1], "angle": 45, "unit": "deg"}


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("vectors", [[1.7e308, -1.7e308, 0], [[1, 2, 3], [1.7e308, -1.7e308, 0]]])
def test_apply_3d_refuses_a_result_beyond_a_double(api: Api, vectors: Any) -> None:
    # x' = (x - y) cos 45 = 2.4e308: the kernel sees the inf in its one pass, the careful path confirms it.
    assert_problem(api.post("/v1/apply", {"rotation": EIGHTH_TURN_Z, "vectors": vectors}), 422, ["body", "vectors"])


@pytest.mark.parametrize("count", [1, 3])
def test_apply_3d_keeps_huge_vectors_whose_result_fits(api: Api, count: int) -> None:
    vectors = [[1.7e308, 0.0, 1e308]] * count
    got = np.array(apply(api, EIGHTH_TURN_Z, vectors if count > 1 else vectors[0])).reshape(-1, 3)
    expected = ScipyRotation.from_rotvec([0, 0, np.pi / 4]).apply(np.array(vectors))
    np.testing.assert_allclose(got, expected, rtol=1e-15)


def test_apply_passes_on_the_rotations_warnings(api: Api) -> None:
    # Nothing lost: a normalized rotation, or radians that look like degrees, are said as /v1/convert says them.
    reply = api.ok(
        "/v1/apply",
        {
            "rotation": {"format": "quaternion", "quaternion": [[2, 0, 0, 0], [1, 0, 0, 0]], "normalize": True},
            "vectors": [1, 0, 0],
        },
    )
    assert [(w["code"], w["index"]) for w in reply["warnings"]] == [("normalized", 0)]
    assert (
        reply["warnings"][0]["message"] == "The rotation was normalized: | |q| - 1 | = 1 exceeded the tolerance 1e-06"
    )
    reply = api.ok(
        "/v1/apply", {"rotation": {"format": "axis_angle", "axis": [0, 0, 1], "angle": 90}, "vectors": [1, 0, 0]}
    )
    assert [(w["code"], w["index"]) for w in reply["warnings"]] == [("angle_looks_like_degrees", None)]
    assert (
        api.ok("/v1/apply", {"rotation": {"format": "quaternion", "quaternion": [1, 0, 0, 0]}, "vectors": [1, 0, 0]})[
            "warnings"
        ]
        == []
    )
