"""POST /v1/convert: every format to every format, single and batch, against scipy and known values."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation as ScipyRotation

from v1_helpers import (
    FRAMES,
    SEQUENCES,
    SPECS_2D,
    SPECS_3D,
    Api,
    api,
    assert_close,
    assert_problem,
    assert_same_planar,
    assert_same_rotations,
    assert_states_conventions,
    conventions_of,
    planar_angles,
    planar_object,
    rotation_object,
    spec_id,
    spec_of,
)

BATCH = 5
#: Shapes of one rotation's value fields.
SINGLE_SHAPES = {
    "angle_2d": {"angle": ()},
    "complex_2d": {"complex": (2,)},
    "spinor_2d": {"spinor": (2,)},
    "matrix_2d": {"matrix": (2, 2)},
    "quaternion": {"quaternion": (4,)},
    "matrix": {"matrix": (3, 3)},
    "euler": {"angles": (3,)},
    "axis_angle": {"axis": (3,), "angle": ()},
    "rotation_vector": {"rotation_vector": (3,)},
    "mrp": {"mrp": (3,)},
}
S = math.sqrt(0.5)


def convert(api: Api, rotation: dict[str, Any], to: dict[str, Any]) -> dict[str, Any]:
    return api.ok("/v1/convert", {"rotation": rotation, "to": to})


def assert_shapes(rotation: dict[str, Any], *, batch: int | None) -> None:
    """Each value field has one rotation's shape, or that shape after a leading batch axis."""
    for name, shape in SINGLE_SHAPES[rotation["format"]].items():
        expected = shape if batch is None else (batch, *shape)
        assert np.shape(rotation[name]) == expected, (name, np.shape(rotation[name]), expected)


def random_3d(seed: int, count: int = BATCH) -> ScipyRotation:
    return ScipyRotation.random(count, rng=np.random.default_rng(seed))


def random_angles(seed: int, count: int = BATCH) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, count)


# Round trips: response rotation, sent back as a request rotation, converts back to the original.


@pytest.mark.parametrize("single", [True, False], ids=["single", "batch"])
@pytest.mark.parametrize("target", SPECS_3D, ids=spec_id)
@pytest.mark.parametrize("source", SPECS_3D, ids=spec_id)
def test_3d_round_trip(api: Api, source: dict[str, str], target: dict[str, str], single: bool) -> None:
    original = rotation_object(random_3d(1), source["format"], single=single, **conventions_of(source))
    there = convert(api, original, target)
    assert there["warnings"] == []
    assert_states_conventions(there["rotation"], target)
    assert_shapes(there["rotation"], batch=None if single else BATCH)
    assert_same_rotations(there["rotation"], original)

    back = convert(api, there["rotation"], spec_of(source))
    assert_states_conventions(back["rotation"], source)
    assert_shapes(back["rotation"], batch=None if single else BATCH)
    assert_same_rotations(back["rotation"], original)


@pytest.mark.parametrize("single", [True, False], ids=["single", "batch"])
@pytest.mark.parametrize("target", SPECS_2D, ids=spec_id)
@pytest.mark.parametrize("source", SPECS_2D, ids=spec_id)
def test_2d_round_trip(api: Api, source: dict[str, str], target: dict[str, str], single: bool) -> None:
    original = planar_object(random_angles(2), source["format"], single=single, **conventions_of(source))
    there = convert(api, original, target)
    assert there["warnings"] == []
    assert_states_conventions(there["rotation"], target)
    assert_shapes(there["rotation"], batch=None if single else BATCH)
    assert_same_planar(there["rotation"], original)

    back = convert(api, there["rotation"], spec_of(source))
    assert_states_conventions(back["rotation"], source)
    assert_shapes(back["rotation"], batch=None if single else BATCH)
    assert_same_planar(back["rotation"], original)


