"""3x3 matrices: Shepperd's conversion at the hard cases, orthogonality defect, projection, conventions."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import core
from core import orthogonality_defect, project_to_rotation, quaternion_from_matrix
from core._matrix import _det3
from core_helpers import ROUND_TRIP, quaternion_angle_between, random_unit_vectors, to_scipy


def test_half_turns_about_every_axis_are_exact(rng):
    """trace = -1: the formulas that divide by w fail here; Shepperd's pivot does not."""
    axes = np.concatenate([np.eye(3), random_unit_vectors(rng, 2000)])
    m = 2 * axes[:, :, None] * axes[:, None, :] - np.eye(3)  # R = 2 a a^T - I, a half turn
    q, defect, _ = quaternion_from_matrix(m)
    assert defect.max() < 1e-14
    expected = np.c_[np.zeros(len(axes)), axes]
    assert quaternion_angle_between(q, expected).max() <= 4e-15


@pytest.mark.parametrize("angle", [0.0, 1e-12, 1e-9, 1e-4, 1.0, np.pi - 1e-4, np.pi - 1e-9, np.pi - 1e-12, np.pi])
def test_every_angle_round_trips(angle, rng):
    axes = random_unit_vectors(rng, 1000)
    r = Rotation.from_rotvec(axes * angle)
    q, _, _ = quaternion_from_matrix(r.as_matrix())
    assert quaternion_angle_between(q, r.as_quat(scalar_first=True)).max() <= ROUND_TRIP
    assert np.allclose(np.linalg.norm(q, axis=1), 1, atol=1e-15)


def test_agrees_with_scipy_on_random_matrices(random_q):
    m = to_scipy(random_q).as_matrix()
    q, _, _ = quaternion_from_matrix(m)
    np.testing.assert_allclose(
        core.canonical(q), Rotation.from_matrix(m).as_quat(canonical=True, scalar_first=True), atol=5e-16
    )


@pytest.mark.parametrize("n", [50, 5000])  # a few matrices and a batch take different evaluation orders
@pytest.mark.parametrize("d", [2, 3])
def test_orthogonality_defect_is_the_frobenius_norm(n, d, rng):
    m = rng.standard_normal((n, d, d))
    expected = np.linalg.norm(np.swapaxes(m, 1, 2) @ m - np.eye(d), axis=(1, 2))
    np.testing.assert_allclose(orthogonality_defect(m), expected, rtol=1e-13)
    assert orthogonality_defect(np.broadcast_to(np.eye(d), (n, d, d))).max() == 0


@pytest.mark.parametrize("n", [50, 5000])
def test_determinants_agree_with_numpy(n, rng):
    m = rng.standard_normal((n, 3, 3))
    np.testing.assert_allclose(_det3(m), np.linalg.det(m), rtol=0, atol=1e-14 * np.abs(m).max() ** 3)


@pytest.mark.parametrize("n", [1, 100])
def test_matrices_whose_gram_matrix_overflows_are_refused_or_projected(n, rng):
    """Entries of 1e200 overflow M^T M: the defect is inf (not NaN) for a few matrices and for a batch."""
    r = Rotation.random(n, rng=rng).as_matrix()
    with np.errstate(over="ignore"):
        assert np.isposinf(orthogonality_defect(r * 1e200)).all()
    with pytest.raises(core.InvalidRotationError, match=r"got \|M\^T M - I\| = inf$") as info:
        quaternion_from_matrix(r * 1e200)
    assert info.value.index == 0
    q, defect, _ = quaternion_from_matrix(r * 1e200, normalize=True)
    assert np.isposinf(defect).all()
    assert quaternion_angle_between(q, Rotation.from_matrix(r).as_quat(scalar_first=True)).max() <= 1e-14
    z = core.complex_from_angle(rng.uniform(-np.pi, np.pi, n))
    with pytest.raises(core.InvalidRotationError, match=r"got \|M\^T M - I\| = inf$"):
        core.decode("matrix_2d", {"matrix": core.matrix_2d_from_complex(z) * 1e200})


@pytest.mark.parametrize("n", [1, 100])
def test_a_gram_entry_of_inf_minus_inf_gives_an_inf_defect_not_nan(n):
    """Columns (s, s, 0) and (-s, s, 0) at s = 1e200: their dot product rounds to -inf + inf = NaN where the BLAS
    kernel (chosen by the CPU) has no fused multiply-add, and a NaN defect passes every tolerance. The diagonal is
    inf, and so must be the defect: the matrix is refused, not rescaled into a rotation. With FMA the kernel's sums
    stay inf, so this fails only on a CPU without it (as under `qemu-x86_64 -cpu Nehalem`), where it did."""
    s = 1e200
    m = np.broadcast_to(np.array([[s, -s, 0.0], [s, s, 0.0], [0.0, 0.0, 1.0]]), (n, 3, 3)).copy()  # det 2 s^2 > 0
    with np.errstate(over="ignore"):
        assert np.isposinf(orthogonality_defect(m)).all()
    with pytest.raises(core.InvalidRotationError, match=r"got \|M\^T M - I\| = inf$"):
        quaternion_from_matrix(m)
    nan = m.copy()
    nan[0, 2, 2] = np.nan  # a NaN entry stays NaN (inputs are checked for it before)
    with np.errstate(over="ignore", invalid="ignore"):
        assert np.isnan(orthogonality_defect(nan)[0])


