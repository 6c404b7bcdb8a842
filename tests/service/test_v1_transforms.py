"""POST /v1/transforms/...: rigid transforms over HTTP, against scipy's RigidTransform, and their errors."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import RigidTransform, Rotation

from core import rigid
from v1_helpers import (
    BATCH_TOO_LARGE,
    INVALID_ROTATION,
    VALIDATION_ERROR,
    Api,
    api,
    assert_close,
    assert_problem,
    random_quaternions,
    small_batch_api,
)

__all__ = ["api", "small_batch_api"]

S = float(np.sqrt(0.5))
Z90 = {"format": "axis_angle", "axis": [0, 0, 1], "angle": 90, "unit": "deg"}
TARGETS = [
    {"format": "transform_matrix", "convention": "column_vectors"},
    {"format": "transform_matrix", "convention": "row_vectors"},
    {"format": "dual_quaternion", "order": "wxyz"},
    {"format": "dual_quaternion", "order": "xyzw"},
    {"format": "exp_coords"},
    {"format": "pose", "rotation": {"format": "quaternion", "order": "xyzw"}},
    {"format": "pose", "rotation": {"format": "euler", "sequence": "ZYZ", "frame": "extrinsic", "unit": "deg"}},
    {"format": "pose", "rotation": {"format": "mrp"}},
]


def _scipy(count: int, seed: int) -> RigidTransform:
    translation = np.random.default_rng(seed).normal(scale=3.0, size=(count, 3))
    return RigidTransform.from_components(
        translation, Rotation.from_quat(random_quaternions(count, seed), scalar_first=True)
    )


def _matrix_object(t: RigidTransform) -> dict[str, Any]:
    return {"format": "transform_matrix", "matrix": t.as_matrix().tolist()}


def _to_matrix(api: Api, transform: dict[str, Any]) -> np.ndarray:
    reply = api.ok("/v1/transforms/convert", {"transform": transform, "to": {"format": "transform_matrix"}})
    return np.array(reply["transform"]["matrix"])


@pytest.mark.parametrize("to", TARGETS, ids=lambda t: "-".join(str(v) for v in t.values())[:60])
def test_every_target_states_its_conventions_and_converts_back(api: Api, to: dict[str, Any]) -> None:
    transforms = _scipy(5, 1)
    reply = api.ok("/v1/transforms/convert", {"transform": _matrix_object(transforms), "to": to})
    transform = reply["transform"]
    assert reply["warnings"] == []
    for key, value in to.items():
        if key == "rotation":
            assert {k: transform["rotation"][k] for k in value} == value
        else:
            assert transform[key] == value
    assert np.abs(_to_matrix(api, transform) - transforms.as_matrix()).max() <= 1e-12


def test_a_pose_with_euler_angles_is_scipys_transform(api: Api) -> None:
    pose = {
        "format": "pose",
        "rotation": {"format": "euler", "angles": [30, 20, 10], "sequence": "ZYX", "frame": "intrinsic", "unit": "deg"},
        "translation": [1, 2, 3],
    }
    expected = RigidTransform.from_components([1, 2, 3], Rotation.from_euler("ZYX", [30, 20, 10], degrees=True))
    assert np.abs(_to_matrix(api, pose) - expected.as_matrix()).max() <= 1e-12
    dq = api.ok("/v1/transforms/convert", {"transform": pose, "to": {"format": "dual_quaternion"}})["transform"]
    assert_close(dq["dual_quaternion"], expected.as_dual_quat(scalar_first=True), atol=1e-12)


def test_compose_applies_the_first_first(api: Api) -> None:
    a, b = _scipy(4, 2), _scipy(4, 3)
    reply = api.ok("/v1/transforms/compose", {"transforms": [_matrix_object(a), _matrix_object(b)]})
    assert reply["transform"]["format"] == "transform_matrix"
    assert np.abs(np.array(reply["transform"]["matrix"]) - (b * a).as_matrix()).max() <= 1e-12
    one = {"format": "pose", "rotation": Z90, "translation": [1, 0, 0]}
    reply = api.ok("/v1/transforms/compose", {"transforms": [one, _matrix_object(b)], "to": {"format": "exp_coords"}})
    expected = b * RigidTransform.from_components([1, 0, 0], Rotation.from_rotvec([0, 0, 90], degrees=True))
    assert_close(reply["transform"]["exp_coords"], expected.as_exp_coords(), atol=1e-12)


def test_inverse_keeps_the_format_by_default(api: Api) -> None:
    t = _scipy(3, 4)
    dq = {"format": "dual_quaternion", "order": "xyzw", "dual_quaternion": t.as_dual_quat().tolist()}
    reply = api.ok("/v1/transforms/inverse", {"transform": dq})
    assert reply["transform"]["order"] == "xyzw"
    assert np.abs(_to_matrix(api, reply["transform"]) - t.inv().as_matrix()).max() <= 1e-12


def test_apply_moves_points_and_turns_vectors(api: Api) -> None:
    pose = {"format": "pose", "rotation": Z90, "translation": [1, 2, 3]}
    reply = api.ok("/v1/transforms/apply", {"transform": pose, "points": [1, 0, 0], "vectors": [[1, 0, 0], [0, 0, 1]]})
    assert_close(reply, {"points": [1, 3, 3], "vectors": [[0, 1, 0], [0, 0, 1]], "warnings": []}, atol=1e-15)
    reply = api.ok("/v1/transforms/apply", {"transform": pose, "vectors": [1, 0, 0]})
    assert reply["points"] is None
    t = _scipy(6, 5)
    points = np.random.default_rng(6).normal(size=(6, 3))
    reply = api.ok("/v1/transforms/apply", {"transform": _matrix_object(t), "points": points.tolist()})
    assert_close(reply["points"], t.apply(points), atol=1e-12)


def test_2d_transforms(api: Api) -> None:
    pose = {"format": "pose_2d", "rotation": {"format": "angle_2d", "angle": 90, "unit": "deg"}, "translation": [1, 2]}
    reply = api.ok("/v1/transforms/convert", {"transform": pose, "to": {"format": "transform_matrix_2d"}})
    assert_close(reply["transform"]["matrix"], [[0, -1, 1], [1, 0, 2], [0, 0, 1]], atol=1e-15)
    reply = api.ok("/v1/transforms/apply", {"transform": pose, "points": [1, 0]})
    assert_close(reply["points"], [1, 3], atol=1e-15)
    reply = api.ok("/v1/transforms/inverse", {"transform": pose})
    assert_close(reply["transform"]["rotation"], {"format": "angle_2d", "angle": -90, "unit": "deg"}, atol=1e-12)
    assert_close(reply["transform"]["translation"], [-2, 1], atol=1e-15)
    lifted = api.ok("/v1/transforms/convert", {"transform": pose, "to": {"format": "exp_coords"}})["transform"]
    back = api.ok("/v1/transforms/convert", {"transform": lifted, "to": {"format": "pose_2d"}})["transform"]
    assert_close(back["translation"], [1, 2], atol=1e-12)


def test_distance_reports_the_angle_and_the_translation_length(api: Api) -> None:
    a, b = _scipy(5, 7), _scipy(5, 8)
    reply = api.ok("/v1/transforms/distance", {"a": _matrix_object(a), "b": _matrix_object(b), "unit": "deg"})
    relative = a.inv() * b
    assert_close(reply["angle"], np.degrees(relative.rotation.magnitude()), atol=1e-10)
    assert_close(reply["translation"], np.linalg.norm(relative.translation, axis=1), atol=1e-12)
    assert reply["unit"] == "deg"


def test_mean_matches_scipy(api: Api) -> None:
    t = _scipy(10, 9)
    weights = np.random.default_rng(10).random(10)
    reply = api.ok("/v1/transforms/mean", {"transform": _matrix_object(t), "weights": weights.tolist()})
    assert np.abs(np.array(reply["transform"]["matrix"]) - t.mean(weights).as_matrix()).max() <= 1e-12
    problem = assert_problem(api.post("/v1/transforms/mean", {"transform": _matrix_object(t), "weights": [1]}), 422)
    assert problem["errors"][0]["loc"] == ["body", "weights"]


def test_interpolate_samples_the_screw_motion(api: Api) -> None:
    start = {
        "format": "pose",
        "rotation": {"format": "quaternion", "quaternion": [1, 0, 0, 0]},
        "translation": [0, 0, 0],
    }
    end = {"format": "pose", "rotation": Z90, "translation": [0, 0, 4]}
    reply = api.ok("/v1/transforms/interpolate", {"start": start, "end": end, "samples": 3})
    assert reply["times"] == [0.0, 0.5, 1.0] and reply["method"] == "sclerp" and reply["path"] == "shortest"
    transforms = reply["transforms"]
    assert transforms["rotation"]["format"] == "quaternion"
    assert_close(transforms["rotation"]["quaternion"][1], [np.cos(np.pi / 8), 0, 0, np.sin(np.pi / 8)], atol=1e-15)
    assert_close(transforms["translation"], [[0, 0, 0], [0, 0, 2], [0, 0, 4]], atol=1e-15)
    keyframes = [{"time": 0, "transform": start}, {"time": 2, "transform": {**end, "translation": [2, 0, 0]}}]
    body = {"keyframes": keyframes, "times": [1], "method": "slerp", "to": {"format": "exp_coords"}}
    slerp = api.ok("/v1/transforms/interpolate", body)
    assert_close(slerp["transforms"]["exp_coords"][0][:3], [0, 0, np.pi / 4], atol=1e-15)
    screw = api.ok("/v1/transforms/interpolate", {**body, "method": "sclerp"})
    hub = rigid.TransformInterpolator(
        "sclerp", [0, 2], np.array([[1.0, 0, 0, 0, 0, 0, 0], [S, 0, 0, S, 2, 0, 0]]), dimension=3
    )([1])
    expected = rigid.encode_transforms(hub, 3, rigid.transform_spec("exp_coords")).values["exp_coords"]
    assert_close(screw["transforms"]["exp_coords"], expected, atol=1e-15)


def test_interpolate_refuses_batches_and_mixed_dimensions(api: Api) -> None:
    batch = {"format": "exp_coords", "exp_coords": [[0] * 6, [0] * 6]}
    one = {"format": "exp_coords", "exp_coords": [0] * 6}
    response = api.post("/v1/transforms/interpolate", {"start": batch, "end": one, "samples": 2})
    assert_problem(response, 422, ["body", "start"])
    planar = {"format": "transform_matrix_2d", "matrix": np.eye(3).tolist()}
    response = api.post("/v1/transforms/interpolate", {"start": one, "end": planar, "samples": 2})
    assert_problem(response, 422, ["body", "end"])


def test_dlb_blends_and_skins(api: Api) -> None:
    bones = {
        "format": "pose",
        "rotation": {"format": "axis_angle", "axis": [[1, 0, 0], [1, 0, 0]], "angle": [0, 180], "unit": "deg"},
        "translation": [[0, 0, 0], [0, 0, 0]],
    }
    reply = api.ok("/v1/transforms/blend", {"bones": bones, "weights": [[1, 1], [2, 0]]})
    assert reply["method"] == "dlb" and reply["points"] is None and reply["matrices"] is None
    assert_close(reply["transforms"]["rotation"]["angle"], [90, 0], atol=1e-12)
    skinned = api.ok("/v1/transforms/blend", {"bones": bones, "weights": [[1, 1]], "points": [[2, 0, 1]]})
    assert_close(skinned["points"], [[2, -1, 0]], atol=1e-15)


def test_linear_blending_returns_the_matrices_as_they_are_with_a_warning(api: Api) -> None:
    bones = {"format": "exp_coords", "exp_coords": [[0, 0, 0, 0, 0, 0], [np.pi, 0, 0, 0, 0, 0]]}
    reply = api.ok("/v1/transforms/blend", {"bones": bones, "weights": [[1, 1], [0, 3]], "method": "linear"})
    assert reply["transforms"] is None
    assert_close(reply["matrices"][0], np.diag([1.0, 0, 0, 1]), atol=1e-15)
    assert_close(reply["determinants"], [0, 1], atol=1e-15)
    assert [w["code"] for w in reply["warnings"]] == ["not_rigid"] and reply["warnings"][0]["index"] == 0
    skinned = api.ok(
        "/v1/transforms/blend", {"bones": bones, "weights": [[1, 1]], "method": "linear", "points": [0, 1, 1]}
    )
    assert_close(skinned["points"], [[0, 0, 0]], atol=1e-15)


@pytest.mark.parametrize(
    ("path", "body", "loc", "problem_type"),
    [
        (
            "/v1/transforms/convert",
            {
                "transform": {
                    "format": "pose",
                    "rotation": {"format": "quaternion", "quaternion": [[1, 0, 0, 0], [0, 0, 0, 0]]},
                    "translation": [[0, 0, 0], [0, 0, 0]],
                },
                "to": {"format": "exp_coords"},
            },
            ["body", "transform", "rotation", "quaternion", 1],
            INVALID_ROTATION,
        ),
        (
            "/v1/transforms/convert",
            {
                "transform": {
                    "format": "pose",
                    "rotation": {"format": "quaternion", "quaternion": [1, 0, 0, 0]},
                    "translation": [[0, 0, 0]],
                },
                "to": {"format": "exp_coords"},
            },
            ["body", "transform", "translation"],
            VALIDATION_ERROR,
        ),
        (
            "/v1/transforms/convert",
            {
                "transform": {"format": "transform_matrix", "matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
                "to": {"format": "pose"},
            },
            ["body", "transform", "matrix", 0],
            VALIDATION_ERROR,
        ),
        (
            "/v1/transforms/convert",
            {
                "transform": {
                    "format": "pose_2d",
                    "rotation": {"format": "quaternion", "quaternion": [1, 0, 0, 0]},
                    "translation": [0, 0],
                },
                "to": {"format": "pose"},
            },
            ["body", "transform", "rotation", "format"],
            VALIDATION_ERROR,
        ),
        (
            "/v1/transforms/convert",
            {"transform": {"format": "exp_coords", "exp_coords": [0.1, 0, 0, 0, 0, 0]}, "to": {"format": "pose_2d"}},
            ["body", "transform"],
            INVALID_ROTATION,
        ),
        (
            "/v1/transforms/blend",
            {"bones": {"format": "exp_coords", "exp_coords": [[0] * 6] * 2}, "weights": [[1, 0, 0]]},
            ["body", "weights"],
            VALIDATION_ERROR,
        ),
        (
            "/v1/transforms/blend",
            {"bones": {"format": "exp_coords", "exp_coords": [[0] * 6] * 2}, "weights": [[1, 0], [0, 0]]},
            ["body", "weights", 1],
            INVALID_ROTATION,
        ),
        (
            "/v1/transforms/apply",
            {"transform": {"format": "exp_coords", "exp_coords": [0] * 6}},
            ["body"],
            VALIDATION_ERROR,
        ),
    ],
)
def test_errors_name_the_field(api: Api, path: str, body: dict[str, Any], loc: list[Any], problem_type: str) -> None:
    assert_problem(api.post(path, body), 422, loc, problem_type=problem_type)


def test_normalize_projects_and_warns(api: Api) -> None:
    dq = {"format": "dual_quaternion", "dual_quaternion": [2, 0, 0, 0, 0.2, 1, 2, 3]}
    assert_problem(
        api.post("/v1/transforms/convert", {"transform": dq, "to": {"format": "pose"}}),
        422,
        ["body", "transform", "dual_quaternion"],
    )
    reply = api.ok("/v1/transforms/convert", {"transform": {**dq, "normalize": True}, "to": {"format": "pose"}})
    assert [w["code"] for w in reply["warnings"]] == ["normalized"]
    assert "max(| |real| - 1 |, |real . dual|) = 1" in reply["warnings"][0]["message"]
    assert_close(reply["transform"]["translation"], [1, 2, 3], atol=1e-15)
    pose = {
        "format": "pose",
        "rotation": {"format": "quaternion", "quaternion": [2, 0, 0, 0], "normalize": True},
        "translation": [0, 0, 0],
    }
    reply = api.ok("/v1/transforms/convert", {"transform": pose, "to": {"format": "pose"}})
    assert "| |q| - 1 | = 1" in reply["warnings"][0]["message"]


def test_batches_above_max_batch_are_refused_before_any_work(small_batch_api: Api) -> None:
    body = {"bones": {"format": "exp_coords", "exp_coords": [0] * 6}, "weights": [[1]] * 4}
    assert_problem(
        small_batch_api.post("/v1/transforms/blend", body), 413, ["body", "weights"], problem_type=BATCH_TOO_LARGE
    )
    pose = {"format": "exp_coords", "exp_coords": [[0] * 6] * 4}
    response = small_batch_api.post("/v1/transforms/compose", {"transforms": [pose]})
    assert_problem(response, 413, ["body", "transforms", 0], problem_type=BATCH_TOO_LARGE)


def test_a_big_batch_is_served_by_a_pool_process(api: Api) -> None:
    """Above INLINE_ITEMS the work goes to a pool process, which must know the transform routes too."""
    t = _scipy(3000, 11)
    reply = api.ok(
        "/v1/transforms/inverse", {"transform": {"format": "exp_coords", "exp_coords": t.as_exp_coords().tolist()}}
    )
    inverse = RigidTransform.from_exp_coords(np.array(reply["transform"]["exp_coords"]))
    assert np.abs(inverse.as_matrix() - t.inv().as_matrix()).max() <= 1e-12


def test_many_not_rigid_rows_are_listed_up_to_the_cap_and_counted(api: Api) -> None:
    bones = {"format": "exp_coords", "exp_coords": [[0, 0, 0, 0, 0, 0], [np.pi, 0, 0, 0, 0, 0]]}
    body = {"bones": bones, "weights": [[1, 1]] * 25, "method": "linear", "points": [0, 1, 1]}
    warnings = api.ok("/v1/transforms/blend", body)["warnings"]
    assert [w["code"] for w in warnings] == ["not_rigid"] * 20 + ["more_warnings"]
    assert warnings[-1]["message"] == "5 more `not_rigid` warnings are not listed"


def test_apply_and_distance_pass_on_the_transforms_warnings(api: Api) -> None:
    pose = {
        "format": "pose",
        "rotation": {"format": "axis_angle", "axis": [0, 0, 1], "angle": 90},
        "translation": [0, 0, 0],
    }
    reply = api.ok("/v1/transforms/apply", {"transform": pose, "points": [1, 0, 0]})
    assert [(w["code"], w["index"]) for w in reply["warnings"]] == [("angle_looks_like_degrees", None)]
    reply = api.ok("/v1/transforms/distance", {"a": {"format": "exp_coords", "exp_coords": [0] * 6}, "b": pose})
    assert [w["message"][:18] for w in reply["warnings"]] == ["The transform `b` "]


def test_a_distance_beyond_the_float_range_is_refused_not_null(api: Api) -> None:
    # |t_b - t_a| of translations 1.5e308 and -1.5e308 is 3e308: JSON would have carried null in a 200.
    def matrix(x: float) -> dict[str, Any]:
        return {"format": "transform_matrix", "matrix": [[1, 0, 0, x], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}

    problem = assert_problem(
        api.post("/v1/transforms/distance", {"a": matrix(1.5e308), "b": matrix(-1.5e308)}), 422, ["body", "b"]
    )
    assert problem["detail"] == "Expected values whose result fits a 64-bit float, got an overflow"


@pytest.mark.parametrize("method", ["dlb", "linear"])
def test_blend_names_weights_and_points_when_their_rows_do_not_pair_up(api: Api, method: str) -> None:
    # dlb had said "Expected `transform` and `points` ...", a field the request does not have.
    body = {
        "bones": {"format": "exp_coords", "exp_coords": [[0] * 6] * 2},
        "weights": [[1, 1], [1, 0]],
        "points": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
        "method": method,
    }
    problem = assert_problem(
        api.post("/v1/transforms/blend", body), 422, ["body", "points"], problem_type=VALIDATION_ERROR
    )
    assert problem["detail"] == (
        "Expected `weights` and `points` to hold the same number of rows or one of them a single row, got 2 and 3"
    )
