"""The quaternion hub: canonical sign, products, matrices, vector rotation, random, equality, mean."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import core
from core import (
    RotationError,
    canonical,
    components_from_quaternion,
    matrix_from_quaternion,
    quaternion_angle,
    quaternion_conjugate,
    quaternion_from_components,
    quaternion_mean,
    quaternion_multiply,
    quaternions_equal,
    rotate_vectors,
)
from core import random_quaternions as core_random
from core_helpers import quaternion_angle_between, random_quaternions, rodrigues, to_scipy


def is_canonical(q: np.ndarray) -> np.ndarray:
    """w > 0, or w == 0 and the first non-zero of x, y, z positive (written independently)."""
    out = []
    for row in q:
        nonzero = row[row != 0]
        out.append(nonzero.size > 0 and nonzero[0] > 0)
    return np.array(out)


def test_canonical_sign_including_w_zero(all_q):
    c = canonical(all_q)
    assert is_canonical(c).all()
    assert np.all((c == all_q).all(axis=1) | (c == -all_q).all(axis=1))


@pytest.mark.parametrize(
    ("q", "expected"),
    [
        ([0.0, -1.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]),
        ([0.0, 0.0, -1.0, 0.0], [0.0, 0.0, 1.0, 0.0]),
        ([0.0, 0.0, 0.0, -1.0], [0.0, 0.0, 0.0, 1.0]),
        ([0.0, 0.0, -0.6, 0.8], [0.0, 0.0, 0.6, -0.8]),
        ([0.0, 0.6, -0.8, 0.0], [0.0, 0.6, -0.8, 0.0]),
        ([-0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0]),
        ([-0.5, 0.5, -0.5, 0.5], [0.5, -0.5, 0.5, -0.5]),
    ],
)
def test_canonical_examples(q, expected):
    out = components_from_quaternion(np.array([q]))
    np.testing.assert_array_equal(out[0], expected)


def test_components_orders(random_q):
    wxyz = components_from_quaternion(random_q, order="wxyz")
    xyzw = components_from_quaternion(random_q, order="xyzw")
    np.testing.assert_array_equal(xyzw, wxyz[:, [1, 2, 3, 0]])
    back, defect, single = quaternion_from_components(xyzw, order="xyzw")
    assert not single and defect.max() < 1e-15
    np.testing.assert_allclose(back, wxyz, atol=3e-16)


def test_product_is_the_matrix_product_and_applies_q_first(random_q):
    p, q = random_q[:5000], random_q[5000:]
    pq = quaternion_multiply(p, q)
    np.testing.assert_allclose(
        matrix_from_quaternion(pq), matrix_from_quaternion(p) @ matrix_from_quaternion(q), atol=2e-15
    )
    expected = (to_scipy(p) * to_scipy(q)).as_quat(scalar_first=True)
    assert quaternion_angle_between(pq, expected).max() <= 1e-14


def test_product_broadcasts_a_single_rotation(random_q):
    p = random_q[:1]
    np.testing.assert_allclose(
        quaternion_multiply(p, random_q[1:50]), quaternion_multiply(np.repeat(p, 49, axis=0), random_q[1:50]), atol=0
    )
    np.testing.assert_allclose(
        quaternion_multiply(random_q[1:50], p), quaternion_multiply(random_q[1:50], np.repeat(p, 49, axis=0)), atol=0
    )


def test_hamilton_units():
    one, i, j, k = np.eye(4)
    for a, b, c in [(i, j, k), (j, k, i), (k, i, j)]:
        np.testing.assert_array_equal(quaternion_multiply(a[None], b[None])[0], c)
        np.testing.assert_array_equal(quaternion_multiply(b[None], a[None])[0], -c)
    np.testing.assert_array_equal(quaternion_multiply(i[None], i[None])[0], -one)


def test_conjugate_is_the_inverse(random_q):
    product = quaternion_multiply(quaternion_conjugate(random_q), random_q)
    assert quaternion_angle_between(product, np.array([[1.0, 0, 0, 0]])).max() <= 2e-15
    assert quaternion_conjugate(random_q) is not random_q


def test_matrix_is_a_rotation_with_the_right_convention(all_q):
    m = matrix_from_quaternion(all_q)
    np.testing.assert_allclose(m @ m.transpose(0, 2, 1), np.broadcast_to(np.eye(3), m.shape), atol=1e-15)
    np.testing.assert_allclose(np.linalg.det(m), 1, atol=1e-15)
    np.testing.assert_array_equal(matrix_from_quaternion(all_q, convention="row_vectors"), m.transpose(0, 2, 1))
    # q and -q give one matrix
    np.testing.assert_array_equal(matrix_from_quaternion(-all_q), m)
    # a quarter turn about z takes x to y for column vectors
    quarter = np.array([[np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)]])
    np.testing.assert_allclose(matrix_from_quaternion(quarter)[0] @ [1, 0, 0], [0, 1, 0], atol=3e-16)


def test_rotate_vectors_is_rodrigues(random_q, rng):
    axis, angle = core.axis_angle_from_quaternion(random_q)
    p = rng.standard_normal((random_q.shape[0], 3))
    np.testing.assert_allclose(rotate_vectors(random_q, p), rodrigues(axis, angle, p), atol=1e-14)
    np.testing.assert_allclose(rotate_vectors(random_q, p), to_scipy(random_q).apply(p), atol=1e-14)


def test_rotate_vectors_broadcasting(random_q, rng):
    p = rng.standard_normal((100, 3))
    one = random_q[:1]
    np.testing.assert_allclose(rotate_vectors(one, p), to_scipy(one).apply(p), atol=1e-14)
    np.testing.assert_allclose(rotate_vectors(random_q[:100], p[:1]), to_scipy(random_q[:100]).apply(p[0]), atol=1e-14)


def test_angle_accurate_near_zero_and_pi():
    for angle in (1e-12, 1e-8, 0.3, np.pi - 1e-9, np.pi):
        q = np.array([[np.cos(angle / 2), 0, np.sin(angle / 2), 0]])
        assert quaternion_angle(q)[0] == pytest.approx(angle, rel=1e-15, abs=1e-15)
        assert quaternion_angle(-q)[0] == pytest.approx(angle, rel=1e-15, abs=1e-15)


def test_random_is_seeded_unit_and_uniform():
    a = core_random(20000, seed=3)
    np.testing.assert_array_equal(a, core_random(20000, seed=3))
    assert not np.array_equal(a, core_random(20000, seed=4))
    np.testing.assert_allclose(np.linalg.norm(a, axis=1), 1, atol=1e-15)
    # uniform on SO(3): the rotation angle has density (1 - cos t) / pi, mean pi/2 + 2/pi
    angles = quaternion_angle(a)
    assert angles.mean() == pytest.approx(np.pi / 2 + 2 / np.pi, abs=0.02)
    # and the rotated x axis is uniform on the sphere: its mean is near zero
    assert np.abs(rotate_vectors(a, np.array([[1.0, 0, 0]])).mean(axis=0)).max() < 0.03


def test_equal_up_to_sign(random_q):
    assert quaternions_equal(random_q, -random_q).all()
    assert quaternions_equal(random_q, random_q + 1e-10).all()
    assert not quaternions_equal(random_q, np.roll(random_q, 1, axis=0)).any()


@pytest.mark.parametrize("weighted", [False, True])
def test_mean_equals_scipy(weighted, rng):
    for spread in (0.1, 1.0, 3.0):
        centre = to_scipy(random_quaternions(rng, 1))
        noise = Rotation.from_rotvec(rng.normal(scale=spread, size=(300, 3)))
        r = centre * noise
        q = r.as_quat(scalar_first=True) * rng.choice([-1.0, 1.0], size=(300, 1))  # signs must not matter
        weights = rng.uniform(0, 2, 300) if weighted else None
        ours = quaternion_mean(q, weights)
        assert ours.shape == (1, 4)
        theirs = r.mean(weights=weights).as_quat(scalar_first=True)
        assert quaternion_angle_between(ours, theirs).max() <= 1e-12


@pytest.mark.parametrize("order", ["wxyz", "xyzw"])
def test_one_quaternion_as_a_list_takes_the_float_path_to_the_rows_of_the_array_path(order: str) -> None:
    rng = np.random.default_rng(11)
    values = rng.normal(size=(200, 4))
    values /= np.linalg.norm(values, axis=1, keepdims=True)
    values[:100] *= 1 + rng.uniform(-1e-7, 1e-7, size=(100, 1))  # within the tolerance, projected
    for row in values:
        one, defect, single = quaternion_from_components(row.tolist(), order=order)
        many, many_defect, _ = quaternion_from_components(np.stack([row, row]), order=order)
        assert single and one.shape == (1, 4)
        # the norm's four squares may be summed in another order: a few units in the last place
        np.testing.assert_allclose(one[0], many[0], rtol=0, atol=4.5e-16)
        np.testing.assert_allclose(defect[0], many_defect[0], rtol=0, atol=4.5e-16)
    # ints are numbers; anything else, or a norm beyond the tolerance, takes the checked array path
    np.testing.assert_array_equal(
        quaternion_from_components([0, 0, 0, 1], order=order)[0],
        quaternion_from_components(np.array([0.0, 0, 0, 1]), order=order)[0],
    )
    with pytest.raises(RotationError, match=r"Expected a unit quaternion"):
        quaternion_from_components([2, 0, 0, 0], order=order)
    with pytest.raises(RotationError, match=r"non-zero quaternion"):
        quaternion_from_components([0, 0, 0, 0], order=order)
    assert quaternion_from_components([1e200, 0, 0, 0], order=order, normalize=True)[1][0] > 1
