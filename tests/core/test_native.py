"""The fused C kernels against their numpy references, on random and edge-case inputs, at most 1e-15 apart.

The C kernels repeat the references' arithmetic term for term (and forbid fused multiply-adds), so on this
machine they agree to the last bit; 1e-15 leaves room for a BLAS that sums the reference's products otherwise.
The encoders to Euler angles, rotation vectors and axis-angle, and the 2D angle encoder, take a vectorised atan2
within an ulp of libm's (numpy's), so they agree to an ulp or two, with the reference's gimbal-lock flags, wraps
at +-pi and signs of zero; the 2D angle decoder, slerp and the Euler angle and rotation vector decoders take a
vectorised sine and cosine, within an ulp too, where their references take the cosine and sine from one tangent
(core._arrays.cos_sin, a few ulps from libm's): those agree to 3 ulps (6.7e-16 at most over every convention).
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import core
from core import _native
from core._quaternion import (
    matrix_from_quaternion_reference,
    quaternion_multiply_reference,
    rotate_vectors_reference,
)

TOLERANCE = 1e-15


def test_the_c_kernels_are_built_and_in_use() -> None:
    # A gate, not a skip: an install that could not compile core/_kernels.c runs numpy's kernels, and this fails.
    assert core.KERNELS == "c", "core/_kernels.c was not built: install a C compiler and reinstall"


def test_rotation_kernels_numpy_selects_the_reference() -> None:
    command = [sys.executable, "-c", "import core; print(core.KERNELS)"]
    done = subprocess.run(command, capture_output=True, text=True, env={"ROTATION_KERNELS": "numpy"}, check=True)
    assert done.stdout.strip() == "numpy"


def unit_rows(n: int, seed: int) -> np.ndarray:
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


EDGES = np.array(
    [
        [1.0, 0.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, -1.0],
        [0.5, 0.5, 0.5, 0.5],
        [np.sqrt(0.5), 0.0, np.sqrt(0.5), 0.0],
        [1.0 - 1e-16, 1e-8, -1e-8, 1e-300],
        [5e-324, 1.0, 0.0, 0.0],
    ]
)


def close(a: np.ndarray, b: np.ndarray) -> None:
    assert a.shape == b.shape and a.dtype == b.dtype == np.float64
    np.testing.assert_allclose(a, b, rtol=0, atol=TOLERANCE)


@pytest.mark.parametrize("n", [0, 1, 2, 7, 64, 10_000])
def test_compose_matches_the_reference(n: int) -> None:
    p, q = unit_rows(n, 1), unit_rows(n, 2)
    close(_native.compose(p, q), quaternion_multiply_reference(p, q))
    if n:
        close(_native.compose(p[:1], q), quaternion_multiply_reference(p[:1], q))  # one broadcasts
        close(_native.compose(p, q[:1]), quaternion_multiply_reference(p, q[:1]))


def test_compose_matches_on_edge_cases_and_strided_inputs() -> None:
    every = np.array([[a, b] for a in range(len(EDGES)) for b in range(len(EDGES))])
    p, q = EDGES[every[:, 0]], EDGES[every[:, 1]]
    close(_native.compose(p, q), quaternion_multiply_reference(p, q))
    wide = unit_rows(50, 3)
    strided = np.asfortranarray(wide)[::2]
    close(_native.compose(strided, strided), quaternion_multiply_reference(strided, strided))


@pytest.mark.parametrize("convention", ["column_vectors", "row_vectors"])
@pytest.mark.parametrize("n", [0, 1, 5, 10_000])
def test_matrices_match_the_reference(n: int, convention: str) -> None:
    q = np.concatenate([unit_rows(n, 4), EDGES]) if n else unit_rows(0, 4)
    expected = matrix_from_quaternion_reference(q, convention=convention)
    close(_native.matrix_from_quaternion(q, convention == "row_vectors"), expected)
    close(core.matrix_from_quaternion(q, convention=convention), expected)


@pytest.mark.parametrize(("nq", "nv"), [(1, 1), (1, 500), (500, 1), (500, 500), (0, 0)])
def test_rotation_of_vectors_matches_the_reference(nq: int, nv: int) -> None:
    q = unit_rows(nq, 5)
    vectors = np.random.default_rng(6).normal(size=(nv, 3)) * 10.0 ** np.random.default_rng(7).integers(-5, 5, (nv, 1))
    expected = rotate_vectors_reference(q, vectors)
    got, finite = _native.rotate(q, vectors)
    assert finite
    scale = np.maximum(np.abs(vectors).max(axis=1, initial=0.0), 1.0)[:, None] if nv else 1.0
    np.testing.assert_allclose(got / scale, expected / scale, rtol=0, atol=4 * TOLERANCE)


@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan, 1.7e308])
def test_rotation_of_vectors_flags_what_is_not_finite(bad: float) -> None:
    q = np.vstack([unit_rows(3, 8), [[np.cos(np.pi / 8), 0.0, 0.0, np.sin(np.pi / 8)]]])  # 45 degrees about z
    vectors = np.ones((4, 3))
    vectors[3] = [bad, -bad, 0.0]  # 1.7e308: finite, but x' = (x - y) cos 45 overflows
    assert _native.rotate(q[:3], vectors[:3])[1]
    assert not _native.rotate(q, vectors)[1]
    assert not _native.rotate(q[3:], vectors)[1]  # one rotation with N vectors


@settings(max_examples=200, deadline=None)
@given(
    hnp.arrays(np.float64, (3, 4), elements=st.floats(-1, 1, allow_subnormal=True)),
    hnp.arrays(np.float64, (3, 4), elements=st.floats(-1, 1, allow_subnormal=True)),
)
def test_compose_and_matrices_match_on_any_numbers(p: np.ndarray, q: np.ndarray) -> None:
    close(_native.compose(p, q), quaternion_multiply_reference(p, q))
    close(_native.matrix_from_quaternion(p, False), matrix_from_quaternion_reference(p))


def test_the_core_operations_give_the_same_answers_with_either_backend() -> None:
    """compose, apply and the matrix encoder through the public core, against the reference in numpy."""
    q = unit_rows(2000, 8)
    vectors = np.random.default_rng(9).normal(size=(2000, 3))
    close(core.compose([q, q[::-1].copy()], 3), quaternion_multiply_reference(q[::-1].copy(), q))
    np.testing.assert_allclose(core.apply(q, vectors, 3), rotate_vectors_reference(q, vectors), rtol=0, atol=4e-15)
    encoded = core.encode(q, 3, "matrix").values["matrix"]
    close(encoded, matrix_from_quaternion_reference(q))


@pytest.mark.parametrize("convention", ["column_vectors", "row_vectors"])
def test_shepperd_with_its_checks_matches_the_reference(convention: str) -> None:
    from scipy.spatial.transform import Rotation as ScipyRotation

    from core._matrix import _LAYOUT, shepperd_with_checks_reference

    rotations = ScipyRotation.random(5000, random_state=12).as_matrix()
    noisy = rotations + np.random.default_rng(13).normal(scale=1e-7, size=rotations.shape)
    reflections = rotations * np.array([1.0, 1.0, -1.0])  # det -1
    edges = np.array([np.eye(3), -np.eye(3), np.diag([1.0, -1.0, -1.0]), np.full((3, 3), 1e50)])
    flat = np.concatenate([rotations, noisy, reflections, edges]).reshape(-1, 9)
    got = _native.shepperd(flat, convention == "row_vectors")
    assert got is not None
    expected = shepperd_with_checks_reference(flat, _LAYOUT[convention])
    for a, b in zip(got, expected, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-15, atol=TOLERANCE)


@pytest.mark.parametrize("rows", [False, True])
@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 7, 9, 5_003])
def test_shepperd_gives_the_same_bits_on_two_lanes_four_lanes_and_one_row_at_a_time(n: int, rows: bool) -> None:
    # The kernel takes four matrices at a time with AVX2, else two, and the last few one at a time: the same IEEE
    # operations in each, so a row's result cannot depend on where it falls.
    from scipy.spatial.transform import Rotation as ScipyRotation

    rotations = ScipyRotation.random(n, random_state=n).as_matrix()
    noisy = rotations + np.random.default_rng(n).normal(scale=1e-7, size=rotations.shape)
    flat = np.concatenate([noisy, -noisy, np.eye(3)[None]]).reshape(-1, 9)[: 2 * n]
    widest, two = _native.shepperd(flat, rows), _native.shepperd(flat, rows, lanes=2)
    assert widest is not None and two is not None
    singly = [_native.shepperd(flat[i : i + 1], rows) for i in range(min(flat.shape[0], 9))]
    for k in range(3):
        np.testing.assert_array_equal(widest[k], two[k])
        for i, alone in enumerate(singly):
            assert alone is not None
            np.testing.assert_array_equal(widest[k][i], alone[k][0])


@pytest.mark.parametrize("lanes", [0, 2])
@pytest.mark.parametrize("at", [0, 57, 95, 98], ids=["first", "in a group", "last group", "after the groups"])
@pytest.mark.parametrize("odd", [np.nan, np.inf, 1e101, -1e101], ids=["nan", "inf", "above 1e100", "below -1e100"])
def test_shepperd_declines_what_needs_the_careful_path(odd: float, at: int, lanes: int) -> None:
    flat = np.tile(np.eye(3).ravel(), (99, 1))  # 99 rows: 24 groups of four and three rows one at a time
    flat[at, 4] = odd
    assert _native.shepperd(flat, False, lanes) is None
    tiny = np.tile(np.eye(3).ravel() * 1e-101, (3, 1))  # all tiny: rescaled first
    assert _native.shepperd(tiny, False, lanes) is None


def test_the_matrix_decoder_gives_the_same_answers_with_either_backend() -> None:
    from core._matrix import _LAYOUT, shepperd_with_checks_reference

    m = core.matrix_from_quaternion(unit_rows(3000, 14))
    q, defect, _ = core.quaternion_from_matrix(m)
    q_reference, _, defect_reference = shepperd_with_checks_reference(m.reshape(-1, 9), _LAYOUT["column_vectors"])
    close(q, q_reference)
    close(defect, defect_reference)


@pytest.mark.parametrize("dimension", [3, 2])
@pytest.mark.parametrize("keys", [2, 7])
def test_slerp_matches_the_reference(dimension: int, keys: int) -> None:
    from core.interpolate import geodesic

    rotations = core.random(keys, dimension, 15)
    times = np.cumsum(np.random.default_rng(16).uniform(0.1, 1.0, keys))
    interpolator = core.make_interpolator("slerp", times, rotations, dimension=dimension)
    t = np.concatenate([np.linspace(times[0], times[-1], 4001), times])
    got = interpolator(t)
    index, fraction = geodesic._locate(times, t)
    expected = geodesic._arc(
        geodesic._take(interpolator._start, index),
        geodesic._take(interpolator._direction, index),
        geodesic._take(interpolator._angle, index),
        fraction,
    )
    np.testing.assert_allclose(got, expected, rtol=0, atol=2 * TOLERANCE)
    np.testing.assert_allclose(
        got[-keys:], rotations * np.sign(np.sum(got[-keys:] * rotations, axis=1))[:, None], atol=1e-15
    )


def _references_of_rotation_vectors_and_mrps() -> tuple[object, object]:
    """The numpy paths of the two decoders, with the C kernels out of their way."""
    from core import _axis_angle

    def reference(function: object) -> object:
        def run(values: np.ndarray) -> object:
            with pytest.MonkeyPatch.context() as patch:
                patch.setattr(_native, "KERNELS", "numpy")
                return function(values)  # type: ignore[operator]

        return run

    return (
        reference(lambda r: _axis_angle.quaternion_from_rotation_vector(r, with_angle=True)),
        reference(_axis_angle.quaternion_from_mrp),
    )


@pytest.mark.parametrize("n", [1, 5, 64, 20_000])
def test_rotation_vectors_and_mrps_decode_as_the_reference_does(n: int) -> None:
    rotvec_reference, mrp_reference = _references_of_rotation_vectors_and_mrps()
    rng = np.random.default_rng(17)
    vectors = rng.normal(size=(n, 3)) * rng.choice([1e-9, 1.0, 3.0, 50.0], size=(n, 1))
    vectors[0] = 0.0  # the identity: sin(theta/2) / theta is 1/2 there
    from core import _axis_angle

    fused = _axis_angle.quaternion_from_rotation_vector(vectors, with_angle=True)
    for a, b in zip(fused, rotvec_reference(vectors), strict=True):  # type: ignore[operator]
        np.testing.assert_allclose(a, b, rtol=0, atol=TOLERANCE)
    mrp = _native.quaternion_from_mrp(vectors)
    assert mrp is not None
    np.testing.assert_allclose(mrp, mrp_reference(vectors), rtol=0, atol=TOLERANCE)  # type: ignore[operator]


def test_the_decoders_leave_huge_vectors_to_the_careful_path() -> None:
    assert _native.quaternion_from_mrp(np.array([[1e151, 0.0, 0.0]])) is None
    beyond = np.zeros((300, 3))
    beyond[299] = [1e150, 0.0, 0.0]  # in the second block of the kernel
    assert _native.quaternion_from_rotation_vector(beyond) is None
    assert _native.quaternion_from_rotation_vector(np.array([[np.nan, 0.0, 0.0]])) is None
    q = core.decode("rotation_vector", {"rotation_vector": [[1e200, 0.0, 0.0]]}).hub  # finite: rescaled
    assert np.all(np.isfinite(q)) and np.isclose(np.linalg.norm(q), 1.0)
    q = core.decode("mrp", {"mrp": [[1e200, 0.0, 0.0], [0.0, 0.0, 1.0]]}).hub  # the shadow set
    np.testing.assert_allclose(np.abs(q[0]), [1.0, 0.0, 0.0, 0.0], atol=1e-15)  # a turn of 4 atan(1e200): 2 pi


@pytest.mark.parametrize("frame", core.FRAMES)
@pytest.mark.parametrize("sequence", core.SEQUENCES)
def test_euler_angles_decode_as_the_reference_does(sequence: str, frame: str) -> None:
    from core import _euler

    rng = np.random.default_rng(18)
    angles = rng.uniform(-4.0, 4.0, size=(3000, 3))
    angles[:8] = [[0, 0, 0], [np.pi, 0, 0], [0, np.pi / 2, 0], [0, -np.pi / 2, 0], [1e-9, 0, -1e-9], [3, 3, 3]] + [
        [0.5, -np.pi / 2, 2.0]
    ] * 2
    got = _euler.quaternion_of_spec(angles, sequence, frame)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(_native, "KERNELS", "numpy")
        expected = _euler.quaternion_of_spec(angles, sequence, frame)
    np.testing.assert_allclose(got, expected, rtol=0, atol=2 * TOLERANCE)  # tangents from libm and numpy


@pytest.mark.parametrize(("width", "columns"), [(4, None), (4, np.array([3, 0, 1, 2])), (2, None), (3, None)])
def test_unit_rows_match_the_reference(width: int, columns: np.ndarray | None) -> None:
    from core._quaternion import normalize_rows

    rng = np.random.default_rng(20)
    rows = rng.normal(size=(5000, width))
    rows /= np.linalg.norm(rows, axis=1, keepdims=True)
    rows *= 1 + rng.uniform(-1e-7, 1e-7, size=(5000, 1))  # within the tolerance, and not exactly unit
    got = _native.unit_rows(rows, columns, 1e-6)
    assert got is not None
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(_native, "KERNELS", "numpy")
        expected = normalize_rows(rows, name="q", what="quaternion", tolerance=1e-6, normalize=False, columns=columns)
    for a, b in zip(got, expected, strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=TOLERANCE)
    rows[4321] *= 1.01  # beyond the tolerance: the careful path's to refuse or project
    assert _native.unit_rows(rows, columns, 1e-6) is None
    with pytest.raises(core.InvalidRotationError) as refused:
        normalize_rows(rows, name="q", what="quaternion", tolerance=1e-6, normalize=False, columns=columns)
    assert refused.value.index == 4321


@pytest.mark.parametrize("n", [0, 1, 9, 20_000])
def test_mrps_encode_as_the_reference_does(n: int) -> None:
    from core import _axis_angle

    q = unit_rows(n, 19)
    q[: min(n, 9)] = np.vstack([EDGES, -EDGES[:1]])[: min(n, 9)]
    if n > 9:
        q[9:20] = [0.0, -0.6, 0.0, 0.8]  # a half turn whose axis leads with a zero: sign from y
        q[20:30, 0] = 1e-17  # within the half-turn snap
        q[30:40] *= -1.0
    got = _native.mrp_from_quaternion(q, _axis_angle._HALF_TURN_W, _axis_angle.HALF_TURN_TOLERANCE)
    expected = _axis_angle.mrp_from_quaternion_reference(q)
    np.testing.assert_array_equal(got, expected)
    assert not (np.signbit(got) != np.signbit(expected)).any()  # the same signed zeros


def _ulps_apart(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """How many doubles lie between a and b (0: the same bits, or +0.0 against -0.0)."""

    def ordered(x: np.ndarray) -> np.ndarray:
        bits = x.view(np.int64)
        return np.where(bits < 0, np.int64(-(2**63)) - bits, bits)

    return np.abs(ordered(a) - ordered(b))


def test_the_encoders_atan2_is_within_an_ulp_of_libms() -> None:
    rng = np.random.default_rng(21)
    n = 500_000
    samples = [
        (rng.normal(size=n), rng.normal(size=n)),
        (rng.uniform(-1, 1, n), rng.uniform(-1, 1, n) * 10.0 ** rng.integers(-30, 1, n)),
        (np.sin(t := rng.uniform(-np.pi, np.pi, n)), np.cos(t)),  # unit circle: every octant's boundaries
        (np.abs(rng.normal(size=n)) * 1e-310, np.abs(rng.normal(size=n))),  # subnormal quotients
    ]
    for y, x in samples:
        got, expected = _native.atan2(y, x), np.arctan2(y, x)  # numpy's arctan2 is libm's
        assert _ulps_apart(got, expected).max() <= 1
        assert (np.signbit(got) == np.signbit(expected)).all()
    special = [0.0, 5e-324, 1e-310, 2.2250738585072014e-308, 1e-300, 1e-160, 1e-17, 0.4375, 0.5, 0.6875]
    special += [np.sqrt(0.5), 1.0 - 2.0**-53, 1.0, 2.0, np.pi, 1e300]
    values = np.array(special + [-v for v in special])
    y, x = (grid.ravel() for grid in np.meshgrid(values, values))  # +-0, subnormals, equal arguments
    got, expected = _native.atan2(y, x), np.arctan2(y, x)
    np.testing.assert_array_equal(got, expected)  # here the same bits: atan2(+-0, -0) = +-pi, (y, y) = pi/4, ...
    assert (np.signbit(got) == np.signbit(expected)).all()


def _euler_edges(sequence: str, frame: str) -> np.ndarray:
    """Quaternions at and about the gimbal locks and at +-pi of the outer angles of one convention, and the
    identity, w = -1, half turns, signed zeros and tiny turns."""
    from core import _euler

    proper = sequence[0] == sequence[2]
    locks = [0.0, np.pi] if proper else [-np.pi / 2, np.pi / 2]
    middles = []
    for lock in locks:
        for offset in (0.0, 1e-300, 1e-15, 5e-14, 1e-13, 1.0000001e-13, 2e-13, 1e-7):
            middles += [lock + offset, lock - offset]
    middles = [m for m in middles if (0.0 <= m <= np.pi if proper else abs(m) <= np.pi / 2)]
    outer = [0.0, 1e-300, -1e-300, 0.3, -2.0, np.pi, -np.pi, np.pi - 1e-15, -np.pi + 1e-15, np.pi / 2]
    angles = np.array([[a, m, c] for m in middles for a in outer for c in outer[:6]])
    q = _euler.quaternion_of_spec(angles, sequence, frame)
    fixed = np.array(
        [
            [1.0, 0.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0, 0.0],
            [-1.0, -0.0, 0.0, -0.0],
            [0.0, 1.0, 0.0, 0.0],
            [-0.0, 0.0, -1.0, 0.0],
            [0.0, -0.0, -0.0, -1.0],
            [0.5, 0.5, 0.5, 0.5],
            [-0.5, 0.5, -0.5, 0.5],
            [np.sqrt(0.5), 0.0, np.sqrt(0.5), 0.0],
            [0.0, np.sqrt(0.5), -np.sqrt(0.5), 0.0],
            [1.0, 1e-300, -1e-300, 5e-324],
            [1e-17, 0.6, 0.0, -0.8],
        ]
    )
    return np.vstack([fixed, q, -q])


@pytest.mark.parametrize("frame", core.FRAMES)
@pytest.mark.parametrize("sequence", core.SEQUENCES)
def test_euler_angles_encode_as_the_reference_does(sequence: str, frame: str) -> None:
    from core import _euler

    q = np.vstack([_euler_edges(sequence, frame), unit_rows(20_000, 22)])
    angles, locked = _euler.euler_of_spec(q, sequence, frame)
    expected, expected_locked = _euler.euler_of_spec_reference(q, sequence, frame)
    np.testing.assert_array_equal(locked, expected_locked)
    assert locked.sum() > 100  # the edges reach the locks
    np.testing.assert_allclose(angles, expected, rtol=0, atol=TOLERANCE)
    assert (np.signbit(angles) == np.signbit(expected)).all()  # no -0.0 where the reference has none
    assert (np.abs(angles[:, [0, 2]]) <= np.pi).all()


@pytest.mark.parametrize("frame", core.FRAMES)
@pytest.mark.parametrize("sequence", ["ZYX", "XYX", "YZY", "XZY"])
def test_euler_angles_are_the_same_bits_a_row_at_a_time_and_several_at_once(sequence: str, frame: str) -> None:
    # The kernel's first and last passes take four rows at a time with AVX2 (two otherwise) and the last rows of a
    # block one at a time (the scalar code): a row's angles, lock flag and signed zeros cannot depend on which.
    from core._euler import GIMBAL_LOCK_TOLERANCE, _kernel_tables

    def kernel(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        bounds = (GIMBAL_LOCK_TOLERANCE, np.pi - GIMBAL_LOCK_TOLERANCE)
        return _native.euler_from_quaternion(rows, *_kernel_tables(sequence, frame), bounds)

    q = np.vstack([_euler_edges(sequence, frame), unit_rows(40, 24)])
    angles, locked = kernel(q)
    assert locked.sum() > 10  # the edges reach the locks, and the rows finished again near them
    for i in range(q.shape[0]):
        alone, alone_locked = kernel(q[i : i + 1])
        assert alone_locked[0] == locked[i]
        np.testing.assert_array_equal(alone[0], angles[i])
        assert (np.signbit(alone[0]) == np.signbit(angles[i])).all()


def _axis_angle_edges() -> np.ndarray:
    """Identity, w = -1, half turns within and just outside HALF_TURN_TOLERANCE, tiny turns, signed zeros."""
    from core import _axis_angle

    edges = [EDGES, -EDGES, [[-1.0, -0.0, 0.0, -0.0], [1.0, -0.0, -0.0, -0.0], [-0.0, 0.0, -0.6, 0.8]]]
    for w in (0.0, 1e-17, _axis_angle._HALF_TURN_W, _axis_angle._HALF_TURN_W * (1 + 1e-6), 1e-13, 1e-12):
        for axis in ([0.0, 0.6, -0.8], [-1e-14, 0.0, 1.0], [-1.0, 0.0, 0.0], [1e-17, -0.6, 0.8], [0.48, 0.6, -0.64]):
            row = np.array([w, *axis])
            row[1:] *= np.sqrt(1 - w * w) / np.linalg.norm(axis)
            edges += [[row], [-row]]
    for size in (1e-300, 1e-200, 1e-160, 1e-150, 1e-140, 1e-17, 1e-8):
        edges += [[[1.0, size, -size, 0.5 * size]], [[-1.0, -0.0, size, 0.0]], [[1.0, 0.0, 0.0, -size]]]
    return np.vstack(edges)


@pytest.mark.parametrize("encoder", ["rotation vector", "axis-angle", "MRP"])
def test_the_snapping_encoders_give_the_same_bits_a_row_at_a_time_and_several_at_once(encoder: str) -> None:
    # Their first passes (the canonical sign and the half-turn snap) take four rows at a time with AVX2, two
    # otherwise, and the last rows one at a time: a row's result, signed zeros included, cannot depend on which.
    from core._axis_angle import _HALF_TURN_W, HALF_TURN_TOLERANCE

    def kernel(rows: np.ndarray) -> list[np.ndarray]:
        if encoder == "rotation vector":
            return [_native.rotation_vector_from_quaternion(rows, _HALF_TURN_W, HALF_TURN_TOLERANCE)]
        if encoder == "axis-angle":
            return list(_native.axis_angle_from_quaternion(rows, _HALF_TURN_W, HALF_TURN_TOLERANCE))
        return [_native.mrp_from_quaternion(rows, _HALF_TURN_W, HALF_TURN_TOLERANCE)]

    t = HALF_TURN_TOLERANCE  # half turns whose first component is the tolerance itself: the next one leads
    at_tolerance = [[0.0, t, -0.6, 0.8], [0.0, -t, 0.0, -1.0], [1e-17, t, t, -1.0], [-1e-17, -t, -t, 1.0]]
    q = np.vstack([_axis_angle_edges(), at_tolerance, unit_rows(40, 25)])
    together = kernel(q)
    for i in range(q.shape[0]):
        for whole, alone in zip(together, kernel(q[i : i + 1]), strict=True):
            np.testing.assert_array_equal(alone[0], whole[i])
            assert (np.signbit(alone[0]) == np.signbit(whole[i])).all()


@pytest.mark.parametrize("n", [1, 7, 300, 20_000])
def test_rotation_vectors_and_axis_angles_encode_as_the_reference_does(n: int) -> None:
    from core import _axis_angle

    q = np.vstack([_axis_angle_edges(), unit_rows(n, 23)])
    rotvec = _axis_angle.rotation_vector_from_quaternion(q)
    expected = _axis_angle.rotation_vector_from_quaternion_reference(q)
    np.testing.assert_allclose(rotvec, expected, rtol=0, atol=TOLERANCE)
    assert (np.signbit(rotvec) == np.signbit(expected)).all()
    for tiny in (True, False):  # the reference takes the scaled axes for a whole batch where one row needs them
        rows = q if tiny else q[np.linalg.norm(q[:, 1:], axis=1) >= 1e-150]
        got = _axis_angle.axis_angle_from_quaternion(rows)
        for a, b in zip(got, _axis_angle.axis_angle_from_quaternion_reference(rows), strict=True):
            np.testing.assert_allclose(a, b, rtol=0, atol=TOLERANCE)
            assert (np.signbit(a) == np.signbit(b)).all()


# 2D, inverse and nlerp: each kernel repeats its reference's arithmetic, so they agree to the last bit, signed
# zeros included; but angles and complex numbers, whose vectorised atan2, sine and cosine are within an ulp of
# libm's (numpy's), which the 1e-15 leaves room for.

COMPLEX_EDGES = np.array(
    [
        [1.0, 0.0],
        [-1.0, 0.0],
        [-1.0, -0.0],  # atan2 gives -pi: the angle is pi
        [0.0, 1.0],
        [0.0, -1.0],
        [-0.0, 1.0],
        [0.0, 0.0],
        [-0.0, -0.0],
        [np.sqrt(0.5), -np.sqrt(0.5)],
        [1.0 - 1e-16, 1e-8],
        [-1.0 + 1e-16, -1e-8],
        [5e-324, -1.0],
        [1e-300, 1.0],
    ]
)


def same(a: np.ndarray, b: np.ndarray) -> None:
    """Within 1e-15, and with the same signed zeros."""
    close(a, b)
    zero = (a == 0) & (b == 0)
    assert not (np.signbit(a[zero]) != np.signbit(b[zero])).any()


def complex_rows(n: int, seed: int) -> np.ndarray:
    """n random unit complex numbers, then the edge cases (n > 0)."""
    theta = np.random.default_rng(seed).uniform(-np.pi, np.pi, n)
    rows = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    return np.concatenate([rows, COMPLEX_EDGES]) if n else rows


SIZES = [0, 1, 2, 7, 10_000]


@pytest.mark.parametrize("n", SIZES)
def test_complex_products_and_conjugates_match_the_reference(n: int) -> None:
    from core import _planar

    a, b = complex_rows(n, 21), complex_rows(n, 22)[::-1].copy()
    same(_native.complex_multiply(a, b), _planar.complex_multiply_reference(a, b))
    same(_native.conjugate(a), _planar.complex_conjugate_reference(a))
    if len(a):
        same(_native.complex_multiply(a[:1], b), _planar.complex_multiply_reference(a[:1], b))  # one broadcasts
        same(_native.complex_multiply(a, b[-1:]), _planar.complex_multiply_reference(a, b[-1:]))
        same(_native.complex_multiply(a[:1], b[-1:]), _planar.complex_multiply_reference(a[:1], b[-1:]))


@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan, 1.7e308])
def test_rotation_of_points_flags_what_is_not_finite(bad: float) -> None:
    z = np.vstack([complex_rows(3, 36)[:3], [[np.sqrt(0.5), np.sqrt(0.5)]]])  # 45 degrees
    points = np.ones((4, 2))
    points[3] = [bad, -bad]  # 1.7e308: finite, but x' = (x - y) cos 45 overflows
    assert _native.rotate_points(z[:3], points[:3])[1]
    assert not _native.rotate_points(z, points)[1]
    assert not _native.rotate_points(z[3:], points)[1]  # one rotation with N points


def test_every_pair_of_complex_edge_cases_multiplies_as_the_reference_does() -> None:
    from core import _planar

    every = np.array([[i, j] for i in range(len(COMPLEX_EDGES)) for j in range(len(COMPLEX_EDGES))])
    a, b = COMPLEX_EDGES[every[:, 0]], COMPLEX_EDGES[every[:, 1]]
    same(_native.complex_multiply(a, b), _planar.complex_multiply_reference(a, b))
    strided = np.asfortranarray(complex_rows(40, 23))[::3]
    same(_native.complex_multiply(strided, strided), _planar.complex_multiply_reference(strided, strided))


@pytest.mark.parametrize("n", SIZES)
def test_quaternion_conjugates_match_the_reference(n: int) -> None:
    from core._quaternion import quaternion_conjugate, quaternion_conjugate_reference

    q = np.concatenate([unit_rows(n, 24), EDGES, -EDGES, np.zeros((1, 4)), -np.zeros((1, 4))]) if n else unit_rows(0, 4)
    same(quaternion_conjugate(q), quaternion_conjugate_reference(q))
    same(quaternion_conjugate(q), q * np.array([1.0, -1.0, -1.0, -1.0]))  # and what a conjugate is


@pytest.mark.parametrize("width", [4, 2])
def test_conjugates_beyond_the_streaming_size_are_exact(width: int) -> None:
    """From 8 MiB of output the kernel writes by streaming stores, aligned to 16 bytes; else by plain ones. Both give
    the very bits of a negation (NaN's sign included), from an input aligned or not."""
    assert _native._LIBRARY is not None
    n = 8 * 1024 * 1024 // (8 * width) + 3  # past the threshold, and not a multiple of anything
    rows = np.random.default_rng(40).normal(size=(n, width))
    rows[:4] = np.array([[np.nan], [-np.nan], [0.0], [-0.0]])  # rows of NaNs and of zeros, of both signs
    expected = rows * np.array([1.0] + [-1.0] * (width - 1))
    expected.view(np.int64)[:, 1:] = rows.view(np.int64)[:, 1:] ^ np.int64(-(2**63))  # negation flips NaN's sign too
    assert_same_bits = np.testing.assert_array_equal
    assert_same_bits(_native.conjugate(rows).view(np.int64), expected.view(np.int64))
    buffer = np.zeros(n * width + 2)
    for in_offset, out_offset in [(1, 0), (0, 1), (1, 1)]:  # by 8 bytes: out unaligned takes the plain stores
        source = buffer[in_offset : in_offset + n * width]
        source[:] = rows.ravel()
        out = np.full(n * width + 1, 7.0)
        _native._LIBRARY.rs_conjugate(source.ctypes.data, out[out_offset:].ctypes.data, n, width)
        assert_same_bits(out[out_offset : out_offset + n * width].view(np.int64), expected.ravel().view(np.int64))
        assert out[n * width if out_offset == 0 else 0] == 7.0  # and nothing beyond the output


@pytest.mark.parametrize("convention", ["column_vectors", "row_vectors"])
@pytest.mark.parametrize("n", SIZES)
def test_2d_matrices_and_spinors_match_the_reference(n: int, convention: str) -> None:
    from core import _planar

    z = complex_rows(n, 25)
    expected = _planar.matrix_2d_from_complex_reference(z, convention=convention)
    same(_native.matrix_2d_from_complex(z, convention == "row_vectors"), expected)
    same(_planar.matrix_2d_from_complex(z, convention=convention), expected)
    same(_native.spinor_from_complex(z), _planar.spinor_from_complex_reference(z))
    spinors = _planar.spinor_from_complex_reference(z)
    same(_native.complex_from_spinor(spinors), _planar.complex_from_spinor_reference(spinors))
    same(_native.complex_from_spinor(z), _planar.complex_from_spinor_reference(z))  # the edges as spinors too


@pytest.mark.parametrize("convention", ["column_vectors", "row_vectors"])
@pytest.mark.parametrize("n", SIZES)
def test_2d_matrix_projection_matches_the_reference(n: int, convention: str) -> None:
    from core import _planar

    z = complex_rows(n, 26)[: n + 6]  # and the edges of unit norm
    rng = np.random.default_rng(27)
    m = _planar.matrix_2d_from_complex_reference(z, convention=convention) + rng.normal(scale=1e-9, size=(len(z), 2, 2))
    if n:  # the public path refuses an empty batch
        got, defect, _ = _planar.complex_from_matrix_2d(m, convention=convention)
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(_native, "KERNELS", "numpy")
            expected, defect_reference, _ = _planar.complex_from_matrix_2d(m, convention=convention)
        same(got, expected)
        same(defect, defect_reference)
    checked = m.transpose(0, 2, 1) if convention == "row_vectors" else m  # a view, read in place
    same(_native.complex_from_matrix_2d(checked), _planar.complex_of_checked_matrix_2d_reference(checked))
    exact = np.array([[[1.0, -0.0], [0.0, 1.0]], [[-1.0, 0.0], [-0.0, -1.0]], [[0.0, -1.0], [1.0, 0.0]]])
    same(_native.complex_from_matrix_2d(exact), _planar.complex_of_checked_matrix_2d_reference(exact))


@pytest.mark.parametrize("n", SIZES)
def test_angles_and_complex_numbers_match_the_reference(n: int) -> None:
    from core import _planar

    rng = np.random.default_rng(28)
    theta = rng.uniform(-4.0, 4.0, n) * 10.0 ** rng.integers(-8, 6, n)
    if n:
        edges = [0.0, -0.0, np.pi, -np.pi, np.pi / 2, -np.pi / 2, 1e-300, -5e-324, 2 * np.pi, 1e300]
        theta = np.concatenate([theta, edges])
    same(_native.complex_from_angle(theta), _planar.complex_from_angle_reference(theta))
    z = complex_rows(n, 29)
    got = _native.angle_from_complex(z)
    same(got, _planar.angle_from_complex_reference(z))
    assert ((got > -np.pi) & (got <= np.pi)).all()


@settings(max_examples=200, deadline=None)
@given(hnp.arrays(np.float64, (4, 2), elements=st.floats(-1, 1, allow_subnormal=True)))
def test_the_2d_kernels_match_on_any_numbers(rows: np.ndarray) -> None:
    from core import _planar

    same(_native.complex_multiply(rows, rows[::-1].copy()), _planar.complex_multiply_reference(rows, rows[::-1]))
    same(_native.conjugate(rows), _planar.complex_conjugate_reference(rows))
    same(_native.complex_from_spinor(rows), _planar.complex_from_spinor_reference(rows))
    same(_native.spinor_from_complex(rows), _planar.spinor_from_complex_reference(rows))
    same(_native.angle_from_complex(rows), _planar.angle_from_complex_reference(rows))


def test_the_2d_operations_give_the_same_answers_with_either_backend() -> None:
    """compose, inverse, apply and every 2D encoder and decoder through the public core, with either backend."""
    a, b = (
        rows[np.abs(np.hypot(rows[:, 0], rows[:, 1]) - 1) < 1e-15]
        for rows in (complex_rows(3000, 30), complex_rows(3000, 31))
    )  # unit: the edges but zero
    points = np.random.default_rng(32).normal(size=(len(a), 2))

    def run() -> list[np.ndarray]:
        out = [core.compose([a, b], 2), core.compose([a[:1], b], 2), core.inverse(a, 2), core.apply(a, points, 2)]
        out.append(core.apply(a[:1], points, 2))
        unit = core.compose([a, b, a[::-1].copy()], 2)
        for name, conventions in [
            ("angle_2d", {"unit": "rad"}),
            ("angle_2d", {"unit": "deg"}),
            ("spinor_2d", {}),
            ("matrix_2d", {"convention": "column_vectors"}),
            ("matrix_2d", {"convention": "row_vectors"}),
        ]:
            encoded = core.encode(unit, 2, name, conventions)
            # degrees compared in radians: the C kernel's atan2 is within an ulp of libm's in radians, which
            # is 57 times more in degrees
            scale = np.rad2deg(1.0) if conventions.get("unit") == "deg" else 1.0
            out += [np.asarray(v) / scale for v in encoded.values.values()]
            out.append(core.decode(name, encoded.values, conventions).hub)
        return out

    got = run()
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(_native, "KERNELS", "numpy")
        expected = run()
    for x, y in zip(got, expected, strict=True):
        same(x, y)


@pytest.mark.parametrize("method", ["nlerp", "nlerp_blow"])
@pytest.mark.parametrize("dimension", [3, 2])
@pytest.mark.parametrize("keys", [2, 7])
@pytest.mark.parametrize("n", SIZES)
def test_nlerp_matches_the_reference(n: int, keys: int, dimension: int, method: str) -> None:
    from core.interpolate import _base

    rotations = core.random(keys, dimension, 33)
    times = np.cumsum(np.random.default_rng(34).uniform(0.1, 1.0, keys))
    interpolator = core.make_interpolator(method, times, rotations, dimension=dimension)
    t = np.random.default_rng(35).uniform(times[0], times[-1], n)
    if n:
        t[: min(n, keys)] = times[: min(n, keys)]  # fractions of 0 and 1: the keys themselves
    index, fraction = _base._locate_reference(times, t)
    expected = interpolator._evaluate_reference(index, fraction)
    same(_native.nlerp(interpolator.keys, interpolator._chord_sum, interpolator._blow, times, t), expected)
    same(interpolator(t), expected)
    if n:
        at_keys = interpolator(times)
        np.testing.assert_allclose(at_keys, interpolator.keys, rtol=0, atol=1e-15)


@pytest.mark.parametrize("convention", ["column_vectors", "row_vectors"])
@pytest.mark.parametrize("n", SIZES)
def test_2d_matrix_checks_match_the_reference(n: int, convention: str) -> None:
    from core import _matrix, _planar

    rng = np.random.default_rng(37)
    z = complex_rows(n, 38)[: n + 6]
    m = _planar.matrix_2d_from_complex_reference(z, convention=convention)
    m = m * rng.choice([1.0, -1.0, 1.5, 1e-3, 1e50], size=(len(m), 1, 1))  # reflections, scaled, singular-ish
    m += rng.normal(scale=1e-7, size=m.shape) * rng.integers(0, 2, size=(len(m), 1, 1))
    got = _native.complex_from_matrix_2d_checked(m, convention == "row_vectors")
    assert got is not None
    column = m.transpose(0, 2, 1) if convention == "row_vectors" else m
    det = column[:, 0, 0] * column[:, 1, 1] - column[:, 0, 1] * column[:, 1, 0]
    same(got[0], _planar.complex_of_checked_matrix_2d_reference(column))
    same(got[1], det)
    if n:
        defect = _matrix.orthogonality_defect(column)
        np.testing.assert_allclose(got[2], defect, rtol=1e-15, atol=TOLERANCE)


@pytest.mark.parametrize("odd", [np.nan, np.inf, 1e101, -1e101], ids=["nan", "inf", "above 1e100", "below -1e100"])
def test_the_2d_matrix_checks_decline_what_needs_the_careful_path(odd: float) -> None:
    m = np.tile(np.eye(2), (100, 1, 1))
    m[57, 1, 0] = odd
    assert _native.complex_from_matrix_2d_checked(m, False) is None
    assert _native.complex_from_matrix_2d_checked(np.tile(np.eye(2) * 1e-101, (3, 1, 1)), False) is None
    quarter_turns = np.array([[[0.0, -1.0], [1.0, 0.0]], [[0.0, 1.0], [-1.0, 0.0]], np.zeros((2, 2))])
    fused = _native.complex_from_matrix_2d_checked(quarter_turns, False)  # zeros are not tiny: no rescaling
    assert fused is not None
    np.testing.assert_array_equal(fused[0][:2], [[0.0, 1.0], [0.0, -1.0]])
    np.testing.assert_array_equal(fused[1], [1.0, 1.0, 0.0])  # the zero matrix: det 0, refused by the caller


@pytest.mark.parametrize("normalize", [False, True])
def test_the_2d_matrix_decoder_refuses_and_projects_as_the_reference_does(normalize: bool) -> None:
    from core import _planar

    rng = np.random.default_rng(39)
    m = _planar.matrix_2d_from_complex_reference(complex_rows(500, 40)[:500])
    m[100:120] += rng.normal(scale=1e-3, size=(20, 2, 2))  # beyond the tolerance: refused, or projected
    m[300] = [[1e-120, 0.0], [0.0, 1e-120]]  # all tiny: the careful path rescales it
    if normalize:
        m[400] = [[3e120, -4e120], [4e120, 3e120]]  # huge too
    outcomes = []
    for backend in ("c", "numpy"):
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(_native, "KERNELS", backend)
            try:
                z, defect, _ = _planar.complex_from_matrix_2d(m, normalize=normalize)
                outcomes.append((z, defect))
            except core.InvalidRotationError as refused:
                outcomes.append((str(refused), refused.index))
            with pytest.raises(core.InvalidRotationError, match="reflection") as reflection:
                _planar.complex_from_matrix_2d(m * np.array([[1.0, 1.0], [-1.0, -1.0]]))
            assert reflection.value.index == 0
            with pytest.raises(core.NonFiniteError) as not_finite:
                _planar.complex_from_matrix_2d(np.where(np.arange(500)[:, None, None] == 250, np.nan, m))
            assert not_finite.value.index == 250
    (c, numpy_) = outcomes
    if normalize:
        same(c[0], numpy_[0])
        np.testing.assert_allclose(c[1], numpy_[1], rtol=1e-15, atol=TOLERANCE)
    else:
        assert c == numpy_ and c[1] == 100


# The vectorised sine and cosine (core/_kernels.c, at its end) of the 2D angle and slerp kernels: fdlibm's
# polynomials after its three-part reduction by pi/2 below 2^20 pi/2, libm's sin and cos beyond (and for inf and NaN).

SINCOS_BOUND = 2**20 * np.pi / 2  # the double below 2^20 pi/2: the last numbers of the vector path lie under it
#: The doubles below the bound nearest a multiple k pi/2, where the reduction cancels most (70 to 72 bits, found
#: over every k up to 2^20 by exact integer arithmetic): the third part of pi/2 makes them libm's to the bit.
CLOSEST_TO_QUARTER_TURNS = np.array(
    [1285231.8377688916, 642615.9188844458, 321307.9594422229, 1240324.3415821523, 871790.3905748408]
    + [826882.8943881015, 413441.44719405076, 1330139.333955631, 1195416.845395413, 597708.4226977065]
)


def _sin_cos_edges() -> np.ndarray:
    """Signed zeros, subnormals, tiny numbers, multiples of pi/4 and pi/2 and their neighbours, both sides of the
    reduction bound, huge numbers, infinities and NaN."""
    tiny = [0.0, 5e-324, 1e-310, 2.2250738585072014e-308, 1e-300, 2.0**-27, 1e-8]
    multiples = np.array([k * np.pi / 4 for k in range(1, 17)] + [k * np.pi / 2 for k in (1e3, 2**19, 2**20 - 1)])
    near = np.concatenate([multiples, np.nextafter(multiples, 0.0), np.nextafter(multiples, np.inf)])
    bound = [SINCOS_BOUND, np.nextafter(SINCOS_BOUND, 0.0), np.nextafter(SINCOS_BOUND, np.inf), 2.0**20 * 1.5]
    huge = [2.0**21, 1e8, 1e22, 1e300, 1.7976931348623157e308, np.inf, np.nan]
    values = np.concatenate([tiny, near, CLOSEST_TO_QUARTER_TURNS, bound, huge])
    return np.concatenate([values, -values])


def test_the_vectorised_sine_and_cosine_are_within_an_ulp_of_libms() -> None:
    rng = np.random.default_rng(40)
    n = 600_000
    samples = [
        rng.uniform(-np.pi / 4, np.pi / 4, n),  # no reduction
        rng.uniform(-2 * np.pi, 2 * np.pi, n),
        rng.uniform(-1e3, 1e3, n),
        rng.uniform(-SINCOS_BOUND, SINCOS_BOUND, n),
        rng.choice([-1.0, 1.0], n) * 10.0 ** rng.uniform(-310, 7, n),  # every scale, across the bound
        rng.integers(-(2**20), 2**20, n) * (np.pi / 2),  # the reduction's second and third parts
        np.nextafter(rng.integers(-(2**21), 2**21, n) * (np.pi / 4), rng.choice([-np.inf, np.inf], n)),
    ]
    for x in samples:
        sine, cosine = _native.sin_cos(x)
        for got, expected in ((sine, np.sin(x)), (cosine, np.cos(x))):  # numpy's sin and cos are libm's here
            apart = _ulps_apart(got, expected)
            assert apart.max() <= 1
            assert (apart == 0).mean() > 0.9  # mostly the same bits
            assert (np.signbit(got) == np.signbit(expected)).all()
        two = _native.sin_cos(x, lanes=2)  # each width gives the same bits
        np.testing.assert_array_equal(two[0], sine)
        np.testing.assert_array_equal(two[1], cosine)
    x = _sin_cos_edges()
    with np.errstate(invalid="ignore"):
        expected_sine, expected_cosine = np.sin(x), np.cos(x)
    for lanes in (0, 2):
        sine, cosine = _native.sin_cos(x, lanes)
        assert _ulps_apart(sine, expected_sine)[~np.isnan(x)].max() <= 1
        assert _ulps_apart(cosine, expected_cosine)[~np.isnan(x)].max() <= 1
        assert (np.signbit(sine) == np.signbit(expected_sine))[~np.isnan(x)].all()  # sin(-0.0) = -0.0, ...
        exact = (np.abs(x) <= 1e-8) | ~(np.abs(x) < SINCOS_BOUND)  # sin x = x and cos x = 1; libm's own beyond
        exact |= np.isin(np.abs(x), CLOSEST_TO_QUARTER_TURNS)
        np.testing.assert_array_equal(sine[exact], expected_sine[exact])
        np.testing.assert_array_equal(cosine[exact], expected_cosine[exact])


@pytest.mark.parametrize("n", [1, 3, 255, 256, 257, 5_003])
def test_angles_become_complex_numbers_as_the_reference_does(n: int) -> None:
    """Blocks of 256 and lanes of 4 or 2, cut anywhere; random angles of every size and the edges, a slow (huge)
    number in some blocks; a non-finite angle (refused before the kernel) gives libm's NaN, and no crash."""
    from core import _planar

    rng = np.random.default_rng(41)
    theta = np.concatenate([rng.uniform(-4.0, 4.0, n) * 10.0 ** rng.integers(-300, 9, n), _sin_cos_edges()])
    theta = theta[np.random.default_rng(42).permutation(len(theta))][: max(n, 3)]
    theta = np.concatenate([theta, _sin_cos_edges()])
    with np.errstate(invalid="ignore"):
        expected = _planar.complex_from_angle_reference(theta)
    got = _native.complex_from_angle(theta)
    finite = np.isfinite(theta)
    same(got[finite], expected[finite])
    np.testing.assert_array_equal(got[~finite], expected[~finite])  # NaN


def _complex_near_half_turns() -> np.ndarray:
    """Rows whose angle is within a few ulps of +-pi or exactly +-pi (a -0.0 imaginary part gives -pi, then pi)."""
    tiny = np.array([0.0, 5e-324, 1e-300, 1e-17, 1.2246467991473532e-16, 4e-16, 1e-15, 1e-14, 2e-14])
    rows = [np.stack([-np.ones_like(tiny), tiny], axis=1), np.stack([-np.ones_like(tiny), -tiny], axis=1)]
    theta = np.pi - np.arange(1, 40) * 2.0**-51
    rows += [np.stack([np.cos(t), np.sin(t)], axis=1) for t in (theta, -theta)]
    rows.append([[-1.0, -0.0], [-0.0, -0.0], [-5e-324, -0.0], [-1e300, -1e-300], [-1e-300, -0.0]])
    # about the midpoint between -pi and the next double up, where atan2's rounding decides whether the angle
    # becomes pi: an ulp there would be a jump of 2 pi
    y = -np.linspace(3.2e-16, 3.6e-16, 401)
    rows.append(np.stack([-np.ones_like(y), y], axis=1))
    return np.vstack(rows)


@pytest.mark.parametrize("n", [1, 3, 255, 256, 257, 5_003])
def test_complex_numbers_become_angles_as_the_reference_does(n: int) -> None:
    from core import _planar

    z = np.vstack([complex_rows(n, 43), _complex_near_half_turns(), COMPLEX_EDGES])
    z = z[np.random.default_rng(44).permutation(len(z))]  # the edges in every lane and block
    got, expected = _native.angle_from_complex(z), _planar.angle_from_complex_reference(z)
    same(got, expected)
    assert (np.signbit(got) == np.signbit(expected)).all()  # +-0.0 as the reference has them
    assert ((got > -np.pi) & (got <= np.pi)).all()
    near = np.abs(np.abs(expected) - np.pi) <= 1e-14  # done again with libm's atan2: the same bits
    np.testing.assert_array_equal(got[near], expected[near])
    assert near.sum() > 50
    huge = np.array([[np.inf, 1.0], [-np.inf, -0.0], [1.0, np.inf], [np.inf, -np.inf], [np.nan, 1.0], [1e308, 1e308]])
    np.testing.assert_array_equal(_native.angle_from_complex(huge), _planar.angle_from_complex_reference(huge))


@pytest.mark.parametrize("dimension", [3, 2])
@pytest.mark.parametrize("keys", [2, 9])
@pytest.mark.parametrize("n", [1, 255, 257, 5_003])
def test_the_arc_kernel_of_slerp_matches_the_reference(dimension: int, keys: int, n: int) -> None:
    from core.interpolate import _base, geodesic

    rotations = core.random(keys, dimension, 45)
    times = np.cumsum(np.random.default_rng(46).uniform(0.1, 1.0, keys))
    interpolator = core.make_interpolator("slerp", times, rotations, dimension=dimension)
    t = np.concatenate([np.random.default_rng(47).uniform(times[0], times[-1], n), times])
    index, fraction = _base._locate_reference(times, t)
    got = _native.arc(interpolator._start, interpolator._direction, np.atleast_1d(interpolator._angle), times, t)
    expected = geodesic._arc(
        geodesic._take(interpolator._start, index),
        geodesic._take(interpolator._direction, index),
        geodesic._take(interpolator._angle, index),
        fraction,
    )
    same(got, expected)
    half = np.array([[1.0, 0.0], [-1.0, 0.0]])  # 2D, a half turn: angle pi, sin(f pi) and cos(f pi) exactly at f = 1
    fractions = np.array([0.0, 0.25, 0.5, 1.0 - 2.0**-53, 1.0])
    start, direction, angle = half[:1], np.array([[0.0, 1.0]]), np.array([np.pi])
    ends = np.array([0.0, 1.0])  # one segment over [0, 1]: its fractions are the sample times
    same(_native.arc(start, direction, angle, ends, fractions), geodesic._arc(start, direction, angle, fractions))
