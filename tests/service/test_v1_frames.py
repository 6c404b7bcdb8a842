"""Frames and presets in the API: `preset` and `axes` on every rotation and target, and POST /v1/change-frame."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import core
from service.settings import Settings
from v1_helpers import Api, api, assert_problem, random_quaternions, serve  # noqa: F401

S = 0.7071067811865476
#: Unity: 90 degrees about up (y), Quaternion (x, y, z, w).
UNITY_TURN = {"format": "quaternion", "quaternion": [0, S, 0, S], "preset": "unity"}


def test_change_frame_gives_unity_as_ros_tcp_connector_does(api: Api) -> None:
    # ROS-TCP-Connector CoordinateSpaces.cs: FLU.ConvertFromRUF(v) = (v.z, -v.x, v.y), and (x, y, z, w) ->
    # (z, -x, y, -w): here (0, 0, S, -S), canonical (0, 0, -S, S)
    body = api.ok(
        "/v1/change-frame",
        {
            "rotation": UNITY_TURN,
            "points": [[1, 2, 3]],
            "vectors": [0, 0, 1],
            "to": {"format": "quaternion", "preset": "ros"},
        },
    )
    assert body == {
        "rotation": {
            "format": "quaternion",
            "quaternion": [0.0, 0.0, -S, S],
            "order": "xyzw",
            "axes": "FLU",
            "preset": "ros",
        },
        "vectors": [1.0, 0.0, 0.0],
        "points": [[3.0, -1.0, 2.0]],
        "change_of_basis": [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        "warnings": [],
    }


def test_change_frame_without_vectors_or_points_sends_them_as_null(api: Api) -> None:
    body = api.ok(
        "/v1/change-frame", {"rotation": UNITY_TURN, "to": {"format": "axis_angle", "axes": "FLU", "unit": "deg"}}
    )
    assert body["vectors"] is None and body["points"] is None
    # the left-hand rule: Unity's positive turn about up is ROS's negative one
    assert body["rotation"] == {
        "format": "axis_angle",
        "axis": [0.0, 0.0, -1.0],
        "angle": 90.0,
        "unit": "deg",
        "axes": "FLU",
    }


def test_change_frame_of_a_batch_into_any_format_matches_the_core(api: Api) -> None:
    q = random_quaternions(50, 3)
    body = api.ok(
        "/v1/change-frame",
        {
            "rotation": {"format": "quaternion", "quaternion": q.tolist(), "axes": "NED"},
            "points": q[:, 1:].tolist(),
            "to": {"format": "euler", "preset": "enu"},
        },
    )
    hub = core.change_frame(q, 3, "NED", "ENU")
    expected = core.encode(hub, 3, "euler", {"preset": "enu"}).values["angles"]
    np.testing.assert_allclose(body["rotation"]["angles"], expected, atol=1e-13)
    np.testing.assert_array_equal(body["points"], q[:, [2, 1, 3]] * [1, 1, -1])
    assert body["rotation"]["axes"] == "ENU" and body["rotation"]["sequence"] == "ZYX"


@pytest.mark.parametrize(
    ("change", "loc", "start"),
    [
        ({"to": {"format": "quaternion", "axes": "FFU"}}, ["body", "to", "axes"], "Expected three letters"),
        ({"to": {"format": "quaternion", "axes": "FXU"}}, ["body", "to", "axes"], "Expected three letters"),
        ({"to": {"format": "quaternion"}}, ["body", "to", "axes"], "Expected `axes` or a `preset`"),
        (
            {"rotation": {"format": "quaternion", "quaternion": [1, 0, 0, 0]}},
            ["body", "rotation", "axes"],
            "Expected `axes` or a `preset`",
        ),
        ({"to": {"format": "angle_2d", "preset": "ros"}}, ["body", "to", "axes"], "Expected `axes` or a `preset`"),
        (
            {"to": {"format": "quaternion", "preset": "godot"}},
            ["body", "to", "preset"],
            "Expected one of",
        ),
        ({"points": [[1, 2]]}, ["body", "points"], "Expected"),
    ],
)
def test_change_frame_refuses_what_names_no_frame(api: Api, change: dict[str, Any], loc: list[Any], start: str) -> None:
    body = {"rotation": UNITY_TURN, "to": {"format": "quaternion", "preset": "ros"}, **change}
    problem = assert_problem(api.post("/v1/change-frame", body), 422, message_start=None)
    assert problem["errors"][0]["loc"] == loc, problem
    assert problem["errors"][0]["message"].startswith(start), problem


def test_a_bad_frame_is_named_with_its_letters(api: Api) -> None:
    problem = assert_problem(
        api.post("/v1/convert", {"rotation": {**UNITY_TURN, "preset": None, "axes": "FBU"}, "to": {"format": "mrp"}}),
        422,
        message_start=None,
    )
    assert problem["errors"][0]["loc"][-1] == "axes"
    assert "'F' and 'B' both name the forward/back" in problem["errors"][0]["message"]


def test_change_frame_is_bounded_by_max_batch() -> None:
    with serve(Settings(max_batch=3)) as small:
        body = {"rotation": UNITY_TURN, "points": [[0, 0, 0]] * 4, "to": {"format": "quaternion", "preset": "ros"}}
        assert_problem(small.post("/v1/change-frame", body), 413, ["body", "points"])


# Presets and frames on the other endpoints


def test_a_preset_expands_and_the_reply_states_what_it_expanded_to(api: Api) -> None:
    body = api.ok("/v1/convert", {"rotation": UNITY_TURN, "to": {"format": "euler", "preset": "unity"}})
    assert body["rotation"] == {
        "format": "euler",
        "angles": [0.0, 0.0, 90.0],
        "sequence": "ZXY",
        "frame": "extrinsic",
        "unit": "deg",
        "axes": "RUF",
        "preset": "unity",
    }


def test_explicit_conventions_override_the_preset(api: Api) -> None:
    body = api.ok(
        "/v1/convert",
        {"rotation": UNITY_TURN, "to": {"format": "quaternion", "preset": "unity", "order": "wxyz", "axes": "FLU"}},
    )
    assert body["rotation"] == {
        "format": "quaternion",
        "quaternion": [S, 0.0, 0.0, -S],
        "order": "wxyz",
        "axes": "FLU",
        "preset": "unity",
    }


def test_convert_between_presets_is_change_frame(api: Api) -> None:
    q = random_quaternions(20, 5)
    for a in core.PRESETS:
        rotation = {"format": "quaternion", "quaternion": q.tolist(), "order": "wxyz", "preset": a}
        for b in ("ros", "unreal"):
            to = {"format": "matrix", "preset": b}
            assert (
                api.ok("/v1/convert", {"rotation": rotation, "to": to})["rotation"]
                == api.ok("/v1/change-frame", {"rotation": rotation, "to": to})["rotation"]
            )


PRESET_TARGETS = [
    {"format": "euler", "preset": "ros"},
    {"format": "euler", "preset": "unreal"},
    {"format": "quaternion", "preset": "unity"},
    {"format": "matrix", "preset": "opencv"},
    {"format": "euler", "preset": "ned", "unit": "deg", "continuous": True},
    {"format": "rotation_vector"},  # no frame: the input's
]


def test_convert_many_targets_take_presets_each_as_a_convert_to_it_alone(api: Api) -> None:
    # The Unity turn about up is, in ROS, a turn the other way about up (z): ROS-TCP-Connector's (z, -x, y, -w)
    # of (0, S, 0, S) is (0, 0, S, -S), a -90 degree yaw.
    for rotation in (UNITY_TURN, {**UNITY_TURN, "quaternion": [UNITY_TURN["quaternion"]] * 3}):
        body = api.ok("/v1/convert-many", {"rotation": rotation, "to": PRESET_TARGETS})
        alone = [api.ok("/v1/convert", {"rotation": rotation, "to": to})["rotation"] for to in PRESET_TARGETS]
        assert [r["rotation"] for r in body["results"]] == alone
    single = api.ok("/v1/convert-many", {"rotation": UNITY_TURN, "to": PRESET_TARGETS})["results"]
    ros = single[0]["rotation"]
    assert ros["axes"] == "FLU" and ros["sequence"] == "XYZ" and ros["frame"] == "extrinsic"
    np.testing.assert_allclose(ros["angles"], [0, 0, -np.pi / 2], atol=1e-15)
    assert single[5]["rotation"]["axes"] == "RUF"  # a target with no frame keeps the input's
    assert single[4]["rotation"]["continuous"] is True


@pytest.mark.parametrize("source", ["unity", "unreal", "ros"])
@pytest.mark.parametrize("path", ["/v1/convert", "/v1/convert-many", "/v1/change-frame"])
def test_one_rotation_answers_as_a_batch_of_two_under_presets_and_continuous_euler(
    api: Api, source: str, path: str
) -> None:
    # One rotation takes the core's scalar path and a batch the array path: they must agree on every convention a
    # preset brings (left-handed frames, Unreal's Euler signs) and on continuous Euler output.
    targets = [
        {"format": "euler", "preset": "unreal", "continuous": True},
        {"format": "euler", "preset": "unity", "continuous": True},
        {"format": "quaternion", "preset": "ros"},
        {"format": "axis_angle", "preset": "unity", "unit": "deg"},
    ]
    for q in random_quaternions(8, 21):
        given = core.encode(q[None, :], 3, "euler" if source != "ros" else "quaternion", {"preset": source})
        values = {k: v[0].tolist() for k, v in given.values.items()}
        one = {"format": given.format, "preset": source, **values}
        two = {"format": given.format, "preset": source, **{k: [v, v] for k, v in values.items()}}
        for to in targets:
            if path == "/v1/convert-many":
                a = api.ok(path, {"rotation": one, "to": [to]})["results"][0]["rotation"]
                b = api.ok(path, {"rotation": two, "to": [to]})["results"][0]["rotation"]
            else:
                a = api.ok(path, {"rotation": one, "to": to})["rotation"]
                b = api.ok(path, {"rotation": two, "to": to})["rotation"]
            assert a.keys() == b.keys()
            for key, value in a.items():
                if isinstance(b[key], list):  # a value field: one rotation against the batch's first row
                    np.testing.assert_allclose(value, b[key][0], rtol=1e-14, atol=1e-13, err_msg=f"{to} {key}")
                else:
                    assert value == b[key]


def test_a_target_without_a_frame_keeps_the_inputs_and_an_input_without_one_takes_the_targets(api: Api) -> None:
    kept = api.ok("/v1/convert", {"rotation": UNITY_TURN, "to": {"format": "quaternion"}})["rotation"]
    assert kept == {"format": "quaternion", "quaternion": [S, 0.0, S, 0.0], "order": "wxyz", "axes": "RUF"}
    plain = {"format": "quaternion", "quaternion": [S, 0, S, 0]}
    taken = api.ok("/v1/convert", {"rotation": plain, "to": {"format": "quaternion", "preset": "ros"}})["rotation"]
    assert taken == {
        "format": "quaternion",
        "quaternion": [0.0, S, 0.0, S],
        "order": "xyzw",
        "axes": "FLU",
        "preset": "ros",
    }
    # no frame anywhere: no axes in the reply, as before frames existed
    assert "axes" not in api.ok("/v1/convert", {"rotation": plain, "to": {"format": "mrp"}})["rotation"]


def test_compose_brings_every_rotation_into_the_targets_frame(api: Api) -> None:
    ros_turn = api.ok("/v1/change-frame", {"rotation": UNITY_TURN, "to": {"format": "quaternion", "preset": "ros"}})
    composed = api.ok(
        "/v1/compose",
        {
            "rotations": [UNITY_TURN, ros_turn["rotation"]],
            "to": {"format": "axis_angle", "preset": "ros", "unit": "deg"},
        },
    )["rotation"]
    # two quarter turns about down: a half turn, whose axis is signed by the half-turn rule
    np.testing.assert_allclose(composed["axis"], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(composed["angle"], 180.0)
    # without a target frame, the first rotation's frame (Unity's) is the reply's
    first = api.ok("/v1/compose", {"rotations": [UNITY_TURN, ros_turn["rotation"]]})["rotation"]
    assert first["axes"] == "RUF" and first["preset"] == "unity" and first["order"] == "xyzw"
    np.testing.assert_allclose(np.abs(first["quaternion"]), [0, 1, 0, 0], atol=1e-15)


def test_distance_and_mean_compare_the_same_physical_rotations(api: Api) -> None:
    ros_turn = api.ok("/v1/change-frame", {"rotation": UNITY_TURN, "to": {"format": "euler", "preset": "ros"}})[
        "rotation"
    ]
    assert api.ok("/v1/distance", {"a": UNITY_TURN, "b": ros_turn})["angle"] == pytest.approx(0, abs=1e-15)
    mean = api.ok(
        "/v1/mean",
        {
            "rotation": {"format": "euler", "angles": [[0, 0, 80], [0, 0, 100]], "preset": "unity"},
            "to": {"format": "euler", "preset": "ros"},
        },
    )["rotation"]
    np.testing.assert_allclose(mean["angles"], ros_turn["angles"], atol=1e-12)


def test_interpolate_keyframes_in_different_frames(api: Api) -> None:
    identity = {"format": "quaternion", "quaternion": [0, 0, 0, 1], "preset": "ros"}
    ros_turn = api.ok("/v1/change-frame", {"rotation": UNITY_TURN, "to": {"format": "quaternion", "preset": "ros"}})[
        "rotation"
    ]
    mixed = api.ok("/v1/interpolate", {"start": identity, "end": UNITY_TURN, "samples": 3})["rotations"]
    same = api.ok("/v1/interpolate", {"start": identity, "end": ros_turn, "samples": 3})["rotations"]
    assert mixed == same and mixed["axes"] == "FLU"


def test_lerp_needs_one_frame_and_answers_in_the_targets(api: Api) -> None:
    ros = {"format": "euler", "angles": [0, 0, 0], "preset": "ros"}
    other = {**ros, "preset": "ned"}
    problem = assert_problem(
        api.post("/v1/interpolate", {"start": ros, "end": other, "method": "lerp", "samples": 2}), 422, ["body", "end"]
    )
    assert "for lerp" in problem["detail"]
    body = api.ok(
        "/v1/interpolate",
        {
            "start": ros,
            "end": {**ros, "angles": [0, 0, 1]},
            "method": "lerp",
            "samples": 2,
            "to": {"format": "euler", "preset": "ned"},
        },
    )
    # yaw about ROS's up is yaw about NED's down with the other sign
    np.testing.assert_allclose(body["rotations"]["angles"][1], [-1, 0, 0], atol=1e-15)


def test_apply_rotates_vectors_in_the_rotations_own_frame(api: Api) -> None:
    # Unity: Quaternion.AngleAxis(90, up) * forward == right (the left-hand rule, on coordinates)
    body = api.ok("/v1/apply", {"rotation": UNITY_TURN, "vectors": [0, 0, 1]})
    np.testing.assert_allclose(body["vectors"], [1, 0, 0], atol=1e-15)


def test_2d_formats_take_a_preset_for_their_unit_but_no_frame(api: Api) -> None:
    body = api.ok(
        "/v1/convert",
        {
            "rotation": {"format": "angle_2d", "angle": 90, "preset": "unity"},
            "to": {"format": "angle_2d", "preset": "unity"},
        },
    )
    assert body["rotation"] == {"format": "angle_2d", "angle": 90.0, "unit": "deg", "preset": "unity"}
    assert_problem(
        api.post(
            "/v1/convert", {"rotation": {"format": "angle_2d", "angle": 1, "axes": "FLU"}, "to": {"format": "mrp"}}
        ),
        422,
        message_start=None,
    )


def test_random_and_from_vectors_state_the_targets_frame(api: Api) -> None:
    drawn = api.ok("/v1/random", {"count": 2, "seed": 1, "to": {"format": "quaternion", "preset": "unreal"}})[
        "rotation"
    ]
    assert drawn["axes"] == "FRU" and drawn["order"] == "xyzw"
    made = api.ok(
        "/v1/from-vectors", {"source": [1, 0, 0], "target": [0, 1, 0], "to": {"format": "euler", "preset": "unreal"}}
    )
    assert made["rotation"]["angles"] == [0.0, 0.0, 90.0] and made["rotation"]["signs"] == "--+"


def test_continuous_euler_output_over_the_api(api: Api) -> None:
    yaw = np.linspace(0, 720, 50)
    body = api.ok(
        "/v1/convert",
        {
            "rotation": {
                "format": "euler",
                "angles": np.column_stack([yaw, 0 * yaw, 0 * yaw]).tolist(),
                "sequence": "ZYX",
                "frame": "intrinsic",
                "unit": "deg",
            },
            "to": {"format": "euler", "sequence": "ZYX", "frame": "intrinsic", "unit": "deg", "continuous": True},
        },
    )
    angles = np.array(body["rotation"]["angles"])
    assert body["rotation"]["continuous"] is True
    np.testing.assert_allclose(angles[:, 0], yaw, atol=1e-9)
    # the reply is a valid request, and its rotations are the same
    again = api.ok(
        "/v1/convert",
        {
            "rotation": body["rotation"],
            "to": {"format": "euler", "sequence": "ZYX", "frame": "intrinsic", "unit": "deg"},
        },
    )
    assert np.abs(np.array(again["rotation"]["angles"])[:, 0]).max() <= 180


def test_the_catalogue_lists_presets_and_frame_letters(api: Api) -> None:
    catalogue = api.get("/v1/formats").json()
    presets = {p["name"]: p for p in catalogue["presets"]}
    assert list(presets) == list(core.PRESETS)
    assert presets["unity"]["conventions"]["axes"] == "RUF" and presets["unity"]["handedness"] == "left"
    assert (
        presets["ros"]["handedness"] == "right"
        and presets["ros"]["sources"][0] == "https://www.ros.org/reps/rep-0103.html"
    )
    assert set(catalogue["frame_letters"]) == set("FBLRUDNESW")
