"""2D rotations, with the unit complex number as hub.

Conventions
-----------
* A 2D rotation by ``theta`` (counter-clockwise, radians) is the unit complex
  number ``(re, im) = (cos theta, sin theta)``, stored as rows of shape (N, 2).
  It rotates the point ``p = x + iy`` as ``z p``; composition is the product.
* ``angle_2d``: ``theta``; output wrapped to (-pi, pi].
* ``spinor_2d``: the half-angle number ``(cos theta/2, sin theta/2)``, which
  rotates as ``s p s*`` (the 2D shadow of ``q p q*``). ``s`` and ``-s`` are
  the same rotation; output is canonical: ``re > 0``, or ``re == 0`` and
  ``im > 0``.
* ``matrix_2d``: ``[[c, -s], [s, c]]`` for column vectors (``v' = M v``), or
  its transpose for row vectors (``v' = v M``).
* In 3D a 2D rotation is the rotation by ``theta`` about +z.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from . import _native
from ._arrays import DEFAULT_TOLERANCE, as_batch, first_index, require_finite, row_norms, wrap_angle
from ._errors import DimensionError, InvalidRotationError
from ._matrix import _refuse_invalid, check_convention, check_rotation_matrices, project_to_rotation
from ._quaternion import MEAN_RESOLUTION, normalize_rows, scaled_weights


def complex_from_angle(theta: np.ndarray) -> np.ndarray:
    """Unit complex numbers (N, 2) of angles (N,) in radians."""
    # numpy's float64 cosine and sine are libm's here, a call per number: the C kernel's vectorised sine and
    # cosine (within an ulp of libm's) took 5.0 ms for a million on one thread against numpy's 33 ms (best of 5)
    if _native.KERNELS == "c":
        return _native.complex_from_angle(theta)
    return complex_from_angle_reference(theta)


def complex_from_angle_reference(theta: np.ndarray) -> np.ndarray:
    """``complex_from_angle`` in numpy: the reference of the C kernel, and its fallback."""
    return np.stack([np.cos(theta), np.sin(theta)], axis=1)


def angle_from_complex(z: np.ndarray) -> np.ndarray:
    """Angles in (-pi, pi] of unit complex numbers (N, 2)."""
    # the C kernel's vectorised atan2 (within an ulp of libm's, and libm's own within 1e-14 of +-pi, where the
    # angle wraps) took 10.1 ms for a million on one thread against numpy's 27 ms (best of 5); it wraps in the
    # same pass, with no temporaries
    if _native.KERNELS == "c":
        return _native.angle_from_complex(z)
    return angle_from_complex_reference(z)


def angle_from_complex_reference(z: np.ndarray) -> np.ndarray:
    """``angle_from_complex`` in numpy: the reference of the C kernel, and its fallback."""
    return wrap_angle(np.arctan2(z[:, 1], z[:, 0]))


def complex_from_components(
    components: npt.ArrayLike, *, tolerance: float = DEFAULT_TOLERANCE, normalize: bool = False, name: str = "complex"
) -> tuple[np.ndarray, np.ndarray, bool]:
    """Validate ``(re, im)`` rows; return ``(unit complex (N, 2), defect (N,), single)``."""
    z, single = as_batch(components, (2,), name)
    unit, defect = normalize_rows(z, name=name, what="complex number", tolerance=tolerance, normalize=normalize)
    return unit, defect, single


def complex_from_spinor(s: np.ndarray) -> np.ndarray:
    """Full-angle complex numbers of unit spinors (N, 2): ``z = s^2``."""
    if _native.KERNELS == "c":
        return _native.complex_from_spinor(s)
    return complex_from_spinor_reference(s)


def complex_from_spinor_reference(s: np.ndarray) -> np.ndarray:
    """``complex_from_spinor`` in numpy: the reference of the C kernel, and its fallback."""
    a, b = s[:, 0], s[:, 1]
    return np.stack([a * a - b * b, 2 * a * b], axis=1)


def spinor_from_complex(z: np.ndarray) -> np.ndarray:
    """Canonical half-angle spinors of unit complex numbers (N, 2).

    Uses the half-angle identities on whichever of ``1 + c`` and ``1 - c`` is
    not small, so that a turn of exactly pi gives exactly ``(0, 1)``.
    """
    if _native.KERNELS == "c":
        return _native.spinor_from_complex(z)
    return spinor_from_complex_reference(z)


def spinor_from_complex_reference(z: np.ndarray) -> np.ndarray:
    """``spinor_from_complex`` in numpy: the reference of the C kernel, and its fallback."""
    c, s = z[:, 0], z[:, 1]
    near_zero = c >= 0
    re = np.empty_like(c)
    im = np.empty_like(c)
    re_a = np.sqrt((1 + c[near_zero]) / 2)
    re[near_zero] = re_a
    im[near_zero] = s[near_zero] / (2 * re_a)
    far = ~near_zero
    im_b = np.sqrt((1 - c[far]) / 2)
    s_far = s[far]
    # theta/2 lies in (-pi/2, pi/2], so re >= 0 and the sign of im is that of s (+ at s == 0, and where re
    # underflows to 0, for a subnormal s: re = 0 takes im > 0)
    re[far] = re_b = np.abs(s_far) / (2 * im_b)
    im[far] = np.where((s_far < 0) & (re_b > 0), -im_b, im_b)
    return np.stack([re, im], axis=1)


def complex_from_matrix_2d(
    matrix: npt.ArrayLike,
    *,
    convention: str = "column_vectors",
    tolerance: float = DEFAULT_TOLERANCE,
    normalize: bool = False,
    name: str = "matrix",
) -> tuple[np.ndarray, np.ndarray, bool]:
    """Unit complex numbers of 2x2 rotation matrices.

    ``(m00 + m11, m10 - m01) / 2`` normalised is exactly the polar projection
    of a 2x2 matrix with positive determinant, so within tolerance (and with
    ``normalize``) the nearest rotation is taken.

    Returns ``(complex (N, 2), defect (N,), single)``. With the C kernels the
    checks (finite, determinant, defect) and the projection take one pass.
    """
    m, single = as_batch(matrix, (2, 2), name, finite=_native.KERNELS == "numpy")
    rows = check_convention(convention) == "row_vectors"
    fused = _native.complex_from_matrix_2d_checked(m, rows) if _native.KERNELS == "c" else None
    if fused is not None:  # all finite and in range, checked in the same pass
        z, det, defect = fused
        beyond = _refuse_invalid(det, defect, name=name, tolerance=tolerance, normalize=normalize)
        if beyond.any():
            column = m.transpose(0, 2, 1) if rows else m
            z[beyond] = complex_of_checked_matrix_2d_reference(project_to_rotation(column[beyond]))
        return z, defect, single
    require_finite(m, name)
    if rows:
        m = m.transpose(0, 2, 1)
    m, defect = check_rotation_matrices(m, name=name, tolerance=tolerance, normalize=normalize)
    z = _native.complex_from_matrix_2d(m) if _native.KERNELS == "c" else complex_of_checked_matrix_2d_reference(m)
    return z, defect, single


def complex_of_checked_matrix_2d_reference(m: np.ndarray) -> np.ndarray:
    """The projection step of ``complex_from_matrix_2d`` in numpy, on checked matrices (N, 2, 2) in the
    column-vector convention: the reference of the C kernel, and its fallback."""
    z = np.stack([m[:, 0, 0] + m[:, 1, 1], m[:, 1, 0] - m[:, 0, 1]], axis=1)
    z /= row_norms(z, rescale=False)[:, None]
    return z


def matrix_2d_from_complex(z: np.ndarray, *, convention: str = "column_vectors") -> np.ndarray:
    """2x2 rotation matrices (N, 2, 2) of unit complex numbers (N, 2)."""
    rows = check_convention(convention) == "row_vectors"
    if _native.KERNELS == "c":
        return _native.matrix_2d_from_complex(z, rows)
    return matrix_2d_from_complex_reference(z, convention=convention)


def matrix_2d_from_complex_reference(z: np.ndarray, *, convention: str = "column_vectors") -> np.ndarray:
    """``matrix_2d_from_complex`` in numpy: the reference of the C kernel, and its fallback."""
    c, s = z[:, 0], z[:, 1]
    m = np.empty((z.shape[0], 2, 2))
    m[:, 0, 0] = c
    m[:, 1, 1] = c
    m[:, 1, 0] = s
    m[:, 0, 1] = -s
    return m.transpose(0, 2, 1) if check_convention(convention) == "row_vectors" else m


def complex_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Product ``a b`` of complex rows (N, 2) or (1, 2): rotation by both angles. A length-1 operand broadcasts."""
    if _native.KERNELS == "c":
        return _native.complex_multiply(a, b)
    return complex_multiply_reference(a, b)