def test_projection_is_the_svd_polar_factor(rng):
    r = Rotation.random(200, rng=rng).as_matrix()
    m = r + rng.normal(scale=0.05, size=r.shape)
    u, _, vt = np.linalg.svd(m)
    polar = u @ np.diag([1, 1, 1.0]) @ vt
    assert np.all(np.linalg.det(m) > 0)
    np.testing.assert_allclose(project_to_rotation(m), polar, atol=1e-14)
    p = project_to_rotation(m)
    np.testing.assert_allclose(p @ np.swapaxes(p, 1, 2), np.broadcast_to(np.eye(3), p.shape), atol=1e-14)
    # the polar factor is the nearest rotation: nudging it never brings it closer
    nudged = p @ Rotation.from_rotvec(rng.normal(scale=1e-3, size=(200, 3))).as_matrix()
    assert np.all(np.linalg.norm(m - p, axis=(1, 2)) <= np.linalg.norm(m - nudged, axis=(1, 2)))


def test_normalize_projects_onto_the_nearest_rotation(rng):
    r = Rotation.random(100, rng=rng).as_matrix()
    m = r + rng.normal(scale=0.01, size=r.shape)
    q, defect, _ = quaternion_from_matrix(m, normalize=True)
    np.testing.assert_allclose(defect, orthogonality_defect(m), rtol=1e-12)
    u, _, vt = np.linalg.svd(m)
    expected = Rotation.from_matrix(u @ vt).as_quat(scalar_first=True)
    assert quaternion_angle_between(q, expected).max() <= 1e-14


@pytest.mark.parametrize("kind", ["scaled", "stretched", "noisy"])
def test_within_tolerance_is_accepted_and_projected_exactly(kind, rng):
    """Regression: Shepperd's formulas alone were off by about half the defect (1.5e-7 rad here)."""
    r = Rotation.random(200, rng=rng).as_matrix()
    if kind == "scaled":
        m = r * (1 + 2e-7)
    elif kind == "stretched":
        m = r @ np.diag([1 + 2.5e-7, 1 - 2e-7, 1 + 1e-7])
    else:
        m = r + rng.normal(scale=1e-7, size=r.shape)
    q, defect, _ = quaternion_from_matrix(m)
    assert defect.max() <= 1e-6 and defect.min() > 5e-8
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1, atol=1e-15)
    u, _, vt = np.linalg.svd(m)
    polar = Rotation.from_matrix(u @ vt).as_quat(scalar_first=True)
    assert quaternion_angle_between(q, polar).max() <= 1e-14


def test_row_vectors_convention_reads_the_transpose(random_q):
    m = to_scipy(random_q[:100]).as_matrix()
    q_row, _, _ = quaternion_from_matrix(m.transpose(0, 2, 1), convention="row_vectors")
    q_col, _, _ = quaternion_from_matrix(m)
    np.testing.assert_array_equal(q_row, q_col)


def test_errors_and_projection_across_blocks_and_conventions(random_q, rng):
    """The checks run block by block: the first bad row is still found, in either convention."""
    m = to_scipy(random_q).as_matrix()
    bad = m.copy()
    bad[9000] = np.diag([1.0, -1.0, 1.0])
    bad[9500] = -np.eye(3)
    with pytest.raises(core.InvalidRotationError, match=r"got det = -1 \(a reflection\)") as info:
        quaternion_from_matrix(bad)
    assert info.value.index == 9000
    noisy = m.copy()
    noisy[[5000, 7000]] += rng.normal(scale=0.05, size=(2, 3, 3))
    with pytest.raises(core.InvalidRotationError, match="^Expected an orthogonal matrix") as info:
        quaternion_from_matrix(noisy.transpose(0, 2, 1), convention="row_vectors")
    assert info.value.index == 5000
    q, defect, _ = quaternion_from_matrix(noisy.transpose(0, 2, 1), convention="row_vectors", normalize=True)
    u, _, vt = np.linalg.svd(noisy[[5000, 7000]])
    expected = Rotation.from_matrix(u @ vt).as_quat(scalar_first=True)
    assert quaternion_angle_between(q[[5000, 7000]], expected).max() <= 1e-14
    assert (
        quaternion_angle_between(np.delete(q, [5000, 7000], axis=0), np.delete(random_q, [5000, 7000], axis=0)).max()
        <= 1e-14
    )
    np.testing.assert_allclose(defect, orthogonality_defect(noisy), rtol=1e-9, atol=1e-15)
