"""Euler angles: all 24 conventions, output ranges, gimbal lock as data, intrinsic vs extrinsic."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import core
from core import euler_from_quaternion, quaternion_from_euler
from core_helpers import (
    EULER_CONVENTIONS,
    ROUND_TRIP,
    gimbal_euler_angles,
    quaternion_angle_between,
    scipy_sequence,
    to_scipy,
)


def elementary_matrix(axis: str, angle: np.ndarray) -> np.ndarray:
    """Active rotation matrices about a coordinate axis, written out by hand."""
    c, s = np.cos(angle), np.sin(angle)
    one, zero = np.ones_like(angle), np.zeros_like(angle)
    rows = {
        "x": [[one, zero, zero], [zero, c, -s], [zero, s, c]],
        "y": [[c, zero, s], [zero, one, zero], [-s, zero, c]],
        "z": [[c, -s, zero], [s, c, zero], [zero, zero, one]],
    }[axis]
    return np.moveaxis(np.array(rows), (0, 1), (-2, -1))


@pytest.mark.parametrize(("sequence", "frame"), EULER_CONVENTIONS)
def test_matches_the_documented_matrix_product(sequence, frame, rng):
    angles = rng.uniform(-np.pi, np.pi, (200, 3))
    a, b, c = (elementary_matrix(sequence[k], angles[:, k]) for k in range(3))
    expected = a @ b @ c if frame == "intrinsic" else c @ b @ a
    q = quaternion_from_euler(angles, sequence, frame)
    np.testing.assert_allclose(core.matrix_from_quaternion(q), expected, atol=1e-15)


@pytest.mark.parametrize(("sequence", "frame"), EULER_CONVENTIONS)
def test_output_ranges_and_never_minus_pi(sequence, frame, all_q):
    angles, locked = euler_from_quaternion(all_q, sequence, frame)
    assert angles.shape == (all_q.shape[0], 3) and locked.shape == (all_q.shape[0],)
    for k in (0, 2):
        assert np.all(angles[:, k] > -np.pi) and np.all(angles[:, k] <= np.pi)
    if sequence[0] == sequence[2]:
        assert np.all(angles[:, 1] >= 0) and np.all(angles[:, 1] <= np.pi)
    else:
        assert np.all(angles[:, 1] >= -np.pi / 2) and np.all(angles[:, 1] <= np.pi / 2)
    # the hard cases make scipy return exactly -pi in every convention; we never do
    theirs = to_scipy(all_q).as_euler(scipy_sequence(sequence, frame), suppress_warnings=True)
    assert (theirs == -np.pi).any()
    assert not (angles == -np.pi).any()


@pytest.mark.parametrize(("sequence", "frame"), EULER_CONVENTIONS)
def test_gimbal_lock_is_flagged_and_zeroes_the_third_angle(sequence, frame, rng):
    locked_angles = gimbal_euler_angles(rng, sequence)
    q = quaternion_from_euler(locked_angles, sequence, frame)
    angles, locked = euler_from_quaternion(q, sequence, frame)
    assert locked.all()
    assert np.all(angles[:, 2] == 0.0) and not np.signbit(angles[:, 2]).any()
    np.testing.assert_allclose(np.abs(angles[:, 1]), np.abs(locked_angles[:, 1]), atol=1e-15)
    # compared as rotations, not numbers
    back = quaternion_from_euler(angles, sequence, frame)
    assert quaternion_angle_between(back, q).max() <= ROUND_TRIP
    # scipy agrees on the rotation (it also zeroes the third angle)
    theirs = Rotation.from_euler(scipy_sequence(sequence, frame), angles)
    assert quaternion_angle_between(theirs.as_quat(scalar_first=True), q).max() <= ROUND_TRIP


@pytest.mark.parametrize(("sequence", "frame"), EULER_CONVENTIONS)
@pytest.mark.parametrize("offset", [1e-6, 1e-9, 1e-11, 1e-12, 3e-13, 1e-13, 3e-14, 0.0])
def test_near_the_lock_round_trips_stay_within_1e_12(sequence, frame, offset, rng):
    """scipy's 1e-7 lock threshold costs ~2e-9 rad here; ours must stay within 1e-12."""
    angles = gimbal_euler_angles(rng, sequence, n=20)
    proper = sequence[0] == sequence[2]
    toward = np.where(angles[:, 1] > 0.5, -1.0, 1.0) if proper else -np.sign(angles[:, 1])
    angles[:, 1] += toward * offset
    q = quaternion_from_euler(angles, sequence, frame)
    out, locked = euler_from_quaternion(q, sequence, frame)
    back = quaternion_from_euler(out, sequence, frame)
    assert quaternion_angle_between(back, q).max() <= ROUND_TRIP
    assert np.all(out[locked, 2] == 0.0)
    if offset >= 1e-11:
        assert not locked.any()


def test_lock_flags_only_the_locked_rows(rng):
    angles = np.array([[0.3, np.pi / 2, 0.2], [0.3, 0.4, 0.2], [0.1, -np.pi / 2, -0.7], [0.3, np.pi / 2 - 1e-6, 0.1]])
    encoded = core.convert(
        "euler",
        {"angles": angles},
        "euler",
        conventions={"sequence": "ZYX", "frame": "intrinsic"},
        to_conventions={"sequence": "ZYX", "frame": "intrinsic"},
    )
    assert encoded.gimbal_locked.tolist() == [True, False, True, False]
    np.testing.assert_allclose(encoded.values["angles"][1], angles[1], atol=1e-15)
    np.testing.assert_allclose(encoded.values["angles"][3], angles[3], atol=1e-9)
    # at +90: only first - third is defined; at -90 only first + third
    assert encoded.values["angles"][0, 2] == 0 and encoded.values["angles"][2, 2] == 0
    np.testing.assert_allclose(encoded.values["angles"][0, 0], 0.3 - 0.2, atol=1e-15)
    np.testing.assert_allclose(encoded.values["angles"][2, 0], 0.1 + -0.7, atol=1e-15)