@pytest.mark.parametrize("single", [True, False], ids=["single", "batch"])
@pytest.mark.parametrize("target", SPECS_3D, ids=spec_id)
@pytest.mark.parametrize("source", SPECS_2D, ids=spec_id)
def test_2d_embeds_in_3d_as_a_turn_about_z(
    api: Api, source: dict[str, str], target: dict[str, str], single: bool
) -> None:
    angles = random_angles(3)
    original = planar_object(angles, source["format"], single=single, **conventions_of(source))
    there = convert(api, original, target)
    assert_states_conventions(there["rotation"], target)
    assert_shapes(there["rotation"], batch=None if single else BATCH)
    about_z = ScipyRotation.from_rotvec(np.outer(angles[:1] if single else angles, [0, 0, 1]))
    assert_same_rotations(there["rotation"], rotation_object(about_z, "quaternion"))

    back = convert(api, there["rotation"], spec_of(source))
    assert_states_conventions(back["rotation"], source)
    assert_same_planar(back["rotation"], original)


@pytest.mark.parametrize("single", [True, False], ids=["single", "batch"])
@pytest.mark.parametrize("target", SPECS_2D, ids=spec_id)
@pytest.mark.parametrize("source", SPECS_3D, ids=spec_id)
def test_3d_about_z_converts_to_2d(api: Api, source: dict[str, str], target: dict[str, str], single: bool) -> None:
    angles = random_angles(4)
    about_z = ScipyRotation.from_rotvec(np.outer(angles, [0, 0, 1]))
    original = rotation_object(about_z, source["format"], single=single, **conventions_of(source))
    there = api.post("/v1/convert", {"rotation": original, "to": target})
    assert there.status_code == 200, there.text
    rotation = there.json()["rotation"]
    assert_states_conventions(rotation, target)
    assert_shapes(rotation, batch=None if single else BATCH)
    expected = planar_object(angles[:1] if single else angles, "complex_2d", single=single)
    assert_same_planar(rotation, expected, atol=1e-7)


@pytest.mark.parametrize("target", SPECS_2D, ids=spec_id)
@pytest.mark.parametrize("source", SPECS_3D, ids=spec_id)
def test_3d_with_a_tilt_does_not_convert_to_2d(api: Api, source: dict[str, str], target: dict[str, str]) -> None:
    # The middle one tilts z by 0.3 rad (about y, after a turn about z).
    tilted = ScipyRotation.from_rotvec([[0, 0, 0.5], [0, 0.3, 0], [0, 0, -1]]) * ScipyRotation.from_rotvec([0, 0, 0.5])
    single = rotation_object(tilted[1:2], source["format"], single=True, **conventions_of(source))
    body = assert_problem(api.post("/v1/convert", {"rotation": single, "to": target}), 422, ["body", "rotation"])
    assert body["detail"].startswith("Expected a rotation about the z axis"), body["detail"]
    assert "tilt = 0.3 rad" in body["detail"], body["detail"]

    batch = rotation_object(tilted, source["format"], **conventions_of(source))
    body = assert_problem(api.post("/v1/convert", {"rotation": batch, "to": target}), 422, ["body", "rotation", 1])
    assert body["detail"].startswith("Expected a rotation about the z axis"), body["detail"]


# Against scipy, whole bodies


def _targets_with_every_euler_convention() -> list[dict[str, str]]:
    eulers = [{"format": "euler", "sequence": s, "frame": f, "unit": "deg"} for s in SEQUENCES for f in FRAMES]
    return [s for s in SPECS_3D if s["format"] != "euler"] + eulers


@pytest.mark.parametrize("target", _targets_with_every_euler_convention(), ids=spec_id)
@pytest.mark.parametrize("seed", [10, 11])
def test_from_quaternions_matches_scipy(api: Api, target: dict[str, str], seed: int) -> None:
    rotations = random_3d(seed, 7)
    body = convert(api, rotation_object(rotations, "quaternion"), target)
    expected = rotation_object(rotations, target["format"], **conventions_of(spec_of(target)))
    assert_close(body, {"rotation": expected, "warnings": []})


@pytest.mark.parametrize("source", _targets_with_every_euler_convention(), ids=spec_id)
@pytest.mark.parametrize("seed", [20, 21])
def test_to_quaternions_matches_scipy(api: Api, source: dict[str, str], seed: int) -> None:
    rotations = random_3d(seed, 7)
    body = convert(
        api, rotation_object(rotations, source["format"], **conventions_of(source)), {"format": "quaternion"}
    )
    assert_close(body, {"rotation": rotation_object(rotations, "quaternion", order="wxyz"), "warnings": []})


