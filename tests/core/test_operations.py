"""Operations on hubs: compose, inverse, apply, distance, mean, from_two_vectors, random, equal.

Algebraic properties run under hypothesis; the rest against scipy and closed forms.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

import core
from core_helpers import (
    perpendicular_unit,
    quaternion_angle_between,
    random_quaternions,
    random_unit_vectors,
    rodrigues,
    to_scipy,
    unit_rows,
)

PROPERTY = settings(max_examples=150, deadline=None, derandomize=True)  # reproducible in CI

finite = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
quaternion_batches = (
    st.integers(1, 8)
    .flatmap(lambda n: arrays(np.float64, (n, 4), elements=finite))
    .filter(lambda a: np.all(np.linalg.norm(a, axis=1) > 1e-3))
    .map(unit_rows)
)
vectors = arrays(np.float64, (3,), elements=st.floats(-100, 100, allow_nan=False)).filter(
    lambda v: np.linalg.norm(v) > 1e-3
)


def matrix(q):
    return core.matrix_from_quaternion(q)


# --- hypothesis: the algebra --------------------------------------------------------------------


@PROPERTY
@given(quaternion_batches, quaternion_batches)
def test_composition_is_the_matrix_product(a, b):
    n = min(len(a), len(b))
    a, b = a[:n], b[:n]
    composed = core.compose([a, b], 3)  # a first, then b
    np.testing.assert_allclose(matrix(composed), matrix(b) @ matrix(a), atol=1e-14)


@PROPERTY
@given(quaternion_batches, vectors)
def test_apply_is_rodrigues(q, p):
    axis, angle = core.axis_angle_from_quaternion(q)
    points = np.repeat(p[None], len(q), axis=0)
    expected = rodrigues(axis, angle, points)
    np.testing.assert_allclose(core.apply(q, p[None], 3), expected, atol=1e-12 * np.linalg.norm(p))
    np.testing.assert_allclose(core.apply(q, points, 3), expected, atol=1e-12 * np.linalg.norm(p))


@PROPERTY
@given(quaternion_batches)
def test_inverse_composes_to_the_identity(q):
    identity = np.array([[1.0, 0, 0, 0]])
    for pair in ([q, core.inverse(q, 3)], [core.inverse(q, 3), q]):
        assert quaternion_angle_between(core.compose(pair, 3), identity).max() <= 2e-15


@PROPERTY
@given(quaternion_batches)
def test_q_and_minus_q_are_equal(q):
    assert core.equal(q, -q, 3).all()
    assert np.all(core.distance(q, -q, 3) <= 1e-15)
    np.testing.assert_array_equal(matrix(q), matrix(-q))
    for fmt in ("quaternion", "rotation_vector", "mrp", "matrix"):
        a, b = core.encode(q, 3, fmt).values, core.encode(-q, 3, fmt).values
        for name in a:
            np.testing.assert_array_equal(a[name], b[name])


@PROPERTY
@given(quaternion_batches, quaternion_batches)
def test_distance_is_symmetric_and_in_range(a, b):
    n = min(len(a), len(b))
    ab, ba = core.distance(a[:n], b[:n], 3), core.distance(b[:n], a[:n], 3)
    np.testing.assert_allclose(ab, ba, atol=1e-15)
    assert np.all((ab >= 0) & (ab <= np.pi))
    np.testing.assert_allclose(ab, quaternion_angle_between(a[:n], b[:n]), atol=1e-14)


@PROPERTY
@given(vectors, vectors)
def test_from_two_vectors_maps_source_onto_target(u, v):
    q = core.from_two_vectors(u[None], v[None])
    mapped = core.apply(q, unit_rows(u[None]), 3)[0]
    np.testing.assert_allclose(mapped, unit_rows(v[None])[0], atol=1e-14)
    # the smallest rotation: its angle is the angle between the vectors
    angle = np.arctan2(np.linalg.norm(np.cross(u, v)), np.dot(u, v))
    assert core.quaternion_angle(q)[0] == pytest.approx(angle, abs=1e-14)


# --- compose ------------------------------------------------------------------------------------


def test_compose_applies_in_list_order_against_scipy(random_q):
    a, b, c = random_q[:1000], random_q[1000:2000], random_q[2000:3000]
    ours = core.compose([a, b, c], 3)
    theirs = (to_scipy(c) * to_scipy(b) * to_scipy(a)).as_quat(scalar_first=True)
    assert quaternion_angle_between(ours, theirs).max() <= 1e-14
    p = np.array([[1.0, 2.0, 3.0]])
    stepwise = core.apply(c, core.apply(b, core.apply(a, p, 3), 3), 3)
    np.testing.assert_allclose(core.apply(ours, p, 3), stepwise, atol=1e-13)


def test_compose_broadcasts_single_rotations(random_q):
    one, many = random_q[:1], random_q[1:101]
    ours = core.compose([one, many, one], 3)
    theirs = (to_scipy(one) * to_scipy(many) * to_scipy(one)).as_quat(scalar_first=True)
    assert ours.shape == (100, 4)
    assert quaternion_angle_between(ours, theirs).max() <= 1e-14
    assert core.compose([random_q[:7]], 3) is not None and core.compose([random_q[:7]], 3).shape == (7, 4)


def test_compose_refuses_mismatched_lengths(random_q):
    with pytest.raises(
        core.ShapeError,
        match=r"^Expected every member to hold one rotation or the same number N, "
        r"got lengths \[3, 1, 4\]",
    ):
        core.compose([random_q[:3], random_q[:1], random_q[:4]], 3)
    with pytest.raises(core.ShapeError, match="^Expected at least one rotation"):
        core.compose([], 3)


def test_compose_2d_adds_angles():
    a = core.complex_from_angle(np.array([0.3, -2.0]))
    b = core.complex_from_angle(np.array([0.5]))
    out = core.compose([a, b], 2)
    np.testing.assert_allclose(core.angle_from_complex(out), [0.8, -1.5], atol=1e-15)


# --- inverse, apply -----------------------------------------------------------------------------


def test_inverse_against_scipy(all_q):
    ours = core.inverse(all_q, 3)
    assert quaternion_angle_between(ours, to_scipy(all_q).inv().as_quat(scalar_first=True)).max() <= 1e-15
    z = core.complex_from_angle(np.array([0.4, -3.0]))
    np.testing.assert_allclose(core.angle_from_complex(core.inverse(z, 2)), [-0.4, 3.0], atol=1e-15)


@pytest.mark.parametrize(("n_rot", "n_vec"), [(1, 500), (500, 500), (500, 1), (1, 1)])
def test_apply_shapes_against_scipy(n_rot, n_vec, random_q, rng):
    q = random_q[:n_rot]
    p = rng.standard_normal((n_vec, 3))
    expected = to_scipy(q).apply(p if n_vec > 1 else p[0])
    ours = core.apply(q, p, 3)
    assert ours.shape == (max(n_rot, n_vec), 3)
    np.testing.assert_allclose(ours, np.atleast_2d(expected), atol=1e-14)


@pytest.mark.parametrize(("n_rot", "n_vec"), [(1, 4), (4, 4), (4, 1)])
@pytest.mark.parametrize("size", [1e300, 1.7e308])
def test_apply_to_vectors_near_the_float_limit_does_not_overflow(n_rot, n_vec, size, random_q, rng):
    # sums of such components overflow; the result is still representable, and ordinary rows stay exact
    q = random_q[:n_rot]
    p = rng.standard_normal((n_vec, 3))
    p[0] = [size, -size, size * 0.5] if size < 1e308 else [size, 0.0, 0.0]
    largest = np.abs(p).max(axis=1)[:, None]
    norm = largest * np.linalg.norm(p / largest, axis=1)[:, None]  # without overflow
    expected = np.atleast_2d(to_scipy(q).apply(p / norm if n_vec > 1 else (p / norm)[0]))
    ours = core.apply(q, p, 3)
    assert np.isfinite(ours).all()
    np.testing.assert_allclose(ours / norm, expected, atol=1e-15)
    z = core.complex_from_angle(np.linspace(0.3, 2.0, n_rot))
    flat = core.apply(z, p[:, :2], 2)
    assert np.isfinite(flat).all()
    np.testing.assert_allclose(flat / largest, core.apply(z, p[:, :2] / largest, 2), rtol=1e-15, atol=1e-15)


def test_apply_refuses_mismatched_lengths(random_q):
    with pytest.raises(core.ShapeError, match="^Expected `rotation` and `vectors` to hold the same number"):
        core.apply(random_q[:3], np.zeros((4, 3)), 3)


def test_apply_2d_rotates_counter_clockwise():
    z = core.complex_from_angle(np.array([np.pi / 2]))
    np.testing.assert_allclose(core.apply(z, np.array([[1.0, 0.0], [0.0, 2.0]]), 2), [[0, 1], [-2, 0]], atol=3e-16)


def test_check_vectors_validates_shape_and_finiteness():
    v, single = core.check_vectors([1.0, 2.0, 3.0], 3)
    assert single and v.shape == (1, 3)
    with pytest.raises(core.ShapeError, match=r"^Expected `vectors` to have shape \(2,\) or \(N, 2\), got \(3,\)"):
        core.check_vectors([1.0, 2.0, 3.0], 2)
    with pytest.raises(core.NonFiniteError, match="^Expected finite numbers in `vectors`"):
        core.check_vectors([[1.0, np.inf, 3.0]], 3)


# --- distance, equal ----------------------------------------------------------------------------


def test_distance_against_scipy_and_axes_1e_9_apart(random_q, rng):
    a, b = random_q[:5000], random_q[5000:]
    theirs = (to_scipy(a).inv() * to_scipy(b)).magnitude()
    np.testing.assert_allclose(core.distance(a, b, 3), theirs, atol=1e-14)
    axes = random_unit_vectors(rng, 100)
    near = unit_rows(axes + 1e-9 * perpendicular_unit(rng, axes))
    for angle in (0.5, 2.0, np.pi):
        p = Rotation.from_rotvec(axes * angle).as_quat(scalar_first=True)
        q = Rotation.from_rotvec(near * angle).as_quat(scalar_first=True)
        separation = np.arccos(np.clip(np.einsum("ij,ij->i", axes, near), -1, 1))
        separation = np.arctan2(np.linalg.norm(np.cross(axes, near), axis=1), np.einsum("ij,ij->i", axes, near))
        expected = 2 * np.arcsin(np.sin(angle / 2) * np.sin(separation))
        np.testing.assert_allclose(core.distance(p, q, 3), expected, rtol=1e-6, atol=1e-16)


def test_distance_2d():
    a = core.complex_from_angle(np.array([0.1, 3.0]))
    b = core.complex_from_angle(np.array([-0.2, -3.0]))
    np.testing.assert_allclose(core.distance(a, b, 2), [0.3, 2 * np.pi - 6.0], atol=1e-15)


def test_equal_tolerance(random_q):
    assert core.equal(random_q, random_q + 5e-10, 3).all()
    assert not core.equal(random_q, random_q + 5e-9, 3).any()
    assert core.equal(random_q, random_q + 5e-9, 3, atol=1e-8).all()
    z = core.complex_from_angle(np.array([0.3]))
    assert core.equal(z, z, 2).all() and not core.equal(z, -z, 2).any()  # 2D has no double cover


# --- mean ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("weighted", [False, True])
def test_mean_against_scipy(weighted, rng):
    r = Rotation.from_rotvec(rng.normal(scale=0.8, size=(1000, 3))) * to_scipy(random_quaternions(rng, 1))
    weights = rng.uniform(0, 3, 1000) if weighted else None
    ours = core.mean(r.as_quat(scalar_first=True), 3, weights)
    theirs = r.mean(weights=weights).as_quat(scalar_first=True)
    assert quaternion_angle_between(ours, theirs).max() <= 1e-12


def test_mean_is_never_a_mean_of_euler_angles():
    conv = {"sequence": "ZYX", "frame": "intrinsic", "unit": "deg"}
    q = core.decode("euler", {"angles": [[0.0, 90.0, 0.0], [90.0, 45.0, 90.0]]}, conv).hub
    mean = core.encode(core.mean(q, 3), 3, "euler", conv, single=True).values["angles"]
    np.testing.assert_allclose(mean, [90.0, 67.5, 90.0], atol=1e-9)


def test_mean_weights_validation(random_q):
    q = random_q[:3]
    with pytest.raises(core.ShapeError, match=r"^Expected one weight per rotation \(3\), got 2 weights"):
        core.mean(q, 3, [1.0, 2.0])
    for dimension, hub in ((3, q), (2, core.complex_from_angle(np.array([0.1, 0.2, 0.3])))):
        with pytest.raises(core.InvalidRotationError, match="^Expected non-negative weights, got -1$") as error:
            core.mean(hub, dimension, [1.0, -1.0, 2.0])
        assert (error.value.field, error.value.index) == ("weights", 1)
        with pytest.raises(
            core.InvalidRotationError, match="^Expected at least one positive weight, got all zero$"
        ) as error:
            core.mean(hub, dimension, [0.0, 0.0, 0.0])
        assert (error.value.field, error.value.index) == ("weights", None)
        for bad in (np.nan, np.inf, -np.inf):
            finite = rf"^Expected finite numbers in `weights`, got {bad}$"
            with pytest.raises(core.NonFiniteError, match=finite) as error:
                core.mean(hub, dimension, [1.0, 2.0, bad])
            assert (error.value.field, error.value.index) == ("weights", 2)
    # a zero weight drops a rotation
    dropped = core.mean(q, 3, [1.0, 0.0, 1.0])
    assert quaternion_angle_between(dropped, core.mean(q[[0, 2]], 3)).max() <= 1e-14


def test_mean_2d_is_the_normalised_sum():
    z = core.complex_from_angle(np.array([0.1, 0.3, 0.5]))
    np.testing.assert_allclose(core.angle_from_complex(core.mean(z, 2)), [0.3], atol=1e-15)
    w = core.mean(z, 2, [1.0, 0.0, 1.0])
    np.testing.assert_allclose(core.angle_from_complex(w), [0.3], atol=1e-15)


EPS = np.finfo(float).eps
IDENTITY_AND_QUARTER_TURN_X = np.array([[1.0, 0.0, 0.0, 0.0], [np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0]])
EIGHTH_TURN_X = np.array([[np.cos(np.pi / 8), np.sin(np.pi / 8), 0.0, 0.0]])  # 45 deg about x
EXTREME_WEIGHTS = [1.7e308, np.finfo(float).max, 1e300, 5e-324, 1e-320, 2.2250738585072014e-308]


@pytest.mark.parametrize("weight", EXTREME_WEIGHTS)
def test_mean_with_extreme_equal_weights_is_the_unweighted_mean(weight):
    """Regression: 1.7e308 weights overflowed K (mean: 180 deg about z), 5e-324 ones lost all precision
    (63.4 deg about x), and in 2D the subnormal sum normalised to the non-unit (1, 1)."""
    ours = core.mean(IDENTITY_AND_QUARTER_TURN_X, 3, [weight, weight])
    np.testing.assert_allclose(ours, EIGHTH_TURN_X, atol=2 * EPS)
    assert core.quaternion_angle(ours)[0] == pytest.approx(np.pi / 4, abs=1e-15)
    z = core.complex_from_angle(np.array([0.0, np.pi / 2]))
    flat = core.mean(z, 2, [weight, weight])
    np.testing.assert_allclose(flat, core.complex_from_angle(np.array([np.pi / 4])), atol=2 * EPS)
    assert abs(np.hypot(*flat[0]) - 1) <= 2 * EPS


@pytest.mark.parametrize("weight", EXTREME_WEIGHTS)
def test_mean_of_many_rotations_with_weights_whose_sum_overflows(weight, rng):
    q = random_quaternions(rng, 1000)
    near = (to_scipy(q[:1]) * Rotation.from_rotvec(rng.normal(scale=0.5, size=(1000, 3)))).as_quat(scalar_first=True)
    ours = core.mean(near, 3, np.full(1000, weight))
    assert quaternion_angle_between(ours, core.mean(near, 3)).max() <= 1e-15
    assert quaternion_angle_between(ours, to_scipy(near).mean().as_quat(scalar_first=True)).max() <= 1e-13
    z = core.complex_from_angle(rng.normal(scale=1.0, size=1000))
    np.testing.assert_allclose(core.mean(z, 2, np.full(1000, weight)), core.mean(z, 2), atol=2 * EPS)


def test_mean_weights_spanning_the_float_range():
    # 5e-324 / 1.7e308 underflows to 0: the tiny weight drops its rotation, as its ratio asks
    q = np.concatenate([IDENTITY_AND_QUARTER_TURN_X, [[0.0, 0.0, 0.0, 1.0]]])
    ours = core.mean(q, 3, [1.7e308, 1.7e308, 5e-324])
    np.testing.assert_allclose(ours, EIGHTH_TURN_X, atol=2 * EPS)
    ratio = core.mean(q, 3, [1e300, 3e300, 1e-300])
    theirs = to_scipy(q).mean(weights=[1.0, 3.0, 0.0]).as_quat(scalar_first=True)
    assert quaternion_angle_between(ratio, theirs).max() <= 1e-15


@pytest.mark.parametrize("seed", range(40))
def test_mean_of_random_weighted_batches_against_scipy(seed):
    """Clusters of every spread, weights with zeros, at scales from 1e-300 to 1e300; scipy sees the ratios."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 300))
    centre = to_scipy(random_quaternions(rng, 1))
    r = centre * Rotation.from_rotvec(rng.normal(scale=rng.uniform(0.01, 1.5), size=(n, 3)))
    q = r.as_quat(scalar_first=True) * rng.choice([-1.0, 1.0], size=(n, 1))  # signs must not matter
    ratios = rng.uniform(0, 1, n) * (rng.uniform(size=n) > 0.2)
    ratios[rng.integers(n)] = 1.0  # not all zero
    scale = 10.0 ** rng.uniform(-300, 300)
    ours = core.mean(q, 3, ratios * scale)
    assert ours.shape == (1, 4) and ours[0, 0] >= 0  # canonical
    assert abs(np.linalg.norm(ours) - 1) <= 2 * EPS
    theirs = r.mean(weights=ratios).as_quat(scalar_first=True)
    assert quaternion_angle_between(ours, theirs).max() <= 1e-12
    angles = rng.normal(scale=rng.uniform(0.01, 1.5), size=n) + rng.uniform(-np.pi, np.pi)
    flat = core.mean(core.complex_from_angle(angles), 2, ratios * scale)
    assert abs(np.hypot(*flat[0]) - 1) <= 2 * EPS
    expected = np.angle(np.sum(ratios * np.exp(1j * angles)))
    np.testing.assert_allclose(core.distance(flat, core.complex_from_angle(np.array([expected])), 2), 0, atol=1e-12)
    # 2D is the 3D mean of rotations about z
    as_3d = core.mean(core.quaternion_from_complex(core.complex_from_angle(angles)), 3, ratios * scale)
    np.testing.assert_allclose(core.complex_from_quaternion(as_3d), flat, atol=1e-12)


