"""Frames and presets on the rigid-transform routes: POST /v1/transforms/change-frame, and the working frame.

The known answer is Unity's ROS-TCP-Connector (CoordinateSpaces.cs): FLU.ConvertFromRUF maps a vector
(x, y, z) to (z, -x, y) and a quaternion (x, y, z, w) to (z, -x, y, -w), as tests/core/test_frames.py cites.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import core
from core import rigid
from service.settings import Settings
from v1_helpers import Api, api, assert_problem, serve

__all__ = ["api"]

S = float(np.sqrt(0.5))
#: Unity: 90 degrees about up (+y), as Quaternion (x, y, z, w).
UNITY_TURN = {"format": "quaternion", "quaternion": [0, S, 0, S], "preset": "unity"}
UNITY_POSE = {"format": "pose", "rotation": UNITY_TURN, "translation": [1, 2, 3]}
ROS_POSE = {"format": "pose", "rotation": {"format": "quaternion", "preset": "ros"}}
#: ROS-TCP-Connector: the translation (z, -x, y); the quaternion (z, -x, y, -w) = (0, 0, S, -S), canonical.
ROS_ANSWER = {
    "format": "pose",
    "rotation": {
        "format": "quaternion",
        "quaternion": [0.0, 0.0, -S, S],
        "order": "xyzw",
        "axes": "FLU",
        "preset": "ros",
    },
    "translation": [3.0, -1.0, 2.0],
}
UNITY_TO_ROS = [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]


def _hub(api: Api, transform: dict[str, Any], axes: str) -> np.ndarray:
    """``transform`` as hub rows in the frame ``axes``, through the API (a matrix target in that frame)."""
    to = {"format": "transform_matrix", "axes": axes}
    matrix = np.array(api.ok("/v1/transforms/convert", {"transform": transform, "to": to})["transform"]["matrix"])
    return rigid.decode_transforms(rigid.transform_spec("transform_matrix"), {"matrix": matrix}).hub


def _random_poses(count: int, seed: int, **rotation: Any) -> dict[str, Any]:
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(count, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return {
        "format": "pose",
        "rotation": {"format": "quaternion", "quaternion": q.tolist(), **rotation},
        "translation": rng.normal(scale=3.0, size=(count, 3)).tolist(),
    }


# POST /v1/transforms/change-frame


def test_change_frame_gives_a_unity_pose_as_ros_tcp_connector_does(api: Api) -> None:
    body = api.ok(
        "/v1/transforms/change-frame",
        {"transform": UNITY_POSE, "points": [[1, 2, 3]], "vectors": [0, 0, 1], "to": ROS_POSE},
    )
    assert body == {
        "transform": ROS_ANSWER,
        "points": [[3.0, -1.0, 2.0]],
        "vectors": [1.0, 0.0, 0.0],
        "change_of_basis": UNITY_TO_ROS,
        "warnings": [],
    }


def test_change_frame_of_a_matrix_is_diag_c_1_t_diag_c_1_transposed(api: Api) -> None:
    poses = _random_poses(50, 1, axes="RDF")
    matrices = np.array(
        api.ok("/v1/transforms/convert", {"transform": poses, "to": {"format": "transform_matrix"}})["transform"][
            "matrix"
        ]
    )
    body = api.ok(
        "/v1/transforms/change-frame",
        {
            "transform": {"format": "transform_matrix", "matrix": matrices.tolist(), "axes": "RDF"},
            "to": {"format": "transform_matrix", "preset": "unreal"},
        },
    )
    c = np.eye(4)
    c[:3, :3] = body["change_of_basis"]
    assert np.linalg.det(c) == -1  # RDF is right-handed, Unreal's FRU left-handed
    np.testing.assert_allclose(body["transform"]["matrix"], c @ matrices @ c.T, rtol=0, atol=1e-15)
    assert body["transform"]["axes"] == "FRU" and body["transform"]["preset"] == "unreal"


def test_points_applied_then_changed_are_points_changed_then_applied(api: Api) -> None:
    poses = _random_poses(20, 2, preset="unity")
    points = np.random.default_rng(3).normal(size=(20, 3)).tolist()
    applied = api.ok("/v1/transforms/apply", {"transform": poses, "points": points})["points"]
    there = api.ok("/v1/transforms/change-frame", {"transform": poses, "points": points, "to": ROS_POSE})
    in_ros = api.ok("/v1/transforms/apply", {"transform": there["transform"], "points": there["points"]})["points"]
    moved = api.ok("/v1/transforms/change-frame", {"transform": poses, "points": applied, "to": ROS_POSE})["points"]
    np.testing.assert_allclose(in_ros, moved, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    ("change", "loc", "start"),
    [
        (
            {"transform": {**UNITY_POSE, "rotation": {"format": "quaternion", "quaternion": [1, 0, 0, 0]}}},
            ["body", "transform", "rotation", "axes"],
            "Expected `axes` or a `preset` stating the frame on the pose's rotation, got neither",
        ),
        (
            {"transform": {"format": "exp_coords", "exp_coords": [0, 0, 0, 0, 0, 1]}},
            ["body", "transform", "axes"],
            "Expected `axes` or a `preset` stating the frame on the 'exp_coords' transform, got neither",
        ),
        (
            {"transform": {"format": "pose_2d", "rotation": {"format": "angle_2d", "angle": 0}, "translation": [1, 2]}},
            ["body", "transform", "format"],
            "Expected `axes` or a `preset` stating the frame, with a 3D transform format (2D 'pose_2d' has no frame)",
        ),
        (
            {"to": {"format": "dual_quaternion"}},
            ["body", "to", "axes"],
            "Expected `axes` or a `preset` stating the frame on the 'dual_quaternion' transform, got neither",
        ),
        ({"to": {"format": "pose"}}, ["body", "to", "rotation", "axes"], "Expected `axes` or a `preset`"),
        ({"points": [[1, 2]]}, ["body", "points"], "Expected"),
    ],
)
def test_change_frame_needs_two_stated_frames(api: Api, change: dict[str, Any], loc: list[Any], start: str) -> None:
    body = {"transform": UNITY_POSE, "to": ROS_POSE, **change}
    problem = assert_problem(api.post("/v1/transforms/change-frame", body), 422, message_start=None)
    assert problem["errors"][0]["loc"] == loc, problem
    assert problem["errors"][0]["message"].startswith(start), problem


def test_change_frame_is_bounded_by_max_batch() -> None:
    with serve(Settings(max_batch=3)) as small:
        body = {"transform": UNITY_POSE, "points": [[0, 0, 0]] * 4, "to": ROS_POSE}
        assert_problem(small.post("/v1/transforms/change-frame", body), 413, ["body", "points"])


# Frames on transform objects


@pytest.mark.parametrize(
    ("transform", "loc"),
    [
        ({"format": "transform_matrix", "matrix": np.eye(4).tolist(), "axes": "FBU"}, ["body", "transform", "axes"]),
        ({"format": "dual_quaternion", "dual_quaternion": [1, 0, 0, 0, 0, 0, 0, 0], "axes": "fbu"}, None),
        ({"format": "exp_coords", "exp_coords": [0] * 6, "axes": "FBU"}, None),
        ({**UNITY_POSE, "rotation": {**UNITY_TURN, "axes": "FBU"}}, ["body", "transform", "rotation", "axes"]),
    ],
)
def test_a_bad_frame_on_a_transform_is_named_with_its_letters(api: Api, transform: dict[str, Any], loc: Any) -> None:
    body = {"transform": transform, "to": {"format": "exp_coords"}}
    problem = assert_problem(api.post("/v1/transforms/convert", body), 422, message_start=None)
    assert problem["errors"][0]["loc"] == (loc or ["body", "transform", "axes"]), problem
    assert "both name the forward/back (F/B, N/S) axis" in problem["errors"][0]["message"], problem


def test_a_pose_states_its_frame_only_through_its_rotation(api: Api) -> None:
    body = {"transform": {**UNITY_POSE, "axes": "RUF"}, "to": {"format": "exp_coords"}}
    problem = assert_problem(api.post("/v1/transforms/convert", body), 422, message_start=None)
    assert problem["errors"][0]["loc"] == ["body", "transform", "axes"], problem


def test_convert_into_a_target_in_another_frame_changes_the_frame(api: Api) -> None:
    # before frames applied to poses, the Unity numbers came back unchanged, labelled FLU
    body = api.ok("/v1/transforms/convert", {"transform": UNITY_POSE, "to": ROS_POSE})
    assert body == {"transform": ROS_ANSWER, "warnings": []}


def test_replies_echo_the_frame_and_what_a_preset_expanded_to(api: Api) -> None:
    body = api.ok(
        "/v1/transforms/convert", {"transform": UNITY_POSE, "to": {"format": "dual_quaternion", "preset": "ros"}}
    )
    transform = body["transform"]
    assert {k: v for k, v in transform.items() if k != "dual_quaternion"} == {
        "format": "dual_quaternion",
        "order": "xyzw",  # the ros preset's quaternion order, for both halves
        "axes": "FLU",
        "preset": "ros",
    }
    # a target without a frame keeps the input's, and says so
    matrix = api.ok("/v1/transforms/convert", {"transform": UNITY_POSE, "to": {"format": "exp_coords"}})["transform"]
    assert matrix["axes"] == "RUF" and "preset" not in matrix
    np.testing.assert_allclose(matrix["exp_coords"][:3], [0, np.pi / 2, 0], atol=1e-15)  # Unity's own numbers


def test_a_pose_target_with_a_preset_renders_its_rotation_in_the_presets_storage(api: Api) -> None:
    to = {"format": "pose", "rotation": {"format": "euler", "preset": "unreal"}}
    body = api.ok("/v1/transforms/convert", {"transform": UNITY_POSE, "to": to})
    rotation = body["transform"]["rotation"]
    assert {k: v for k, v in rotation.items() if k != "angles"} == {
        "format": "euler",
        "sequence": "XYZ",
        "frame": "extrinsic",
        "unit": "deg",
        "signs": "--+",
        "axes": "FRU",
        "preset": "unreal",
    }
    # Unity's 90 degrees to the right about up is Unreal's yaw of +90 (FRotator [roll, pitch, yaw])
    np.testing.assert_allclose(rotation["angles"], [0, 0, 90], atol=1e-12)
    assert body["transform"]["translation"] == [3.0, 1.0, 2.0]  # Unity (1, 2, 3) = forward 3, right 1, up 2


def test_no_frame_anywhere_changes_nothing_and_states_none(api: Api) -> None:
    pose = {**UNITY_POSE, "rotation": {"format": "quaternion", "quaternion": [S, 0, S, 0]}}
    body = api.ok("/v1/transforms/convert", {"transform": pose, "to": {"format": "dual_quaternion"}})
    assert set(body["transform"]) == {"format", "dual_quaternion", "order"}


# The working frame of each operation


def test_compose_brings_every_transform_into_the_targets_frame(api: Api) -> None:
    a, b = _random_poses(5, 4, preset="unity"), _random_poses(5, 5, axes="NED")
    body = api.ok("/v1/transforms/compose", {"transforms": [a, b], "to": {"format": "transform_matrix", "axes": "FLU"}})
    hub_a, hub_b = _hub(api, a, "FLU"), _hub(api, b, "FLU")
    expected = _hub_matrices(rigid.compose_transforms([hub_a, hub_b], 3))
    np.testing.assert_allclose(body["transform"]["matrix"], expected, rtol=0, atol=1e-12)
    # without a target: the first input's frame, and its format
    first = api.ok("/v1/transforms/compose", {"transforms": [a, b]})["transform"]
    assert first["rotation"]["axes"] == "RUF" and first["rotation"]["preset"] == "unity"


def _hub_matrices(hub: np.ndarray) -> np.ndarray:
    return rigid.encode_transforms(hub, 3, rigid.transform_spec("transform_matrix")).values["matrix"]


def test_inverse_mean_and_distance_work_on_the_same_physical_transforms(api: Api) -> None:
    unity = _random_poses(6, 6, preset="unity")
    ros = api.ok("/v1/transforms/change-frame", {"transform": unity, "to": ROS_POSE})["transform"]
    distance = api.ok("/v1/transforms/distance", {"a": unity, "b": ros})
    np.testing.assert_allclose(distance["angle"], 0, atol=1e-7)
    np.testing.assert_allclose(distance["translation"], 0, atol=1e-12)
    for path, extra in (("/v1/transforms/inverse", {}), ("/v1/transforms/mean", {})):
        there = api.ok(path, {"transform": unity, "to": ROS_POSE, **extra})["transform"]
        direct = api.ok(path, {"transform": ros, **extra})["transform"]
        np.testing.assert_allclose(_hub(api, there, "FLU"), _hub(api, direct, "FLU"), rtol=0, atol=1e-12)


def test_interpolate_keyframes_in_different_frames(api: Api) -> None:
    start = {"format": "exp_coords", "exp_coords": [0, 0, 0, 0, 0, 0], "preset": "unity"}
    end = {"format": "pose", "rotation": {"format": "axis_angle", "axis": [0, 0, 1], "angle": 1.0, "axes": "FLU"},
           "translation": [0, 0, 2]}  # fmt: skip
    body = api.ok("/v1/transforms/interpolate", {"start": start, "end": end, "samples": 3})
    last = body["transforms"]
    assert last["axes"] == "RUF" and last["preset"] == "unity"
    # ROS's turn about up is Unity's negative turn about its up (+y); ROS's up, 2, is Unity's y
    np.testing.assert_allclose(last["exp_coords"][-1][:3], [0, -1.0, 0], atol=1e-12)
    end_in_unity = api.ok("/v1/transforms/apply", {"transform": last | {"exp_coords": last["exp_coords"][-1]},
                                                   "points": [0, 0, 0]})["points"]  # fmt: skip
    np.testing.assert_allclose(end_in_unity, [0, 2, 0], atol=1e-12)


def test_blend_skins_points_given_in_the_working_frame(api: Api) -> None:
    bones = _random_poses(2, 7, preset="unity")
    points = [[1.0, 2.0, 3.0]]
    weights = [[0.3, 0.7]]
    in_unity = api.ok("/v1/transforms/blend", {"bones": bones, "weights": weights, "points": points})["points"]
    ros_points = core.vectors_in_frame(np.array(points), core.frame_of("RUF"), core.frame_of("FLU")).tolist()
    in_ros = api.ok("/v1/transforms/blend", {"bones": bones, "weights": weights, "points": ros_points, "to": ROS_POSE})[
        "points"
    ]
    expected = core.vectors_in_frame(np.array(in_unity), core.frame_of("RUF"), core.frame_of("FLU"))
    np.testing.assert_allclose(in_ros, expected, rtol=0, atol=1e-12)
    blended = api.ok("/v1/transforms/blend", {"bones": bones, "weights": weights, "to": ROS_POSE})["transforms"]
    assert blended["rotation"]["axes"] == "FLU"