@pytest.mark.parametrize("single", [True, False], ids=["single", "batch"])
def test_every_output_is_canonical(api: Api, single: bool) -> None:
    """Quaternion w >= 0 (w = 0: first non-zero of x, y, z positive); axis_angle angle in [0, pi];
    rotation_vector norm <= pi; mrp norm <= 1; 2D angle in (-pi, pi]; spinor re >= 0."""
    q = [[-S, 0, 0, -S], [0, 0, -1, 0], [0, 0, 0, -1], [-1, 0, 0, 0]]
    rotation = {"format": "quaternion", "quaternion": q[0] if single else q}
    quaternion = np.atleast_2d(convert(api, rotation, {"format": "quaternion"})["rotation"]["quaternion"])
    assert_close(quaternion.tolist(), [[S, 0, 0, S], [0, 0, 1, 0], [0, 0, 0, 1], [1, 0, 0, 0]][: len(quaternion)])

    axis_angle = convert(api, rotation, {"format": "axis_angle"})["rotation"]
    assert np.all((np.asarray(axis_angle["angle"]) >= 0) & (np.asarray(axis_angle["angle"]) <= np.pi + 1e-12))
    rotvec = np.atleast_2d(convert(api, rotation, {"format": "rotation_vector"})["rotation"]["rotation_vector"])
    assert np.all(np.linalg.norm(rotvec, axis=1) <= np.pi + 1e-12)
    mrp = np.atleast_2d(convert(api, rotation, {"format": "mrp"})["rotation"]["mrp"])
    assert np.all(np.linalg.norm(mrp, axis=1) <= 1 + 1e-12)

    angles = [-180.0, 540.0, -190.0, 360.0]
    planar = {"format": "angle_2d", "angle": angles[0] if single else angles, "unit": "deg"}
    body = convert(api, planar, {"format": "angle_2d", "unit": "deg"})
    expected = [180.0, 180.0, 170.0, 0.0]
    assert_close(body["rotation"]["angle"], expected[0] if single else expected, atol=1e-9)
    spinor = np.atleast_2d(convert(api, planar, {"format": "spinor_2d"})["rotation"]["spinor"])
    assert np.all(spinor[:, 0] >= -1e-12)


def test_identity_axis_angle_is_plus_x(api: Api) -> None:
    body = convert(api, {"format": "quaternion", "quaternion": [1, 0, 0, 0]}, {"format": "axis_angle"})
    assert_close(
        body, {"rotation": {"format": "axis_angle", "axis": [1, 0, 0], "angle": 0, "unit": "rad"}, "warnings": []}
    )


HALF_TURN_TARGETS = [
    ({"format": "axis_angle", "unit": "deg"}, {"axis": [0.0, 0.6, -0.8], "angle": 180.0}),
    ({"format": "rotation_vector", "unit": "deg"}, {"rotation_vector": [0.0, 108.0, -144.0]}),
    ({"format": "mrp"}, {"mrp": [0.0, 0.6, -0.8]}),
]


def _half_turn(fmt: str, axis: list[float], **extra: Any) -> dict[str, Any]:
    """A half turn about ``axis`` in ``fmt`` (axis_angle in degrees, rotation_vector in radians)."""
    if fmt == "axis_angle":
        return {"format": fmt, "axis": axis, "angle": 180, "unit": "deg"}
    if fmt == "rotation_vector":
        return {"format": fmt, "rotation_vector": [math.pi * c for c in axis]}
    if fmt == "mrp":
        return {"format": fmt, "mrp": axis}
    return {"format": fmt, "quaternion": [extra.get("w", 0.0), *axis]}