weight_lists = st.lists(st.one_of(st.just(0.0), st.floats(1e-3, 1.0)), min_size=1, max_size=8).filter(any)


@PROPERTY
@given(quaternion_batches, weight_lists, st.integers(-1000, 1000))
def test_mean_depends_only_on_the_weight_ratios(q, weights, exponent):
    """Scaling weights by a power of two is exact, and so must be the mean: bit for bit, or refused both times."""
    w = np.resize(np.asarray(weights), len(q))
    w[0] = w[0] if w.any() else 1.0  # resizing may cut off the positive ones
    for dimension, hub in ((3, q), (2, core.complex_from_angle(np.arctan2(q[:, 1], q[:, 0])))):
        try:
            expected = core.mean(hub, dimension, w)
        except core.InvalidRotationError:
            with pytest.raises(core.InvalidRotationError, match="^Expected rotations with a unique mean"):
                core.mean(hub, dimension, np.ldexp(w, exponent))
            continue
        np.testing.assert_array_equal(core.mean(hub, dimension, np.ldexp(w, exponent)), expected)
        assert abs(np.linalg.norm(expected) - 1) <= 2 * EPS
        assert expected[0, 0] >= 0 or dimension == 2


@pytest.mark.parametrize("seed", range(20))
def test_mean_of_uniformly_random_rotations_is_not_refused(seed):
    """The tolerance refuses only ties: even rotations spread over the whole space have a unique mean."""
    rng = np.random.default_rng(seed)
    for n in (2, 3, 10, 1000):
        weights = rng.uniform(0, 1, n) if seed % 2 else None
        q = core.random(n, 3, seed=seed)
        ours = core.mean(q, 3, weights)
        assert (
            quaternion_angle_between(ours, to_scipy(q).mean(weights=weights).as_quat(scalar_first=True)).max() <= 1e-9
        )
        core.mean(core.random(n, 2, seed=seed), 2, weights)
    core.mean(core.random(200_000, 3, seed=seed), 3)