def complex_multiply_reference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``complex_multiply`` in numpy: the reference of the C kernel, and its fallback."""
    return np.stack([a[:, 0] * b[:, 0] - a[:, 1] * b[:, 1], a[:, 0] * b[:, 1] + a[:, 1] * b[:, 0]], axis=1)


def complex_conjugate(z: np.ndarray) -> np.ndarray:
    """Conjugate ``(re, -im)``: the inverse rotation."""
    if _native.KERNELS == "c":
        return _native.conjugate(z)
    return complex_conjugate_reference(z)


def complex_conjugate_reference(z: np.ndarray) -> np.ndarray:
    """``complex_conjugate`` in numpy: the reference of the C kernel, and its fallback."""
    conjugate: np.ndarray = z * np.array([1.0, -1.0])
    return conjugate


def rotate_points(z: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Rotate 2D points (N, 2) by unit complex numbers (N, 2); either may have length 1."""
    return complex_multiply(z, points)


def complex_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle in [0, pi] between 2D rotations ``a`` and ``b``."""
    d = complex_multiply(complex_conjugate(a), b)
    angle: np.ndarray = np.abs(np.arctan2(d[:, 1], d[:, 0]))
    return angle


def complex_mean(z: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """Chordal L2 mean of 2D rotations: the normalised (weighted) sum of ``z``.

    The Frobenius-nearest rotation to the mean matrix is the normalised mean of
    the complex numbers. ``weights`` (N,) are finite, non-negative and not all
    zero (``core.mean`` checks them); only their ratios count, so they are
    divided by their largest first, and neither 1e308 nor subnormal weights
    overflow or underflow. Returns a unit complex number, shape (1, 2).

    Raises InvalidRotationError when the mean is not unique: the sum has a
    length within ``MEAN_RESOLUTION * N * sum(w)`` of zero (rotations that
    cancel out, such as 0 and pi equally weighted), so rounding alone could
    give it any direction.
    """
    if weights is None:
        total = z.sum(axis=0)
        weight_sum = float(z.shape[0])
    else:
        w = scaled_weights(weights)
        total = w @ z
        weight_sum = float(w.sum())
    norm = np.hypot(total[0], total[1])
    resolution = MEAN_RESOLUTION * z.shape[0] * weight_sum
    if not norm > resolution:
        raise InvalidRotationError(
            f"Expected rotations with a unique mean, got a weighted sum of complex numbers of length {norm:.3g} "
            f"(weights scaled to a largest of 1, summing to {weight_sum:.6g}), within {resolution:.3g} of zero "
            f"(MEAN_RESOLUTION * N * sum w): they cancel out",
            field="rotation",
        )
    # |total| >= resolution >= 4 eps keeps total far from the subnormals, so one division leaves a
    # unit number to an ulp or two
    mean: np.ndarray = (total / norm)[None, :]
    return mean


def random_complex(count: int, seed: int | None) -> np.ndarray:
    """``count`` uniformly distributed 2D rotations: angles uniform on [-pi, pi) from a seeded PCG64 generator."""
    return complex_from_angle(np.random.default_rng(seed).uniform(-np.pi, np.pi, count))


def complex_from_two_vectors(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The 2D rotation taking the direction of ``source`` onto that of ``target`` (both (N, 2), non-zero)."""
    dot = np.einsum("ij,ij->i", source, target)
    cross = source[:, 0] * target[:, 1] - source[:, 1] * target[:, 0]
    z = np.stack([dot, cross], axis=1)
    unit: np.ndarray = z / row_norms(z, rescale=False)[:, None]
    return unit