@pytest.mark.parametrize(("target", "expected"), HALF_TURN_TARGETS, ids=[t["format"] for t, _ in HALF_TURN_TARGETS])
@pytest.mark.parametrize(
    ("source", "extra"),
    [("axis_angle", {}), ("rotation_vector", {}), ("mrp", {}), ("quaternion", {}), ("quaternion", {"w": 1e-17})],
    ids=["axis_angle", "rotation_vector", "mrp", "quaternion", "quaternion-w-noise"],
)
def test_a_half_turn_has_one_output_whichever_sign_its_axis_has(
    api: Api, source: str, extra: dict[str, float], target: dict[str, str], expected: dict[str, Any]
) -> None:
    """At 180 deg an axis and its negation are one rotation: one reply, byte for byte, its first component
    beyond the tolerance positive, whatever sign float noise gives w."""
    replies = [
        api.post("/v1/convert", {"rotation": _half_turn(source, axis, **extra), "to": target}).content
        for axis in ([0, -0.6, 0.8], [0, 0.6, -0.8])
    ]
    assert replies[0] == replies[1], replies
    assert_close(json.loads(replies[0])["rotation"], {**spec_of(target), **expected}, atol=1e-13)


def test_a_turn_just_short_of_half_keeps_its_axis(api: Api) -> None:
    # 1e-9 rad short of a half turn, about -x: a different rotation from the one about +x
    rotation = {"format": "quaternion", "quaternion": [math.sin(0.5e-9), -math.cos(0.5e-9), 0, 0]}
    body = convert(api, rotation, {"format": "axis_angle"})
    assert_close(body["rotation"], {"format": "axis_angle", "axis": [-1, 0, 0], "angle": math.pi - 1e-9, "unit": "rad"})


# Known values


def test_quarter_turn_quaternion_is_euler_90_0_0(api: Api) -> None:
    body = convert(
        api,
        {"format": "quaternion", "quaternion": [0.7071068, 0, 0, 0.7071068]},
        {"format": "euler", "sequence": "ZYX", "frame": "intrinsic", "unit": "deg"},
    )
    assert_close(
        body,
        {
            "rotation": {
                "format": "euler",
                "angles": [90, 0, 0],
                "sequence": "ZYX",
                "frame": "intrinsic",
                "unit": "deg",
            },
            "warnings": [],
        },
        atol=1e-5,
    )


def test_intrinsic_zyx_is_extrinsic_xyz_reversed(api: Api) -> None:
    body = convert(
        api,
        {"format": "euler", "angles": [30, 20, 10], "sequence": "ZYX", "frame": "intrinsic", "unit": "deg"},
        {"format": "euler", "sequence": "xyz", "frame": "extrinsic", "unit": "deg"},
    )
    assert_close(
        body,
        {
            "rotation": {
                "format": "euler",
                "angles": [10, 20, 30],
                "sequence": "XYZ",
                "frame": "extrinsic",
                "unit": "deg",
            },
            "warnings": [],
        },
    )


ZYX_DEG = {"format": "euler", "sequence": "ZYX", "frame": "intrinsic", "unit": "deg"}


def _gimbal_warning(index: int | None) -> dict[str, Any]:
    return {
        "code": "gimbal_lock",
        "index": index,
        "message": (
            "Gimbal lock: the middle angle is +-90 degrees, so only the sum or difference of angles[0] and angles[2] "
            "is defined; angles[2] (about X) was set to 0"
        ),
    }


def test_talks_gimbal_lock_pair_is_one_rotation(api: Api) -> None:
    """The talk: (0, 90, 0) and (90, 90, 90) ZYX intrinsic are the same rotation."""
    pair = {**ZYX_DEG, "angles": [[0, 90, 0], [90, 90, 90]]}
    quaternions = convert(api, pair, {"format": "quaternion"})["rotation"]["quaternion"]
    assert_close(quaternions[1], quaternions[0])
    assert_close(quaternions[0], [S, 0, S, 0])

    body = convert(api, pair, ZYX_DEG)
    assert_close(
        body,
        {
            "rotation": {**ZYX_DEG, "angles": [[0, 90, 0], [0, 90, 0]]},
            "warnings": [_gimbal_warning(0), _gimbal_warning(1)],
        },
    )
    distance = api.ok(
        "/v1/distance", {"a": {**ZYX_DEG, "angles": [0, 90, 0]}, "b": {**ZYX_DEG, "angles": [90, 90, 90]}}
    )
    assert_close(distance, {"angle": 0.0, "unit": "rad", "warnings": []}, atol=1e-7)