HALF_TURN_Z = [0.0, 0.0, 0.0, 1.0]
NOT_UNIQUE_3D = {
    "identity and half turn about z": ([[1.0, 0, 0, 0], HALF_TURN_Z], None),
    "half turns about x and y": ([[0.0, 1, 0, 0], [0.0, 0, 1, 0]], [2.0, 2.0]),
    "identity and the three half turns": ([[1.0, 0, 0, 0], [0.0, 1, 0, 0], [0.0, 0, 1, 0], HALF_TURN_Z], None),
    "a quarter turn each way about x": (
        [[np.cos(np.pi / 4), np.sin(np.pi / 4), 0, 0], [np.cos(np.pi / 4), -np.sin(np.pi / 4), 0, 0]],
        [1.7e308, 1.7e308],
    ),
    "identity and half turn, subnormal weights": ([[1.0, 0, 0, 0], HALF_TURN_Z], [5e-324, 5e-324]),
    "equal weights, repeated": ([[1.0, 0, 0, 0]] * 3 + [HALF_TURN_Z] * 3, [1.0, 2.0, 3.0, 3.0, 2.0, 1.0]),
}


@pytest.mark.parametrize("case", NOT_UNIQUE_3D.values(), ids=NOT_UNIQUE_3D)
def test_mean_that_is_not_unique_is_refused_in_3d(case):
    """Regression: the identity and a half turn about z answered an arbitrary rotation about z."""
    q, weights = np.array(case[0]), case[1]
    with pytest.raises(
        core.InvalidRotationError,
        match=r"^Expected rotations with a unique mean, got the two largest "
        r"eigenvalues of sum w q q\^T \(.*\) equal within "
        r"[0-9.e-]+ \(MEAN_RESOLUTION \* N \* sum w\)$",
    ) as error:
        core.mean(q * np.array([[1.0], [-1.0]] * (len(q) // 2)), 3, weights)  # signs must not matter
    assert (error.value.field, error.value.index) == ("rotation", None)


@pytest.mark.parametrize(
    "fmt, values, conventions",
    [
        ("axis_angle", {"axis": [[0, 0, 1], [0, 0, 1]], "angle": [0, 180]}, {"unit": "deg"}),
        ("rotation_vector", {"rotation_vector": [[0, 0, 0], [0, 0, np.pi]]}, {}),
        ("matrix", {"matrix": [np.eye(3), np.diag([-1.0, -1.0, 1.0])]}, {}),
        ("euler", {"angles": [[0, 0, 0], [180, 0, 0]]}, {"sequence": "ZYX", "frame": "intrinsic", "unit": "deg"}),
    ],
)
def test_mean_of_decoded_half_turns_is_refused(fmt, values, conventions):
    """Decoded half turns carry cos(pi/2) = 6e-17: a tie up to rounding is a tie."""
    hub = core.decode(fmt, values, conventions).hub
    with pytest.raises(core.InvalidRotationError, match="^Expected rotations with a unique mean"):
        core.mean(hub, 3)


NOT_UNIQUE_2D = {
    "0 and pi": ([0.0, np.pi], None),
    "pi/2 and -pi/2, weighted": ([np.pi / 2, -np.pi / 2], [3.0, 3.0]),
    "three thirds": ([0.0, 2 * np.pi / 3, -2 * np.pi / 3], None),
    "0 and pi, 1.7e308 weights": ([0.0, np.pi], [1.7e308, 1.7e308]),
    "0 and pi, subnormal weights": ([0.0, np.pi], [5e-324, 5e-324]),
    "0.1 and 0.1 + pi": ([0.1, 0.1 + np.pi], None),
}


@pytest.mark.parametrize("case", NOT_UNIQUE_2D.values(), ids=NOT_UNIQUE_2D)
def test_mean_that_is_not_unique_is_refused_in_2d(case):
    z = core.complex_from_angle(np.array(case[0]))
    with pytest.raises(
        core.InvalidRotationError,
        match=r"^Expected rotations with a unique mean, got a weighted sum of complex numbers of length "
        r"[0-9.e-]+ \(weights scaled to a largest of 1, summing to [0-9.]+\), within [0-9.e-]+ "
        r"of zero \(MEAN_RESOLUTION \* N \* sum w\): they cancel out$",
    ) as error:
        core.mean(z, 2, case[1])
    assert (error.value.field, error.value.index) == ("rotation", None)


@pytest.mark.parametrize("tilt", [1e-9, 1e-6, 1e-3])
def test_mean_next_to_a_tie_is_answered(tilt):
    """Ties are refused, but weights 1 and 1 + tilt are no tie: the heavier rotation is the mean."""
    q = np.array([[1.0, 0, 0, 0], HALF_TURN_Z])
    np.testing.assert_allclose(core.mean(q, 3, [1.0, 1.0 + tilt]), [HALF_TURN_Z], atol=1e-15)
    np.testing.assert_allclose(core.mean(q, 3, [1.0 + tilt, 1.0]), [[1.0, 0, 0, 0]], atol=1e-15)
    z = core.complex_from_angle(np.array([0.3, 0.3 + np.pi]))
    np.testing.assert_allclose(
        core.mean(z, 2, [1.0, 1.0 + tilt]), core.complex_from_angle(np.array([0.3 + np.pi])), atol=1e-15 / tilt
    )
    np.testing.assert_allclose(core.mean(z, 2, [1.0 + tilt, 1.0]), z[:1], atol=1e-15 / tilt)


# --- from_two_vectors ---------------------------------------------------------------------------


@pytest.mark.parametrize("offset", [1.0, 1e-3, 1e-9, 1e-12, 1e-15, 0.0])
@pytest.mark.parametrize("antiparallel", [False, True])
def test_from_two_vectors_near_parallel_and_antiparallel(offset, antiparallel, rng):
    """Regression: near antiparallel, w = u . h carried the norm error of u and v
    (5e-7 rad off at 1e-9 from antiparallel, 0.5 rad at 1e-15, any angle at 0)."""
    u = random_unit_vectors(rng, 2000) * rng.uniform(0.1, 10, (2000, 1))
    un = unit_rows(u)
    p = perpendicular_unit(rng, un)
    base = -un if antiparallel else un
    v = (np.cos(offset) * base + np.sin(offset) * p) * rng.uniform(0.1, 10, (2000, 1))
    vn = unit_rows(v)
    q = core.from_two_vectors(u, v)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1, atol=1e-15)
    mapped = core.apply(q, un, 3)
    assert np.linalg.norm(mapped - vn, axis=1).max() <= 2e-15
    angle = np.arctan2(np.linalg.norm(np.cross(un, vn), axis=1), np.einsum("ij,ij->i", un, vn))
    np.testing.assert_allclose(core.quaternion_angle(q), angle, atol=2e-15)
    # the rotation axis is perpendicular to both (the smallest rotation); sin(angle/2) scales it
    for w in (un, vn):
        assert np.abs(np.einsum("ij,ij->i", q[:, 1:], w)).max() <= 1e-15


def test_from_two_vectors_exactly_antiparallel_uses_the_documented_axis():
    u = np.array([[1.0, 2.0, 0.5], [0.0, 0.0, 3.0], [1.0, 0.0, 0.0]])
    q = core.from_two_vectors(u, -2 * u)
    assert np.all(q[:, 0] == 0)
    un = unit_rows(u)
    smallest = np.eye(3)[np.argmin(np.abs(un), axis=1)]
    expected = unit_rows(np.cross(un, smallest))
    np.testing.assert_allclose(q[:, 1:], expected, atol=1e-16)
    np.testing.assert_allclose(core.apply(q, un, 3), -un, atol=1e-15)


@pytest.mark.parametrize("scale", [-3.0, -0.1, -7.3, -1.0])
def test_from_two_vectors_antiparallel_up_to_rounding_is_a_half_turn(scale, rng):
    """Regression (found by hypothesis): (1, 1, 1) and (-3, -3, -3) normalise to vectors an ulp apart
    along their own direction, so u x h is exactly zero; that read as the identity."""
    u = np.concatenate([[[1.0, 1.0, 1.0], [1.0, 2.0, 3.0], [0.3, -0.3, 0.3]], rng.standard_normal((500, 3))])
    q = core.from_two_vectors(u, scale * u)
    # and a target off antiparallel by subnormal amounts (found by hypothesis: |u x h| underflowed to 0)
    tiny = core.from_two_vectors(np.array([[0.0, 0, 1]]), np.array([[2.2250738585e-311, 2.2250738585e-311, -1.0]]))
    np.testing.assert_allclose(core.apply(tiny, np.array([[0.0, 0, 1]]), 3), [[0.0, 0, -1]], atol=1e-15)
    np.testing.assert_allclose(core.quaternion_angle(q), np.pi, atol=1e-15)
    un = unit_rows(u)
    np.testing.assert_allclose(core.apply(q, un, 3), -un, atol=1e-15)


def test_from_two_vectors_against_scipy_align_vectors(rng):
    u, v = random_unit_vectors(rng, 20), random_unit_vectors(rng, 20)
    for a, b in zip(u, v, strict=True):
        theirs, _ = Rotation.align_vectors(b[None], a[None])
        ours = core.from_two_vectors(a[None], b[None])
        assert quaternion_angle_between(ours, theirs.as_quat(scalar_first=True)).max() <= 1e-14


def test_from_two_vectors_broadcasts_and_2d(rng):
    u = np.array([[1.0, 0.0, 0.0]])
    v = random_unit_vectors(rng, 30)
    q = core.from_two_vectors(u, v)
    np.testing.assert_allclose(core.apply(q, u, 3), v, atol=1e-15)
    z = core.from_two_vectors(np.array([[2.0, 0.0]]), np.array([[0.0, 3.0], [-1.0, 0.0], [1.0, 1.0]]))
    np.testing.assert_allclose(core.angle_from_complex(z), [np.pi / 2, np.pi, np.pi / 4], atol=1e-15)


def test_from_two_vectors_refuses_zero_and_mixed_dimensions():
    with pytest.raises(core.InvalidRotationError, match=r"^Expected a non-zero `target` vector, got \|target\| = 0"):
        core.from_two_vectors(np.array([[1.0, 0, 0], [0, 1.0, 0]]), np.array([[1.0, 0, 0], [0, 0, 0]]))
    with pytest.raises(core.DimensionError, match="^Expected `source` and `target` of one dimension, got 3 and 2"):
        core.from_two_vectors(np.array([[1.0, 0, 0]]), np.array([[1.0, 0]]))


# --- random -------------------------------------------------------------------------------------


def test_random_is_seeded_and_unit():
    a = core.random(1000, 3, seed=5)
    np.testing.assert_array_equal(a, core.random(1000, 3, seed=5))
    np.testing.assert_allclose(np.linalg.norm(a, axis=1), 1, atol=1e-15)
    z = core.random(1000, 2, seed=5)
    np.testing.assert_array_equal(z, core.random(1000, 2, seed=5))
    np.testing.assert_allclose(np.linalg.norm(z, axis=1), 1, atol=1e-15)
    assert abs(core.angle_from_complex(z).mean()) < 0.2
    with pytest.raises(core.ShapeError, match="^Expected a count of at least 1, got 0"):
        core.random(0, 3)
    with pytest.raises(core.DimensionError, match="^Expected a dimension of 2 or 3, got 4"):
        core.random(3, 4)


def test_hub_width():
    assert core.hub_width(3) == 4 and core.hub_width(2) == 2


def test_batches_spanning_several_blocks_broadcast_like_single_blocks(rng):
    """The kernels run over blocks of core BLOCK_ROWS rows; a batch of 2 blocks + 3 rows, against scipy."""
    n = 2 * core._arrays.BLOCK_ROWS + 3
    q = random_quaternions(rng, n)
    one = random_quaternions(rng, 1)
    vectors = rng.standard_normal((n, 3))
    r, r1 = to_scipy(q), to_scipy(one)
    assert quaternion_angle_between(core.compose([one, q], 3), (r * r1).as_quat(scalar_first=True)).max() <= 1e-14
    assert quaternion_angle_between(core.compose([q, one], 3), (r1 * r).as_quat(scalar_first=True)).max() <= 1e-14
    np.testing.assert_allclose(core.apply(q, vectors, 3), r.apply(vectors), atol=1e-14)
    np.testing.assert_allclose(core.apply(one, vectors, 3), r1.apply(vectors), atol=1e-14)
    np.testing.assert_allclose(core.apply(q, vectors[:1], 3), r.apply(vectors[0]), atol=1e-14)
    np.testing.assert_array_equal(core.inverse(q, 3), q * [1.0, -1.0, -1.0, -1.0])
    np.testing.assert_allclose(core.matrix_from_quaternion(q), r.as_matrix(), atol=1e-15)
    np.testing.assert_allclose(
        core.components_from_quaternion(q, order="xyzw"), r.as_quat(canonical=True), atol=4.5e-16
    )


def test_a_long_run_of_one_rotation_members_composes_as_the_product_in_order() -> None:
    # Runs of 16 or more one-rotation members are multiplied in pairs, level by level: the product in list order
    # (rotations[0] first), within rounding of the one-by-one product, batches among them broadcasting.
    rng = np.random.default_rng(8)
    members = [core.random(1, 3, int(seed)) for seed in rng.integers(0, 2**31, 1000)]
    members[400] = core.random(4, 3, 5)
    members[401] = core.random(1, 3, 6)
    expected = members[0]
    for member in members[1:]:
        expected = core.compose([expected, member], 3)  # two members: no folding
    got = core.compose(members, 3)
    assert got.shape == (4, 4)
    assert core.distance(got, expected, 3).max() < 1e-13
    angles = rng.uniform(-np.pi, np.pi, 40)
    planar = core.compose([core.complex_from_angle(a[None]) for a in angles], 2)
    assert abs(np.angle(planar[0] @ [1, 1j]) - np.angle(np.exp(1j * angles.sum()))) < 1e-13
