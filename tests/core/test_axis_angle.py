"""Axis-angle, rotation vectors and MRPs: small angles, half turns, ranges, against scipy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from core import (
    axis_angle_from_quaternion,
    mrp_from_quaternion,
    quaternion_from_axis_angle,
    quaternion_from_mrp,
    quaternion_from_rotation_vector,
    rotation_vector_from_quaternion,
)
from core_helpers import ROUND_TRIP, quaternion_angle_between, random_unit_vectors, to_scipy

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