def test_gimbal_lock_warning_single_has_null_index(api: Api) -> None:
    body = convert(api, {**ZYX_DEG, "angles": [90, 90, 90]}, ZYX_DEG)
    assert_close(body, {"rotation": {**ZYX_DEG, "angles": [0, 90, 0]}, "warnings": [_gimbal_warning(None)]})


def test_gimbal_lock_warnings_name_only_the_locked_rows(api: Api) -> None:
    angles = [[10, 20, 30], [10, -90, 30], [40, 0, 0]]
    body = convert(api, {**ZYX_DEG, "angles": angles}, ZYX_DEG)
    # At -90 the sum angles[0] + angles[2] is what is defined: 10 + 30 goes all into angles[0].
    assert_close(body["rotation"]["angles"], [[10, 20, 30], [40, -90, 0], [40, 0, 0]], atol=1e-7)
    assert body["warnings"] == [_gimbal_warning(1)]


def test_gimbal_lock_of_a_proper_euler_sequence(api: Api) -> None:
    zxz = {"format": "euler", "sequence": "ZXZ", "frame": "intrinsic", "unit": "deg"}
    body = convert(api, {**zxz, "angles": [[10, 0, 20], [10, 180, 20]]}, zxz)
    assert_close(body["rotation"], {**zxz, "angles": [[30, 0, 0], [-10, 180, 0]]}, atol=1e-9)
    assert [(w["code"], w["index"]) for w in body["warnings"]] == [("gimbal_lock", 0), ("gimbal_lock", 1)]
    assert "0 or 180 degrees" in body["warnings"][0]["message"]
    assert "angles[2] (about Z) was set to 0" in body["warnings"][0]["message"]


def test_more_than_twenty_warnings_are_counted(api: Api) -> None:
    body = convert(api, {**ZYX_DEG, "angles": [[10, 90, 20]] * 23}, ZYX_DEG)
    assert body["warnings"] == [_gimbal_warning(i) for i in range(20)] + [
        {"code": "more_warnings", "index": None, "message": "3 more `gimbal_lock` warnings are not listed"}
    ]


@pytest.mark.parametrize(
    ("rotation", "defect"),
    [
        ({"format": "quaternion", "quaternion": [0, 0, 0, 1.5]}, "| |q| - 1 | = 0.5 "),
        ({"format": "matrix", "matrix": [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]}, "|M^T M - I| = 0.141774 "),
        ({"format": "axis_angle", "axis": [0, 0, 2], "angle": 1}, "| |axis| - 1 | = 1 "),
        ({"format": "complex_2d", "complex": [0, 0.5]}, "| |z| - 1 | = 0.5 "),
        ({"format": "spinor_2d", "spinor": [0, 3]}, "| |s| - 1 | = 2 "),
        ({"format": "matrix_2d", "matrix": [[2, 0], [0, 2]]}, "|M^T M - I| = 4.24264 "),
    ],
    ids=lambda v: v["format"] if isinstance(v, dict) else None,
)
def test_normalize_reports_the_defect(api: Api, rotation: dict[str, Any], defect: str) -> None:
    body = convert(api, {**rotation, "normalize": True}, {"format": "quaternion"})
    (warning,) = body["warnings"]
    assert (warning["code"], warning["index"]) == ("normalized", None)
    assert defect in warning["message"], warning["message"]
    assert "exceeded the tolerance 1e-06" in warning["message"], warning["message"]
    quaternion = body["rotation"]["quaternion"]
    assert abs(np.linalg.norm(quaternion) - 1) < 1e-12


def test_normalized_results(api: Api) -> None:
    body = convert(
        api,
        {"format": "quaternion", "quaternion": [[1, 0, 0, 0], [0, 0, 0, 1.5], [2, 0, 0, 2]], "normalize": True},
        {"format": "quaternion"},
    )
    assert_close(body["rotation"]["quaternion"], [[1, 0, 0, 0], [0, 0, 0, 1], [S, 0, 0, S]])
    assert [(w["code"], w["index"]) for w in body["warnings"]] == [("normalized", 1), ("normalized", 2)]

    body = convert(
        api,
        {"format": "matrix", "matrix": [[0, -2, 0], [2, 0, 0], [0, 0, 2]], "normalize": True},
        {"format": "quaternion"},
    )
    assert_close(body["rotation"]["quaternion"], [S, 0, 0, S])