def quaternion_from_complex(z: np.ndarray) -> np.ndarray:
    """Embed 2D rotations as 3D rotations about +z: ``(cos t/2, 0, 0, sin t/2)``."""
    s = spinor_from_complex(z)
    q = np.zeros((z.shape[0], 4))
    q[:, 0] = s[:, 0]
    q[:, 3] = s[:, 1]
    return q


def tilt_of_quaternion(q: np.ndarray) -> np.ndarray:
    """Angle in [0, pi] between ``R z`` and ``z``: how far a rotation is from one about z."""
    tilt: np.ndarray = 2 * np.arctan2(np.hypot(q[:, 1], q[:, 2]), np.hypot(q[:, 0], q[:, 3]))
    return tilt


def complex_from_quaternion(q: np.ndarray, *, tolerance: float = DEFAULT_TOLERANCE) -> np.ndarray:
    """2D rotations of 3D rotations about z; refuses a tilt above ``tolerance`` rad.

    The in-plane angle is that of ``(w, z)``; a tilt within tolerance is dropped.
    """
    tilt = tilt_of_quaternion(q)
    bad = tilt > tolerance
    if bad.any():
        i = first_index(bad)
        raise DimensionError(
            f"Expected a rotation about the z axis to convert to 2D (tilt <= {tolerance:g} rad), "
            f"got tilt = {tilt[i]:.6g} rad",
            field="rotation",
            index=i,
        )
    w, z = q[:, 0], q[:, 3]
    n2 = w * w + z * z
    out = np.stack([(w * w - z * z) / n2, 2 * w * z / n2], axis=1)
    unit: np.ndarray = out / row_norms(out, rescale=False)[:, None]
    return unit