def test_non_euler_formats_report_no_lock():
    encoded = core.convert("quaternion", {"quaternion": [1.0, 0, 0, 0]}, "matrix")
    assert encoded.gimbal_locked is None


def test_talk_example_90_90_90_equals_0_90_0_in_zyx_intrinsic():
    conv = {"sequence": "ZYX", "frame": "intrinsic", "unit": "deg"}
    a = core.decode("euler", {"angles": [90.0, 90.0, 90.0]}, conv).hub
    b = core.decode("euler", {"angles": [0.0, 90.0, 0.0]}, conv).hub
    assert quaternion_angle_between(a, b).max() <= 1e-15
    # and it is the same as xyz extrinsic
    c = core.decode("euler", {"angles": [90.0, 90.0, 90.0]}, {**conv, "sequence": "xyz", "frame": "extrinsic"}).hub
    assert quaternion_angle_between(a, c).max() <= 1e-15


def test_true_midpoint_of_the_talk_keys_is_90_67_5_90():
    """Halfway (slerp) between (0, 90, 0) and (90, 45, 90) ZYX intrinsic degrees."""
    conv = {"sequence": "ZYX", "frame": "intrinsic", "unit": "deg"}
    q0 = core.decode("euler", {"angles": [0.0, 90.0, 0.0]}, conv).hub
    q1 = core.decode("euler", {"angles": [90.0, 45.0, 90.0]}, conv).hub
    assert core.distance(q0, q1, 3)[0] == pytest.approx(np.pi / 4, abs=1e-15)
    mid = q0 + q1 * np.sign(np.sum(q0 * q1))
    mid /= np.linalg.norm(mid)
    angles = core.encode(mid, 3, "euler", conv, single=True).values["angles"]
    np.testing.assert_allclose(angles, [90.0, 67.5, 90.0], atol=1e-12)


@pytest.mark.parametrize("sequence", ["xyz", "zyx", "zxz", "yxy"])
def test_intrinsic_equals_reversed_extrinsic(sequence, rng):
    angles = rng.uniform(-np.pi, np.pi, (500, 3))
    a = quaternion_from_euler(angles, sequence, "intrinsic")
    b = quaternion_from_euler(angles[:, ::-1], sequence[::-1], "extrinsic")
    assert quaternion_angle_between(a, b).max() <= 1e-15
    out_a, _ = euler_from_quaternion(a, sequence, "intrinsic")
    out_b, _ = euler_from_quaternion(a, sequence[::-1], "extrinsic")
    np.testing.assert_allclose(out_a, out_b[:, ::-1], atol=1e-15)


def test_angles_i_is_about_sequence_i():
    """A lone turn in position i is about the axis named there, whatever the frame."""
    for frame in core.FRAMES:
        for position in range(3):
            angles = np.zeros((1, 3))
            angles[0, position] = 0.4
            q = quaternion_from_euler(angles, "zyx", frame)
            axis = {"z": 3, "y": 2, "x": 1}["zyx"[position]]
            expected = np.zeros((1, 4))
            expected[0, 0], expected[0, axis] = np.cos(0.2), np.sin(0.2)
            np.testing.assert_allclose(q, expected, atol=1e-16)


def test_sequence_is_case_insensitive_and_echoed_upper_case(random_q):
    lower = core.encode(random_q[:5], 3, "euler", {"sequence": "zyx", "frame": "extrinsic"})
    upper = core.encode(random_q[:5], 3, "euler", {"sequence": "ZYX", "frame": "extrinsic"})
    np.testing.assert_array_equal(lower.values["angles"], upper.values["angles"])
    assert lower.conventions["sequence"] == "ZYX"


def test_constants_describe_the_24_conventions():
    assert len(core.SEQUENCES) == 12 and len(set(core.SEQUENCES)) == 12
    assert set(core.TAIT_BRYAN) | set(core.PROPER_EULER) == set(core.SEQUENCES)
    assert core.FRAMES == ("intrinsic", "extrinsic")
    assert core.GIMBAL_LOCK_TOLERANCE <= 1e-12


@pytest.mark.parametrize("frame", ["intrinsic", "extrinsic"])
@pytest.mark.parametrize(
    "sequence", ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ"]
)
def test_one_quaternion_takes_the_float_path_to_the_angles_of_the_array_path(sequence: str, frame: str) -> None:
    rng = np.random.default_rng(7)
    q = rng.normal(size=(300, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    # near and at gimbal lock too: the middle angle at its singular values
    locked = euler_from_quaternion(q, sequence, frame)[0]
    locked[:, 1] = 0.0 if sequence[0] == sequence[2] else np.pi / 2
    q = np.concatenate([q, quaternion_from_euler(locked[:50], sequence, frame)])
    batch_angles, batch_locked = euler_from_quaternion(q, sequence, frame)
    for i in range(q.shape[0]):
        angles, lock = euler_from_quaternion(q[i : i + 1], sequence, frame)
        assert angles.shape == (1, 3) and lock.shape == (1,)
        np.testing.assert_allclose(angles[0], batch_angles[i], rtol=0, atol=4e-16 * np.pi)
        assert lock[0] == batch_locked[i]