def test_normalize_within_tolerance_gives_no_warning(api: Api) -> None:
    body = convert(
        api, {"format": "quaternion", "quaternion": [1 + 5e-7, 0, 0, 0], "normalize": True}, {"format": "quaternion"}
    )
    assert body == {
        "rotation": {"format": "quaternion", "quaternion": [1.0, 0.0, 0.0, 0.0], "order": "wxyz"},
        "warnings": [],
    }


@pytest.mark.parametrize(
    "rotation",
    [
        {"format": "angle_2d", "angle": 7},
        {"format": "axis_angle", "axis": [0, 0, 1], "angle": 90},
        {"format": "euler", "angles": [0, 0, 90], "sequence": "ZYX", "frame": "intrinsic"},
        {"format": "rotation_vector", "rotation_vector": [0, 0, 7], "unit": "rad"},
    ],
    ids=lambda v: v["format"],
)
def test_radians_above_two_pi_look_like_degrees(api: Api, rotation: dict[str, Any]) -> None:
    body = convert(api, rotation, {"format": "quaternion"})
    assert body["warnings"] == [
        {
            "code": "angle_looks_like_degrees",
            "index": None,
            "message": ("The rotation has an angle above 2 pi in `unit: rad`; if it is in degrees, send `unit: deg`"),
        }
    ]
    in_degrees = convert(api, {**rotation, "unit": "deg"}, {"format": "quaternion"})
    assert in_degrees["warnings"] == []


def test_radian_warning_names_the_batch_index(api: Api) -> None:
    body = convert(api, {"format": "angle_2d", "angle": [1, 6.2, -7, 3]}, {"format": "angle_2d"})
    assert [(w["code"], w["index"]) for w in body["warnings"]] == [("angle_looks_like_degrees", 2)]


def test_xyzw_order_in_and_out(api: Api) -> None:
    body = convert(api, {"format": "quaternion", "quaternion": [0, 0, S, S], "order": "xyzw"}, {"format": "quaternion"})
    assert_close(
        body, {"rotation": {"format": "quaternion", "quaternion": [S, 0, 0, S], "order": "wxyz"}, "warnings": []}
    )
    body = convert(
        api,
        {"format": "quaternion", "quaternion": [[S, 0, 0, S], [1, 0, 0, 0]]},
        {"format": "quaternion", "order": "xyzw"},
    )
    assert_close(
        body,
        {
            "rotation": {"format": "quaternion", "quaternion": [[0, 0, S, S], [0, 0, 0, 1]], "order": "xyzw"},
            "warnings": [],
        },
    )


