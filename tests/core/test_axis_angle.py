"""Axis-angle, rotation vectors and MRPs: small angles, half turns (one output each), ranges, against scipy."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import core
from core import (
    HALF_TURN_TOLERANCE,
    axis_angle_from_quaternion,
    mrp_from_quaternion,
    quaternion_from_axis_angle,
    quaternion_from_mrp,
    quaternion_from_rotation_vector,
    rotation_vector_from_quaternion,
)
from core_helpers import ROUND_TRIP, quaternion_angle_between, random_unit_vectors, to_scipy, unit_rows

ANGLES = [0.0, 1e-300, 1e-15, 1e-9, 1e-4, 9.99e-4, 1e-3, 1.001e-3, 0.5, 2.0, np.pi - 1e-9, np.pi]


@pytest.mark.parametrize("angle", ANGLES)
def test_rotation_vector_at_every_angle(angle, rng):
    axes = random_unit_vectors(rng, 500)
    rotvec = axes * angle
    q = quaternion_from_rotation_vector(rotvec)
    expected = Rotation.from_rotvec(rotvec).as_quat(scalar_first=True)
    np.testing.assert_allclose(q, expected, atol=4e-16)  # no sign freedom: w = cos(angle/2) >= 0
    back = rotation_vector_from_quaternion(q)
    if angle < np.pi:
        np.testing.assert_allclose(back, rotvec, rtol=1e-14, atol=1e-300)
    assert quaternion_angle_between(quaternion_from_rotation_vector(back), q).max() <= ROUND_TRIP


def test_rotation_vector_beyond_pi_wraps(rng):
    axes = random_unit_vectors(rng, 100)
    q = quaternion_from_rotation_vector(axes * (2 * np.pi - 0.25))
    back = rotation_vector_from_quaternion(q)
    np.testing.assert_allclose(back, -axes * 0.25, atol=1e-14)


def test_output_ranges(all_q):
    rotvec = rotation_vector_from_quaternion(all_q)
    assert np.all(np.linalg.norm(rotvec, axis=1) <= np.pi * (1 + 2e-16))
    axis, angle = axis_angle_from_quaternion(all_q)
    assert np.all((angle >= 0) & (angle <= np.pi))
    np.testing.assert_allclose(np.linalg.norm(axis, axis=1), 1, atol=1e-15)
    mrp = mrp_from_quaternion(all_q)
    assert np.all(np.linalg.norm(mrp, axis=1) <= 1 + 1e-15)


def test_identity_axis_is_plus_x():
    axis, angle = axis_angle_from_quaternion(np.array([[1.0, 0, 0, 0], [-1.0, 0, 0, 0]]))
    np.testing.assert_array_equal(axis, [[1.0, 0, 0], [1.0, 0, 0]])
    np.testing.assert_array_equal(angle, [0.0, 0.0])


def test_axis_angle_against_scipy(all_q):
    axis, angle = axis_angle_from_quaternion(all_q)
    rotvec = to_scipy(all_q).as_rotvec()
    theirs = Rotation.from_rotvec(axis * angle[:, None]).as_quat(scalar_first=True)
    assert quaternion_angle_between(theirs, all_q).max() <= 1e-14
    np.testing.assert_allclose(angle, np.linalg.norm(rotvec, axis=1), atol=1e-15)
    q = quaternion_from_axis_angle(axis, angle)
    assert quaternion_angle_between(q, all_q).max() <= ROUND_TRIP


def test_axis_angle_accepts_any_angle(rng):
    axes = random_unit_vectors(rng, 50)
    for angle in (-0.3, 4.0, 7.0, -10.0):
        q = quaternion_from_axis_angle(axes, np.full(50, angle))
        expected = Rotation.from_rotvec(axes * angle).as_quat(scalar_first=True)
        assert quaternion_angle_between(q, expected).max() <= 1e-14


def test_mrp_against_scipy_and_shadow_set(all_q, rng):
    mrp = mrp_from_quaternion(all_q)
    theirs = Rotation.from_mrp(mrp).as_quat(scalar_first=True)
    assert quaternion_angle_between(theirs, all_q).max() <= 1e-14
    assert quaternion_angle_between(quaternion_from_mrp(mrp), all_q).max() <= ROUND_TRIP
    # the shadow set p / -|p|^2 is the same rotation
    p = mrp_from_quaternion(all_q[:5000])
    p = p[np.linalg.norm(p, axis=1) > 1e-3]
    shadow = -p / np.einsum("ij,ij->i", p, p)[:, None]
    assert quaternion_angle_between(quaternion_from_mrp(shadow), quaternion_from_mrp(p)).max() <= 1e-14
    assert np.all(np.linalg.norm(mrp_from_quaternion(quaternion_from_mrp(shadow)), axis=1) <= 1 + 1e-15)


# --- half turns: one output per rotation --------------------------------------------------------

# Coordinate axes (either sign), axes with leading zeros, and a diagonal: the first non-zero rule's cases.
SPECIAL_AXES = unit_rows(
    np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, -1], [0, -0.6, 0.8], [0, 0.6, -0.8], [-1, 1, -1.0]])
)


def outputs(q: np.ndarray) -> dict[str, np.ndarray]:
    """The three encodings that have a sign to choose at a half turn, axis-angle as (x, y, z, angle) rows."""
    axis, angle = axis_angle_from_quaternion(q)
    return {
        "axis_angle": np.c_[axis, angle],
        "rotation_vector": rotation_vector_from_quaternion(q),
        "mrp": mrp_from_quaternion(q),
    }


def first_nonzero(v: np.ndarray) -> np.ndarray:
    """The first component of each row beyond the tolerance: the one whose sign the rule fixes."""
    return v[np.arange(len(v)), np.argmax(np.abs(v) > HALF_TURN_TOLERANCE, axis=1)]


def half_turns_every_way(axes: np.ndarray) -> dict[str, np.ndarray]:
    """Half turns about ``axes``, made through every 3D format and by composing and conjugating."""
    n = len(axes)
    half = quaternion_from_axis_angle(axes, np.full(n, np.pi))
    quarter = quaternion_from_axis_angle(axes, np.full(n, np.pi / 2))
    third = quaternion_from_axis_angle(axes, np.full(n, np.pi / 3))
    turn = core.random(n, 3, seed=3)
    conjugate_of = quaternion_from_axis_angle(core.apply(core.inverse(turn, 3), axes, 3), np.full(n, np.pi))
    made = {
        "axis_angle": half,
        "axis_angle deg": core.decode("axis_angle", {"axis": axes, "angle": np.full(n, 180.0)}, {"unit": "deg"}).hub,
        "rotation_vector": quaternion_from_rotation_vector(axes * np.pi),
        "rotation_vector deg": core.decode("rotation_vector", {"rotation_vector": axes * 180.0}, {"unit": "deg"}).hub,
        "matrix": core.decode("matrix", {"matrix": 2 * np.einsum("ni,nj->nij", axes, axes) - np.eye(3)}).hub,
        "mrp": quaternion_from_mrp(axes),
        "two quarter turns": core.compose([quarter, quarter], 3),
        "three thirds": core.compose([third, third, third], 3),
        # T H T^-1 with H about T^-1 axis
        "conjugated": core.compose([core.inverse(turn, 3), conjugate_of, turn], 3),
        "opposite vectors": core.from_two_vectors(axes, -axes),
    }
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # scipy's gimbal lock, on a few axes
        for sequence in ("ZYX", "XYZ", "ZXZ"):
            angles = Rotation.from_rotvec(axes * np.pi).as_euler(sequence, degrees=True)
            made[f"euler {sequence}"] = core.decode(
                "euler", {"angles": angles}, {"sequence": sequence, "frame": "intrinsic", "unit": "deg"}
            ).hub
    return made


def test_the_float_noise_of_a_half_turn_is_far_below_the_tolerance(rng):
    # HALF_TURN_TOLERANCE's premise: made any way, a half turn lands far inside it (at most 1.6e-15 rad measured).
    axes = np.concatenate([SPECIAL_AXES, random_unit_vectors(rng, 5000)])
    for how, q in half_turns_every_way(axes).items():
        assert 2 * np.abs(q[:, 0]).max() <= HALF_TURN_TOLERANCE / 50, how


def test_an_axis_and_its_negation_at_pi_give_one_output(rng):
    axes = np.concatenate([SPECIAL_AXES, random_unit_vectors(rng, 200)])
    for how, made in half_turns_every_way(axes).items():
        negated = half_turns_every_way(-axes)[how]
        ours, theirs = outputs(made), outputs(negated)
        for fmt in ours:
            # equal but for the few ulps the two ways of making it differ by, and no -0.0 (JSON writes "-0.0")
            np.testing.assert_allclose(ours[fmt], theirs[fmt], rtol=0, atol=4e-15, err_msg=f"{how} {fmt}")
            assert not np.any((ours[fmt] == 0) & np.signbit(ours[fmt])), (how, fmt)
            assert np.all(first_nonzero(ours[fmt][:, :3]) > 0), (how, fmt)
        assert np.all(ours["axis_angle"][:, 3] == np.pi), how
        if how != "opposite vectors":  # that one turns about an axis perpendicular to them
            np.testing.assert_allclose(np.abs(ours["axis_angle"][:, :3]), np.abs(axes), atol=1e-15)
        np.testing.assert_allclose(np.linalg.norm(ours["rotation_vector"], axis=1), np.pi, rtol=1e-15)
        np.testing.assert_allclose(np.linalg.norm(ours["mrp"], axis=1), 1, rtol=1e-15)


def test_q_and_minus_q_give_one_output(all_q):
    for fmt, value in outputs(all_q).items():
        np.testing.assert_array_equal(value, outputs(-all_q)[fmt], err_msg=fmt)


def test_near_a_half_turn_against_scipy_up_to_the_sign_rule(all_q, rng):
    # the hard cases hold half turns and turns 1e-15 and 1e-9 rad from one; add some at the tolerance's edge
    d = np.repeat([1e-14, 0.9 * HALF_TURN_TOLERANCE, 1.1 * HALF_TURN_TOLERANCE, 1e-12], 50)
    axes = random_unit_vectors(rng, len(d))
    q = np.concatenate([all_q, np.c_[np.sin(d / 2), np.cos(d / 2)[:, None] * axes]])
    theirs = {"rotation_vector": to_scipy(q).as_rotvec(), "mrp": to_scipy(q).as_mrp()}
    half = np.pi - np.linalg.norm(theirs["rotation_vector"], axis=1) <= HALF_TURN_TOLERANCE
    assert half.sum() > 100 and (~half).sum() > 100
    for fmt in theirs:
        ours = outputs(q)[fmt]
        np.testing.assert_allclose(ours[~half], theirs[fmt][~half], rtol=1e-14, atol=1e-15, err_msg=fmt)
        # a half turn: scipy keeps the sign its w had, ours is canonical; both the same rotation within the tolerance
        sign = np.where(np.einsum("ij,ij->i", ours[half], theirs[fmt][half]) < 0, -1.0, 1.0)[:, None]
        np.testing.assert_allclose(ours[half], sign * theirs[fmt][half], atol=2 * HALF_TURN_TOLERANCE, err_msg=fmt)
        assert np.all(first_nonzero(ours[half]) > 0), fmt


component = st.one_of(st.sampled_from([0.0, -0.0, 1.0, -1.0]), st.floats(-1, 1, allow_nan=False))
unit_axes = st.tuples(component, component, component).map(np.array).filter(lambda v: np.linalg.norm(v) > 1e-3)
# from pi: exact, subnormal, float noise, either side of the tolerance, and well beyond it
offsets = st.one_of(
    st.sampled_from([0.0, 5e-324, 1e-16, 1.6e-15, 5e-14, 0.99e-13, 1.01e-13, 3e-13, 1e-11, 1e-8]),
    st.floats(0, 1e-12),
)


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(axis=unit_axes, offset=offsets, side=st.sampled_from([1.0, -1.0]))
def test_round_trips_near_a_half_turn(axis, offset, side):
    """A turn of pi - offset about ``side * axis`` (w has the sign of ``side``): the output is the exact
    half turn with the canonical axis within the tolerance, the rotation itself beyond it, and round trips
    always stay within ROUND_TRIP."""
    axis = axis / np.linalg.norm(axis)
    q = np.array([np.r_[side * np.sin(offset / 2), np.cos(offset / 2) * axis]])
    axis_out, angle = axis_angle_from_quaternion(q)
    rotvec, mrp = rotation_vector_from_quaternion(q), mrp_from_quaternion(q)
    assert 0 <= angle[0] <= np.pi and np.linalg.norm(rotvec) <= np.pi * (1 + 2e-16)
    assert np.linalg.norm(mrp) <= 1 + 1e-15
    for back in (quaternion_from_axis_angle(axis_out, angle), quaternion_from_rotation_vector(rotvec)):
        assert quaternion_angle_between(back, q)[0] <= ROUND_TRIP
    assert quaternion_angle_between(quaternion_from_mrp(mrp), q)[0] <= ROUND_TRIP
    if offset <= 0.99 * HALF_TURN_TOLERANCE:
        assert angle[0] == np.pi
        assert first_nonzero(axis_out)[0] > 0 and first_nonzero(mrp)[0] > 0 and first_nonzero(rotvec)[0] > 0
        np.testing.assert_allclose(np.abs(axis_out[0]), np.abs(axis), atol=1e-15)
        # the same half turn about -axis gives the same output
        mirrored = np.array([np.r_[q[0, 0], -q[0, 1:]]])
        for fmt, value in outputs(mirrored).items():
            np.testing.assert_array_equal(value, outputs(q)[fmt], err_msg=fmt)
    elif offset >= 1.01 * HALF_TURN_TOLERANCE:
        # a rotation short of a half turn keeps its axis: about side * axis
        assert angle[0] == pytest.approx(np.pi - offset, abs=1e-15)
        np.testing.assert_allclose(axis_out[0], side * axis, atol=1e-15)


@pytest.mark.parametrize("kernels", ["c", "numpy"])
def test_equal_rotations_give_the_same_axis_bits(kernels: str, monkeypatch: pytest.MonkeyPatch) -> None:
    # q and -q, and zeros of either sign, are one rotation: the axis prints alike (no -0.0), as a rotation
    # vector's does, in a batch and alone (the scalar path).
    from core import _native

    monkeypatch.setattr(_native, "KERNELS", kernels)
    q = np.array([[-0.8, 0.0, 0.6, 0.0], [0.8, -0.0, -0.6, -0.0], [0.8, 0.0, -0.6, 0.0], [0.0, -0.0, 1.0, -0.0]])
    batch = core.encode(q, 3, "axis_angle").values["axis"]
    alone = np.array([core.encode(row[None], 3, "axis_angle").values["axis"][0] for row in q])
    for axes in (batch, alone):
        assert not np.signbit(axes[axes == 0]).any(), axes
        np.testing.assert_array_equal(axes[:3], [[0.0, -1.0, 0.0]] * 3)
