"""Coordinate frames and presets: known answers from each ecosystem's own source, and round trips.

Each known answer cites where it comes from. The ecosystems' formulas are written out here from their source
(three.js's setFromEuler, Unreal's FRotationTranslationMatrix, Blender's eul_to_mat3, tf2's setRPY, Unity's
documented Euler order) and compared with what the presets decode.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import core
from core_helpers import random_quaternions

PRESETS = list(core.PRESETS)
#: The 48 frames of F/B, L/R, U/D letters: every order of the three axes, every sign.
BODY_FRAMES = [
    "".join(letters)
    for axes in itertools.permutations([("F", "B"), ("L", "R"), ("U", "D")])
    for letters in itertools.product(*axes)
]


def _hub(q_xyzw: np.ndarray) -> np.ndarray:
    return q_xyzw[:, [3, 0, 1, 2]]


def _geodesic(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The angle (rad) between unit quaternions (w, x, y, z), accurate near zero."""
    return 2 * np.arctan2(np.linalg.norm(p - q, axis=1), np.linalg.norm(p + q, axis=1)).clip(max=np.pi) % np.pi


def _angle_between(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    return np.minimum(_geodesic(p, q), _geodesic(p, -q))


# Frames as data


def test_there_are_48_body_frames_half_of_them_left_handed() -> None:
    frames = [core.frame_of(letters) for letters in BODY_FRAMES]
    assert len({f.basis.tobytes() for f in frames}) == 48
    assert sorted(f.handedness for f in frames) == [-1] * 24 + [1] * 24
    for f in frames:
        assert np.array_equal(np.abs(f.basis).sum(axis=0), np.ones(3))  # a signed permutation
        assert f.handedness == round(np.linalg.det(f.basis))


@pytest.mark.parametrize(
    ("letters", "right"),
    [
        ("FLU", True),  # ROS body, REP 103
        ("RUF", False),  # Unity
        ("FRU", False),  # Unreal
        ("RUB", True),  # three.js
        ("RFU", True),  # Blender
        ("RDF", True),  # OpenCV camera, ROS optical
        ("NED", True),
        ("ENU", True),
        ("FRD", True),
    ],
)
def test_handedness_follows_from_the_letters(letters: str, right: bool) -> None:
    assert core.frame_of(letters).right_handed is right


def test_geographic_letters_are_aliases_a_vehicle_at_zero_yaw_facing_north() -> None:
    # ROS-TCP-Connector, CoordinateSpaces.cs: NED.ConvertFromRUF(v) = (v.z, v.x, -v.y), i.e. NED = FRD;
    # ENU.ConvertFromRUF(v) = (v.x, v.z, v.y), i.e. ENU = RFU
    assert np.array_equal(core.frame_of("NED").basis, core.frame_of("FRD").basis)
    assert np.array_equal(core.frame_of("ENU").basis, core.frame_of("RFU").basis)
    assert np.array_equal(core.frame_of("nwu").basis, core.frame_of("FLU").basis)
    assert core.frame_of("ned").letters == "NED"


@pytest.mark.parametrize(
    ("letters", "named"),
    [
        ("FFU", "'F' and 'F' both name the forward/back"),
        ("FBU", "'F' and 'B' both name the forward/back"),
        ("ULD", "'U' and 'D' both name the up/down"),
        ("FXU", "unknown letters 'X'"),
        ("XYZ", "unknown letters 'X', 'Y', 'Z'"),
        ("FL", "2 letters"),
        ("FLUR", "4 letters"),
        ("NRD", "with N/E/S/W and F/B/L/R not mixed"),
    ],
)
def test_a_frame_that_repeats_an_axis_or_has_unknown_letters_is_refused_by_name(letters: str, named: str) -> None:
    with pytest.raises(core.ConventionError) as info:
        core.frame_of(letters, field="to.axes")
    assert info.value.field == "to.axes"
    assert info.value.message.startswith("Expected three letters naming different axes")
    assert repr(letters) in info.value.message and named in info.value.message


def test_a_frame_must_be_a_string() -> None:
    with pytest.raises(core.ConventionError, match="got 3"):
        core.frame_of(3)


# Known answers


def test_a_unity_point_is_the_ros_point_z_minus_x_y() -> None:
    # ROS-TCP-Connector, CoordinateSpaces.cs: FLU.ConvertFromRUF(Vector3 v) => new Vector3(v.z, -v.x, v.y)
    moved = core.vectors_in_frame(np.array([[1.0, 2.0, 3.0]]), core.frame_of("RUF"), core.frame_of("FLU"))
    assert moved.tolist() == [[3.0, -1.0, 2.0]]


@pytest.mark.parametrize(
    ("target", "vector", "quaternion"),
    [
        # ROS-TCP-Connector, CoordinateSpaces.cs, ConvertFromRUF of each coordinate space: (x, y, z) and (x, y, z, w)
        ("FLU", lambda x, y, z: (z, -x, y), lambda x, y, z, w: (z, -x, y, -w)),
        ("NED", lambda x, y, z: (z, x, -y), lambda x, y, z, w: (z, x, -y, -w)),
        ("ENU", lambda x, y, z: (x, z, y), lambda x, y, z, w: (x, z, y, -w)),
    ],
)
def test_unity_quaternions_convert_as_ros_tcp_connector_does(target, vector, quaternion, random_q) -> None:
    unity = core.components_from_quaternion(random_q, order="xyzw")
    theirs = np.column_stack(quaternion(*unity.T))  # the same rotation up to sign
    ours = core.quaternions_in_frame(_hub(unity), core.frame_of("RUF"), core.frame_of(target))
    np.testing.assert_array_equal(core.canonical(ours), core.canonical(_hub(theirs)))
    points = random_q[:, 1:]
    np.testing.assert_array_equal(
        core.vectors_in_frame(points, core.frame_of("RUF"), core.frame_of(target)), np.column_stack(vector(*points.T))
    )


def test_unity_identity_facing_z_is_ros_identity_facing_x() -> None:
    identity = np.array([[1.0, 0.0, 0.0, 0.0]])
    ros = core.quaternions_in_frame(identity, core.frame_of("RUF"), core.frame_of("FLU"))
    np.testing.assert_array_equal(ros, identity)
    forward = core.vectors_in_frame(np.array([[0.0, 0.0, 1.0]]), core.frame_of("RUF"), core.frame_of("FLU"))
    assert forward.tolist() == [[1.0, 0.0, 0.0]]


def test_the_opencv_camera_frame_is_ros_optical_and_ros_body_is_z_minus_x_minus_y() -> None:
    # OpenCV calib3d: x right, y down, z forward; REP 103: "_optical: z forward, x right, y down"
    assert core.PRESETS["opencv"].axes == core.PRESETS["ros_optical"].axes == "RDF"
    optical, body = core.frame_of("RDF"), core.frame_of("FLU")
    # a point ahead of the camera, right of and below its centre: forward, to the right (-left) and down (-up)
    assert core.vectors_in_frame(np.array([[1.0, 2.0, 3.0]]), optical, body).tolist() == [[3.0, -1.0, -2.0]]
    # REP 103's optical rotation (roll -90 deg, yaw -90 deg about fixed axes) takes body axes to optical ones
    rotation = Rotation.from_euler("xyz", [-90, 0, -90], degrees=True).as_matrix()
    np.testing.assert_allclose(rotation.T, core.change_of_basis(body, optical), atol=1e-15)


def test_ned_against_enu_swaps_north_and_east_and_negates_down() -> None:
    # mavros ftf_frame_conversions.cpp: a vector changes between ENU and NED as (y, x, -z) (NED_ENU_REFLECTION_XY,
    # NED_ENU_REFLECTION_Z); a rotation in one frame is the same rotation with its axis so mapped
    ned, enu = core.frame_of("NED"), core.frame_of("ENU")
    assert core.vectors_in_frame(np.array([[1.0, 2.0, 3.0]]), ned, enu).tolist() == [[2.0, 1.0, -3.0]]
    q = core.canonical(np.array([[0.5, 0.1, 0.7, 0.5]]) / np.linalg.norm([0.5, 0.1, 0.7, 0.5]))
    np.testing.assert_array_equal(core.quaternions_in_frame(q, ned, enu), q[:, [0, 2, 1, 3]] * [1, 1, 1, -1])
    assert core.change_of_basis(ned, enu).tolist() == [[0, 1, 0], [1, 0, 0], [0, 0, -1]]


def test_in_a_left_handed_frame_a_positive_angle_turns_by_the_left_hand_rule() -> None:
    # Unity: Quaternion.AngleAxis(90, Vector3.up) * Vector3.forward == Vector3.right (clockwise seen from above)
    unity = core.decode("axis_angle", {"axis": [0, 1, 0], "angle": 90}, {"preset": "unity"})
    np.testing.assert_allclose(core.apply(unity.hub, np.array([[0.0, 0.0, 1.0]]), 3), [[1, 0, 0]], atol=1e-15)
    # the same physical turn in ROS (right-handed): about up, by -90 degrees, forward to right (-left)
    ros = core.change_frame(unity.hub, 3, "RUF", "FLU")
    axis_angle = core.encode(ros, 3, "axis_angle", {"unit": "deg"}).values
    np.testing.assert_allclose(axis_angle["axis"], [[0, 0, -1]], atol=1e-15)
    np.testing.assert_allclose(axis_angle["angle"], [90.0])
    np.testing.assert_allclose(core.apply(ros, np.array([[1.0, 0.0, 0.0]]), 3), [[0, -1, 0]], atol=1e-15)


# The ecosystems' Euler angles, from their source


def _threejs_xyz(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """three.js src/math/Quaternion.js, setFromEuler, case 'XYZ' (x, y, z, w)."""
    c1, c2, c3 = np.cos(x / 2), np.cos(y / 2), np.cos(z / 2)
    s1, s2, s3 = np.sin(x / 2), np.sin(y / 2), np.sin(z / 2)
    return np.column_stack(
        [
            s1 * c2 * c3 + c1 * s2 * s3,
            c1 * s2 * c3 - s1 * c2 * s3,
            c1 * c2 * s3 + s1 * s2 * c3,
            c1 * c2 * c3 - s1 * s2 * s3,
        ]
    )


def _unreal_matrix(pitch: np.ndarray, yaw: np.ndarray, roll: np.ndarray) -> np.ndarray:
    """FRotationTranslationMatrix (RotationTranslationMatrix.h), degrees; row vectors: row i is axis i rotated."""
    sp, sy, sr = (np.sin(np.deg2rad(a)) for a in (pitch, yaw, roll))
    cp, cy, cr = (np.cos(np.deg2rad(a)) for a in (pitch, yaw, roll))
    rows = [
        [cp * cy, cp * sy, sp],
        [sr * sp * cy - cr * sy, sr * sp * sy + cr * cy, -sr * cp],
        [-(cr * sp * cy + sr * sy), cy * sr - cr * sp * sy, cr * cp],
    ]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def _blender_xyz(eul: np.ndarray) -> np.ndarray:
    """Blender math_rotation.cc, eul_to_mat3, as rows (Blender's mat[col][row] is column-major)."""
    ci, cj, ch = np.cos(eul.T)
    si, sj, sh = np.sin(eul.T)
    cc, cs, sc, ss = ci * ch, ci * sh, si * ch, si * sh
    columns = [[cj * ch, cj * sh, -sj], [sj * sc - cs, sj * ss + cc, cj * si], [sj * cc + ss, sj * cs - sc, cj * ci]]
    return np.stack([np.stack(col, axis=-1) for col in columns], axis=-1)


def _decoded_matrix(preset: str, angles: np.ndarray) -> np.ndarray:
    hub = core.decode("euler", {"angles": angles}, {"preset": preset}).hub
    return core.matrix_from_quaternion(hub)


def test_threejs_euler_xyz_is_its_setfromeuler(rng) -> None:
    angles = rng.uniform(-np.pi, np.pi, (1000, 3))
    ours = core.decode("euler", {"angles": angles}, {"preset": "threejs"}).hub
    theirs = _hub(_threejs_xyz(*angles.T))
    assert _angle_between(ours, theirs).max() < 1e-14


def test_unreal_frotator_is_its_rotation_matrix_with_its_sign_rules(rng) -> None:
    pitch, yaw, roll = rng.uniform(-180, 180, (3, 1000))
    # the preset's angles are [roll, pitch, yaw] with signs --+; Unreal's matrix is for row vectors
    ours = _decoded_matrix("unreal", np.column_stack([roll, pitch, yaw]))
    np.testing.assert_allclose(ours, _unreal_matrix(pitch, yaw, roll).transpose(0, 2, 1), atol=1e-14)
    # the sign rules, as Unreal states them: +pitch lifts the nose (x toward +z), +yaw turns right (x toward +y),
    # +roll is clockwise seen from behind (z toward +y)
    nose_up = _decoded_matrix("unreal", np.array([[0.0, 90.0, 0.0]]))[0]
    turn_right = _decoded_matrix("unreal", np.array([[0.0, 0.0, 90.0]]))[0]
    clockwise = _decoded_matrix("unreal", np.array([[90.0, 0.0, 0.0]]))[0]
    np.testing.assert_allclose(nose_up @ [1, 0, 0], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(turn_right @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(clockwise @ [0, 0, 1], [0, 1, 0], atol=1e-15)


def test_blender_euler_xyz_is_its_eul_to_mat3(rng) -> None:
    angles = rng.uniform(-np.pi, np.pi, (1000, 3))
    np.testing.assert_allclose(_decoded_matrix("blender", angles), _blender_xyz(angles), atol=1e-14)


def test_unity_euler_applies_z_then_x_then_y(rng) -> None:
    # Transform.eulerAngles: "a rotation z degrees around the z axis, x degrees around the x axis, and y degrees
    # around the y axis (in that order)", about the fixed axes: R = Ry Rx Rz. The preset's angles are [z, x, y].
    x, y, z = rng.uniform(-180, 180, (3, 1000))
    expected = Rotation.from_euler("y", y[:, None], degrees=True) * Rotation.from_euler("x", x[:, None], degrees=True)
    expected = expected * Rotation.from_euler("z", z[:, None], degrees=True)
    ours = _decoded_matrix("unity", np.column_stack([z, x, y]))
    np.testing.assert_allclose(ours, expected.as_matrix(), atol=1e-14)


def test_ros_rpy_is_about_the_fixed_axes(rng) -> None:
    # tf2 Quaternion::setRPY: "rotation around the fixed axes: roll about X, then pitch about Y, then yaw about Z"
    rpy = rng.uniform(-np.pi, np.pi, (1000, 3))
    expected = Rotation.from_euler("z", rpy[:, 2:]) * Rotation.from_euler("y", rpy[:, 1:2])
    expected = expected * Rotation.from_euler("x", rpy[:, :1])
    np.testing.assert_allclose(_decoded_matrix("ros", rpy), expected.as_matrix(), atol=1e-14)


def test_ned_yaw_pitch_roll_is_the_aerospace_sequence(rng) -> None:
    # yaw about z (down), then pitch about the new y, then roll about the newest x: intrinsic ZYX (3-2-1)
    ypr = rng.uniform(-np.pi, np.pi, (1000, 3))
    np.testing.assert_allclose(_decoded_matrix("ned", ypr), Rotation.from_euler("ZYX", ypr).as_matrix(), atol=1e-14)


# The change of frame: the formula, and round trips


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(BODY_FRAMES), st.sampled_from(BODY_FRAMES), st.integers(0, 2**32 - 1))
def test_rotations_change_frame_as_c_r_c_transposed(source: str, target: str, seed: int) -> None:
    q = random_quaternions(np.random.default_rng(seed), 50)
    a, b = core.frame_of(source), core.frame_of(target)
    c = core.change_of_basis(a, b)
    moved = core.matrix_from_quaternion(core.quaternions_in_frame(q, a, b))
    np.testing.assert_allclose(moved, c @ core.matrix_from_quaternion(q) @ c.T, atol=1e-14)
    assert np.allclose(np.linalg.det(moved), 1.0)  # proper even when the handedness flips
    # applying then changing frame is changing frame then applying
    p = np.random.default_rng(seed + 1).normal(size=(50, 3))
    np.testing.assert_allclose(
        core.vectors_in_frame(core.apply(q, p, 3), a, b),
        core.apply(core.quaternions_in_frame(q, a, b), core.vectors_in_frame(p, a, b), 3),
        atol=1e-13,
    )


def _stored(hub: np.ndarray, preset: str, fmt: str) -> core.Decoded:
    """Hub rotations in ``preset``'s frame, encoded in its storage conventions for ``fmt`` and decoded again."""
    encoded = core.encode(hub, 3, fmt, {"preset": preset})
    return core.decode(fmt, encoded.values, encoded.conventions)


def _formats_of(preset: str) -> list[str]:
    # an Euler format needs a sequence: OpenCV names none
    return ["quaternion", "euler"] if "sequence" in core.PRESETS[preset].conventions else ["quaternion"]


@pytest.mark.parametrize(("a", "b"), list(itertools.product(PRESETS, PRESETS)), ids=lambda p: p)
def test_round_trips_over_every_pair_of_presets_stay_within_1e_12_rad(a: str, b: str, random_q) -> None:
    axes_a, axes_b = core.PRESETS[a].axes, core.PRESETS[b].axes
    for fmt_a in _formats_of(a):
        start = _stored(random_q, a, fmt_a).hub
        there = core.change_frame(start, 3, axes_a, axes_b)
        for fmt_b in _formats_of(b):
            back = core.change_frame(_stored(there, b, fmt_b).hub, 3, axes_b, axes_a)
            worst = float(_angle_between(back, start).max())
            assert worst <= 1e-12, (a, fmt_a, b, fmt_b, worst)


def test_the_change_of_frame_is_exact_for_quaternions(random_q) -> None:
    for a, b in itertools.product(PRESETS, PRESETS):
        there = core.change_frame(random_q, 3, core.PRESETS[a].axes, core.PRESETS[b].axes)
        back = core.change_frame(there, 3, core.PRESETS[b].axes, core.PRESETS[a].axes)
        np.testing.assert_array_equal(back, random_q)


def test_no_change_without_two_frames_or_in_2d() -> None:
    q = np.array([[1.0, 0.0, 0.0, 0.0]])
    assert core.change_frame(q, 3, None, "FLU") is q
    assert core.change_frame(q, 3, "NED", "FRD") is q  # one basis, two names
    z = np.array([[1.0, 0.0]])
    assert core.change_frame(z, 2, "RUF", "FLU") is z


# Presets in the table


def test_a_preset_fills_in_what_the_format_has_and_explicit_conventions_win() -> None:
    assert core.spec("quaternion", {"preset": "unity"}).conventions == {
        "order": "xyzw",
        "axes": "RUF",
        "preset": "unity",
    }
    assert core.spec("quaternion", {"preset": "unity", "order": "wxyz"})["order"] == "wxyz"
    assert core.spec("angle_2d", {"preset": "unity"}).conventions == {"unit": "deg", "preset": "unity"}
    assert core.spec("euler", {"preset": "unreal"}).conventions == {
        "sequence": "XYZ",
        "frame": "extrinsic",
        "unit": "deg",
        "signs": "--+",
        "axes": "FRU",
        "preset": "unreal",
    }
    with pytest.raises(core.ConventionError, match="Expected `sequence` for format 'euler', got none"):
        core.spec("euler", {"preset": "opencv"})
    with pytest.raises(core.ConventionError, match="Expected `preset` to be one of 'ros', "):
        core.spec("quaternion", {"preset": "godot"})


def test_every_preset_names_a_frame_and_cites_its_sources() -> None:
    for preset in core.PRESETS.values():
        assert core.check_axes(preset.axes) == preset.axes
        assert preset.sources and all(source.startswith("https://") for source in preset.sources)
        for name, value in preset.conventions.items():
            row = next(f for f in core.FORMATS.values() if f.convention(name) is not None)
            convention = row.convention(name)
            assert convention is not None and (convention.check is not None or value in convention.values)


def test_euler_signs_negate_each_angle_and_keep_the_outer_angles_half_open() -> None:
    conventions = {"sequence": "XYZ", "frame": "extrinsic", "signs": "-+-", "unit": "deg"}
    plain = core.decode("euler", {"angles": [10, 20, 30]}, {"sequence": "XYZ", "frame": "extrinsic", "unit": "deg"})
    signed = core.decode("euler", {"angles": [-10, 20, -30]}, conventions)
    np.testing.assert_allclose(signed.hub, plain.hub, atol=1e-15)
    half_turn = core.decode("euler", {"angles": [180, 0, 0]}, {"sequence": "XYZ", "frame": "extrinsic", "unit": "deg"})
    assert core.encode(half_turn.hub, 3, "euler", conventions).values["angles"][0].tolist() == [180.0, 0.0, 0.0]


# Continuous Euler angles


def test_continuous_euler_unwraps_the_outer_angles_and_keeps_the_rotations() -> None:
    yaw = np.linspace(0, 6 * np.pi, 400)  # three turns about z
    tilt = 0.3 * np.sin(np.linspace(0, 4 * np.pi, 400))
    hub = core.decode(
        "euler", {"angles": np.column_stack([yaw, tilt, 2 * yaw])}, {"sequence": "ZYX", "frame": "intrinsic"}
    ).hub
    conventions = {"sequence": "ZYX", "frame": "intrinsic", "unit": "deg"}
    wrapped = core.encode(hub, 3, "euler", conventions).values["angles"]
    continuous = core.encode(hub, 3, "euler", conventions, continuous=True)
    angles = continuous.values["angles"]
    assert continuous.continuous and np.abs(wrapped[:, 0]).max() <= 180
    assert np.abs(np.diff(angles, axis=0)).max() <= 180
    np.testing.assert_allclose(angles[-1, 0], 1080.0, atol=1e-9)
    np.testing.assert_array_equal(angles[:, 1], wrapped[:, 1])  # the middle angle is left as it is
    back = core.decode("euler", {"angles": angles}, conventions).hub
    assert _angle_between(back, hub).max() <= 1e-12


def test_continuous_is_ignored_by_formats_with_nothing_to_unwrap(random_q) -> None:
    encoded = core.encode(random_q, 3, "quaternion", continuous=True)
    assert not encoded.continuous
