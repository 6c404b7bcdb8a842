"""Tests of core.interpolate: every method against its definition, scipy, and the source talk's examples."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation, RotationSpline, Slerp

from core._codec import FORMATS, lerp_values
from core._errors import InterpolationError, RotationError
from core._planar import complex_distance, complex_from_angle, quaternion_from_complex
from core._quaternion import quaternion_conjugate, quaternion_distance, quaternion_multiply, random_quaternions
from core.interpolate import (
    BEZIER_MAX_KEYFRAMES,
    BLOW_PUBLISHED,
    HUB_METHODS,
    METHODS,
    blow_coefficient,
    make_interpolator,
    quaternion_exp,
    quaternion_log,
    slerp_rows,
)
from core.interpolate._spline_solver import (
    _acceleration_nonlinear_term,
    _BlockTridiagonal,
    _rate_to_rotvec_dot,
    _rotvec_dot_to_rate,
)

LERP_FORMATS = tuple(FORMATS)
SEED = 20240613


def keyframes(count: int, seed: int, *, dimension: int = 3, spread: float = 1.0):
    """Uneven increasing times and random keys (3D: uniform quaternions; 2D: angles with steps up to 3 rad)."""
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.2, 2.0, count)) - 1.0
    if dimension == 3:
        if spread < 1.0:  # small steps: exponentials of a random walk, neighbours about `spread` rad apart
            return times, quaternion_exp(np.cumsum(rng.normal(size=(count, 3)) * spread / 4, axis=0))
        return times, random_quaternions(count, seed)
    return times, complex_from_angle(np.cumsum(rng.uniform(-3.0, 3.0, count)))


def distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return complex_distance(a, b) if a.shape[1] == 2 else quaternion_distance(a, b)


def samples_between(times: np.ndarray, count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.concatenate([np.sort(rng.uniform(times[0], times[-1], count)), times])


def scipy_rotations(q: np.ndarray) -> Rotation:
    return Rotation.from_quat(q, scalar_first=True)


def consistent_signs(keys: np.ndarray) -> np.ndarray:
    """Quaternion keys with the signs that make every consecutive dot product non-negative."""
    signs = np.concatenate([[1.0], np.cumprod(np.where(np.einsum("ij,ij->i", keys[1:], keys[:-1]) < 0, -1.0, 1.0))])
    return keys * signs[:, None]


def angular_velocity(interpolator, t: float, side: int, dimension: int) -> np.ndarray:
    """One-sided body angular velocity at ``t`` (side -1: from before, +1: from after), Richardson-extrapolated."""

    def estimate(h):
        near, far = interpolator(np.array([t, t + side * h]))
        if dimension == 2:
            turn = np.array([np.arctan2(near[0] * far[1] - near[1] * far[0], near @ far)])
        else:
            turn = 2 * quaternion_log(quaternion_multiply(quaternion_conjugate(near[None]), far[None]))[0]
        return turn / (side * h)

    return 2 * estimate(1e-5) - estimate(2e-5)


# --- the catalogue --------------------------------------------------------------------------------------------


def test_methods_list_every_method_of_the_issue():
    assert METHODS == ("slerp", "nlerp", "nlerp_blow", "lerp", "squad", "spline", "bezier")
    assert "lerp" not in HUB_METHODS and set(HUB_METHODS) | {"lerp"} == set(METHODS)


# --- properties shared by every method --------------------------------------------------------------------------


@pytest.mark.parametrize("dimension", [2, 3])
@pytest.mark.parametrize("method", HUB_METHODS)
def test_every_method_passes_through_its_keys_and_returns_unit_rows(method, dimension):
    times, keys = keyframes(6, SEED, dimension=dimension)
    interpolator = make_interpolator(method, times, keys, dimension=dimension)
    at_keys = interpolator(times)
    error = distance(at_keys, keys)
    if method == "bezier":
        assert error[[0, -1]].max() < 1e-13
        assert error[1:-1].min() > 1e-3  # an inner control point is not on the curve
    else:
        assert error.max() < 1e-13
    out = interpolator(samples_between(times, 400, SEED))
    assert out.shape == (406, keys.shape[1])
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1, atol=1e-14)


@pytest.mark.parametrize("method", HUB_METHODS)
def test_shortest_path_ignores_signs_and_direct_keeps_them(method):
    times, keys = keyframes(4, SEED + 1)
    keys = consistent_signs(keys)
    flipped = keys * np.array([1, -1, 1, 1])[:, None]  # key 1 now has negative dots with both neighbours
    t = samples_between(times, 200, SEED)

    reference = make_interpolator(method, times, keys, dimension=3, path="shortest")(t)
    shortest = make_interpolator(method, times, flipped, dimension=3, path="shortest")(t)
    assert distance(reference, shortest).max() < 1e-12
    same_signs = make_interpolator(method, times, keys, dimension=3, path="direct")(t)
    assert distance(reference, same_signs).max() < 1e-12
    direct = make_interpolator(method, times, flipped, dimension=3, path="direct")(t)
    assert distance(reference, direct).max() > 0.5  # the long way round
    through = [0, 3] if method == "bezier" else [0, 1, 2, 3]
    assert distance(direct[-4:], keys)[through].max() < 1e-12  # and still through the keys


@pytest.mark.parametrize("method", HUB_METHODS)
def test_2d_has_no_double_cover_so_both_paths_agree(method):
    times, keys = keyframes(5, SEED, dimension=2)
    t = samples_between(times, 100, SEED)
    np.testing.assert_array_equal(
        make_interpolator(method, times, keys, dimension=2, path="direct")(t),
        make_interpolator(method, times, keys, dimension=2, path="shortest")(t),
    )


@pytest.mark.parametrize("method", ["slerp", "squad", "spline", "bezier"])
def test_2d_equals_3d_about_z(method):
    times, keys = keyframes(7, SEED + 2, dimension=2)
    t = samples_between(times, 300, SEED)
    planar = make_interpolator(method, times, keys, dimension=2)(t)
    spatial = make_interpolator(method, times, quaternion_from_complex(keys), dimension=3)(t)
    assert quaternion_distance(quaternion_from_complex(planar), spatial).max() < 1e-12


@settings(max_examples=25, deadline=None, derandomize=True)
@given(
    count=st.integers(2, 9),
    seed=st.integers(0, 2**32 - 1),
    dimension=st.sampled_from([2, 3]),
    method=st.sampled_from(HUB_METHODS),
)
def test_any_keys_give_finite_unit_rotations(count, seed, dimension, method):
    times, keys = keyframes(count, seed, dimension=dimension)  # 2D steps are below 3 rad: nlerp is defined
    out = make_interpolator(method, times, keys, dimension=dimension)(np.linspace(times[0], times[-1], 50))
    assert np.isfinite(out).all()
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1, atol=1e-13)


def test_empty_and_scalar_sample_times():
    times, keys = keyframes(3, SEED)
    interpolator = make_interpolator("slerp", times, keys, dimension=3)
    assert interpolator([]).shape == (0, 4)
    assert interpolator(times[1]).shape == (1, 4)
    assert "method='slerp'" in repr(interpolator) and "keyframes=3" in repr(interpolator)


# --- slerp ------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("count", [2, 3, 8, 40])
def test_slerp_matches_scipy(count):
    times, keys = keyframes(count, SEED + count)
    t = samples_between(times, 2000, SEED)
    ours = make_interpolator("slerp", times, keys, dimension=3)(t)
    theirs = Slerp(times, scipy_rotations(keys))(t).as_quat(scalar_first=True)
    assert quaternion_distance(ours, theirs).max() < 1e-12


def test_slerp_has_constant_speed_within_a_segment():
    times, keys = np.array([0.0, 2.0]), random_quaternions(2, SEED)
    out = make_interpolator("slerp", times, keys, dimension=3)(np.linspace(0, 2, 9))
    steps = quaternion_distance(out[:-1], out[1:])
    np.testing.assert_allclose(steps, quaternion_distance(keys[:1], keys[1:])[0] / 8, rtol=1e-12)


def test_slerp_of_keys_1e_12_apart_is_finite_and_exact():
    half = 0.5e-12  # a rotation by 1e-12 rad about x
    keys = np.array([[1.0, 0, 0, 0], [np.cos(half), np.sin(half), 0, 0]])
    t = np.linspace(0, 1, 11)
    out = make_interpolator("slerp", [0, 1], keys, dimension=3)(t)
    assert np.isfinite(out).all()
    np.testing.assert_allclose(out[:, 1], np.sin(t * half), rtol=1e-14, atol=0)
    np.testing.assert_array_equal(out[:, 0], 1.0)
    theirs = Slerp([0, 1], scipy_rotations(keys))(t).as_quat(scalar_first=True)
    assert quaternion_distance(out, theirs).max() < 1e-20


def test_slerp_of_identical_keys_stays_there():
    keys = np.repeat(random_quaternions(1, SEED), 2, axis=0)
    out = make_interpolator("slerp", [0, 1], keys, dimension=3)(np.linspace(0, 1, 5))
    np.testing.assert_array_equal(out, np.repeat(keys[:1], 5, axis=0))


def test_slerp_of_keys_180_degrees_apart():
    keys = np.array([[1.0, 0, 0, 0], [0.0, 0, 0.6, 0.8]])  # a half turn about (0, 0.6, 0.8)
    t = np.linspace(0, 1, 5)
    out = make_interpolator("slerp", [0, 1], keys, dimension=3)(t)
    np.testing.assert_allclose(quaternion_distance(np.repeat(keys[:1], 5, axis=0), out), np.pi * t, atol=1e-15)
    np.testing.assert_allclose(out[2], [np.sqrt(0.5), 0, 0.6 * np.sqrt(0.5), 0.8 * np.sqrt(0.5)], atol=1e-16)


def test_slerp_2d_turns_by_the_wrapped_difference():
    keys = complex_from_angle(np.deg2rad([170.0, -170.0, 10.0, 190.0]))
    out = make_interpolator("slerp", [0, 1, 2, 3], keys, dimension=2)(np.array([0.5, 1.5, 2.5]))
    # 170 -> 190 (through 180), -170 -> 10 (counter-clockwise, 180 degrees: the tie goes counter-clockwise)
    # 10 -> 190 = -170: exactly 180 degrees again, counter-clockwise
    # compared on the circle: at exactly 180 degrees, +-180 is the last bit of libm's sine (CPU-dependent)
    difference = np.angle((out[:, 0] + 1j * out[:, 1]) * np.exp(-1j * np.deg2rad([180.0, -80.0, 100.0])))
    np.testing.assert_allclose(difference, 0.0, atol=1e-12)


def test_slerp_rows_and_exp_log_primitives():
    p, q = random_quaternions(50, SEED), random_quaternions(50, SEED + 1)
    f = np.random.default_rng(SEED).uniform(0, 1, 50)
    out = slerp_rows(p, q, f)

    def four_d_angle(a, b):
        return 2 * np.arctan2(np.linalg.norm(b - a, axis=1), np.linalg.norm(b + a, axis=1))

    # on the direct great circle, no sign flipped: f and 1 - f of the way
    np.testing.assert_allclose(four_d_angle(p, out), f * four_d_angle(p, q), atol=1e-14)
    np.testing.assert_allclose(four_d_angle(out, q), (1 - f) * four_d_angle(p, q), atol=1e-14)
    np.testing.assert_allclose(quaternion_exp(quaternion_log(p)), p, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(quaternion_log(p), axis=1), four_d_angle(np.array([[1.0, 0, 0, 0]]), p))
    np.testing.assert_array_equal(quaternion_exp(np.zeros((1, 3))), [[1.0, 0, 0, 0]])


def test_primitives_take_zero_rows():
    assert quaternion_log(np.empty((0, 4))).shape == (0, 3)
    assert quaternion_exp(np.empty((0, 3))).shape == (0, 4)
    assert slerp_rows(np.empty((0, 4)), np.empty((0, 4)), np.empty(0)).shape == (0, 4)
    assert lerp_values("spinor_2d", [[1.0, 0.0], [0.0, 1.0]], [0, 1], []).shape == (0, 2)


# --- nlerp and nlerp_blow -----------------------------------------------------------------------------------------


def test_nlerp_is_the_normalised_lerp():
    times, keys = keyframes(4, SEED)
    t = samples_between(times, 100, SEED)
    out = make_interpolator("nlerp", times, keys, dimension=3)(t)
    flipped = keys * np.concatenate([[1.0], np.cumprod(np.sign(np.einsum("ij,ij->i", keys[1:], keys[:-1])))])[:, None]
    i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, 2)
    f = ((t - times[i]) / (times[i + 1] - times[i]))[:, None]
    lerp = (1 - f) * flipped[i] + f * flipped[i + 1]
    np.testing.assert_allclose(out, lerp / np.linalg.norm(lerp, axis=1, keepdims=True), atol=1e-15)


def test_nlerp_2d_refuses_keys_180_degrees_apart_naming_the_time():
    keys = complex_from_angle(np.deg2rad([10.0, 100.0, 280.0]))
    with pytest.raises(
        InterpolationError,
        match=re.escape(
            "Expected consecutive keyframes less than 180 degrees apart for nlerp in 2D, got keyframes 1 and 2 "
            "180 degrees apart: the lerp passes through zero at t = 3"
        ),
    ) as caught:
        make_interpolator("nlerp", [0, 2, 4], keys, dimension=2)
    assert (caught.value.field, caught.value.index) == ("keyframes", 2)
    with pytest.raises(InterpolationError, match="passes through zero at t = 0.5"):
        make_interpolator("nlerp_blow", [0, 1], complex_from_angle(np.deg2rad([-90.0, 90.0])), dimension=2)
    # 179.9 degrees is fine, and passes through the midpoint direction
    out = make_interpolator("nlerp", [0, 1], complex_from_angle(np.deg2rad([0.0, 179.9])), dimension=2)([0.5])
    np.testing.assert_allclose(np.rad2deg(np.arctan2(out[0, 1], out[0, 0])), 89.95, atol=1e-9)


def test_nlerp_direct_refuses_opposite_quaternions_and_slerp_too():
    q = random_quaternions(1, SEED)
    keys = np.concatenate([q, -q])
    make_interpolator("nlerp", [0, 1], keys, dimension=3)  # shortest: the same rotation, no turn
    with pytest.raises(InterpolationError, match="q and -q at keyframes 0 and 1: the lerp passes through zero"):
        make_interpolator("nlerp", [0, 1], keys, dimension=3, path="direct")
    for method in ("slerp", "squad", "spline", "bezier"):
        with pytest.raises(InterpolationError, match="a full turn about an undefined axis"):
            make_interpolator(method, [0, 1], keys, dimension=3, path="direct")


def nlerp_errors(method: str, degrees: np.ndarray, samples: int = 401) -> np.ndarray:
    """Worst angle (rad) between ``method`` and slerp per rotation angle between two 3D keys."""
    axis = np.array([2.0, -1.0, 2.0]) / 3
    t = np.linspace(0, 1, samples)
    worst = np.empty(degrees.shape)
    for n, angle in enumerate(np.deg2rad(degrees)):  # test set-up: one interpolator per angle
        keys = np.array([[1.0, 0, 0, 0], [np.cos(angle / 2), *(np.sin(angle / 2) * axis)]])
        got = make_interpolator(method, [0, 1], keys, dimension=3)(t)
        worst[n] = quaternion_distance(got, make_interpolator("slerp", [0, 1], keys, dimension=3)(t)).max()
    return worst


def test_nlerp_blow_meets_its_targets_on_a_grid():
    degrees = np.concatenate([[1e-3, 0.01, 0.1], np.linspace(0.5, 180, 360)])
    ours = nlerp_errors("nlerp_blow", degrees)
    plain = nlerp_errors("nlerp", degrees)
    assert ours[degrees <= 90].max() <= 3e-4
    assert ours[degrees <= 30].max() <= 1e-6
    assert np.all(ours <= plain + 1e-15)  # never worse than nlerp
    assert ours[degrees == 90][0] == pytest.approx(2.21e-4, rel=0.01)  # the documented figure


def test_blows_published_constants_miss_the_targets_that_ours_meet():
    # the same cubic with Blow's k (analytic error along the great circle), to show the test above can fail
    s = np.linspace(0, 1, 401)
    attenuation, slope = BLOW_PUBLISHED

    def error(degrees, k):
        alpha = np.deg2rad(degrees) / 2
        corrected = s + k * s * (s - 1) * (2 * s - 1)
        return (
            2
            * np.abs(np.arctan2(corrected * np.sin(alpha), 1 - corrected + corrected * np.cos(alpha)) - s * alpha).max()
        )

    blow_10 = error(10.0, slope * (1 - attenuation * np.cos(np.deg2rad(5))) ** 2)
    assert blow_10 > error(10.0, 0.0) > 1e-6  # worse than nlerp at 10 degrees
    assert error(90.0, slope * (1 - attenuation * np.cos(np.deg2rad(45))) ** 2) == pytest.approx(6.55e-4, rel=0.01)
    assert error(30.0, blow_coefficient(np.array([1 - np.cos(np.deg2rad(15))]))[0]) < 1e-6


def test_blow_coefficient_vanishes_like_one_third_of_one_minus_cos():
    u = np.array([1e-12, 1e-6])
    np.testing.assert_allclose(blow_coefficient(u), u / 3, rtol=1e-6)


# --- squad --------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("dimension", [2, 3])
def test_squad_is_c1_in_time_with_uneven_times(dimension):
    times, keys = keyframes(6, SEED + 3, dimension=dimension)
    assert np.ptp(np.diff(times)) > 0.5  # really uneven
    squad = make_interpolator("squad", times, keys, dimension=dimension)
    for t in times[1:-1]:
        before = angular_velocity(squad, t, -1, dimension)
        after = angular_velocity(squad, t, +1, dimension)
        assert np.linalg.norm(before - after) < 1e-6 * (1 + np.linalg.norm(after))


def test_squad_velocity_at_a_key_is_the_total_turn_over_the_total_time():
    times, keys = keyframes(3, SEED + 4)
    keys = consistent_signs(keys)
    squad = make_interpolator("squad", times, keys, dimension=3)
    logs = quaternion_log(quaternion_multiply(quaternion_conjugate(keys[:-1]), keys[1:]))
    expected = 2 * (logs[0] + logs[1]) / (times[2] - times[0])
    np.testing.assert_allclose(angular_velocity(squad, times[1], +1, 3), expected, atol=1e-7)


@pytest.mark.parametrize("dimension", [2, 3])
def test_squad_with_two_keys_is_slerp(dimension):
    times, keys = keyframes(2, SEED, dimension=dimension)
    t = samples_between(times, 100, SEED)
    assert (
        distance(
            make_interpolator("squad", times, keys, dimension=dimension)(t),
            make_interpolator("slerp", times, keys, dimension=dimension)(t),
        ).max()
        < 1e-14
    )


# --- spline -------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("count, spread", [(2, 1.0), (3, 1.0), (4, 1.0), (11, 1.0), (33, 1.0), (12, 0.2), (7, 1e-4)])
def test_spline_matches_scipy(count, spread):
    times, keys = keyframes(count, SEED + count, spread=spread)
    t = samples_between(times, 1500, SEED)
    ours = make_interpolator("spline", times, keys, dimension=3)(t)
    theirs = RotationSpline(times, scipy_rotations(keys))(t).as_quat(scalar_first=True)
    assert quaternion_distance(ours, theirs).max() < 1e-9


def test_spline_2d_is_a_c2_cubic_in_the_unwrapped_angle_with_scipys_end_rates():
    times, keys = keyframes(6, SEED + 5, dimension=2)
    spline = make_interpolator("spline", times, keys, dimension=2)
    h = 1e-3

    def one_sided(t, side):  # exact on a cubic: first and second derivative from four samples on one side
        z = spline(t + side * h * np.arange(4))
        angle = np.unwrap(np.arctan2(z[:, 1], z[:, 0]))
        first = side * (-11 * angle[0] + 18 * angle[1] - 9 * angle[2] + 2 * angle[3]) / (6 * h)
        second = (2 * angle[0] - 5 * angle[1] + 4 * angle[2] - angle[3]) / h**2
        return np.array([first, second])

    for t in times[1:-1]:
        np.testing.assert_allclose(one_sided(t, -1), one_sided(t, +1), rtol=1e-5, atol=1e-5)
    steps = np.angle((keys[1:, 0] + 1j * keys[1:, 1]) / (keys[:-1, 0] + 1j * keys[:-1, 1]))
    np.testing.assert_allclose(one_sided(times[0], +1)[0], steps[0] / (times[1] - times[0]), rtol=1e-7)
    np.testing.assert_allclose(one_sided(times[-1], -1)[0], steps[-1] / (times[-1] - times[-2]), rtol=1e-7)


def test_block_cyclic_reduction_solves_like_a_dense_solve():
    rng = np.random.default_rng(SEED)
    for n in [1, 2, 3, 4, 5, 8, 13, 16, 17]:
        for m in (1, 3):
            lower, upper = rng.normal(size=(2, n, m, m))
            diagonal = rng.normal(size=(n, m, m)) * 0.1 + 4 * m * np.eye(m)
            dense = np.zeros((n * m, n * m))
            for i in range(n):
                dense[i * m : (i + 1) * m, i * m : (i + 1) * m] = diagonal[i]
                if i:
                    dense[i * m : (i + 1) * m, (i - 1) * m : i * m] = lower[i]
                if i < n - 1:
                    dense[i * m : (i + 1) * m, (i + 1) * m : (i + 2) * m] = upper[i]
            rhs = rng.normal(size=(n, m))
            got = _BlockTridiagonal(lower, diagonal, upper).solve(rhs)
            np.testing.assert_allclose(got.ravel(), np.linalg.solve(dense, rhs.ravel()), atol=1e-12)


def test_spline_coefficient_functions_are_continuous_where_series_meet_closed_forms():
    axis = np.array([0.6, 0.0, 0.8])
    r = np.outer([0.3 - 1e-9, 0.3 + 1e-9], axis)
    r_dot = np.array([[0.3, -0.2, 0.5]] * 2)
    for values in (_rate_to_rotvec_dot(r), _rotvec_dot_to_rate(r), _acceleration_nonlinear_term(r, r_dot)):
        np.testing.assert_allclose(values[0], values[1], atol=1e-8)
    np.testing.assert_allclose(
        _rotvec_dot_to_rate(r) @ _rate_to_rotvec_dot(r), np.broadcast_to(np.eye(3), (2, 3, 3)), atol=1e-15
    )


# --- bezier -------------------------------------------------------------------------------------------------------


def test_bezier_is_de_casteljau_with_slerp():
    times, keys = keyframes(4, SEED + 6, spread=0.5)
    t = np.linspace(times[0], times[-1], 7)
    expected = []
    for s in (t - times[0]) / (times[-1] - times[0]):  # reference: scipy's Slerp, one sample at a time
        points = list(keys)
        while len(points) > 1:
            points = [
                Slerp([0, 1], scipy_rotations(np.stack([a, b])))([s]).as_quat(scalar_first=True)[0]
                for a, b in zip(points[:-1], points[1:], strict=True)
            ]
        expected.append(points[0])
    got = make_interpolator("bezier", times, keys, dimension=3)(t)
    assert quaternion_distance(got, np.array(expected)).max() < 1e-12


def test_bezier_with_two_keys_is_slerp_and_refuses_too_many_keys():
    times, keys = keyframes(2, SEED)
    t = samples_between(times, 50, SEED)
    assert (
        quaternion_distance(
            make_interpolator("bezier", times, keys, dimension=3)(t),
            make_interpolator("slerp", times, keys, dimension=3)(t),
        ).max()
        < 1e-14
    )
    times, keys = keyframes(BEZIER_MAX_KEYFRAMES + 1, SEED)
    with pytest.raises(InterpolationError, match=f"Expected at most {BEZIER_MAX_KEYFRAMES} keyframes for bezier"):
        make_interpolator("bezier", times, keys, dimension=3)


# --- lerp in the keyframes' own formats: the source talk's examples -----------------------------------------------


def test_euler_lerp_midpoint_is_the_talks_45_67_5_45_not_the_true_midpoint():
    keys = np.deg2rad([[0.0, 90.0, 0.0], [90.0, 45.0, 90.0]])
    mid = lerp_values("euler", keys, [0, 1], [0.5])
    np.testing.assert_allclose(np.rad2deg(mid), [[45.0, 67.5, 45.0]], atol=1e-12)
    # the true midpoint (slerp) is (90, 67.5, 90) in ZYX intrinsic, 22.5 degrees from each key 45 degrees apart
    first, second = Rotation.from_euler("ZYX", np.rad2deg(keys), degrees=True)
    assert np.rad2deg((first.inv() * second).magnitude()) == pytest.approx(45.0)
    quats = Rotation.from_euler("ZYX", np.rad2deg(keys), degrees=True).as_quat(scalar_first=True)
    true_mid = scipy_rotations(make_interpolator("slerp", [0, 1], quats, dimension=3)([0.5]))
    np.testing.assert_allclose(true_mid.as_euler("ZYX", degrees=True), [[90.0, 67.5, 90.0]], atol=1e-9)
    for key in (first, second):
        assert np.rad2deg((key.inv() * true_mid).magnitude()[0]) == pytest.approx(22.5)
    lerped = Rotation.from_euler("ZYX", np.rad2deg(mid), degrees=True)
    assert np.rad2deg((second.inv() * lerped).magnitude()[0]) > 30  # the lerp is off the geodesic


def test_angle_2d_lerp_from_30_to_390_degrees_does_not_spin():
    out = lerp_values("angle_2d", np.deg2rad([30.0, 390.0]), [0, 1], np.linspace(0, 1, 5))
    np.testing.assert_allclose(np.rad2deg(out), 30.0, atol=1e-12)
    out = lerp_values("angle_2d", np.deg2rad([350.0, 10.0]), [0, 1], [0.5])
    np.testing.assert_allclose(np.rad2deg(out), [360.0], atol=1e-12)  # through 0, not through 180


def test_matrix_2d_lerp_from_minus_90_to_90_refuses_the_zero_matrix_at_t_half():
    matrices = np.array([[[0.0, 1.0], [-1.0, 0.0]], [[0.0, -1.0], [1.0, 0.0]]])  # -90 and +90 degrees
    with pytest.raises(
        InterpolationError,
        match=re.escape(
            "Expected a lerped matrix that Gram-Schmidt can orthonormalise, got a first column of length 0 at t = 0.5 "
            "(index 1)"
        ),
    ) as caught:
        lerp_values("matrix_2d", matrices, [0, 1], [0.25, 0.5, 0.75])
    assert (caught.value.field, caught.value.index) == ("times", 1)
    from_angles = complex_from_angle(np.deg2rad([-90.0, 90.0]))  # cos(90 deg) is 6e-17, not 0: still refused
    as_matrices = np.stack(
        [np.stack([from_angles[:, 0], from_angles[:, 1]], 1), np.stack([-from_angles[:, 1], from_angles[:, 0]], 1)],
        axis=2,
    )
    with pytest.raises(InterpolationError, match="at t = 0.5"):
        lerp_values("matrix_2d", as_matrices, [0, 1], [0.5])
    out = lerp_values("matrix_2d", matrices, [0, 1], [0.25, 0.75])  # either side: a jump from -90 to +90
    np.testing.assert_allclose(out, matrices, atol=1e-15)


def test_matrix_lerp_is_orthonormalised_and_passes_through_the_keys():
    times, keys = keyframes(4, SEED + 7)
    matrices = scipy_rotations(keys).as_matrix()
    t = samples_between(times, 200, SEED)
    out = lerp_values("matrix", matrices, times, t)
    np.testing.assert_allclose(out @ out.transpose(0, 2, 1), np.broadcast_to(np.eye(3), out.shape), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(out), 1, atol=1e-14)
    np.testing.assert_allclose(out[-4:], matrices, atol=1e-14)
    half_turn = np.array([np.eye(3), np.diag([1.0, -1.0, -1.0])])  # 180 degrees about x: rank 1 at t = 0.5
    with pytest.raises(InterpolationError, match=r"at t = 1 \(index 0\)"):
        lerp_values("matrix", half_turn, [0, 2], [1.0])


def test_lerp_of_the_other_formats():
    times = [0.0, 1.0, 3.0]
    t = np.array([0.5, 2.0])
    rotvec = np.array([[0.1, 0, 0], [0.3, 0.2, 0], [0, 0, 0]])
    np.testing.assert_allclose(lerp_values("rotation_vector", rotvec, times, t), [[0.2, 0.1, 0], [0.15, 0.1, 0]])
    np.testing.assert_allclose(lerp_values("mrp", rotvec, times, t), [[0.2, 0.1, 0], [0.15, 0.1, 0]])
    axis_angle = np.array([[1.0, 0, 0, 3.0], [0, 1.0, 0, -3.0], [0, 1.0, 0, 0.5]])
    out = lerp_values("axis_angle", axis_angle, times, t)
    np.testing.assert_allclose(out[0], [np.sqrt(0.5), np.sqrt(0.5), 0, np.pi], atol=1e-12)  # 3 -> -3 through pi
    np.testing.assert_allclose(out[1], [0, 1, 0, -3 + 0.5 * (3.5 - 2 * np.pi)], atol=1e-12)  # -3 -> 0.5 through -pi
    spinors = np.array([[1.0, 0.0], [-np.sqrt(0.5), -np.sqrt(0.5)], [0.0, 1.0]])
    out = lerp_values("spinor_2d", spinors, times, t)  # shortest: the second is flipped to (0.707, 0.707)
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1)
    np.testing.assert_allclose(out[0] / np.linalg.norm(out[0]), [np.cos(np.pi / 8), np.sin(np.pi / 8)])
    direct = lerp_values("spinor_2d", spinors, times, t, path="direct")
    np.testing.assert_allclose(direct[0], [np.cos(-3 * np.pi / 8), np.sin(-3 * np.pi / 8)])
    quaternions = random_quaternions(3, SEED)
    np.testing.assert_array_equal(
        lerp_values("quaternion", quaternions, times, t), make_interpolator("nlerp", times, quaternions, dimension=3)(t)
    )
    complexes = complex_from_angle(np.array([0.0, 1.0, -2.0]))
    np.testing.assert_array_equal(
        lerp_values("complex_2d", complexes, times, t), make_interpolator("nlerp", times, complexes, dimension=2)(t)
    )


@pytest.mark.parametrize("format_name", LERP_FORMATS)
def test_lerp_passes_through_the_keys_of_every_format(format_name):
    times, keys = keyframes(3, SEED + 8, spread=0.5)
    rotation = scipy_rotations(keys)
    values = {
        "angle_2d": np.array([0.3, -2.0, 2.5]),
        "complex_2d": complex_from_angle(np.array([0.3, -2.0, 2.5])),
        "spinor_2d": complex_from_angle(np.array([0.15, -1.0, 1.25])),
        "matrix_2d": np.array([[[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]] for a in (0.3, -2.0, 2.5)]),
        "quaternion": keys,
        "matrix": rotation.as_matrix(),
        "euler": rotation.as_euler("ZYX"),
        "axis_angle": np.concatenate(
            [rotation.as_rotvec() / rotation.magnitude()[:, None], rotation.magnitude()[:, None]], axis=1
        ),
        "rotation_vector": rotation.as_rotvec(),
        "mrp": rotation.as_mrp(),
    }[format_name]
    out = lerp_values(format_name, values, times, times)
    if format_name in ("quaternion", "spinor_2d"):  # a double cover: compare up to sign
        out = out * np.sign(np.einsum("ij,ij->i", out, values))[:, None]
    if format_name in ("angle_2d", "euler"):  # angles move by wrapped steps and are not wrapped afterwards
        out = values + np.remainder(out - values + np.pi, 2 * np.pi) - np.pi
    np.testing.assert_allclose(out, values, atol=1e-14)


# --- validation -----------------------------------------------------------------------------------------------------


def test_sample_times_outside_the_range_are_refused_naming_the_range():
    interpolator = make_interpolator("slerp", [0.0, 1.0], random_quaternions(2, SEED), dimension=3)
    with pytest.raises(
        InterpolationError, match=re.escape("Expected every time in [0, 1], got 1.5 at index 3")
    ) as caught:
        interpolator([0.0, 0.5, 1.0, 1.5])
    assert isinstance(caught.value, RotationError)
    assert (caught.value.field, caught.value.index) == ("times", 3)
    with pytest.raises(InterpolationError, match=re.escape("Expected every time in [0.25, 2], got -0.1 at index 0")):
        make_interpolator("spline", [0.25, 1, 2], random_quaternions(3, SEED), dimension=3)([-0.1])
    with pytest.raises(InterpolationError, match=re.escape("Expected finite times, got nan at index 1")):
        interpolator([0.5, np.nan])
    with pytest.raises(InterpolationError, match=re.escape("Expected every time in [0, 1], got 1.5 at index 0")):
        lerp_values("euler", np.zeros((2, 3)), [0, 1], [1.5])
    with pytest.raises(InterpolationError, match="Expected times of shape"):
        interpolator(np.zeros((2, 2)))


@pytest.mark.parametrize(
    "times, message, index",
    [
        ([0.0], "Expected at least 2 keyframes, got 1", None),
        ([0.0, 1.0, 1.0, 2.0], "Expected strictly increasing keyframe times, got 1 after 1 at index 2", 2),
        ([0.0, 2.0, 1.0], "Expected strictly increasing keyframe times, got 1 after 2 at index 2", 2),
        ([0.0, np.inf], "Expected finite keyframe times, got inf at index 1", 1),
        ([[0.0, 1.0]], "Expected keyframe times of shape (K,), got shape (1, 2)", None),
    ],
)
def test_bad_keyframe_times_are_refused(times, message, index):
    keys = random_quaternions(max(1, np.size(times)), SEED)
    with pytest.raises(InterpolationError, match=re.escape(message)) as caught:
        make_interpolator("slerp", times, keys, dimension=3)
    assert (caught.value.field, caught.value.index) == ("keyframes", index)
    with pytest.raises(InterpolationError, match=re.escape(message)):
        lerp_values("angle_2d", np.zeros(np.size(times)), times, [0.0])


def test_bad_keys_methods_and_paths_are_refused():
    times = [0.0, 1.0]
    with pytest.raises(
        InterpolationError,
        match=re.escape("Expected quaternion keys (w, x, y, z) of shape (2, 4) (one per keyframe time), got (2, 2)"),
    ):
        make_interpolator("slerp", times, np.zeros((2, 2)), dimension=3)
    with pytest.raises(InterpolationError, match="Expected complex keys"):
        make_interpolator("slerp", times, random_quaternions(3, SEED), dimension=2)
    keys = random_quaternions(2, SEED)
    keys[1, 2] = np.nan
    with pytest.raises(InterpolationError, match="non-finite values at keyframe 1"):
        make_interpolator("slerp", times, keys, dimension=3)
    with pytest.raises(InterpolationError, match="Expected `method` to be one of 'slerp', 'nlerp'"):
        make_interpolator("cubic", times, random_quaternions(2, SEED), dimension=3)
    with pytest.raises(InterpolationError, match="got 'lerp', which needs the keyframes' own format"):
        make_interpolator("lerp", times, random_quaternions(2, SEED), dimension=3)
    with pytest.raises(InterpolationError, match="Expected `path` to be one of 'shortest', 'direct', got 'long'"):
        make_interpolator("slerp", times, random_quaternions(2, SEED), dimension=3, path="long")
    with pytest.raises(InterpolationError, match="Expected `dimension` to be 2 or 3, got 4"):
        make_interpolator("slerp", times, random_quaternions(2, SEED), dimension=4)
    with pytest.raises(InterpolationError, match="Expected a format to lerp, one of 'angle_2d'"):
        lerp_values("degrees", np.zeros(2), times, [0.0])
    with pytest.raises(InterpolationError, match=re.escape("Expected euler values of shape (2, 3)")):
        lerp_values("euler", np.zeros((2, 2)), times, [0.0])


@pytest.mark.parametrize("dimension", [2, 3])
@pytest.mark.parametrize("method", HUB_METHODS)
def test_large_batches_are_evaluated_in_blocks_that_agree_with_small_ones(method, dimension):
    times, keys = keyframes(10, SEED + 9, dimension=dimension)
    interpolator = make_interpolator(method, times, keys, dimension=dimension)
    t = np.linspace(times[0], times[-1], 70001)  # over one block of 65536 samples, and several bezier blocks
    whole = interpolator(t)
    picked = np.array([0, 1, 26213, 26214, 65535, 65536, 70000])
    np.testing.assert_array_equal(whole[picked], interpolator(t[picked]))


def test_a_lerp_that_overflows_names_the_first_keyframe_of_its_segment() -> None:
    values = np.array([[0.0, 0, 0], [1.7e308, 0, 0], [-1.7e308, 0, 0]])
    with np.errstate(all="raise"):  # no floating-point warning escapes either
        with pytest.raises(InterpolationError, match="overflow between keyframes 1 and 2 at t = 1.5") as error:
            lerp_values("rotation_vector", values, np.array([0.0, 1.0, 2.0]), np.array([0.5, 1.5]))
    assert (error.value.field, error.value.index) == ("keyframes", 1)


@pytest.mark.parametrize("step", [1e-103, 1e-200, 1e104, 1e200])
def test_a_spline_refuses_time_steps_whose_cube_leaves_the_float_range(step: float) -> None:
    # Its coefficients divide by h^3: at 1e-103 every sample was NaN, at 1e104 the curve missed its last keyframe
    # by a radian; both without a word. scipy's RotationSpline raises there too.
    keys = np.array([[1.0, 0, 0, 0], [np.cos(0.5), 0, 0, np.sin(0.5)], [np.cos(0.5), 0, np.sin(0.5), 0]])
    with pytest.raises(InterpolationError, match=r"^Expected keyframe time steps between 1e-100 and 1e\+100 "):
        make_interpolator("spline", [0.0, step, 2 * step], keys, dimension=3)
    wide = make_interpolator("spline", [0.0, 1e99, 2e99], keys, dimension=3)([0.0, 1e99, 2e99])
    assert np.abs(np.abs(np.einsum("ij,ij->i", wide, keys)) - 1).max() < 1e-12  # through its keyframes


@pytest.mark.parametrize("method", ["slerp", "nlerp", "squad", "spline", "bezier"])
def test_keyframe_times_whose_span_overflows_are_refused(method: str) -> None:
    # -1e308 to 1e308: finite times whose span is not; every fraction was NaN or 0.
    keys = np.array([[1.0, 0, 0, 0], [np.cos(0.5), 0, 0, np.sin(0.5)]])
    with pytest.raises(InterpolationError, match="span fits a 64-bit float") as caught:
        make_interpolator(method, [-1e308, 1e308], keys, dimension=3)
    assert caught.value.field == "keyframes" and caught.value.index == 1


def test_spinors_keep_their_signs_as_quaternions_about_z_do() -> None:
    # (cos h, sin h) with its sign is the quaternion (cos h, 0, 0, sin h): the long way where the signs say so.
    halves = np.radians([0.0, 80.0, 190.0])  # the second pair's dot product is negative
    spinors = np.stack([np.cos(halves), np.sin(halves)], axis=1)
    samples = np.linspace(0.0, 2.0, 9)
    from core.interpolate import interpolate_spinors

    got = interpolate_spinors("slerp", [0.0, 1.0, 2.0], spinors, samples)
    about_z = np.stack([spinors[:, 0], 0 * halves, 0 * halves, spinors[:, 1]], axis=1)
    q = make_interpolator("slerp", [0.0, 1.0, 2.0], about_z, dimension=3, path="direct")(samples)
    np.testing.assert_allclose(np.angle(got @ [1, 1j]), np.angle(np.exp(2j * np.arctan2(q[:, 3], q[:, 0]))), atol=1e-12)
    assert abs(np.degrees(np.angle(got[6] @ [1, 1j])) + 90) < 1e-9  # 160 + 110 degrees at t = 1.5, the long way
    with pytest.raises(InterpolationError, match="not opposite with path='direct'") as caught:
        interpolate_spinors("slerp", [0.0, 1.0], np.array([[1.0, 0.0], [-1.0, 0.0]]), samples[:1])
    assert (caught.value.field, caught.value.index) == ("spinors", 1)