@pytest.mark.parametrize("fmt", ["matrix", "matrix_2d"])
def test_row_vector_matrices_are_transposes(api: Api, fmt: str) -> None:
    rotation = {"format": "angle_2d", "angle": [30, 90, -120], "unit": "deg"}
    column = convert(api, rotation, {"format": fmt})["rotation"]
    row = convert(api, rotation, {"format": fmt, "convention": "row_vectors"})["rotation"]
    assert (column["convention"], row["convention"]) == ("column_vectors", "row_vectors")
    assert_close(row["matrix"], np.swapaxes(np.array(column["matrix"]), 1, 2))
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    expected = [[c, -s], [s, c]] if fmt == "matrix_2d" else [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    assert_close(column["matrix"][0], expected)
    back = convert(api, row, {"format": "angle_2d", "unit": "deg"})["rotation"]
    assert_close(back["angle"], [30, 90, -120])


def test_lower_case_sequence_comes_back_upper_case(api: Api) -> None:
    body = convert(
        api,
        {"format": "euler", "angles": [0.1, 0.2, 0.3], "sequence": "zyx", "frame": "intrinsic"},
        {"format": "euler", "sequence": "zyx", "frame": "intrinsic"},
    )
    assert_close(
        body,
        {
            "rotation": {
                "format": "euler",
                "angles": [0.1, 0.2, 0.3],
                "sequence": "ZYX",
                "frame": "intrinsic",
                "unit": "rad",
            },
            "warnings": [],
        },
    )


def test_defaults_are_stated_in_the_output(api: Api) -> None:
    for target, stated in [
        ({"format": "quaternion"}, {"order": "wxyz"}),
        ({"format": "matrix"}, {"convention": "column_vectors"}),
        ({"format": "axis_angle"}, {"unit": "rad"}),
        ({"format": "rotation_vector"}, {"unit": "rad"}),
        ({"format": "euler", "sequence": "XYZ", "frame": "extrinsic"}, {"unit": "rad"}),
        ({"format": "angle_2d"}, {"unit": "rad"}),
        ({"format": "matrix_2d"}, {"convention": "column_vectors"}),
    ]:
        rotation = convert(api, {"format": "quaternion", "quaternion": [1, 0, 0, 0]}, target)["rotation"]
        assert {k: rotation[k] for k in stated} == stated, rotation


def test_single_rotation_given_as_a_batch_of_one_stays_a_batch(api: Api) -> None:
    body = convert(api, {"format": "quaternion", "quaternion": [[1, 0, 0, 0]]}, {"format": "axis_angle"})
    assert_close(body["rotation"], {"format": "axis_angle", "axis": [[1, 0, 0]], "angle": [0], "unit": "rad"})


# Properties over random rotations, through the API

unit_quaternions = (
    st.lists(st.floats(-1, 1, allow_nan=False), min_size=4, max_size=4)
    .filter(lambda q: np.linalg.norm(q) > 0.1)
    .map(lambda q: (np.asarray(q) / np.linalg.norm(q)).tolist())
)


@settings(max_examples=40, deadline=None, derandomize=True, database=None)
@given(q=unit_quaternions, target=st.sampled_from(SPECS_3D))
def test_random_rotation_round_trips(api: Api, q: list[float], target: dict[str, str]) -> None:
    there = convert(api, {"format": "quaternion", "quaternion": q}, target)
    back = convert(api, there["rotation"], {"format": "quaternion"})["rotation"]["quaternion"]
    assert abs(abs(np.dot(back, q)) - 1) < 1e-9, (q, there, back)
    assert back[0] >= 0


@settings(max_examples=40, deadline=None, derandomize=True, database=None)
@given(angle=st.floats(-1e4, 1e4, allow_nan=False), target=st.sampled_from(SPECS_2D + SPECS_3D))
def test_random_planar_angle_round_trips(api: Api, angle: float, target: dict[str, str]) -> None:
    there = convert(api, {"format": "angle_2d", "angle": angle, "unit": "deg"}, target)
    back = convert(api, there["rotation"], {"format": "angle_2d", "unit": "deg"})["rotation"]["angle"]
    assert -180 < back <= 180
    assert abs(math.remainder(back - angle, 360)) < 1e-7, (angle, there, back)
    assert planar_angles({"format": "angle_2d", "angle": back, "unit": "deg"}).shape == (1,)


def test_a_continuous_reply_sent_back_draws_no_degrees_warning(api: Api) -> None:
    # Its unwrapped angles pass 2 pi on purpose (here 15.7 rad); without `continuous` the same angles do warn.
    euler = {"format": "euler", "sequence": "ZYX", "frame": "intrinsic"}
    rotation = {**euler, "angles": [[a, 0, 0] for a in range(0, 1000, 100)], "unit": "deg"}
    reply = api.ok("/v1/convert", {"rotation": rotation, "to": {**euler, "continuous": True}})["rotation"]
    assert reply["continuous"] is True and max(row[0] for row in reply["angles"]) > 15
    assert api.ok("/v1/convert", {"rotation": reply, "to": {"format": "quaternion"}})["warnings"] == []
    plain = {key: value for key, value in reply.items() if key != "continuous"}
    warned = api.ok("/v1/convert", {"rotation": plain, "to": {"format": "quaternion"}})["warnings"]
    assert {w["code"] for w in warned} == {"angle_looks_like_degrees"}
