"""The kernels of rigid motion on the hub: (unit quaternion, translation) in 3D, (unit complex, translation) in 2D.

Conventions
-----------
* A transform rotates, then translates: ``T(p) = R p + t`` (column vectors, active rotation).
* The 3D hub is one row of 7 per transform, ``(w, x, y, z, tx, ty, tz)``; the 2D hub one row of 4,
  ``(cos a, sin a, tx, ty)``. The quaternion's sign is free inside the core; encoders make it canonical.
* ``compose_pair(a, b)`` is ``b`` after ``a``: ``b(a(p))``, the matrix product ``B A``.
* A unit dual quaternion is ``r + eps d`` with ``d = t r / 2`` (``t`` the pure quaternion of the translation),
  as in scipy and pytransform3d; stored as 8 numbers, the real part first.
* Exponential coordinates are the twist ``(omega, v)`` of scipy's ``RigidTransform.from_exp_coords``:
  ``R = exp(omega)``, ``t = V(omega) v`` with ``V = I + B K + C K^2``, ``K = [omega]x``,
  ``B = (1 - cos a) / a^2``, ``C = (a - sin a) / a^3`` and ``a = |omega|``.

Every function takes batches; a batch of length 1 broadcasts against one of length N.
"""

from __future__ import annotations

import numpy as np

from .._arrays import row_norms
from .._planar import complex_multiply, quaternion_from_complex, rotate_points
from .._quaternion import quaternion_conjugate, quaternion_multiply, rotate_vectors

#: Angle below which the coefficients of V and its inverse come from their series: the first term left
#: out is below 1e-17 relative there, while the closed forms lose digits to cancellation.
SERIES_ANGLE = 0.05


def width(dimension: int) -> int:
    """Columns of the hub: 7 in 3D, 4 in 2D."""
    return 7 if dimension == 3 else 4


def rotation_width(dimension: int) -> int:
    return 4 if dimension == 3 else 2


def join(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """One hub array of rotations (N, 4 or 2) and translations (N, 3 or 2); a length-1 side broadcasts."""
    n = max(rotation.shape[0], translation.shape[0])
    out = np.empty((n, rotation.shape[1] + translation.shape[1]))
    out[:, : rotation.shape[1]] = rotation
    out[:, rotation.shape[1] :] = translation
    return out


def split(hub: np.ndarray, dimension: int) -> tuple[np.ndarray, np.ndarray]:
    """The rotation and translation columns of a hub array (views)."""
    k = rotation_width(dimension)
    return hub[:, :k], hub[:, k:]


def rotate(rotation: np.ndarray, vectors: np.ndarray, dimension: int) -> np.ndarray:
    """``R v`` for hub rotations and vectors of the dimension; either side may have length 1."""
    if dimension == 3:
        return rotate_vectors(np.ascontiguousarray(rotation), np.ascontiguousarray(vectors))
    return rotate_points(rotation, vectors)


def multiply(a: np.ndarray, b: np.ndarray, dimension: int) -> np.ndarray:
    """The hub rotation ``a b`` (``b`` applied first)."""
    if dimension == 3:
        return quaternion_multiply(np.ascontiguousarray(a), np.ascontiguousarray(b))
    return complex_multiply(a, b)


def conjugate(rotation: np.ndarray, dimension: int) -> np.ndarray:
    if dimension == 3:
        return quaternion_conjugate(rotation)
    conjugated: np.ndarray = rotation * np.array([1.0, -1.0])
    return conjugated


def compose_pair(a: np.ndarray, b: np.ndarray, dimension: int) -> np.ndarray:
    """``b`` after ``a``: rotation ``R_b R_a``, translation ``R_b t_a + t_b``."""
    qa, ta = split(a, dimension)
    qb, tb = split(b, dimension)
    translation = rotate(qb, ta, dimension)
    translation += tb
    return join(multiply(qb, qa, dimension), translation)


def inverse(hub: np.ndarray, dimension: int) -> np.ndarray:
    """``T^-1``: rotation ``R^T``, translation ``-R^T t``."""
    q, t = split(hub, dimension)
    q_inverse = conjugate(q, dimension)
    translation = rotate(q_inverse, t, dimension)
    np.negative(translation, out=translation)
    return join(q_inverse, translation)


def apply_points(hub: np.ndarray, points: np.ndarray, dimension: int) -> np.ndarray:
    """``R p + t``: points move with the whole transform."""
    q, t = split(hub, dimension)
    moved = rotate(q, points, dimension)
    moved += t
    return moved


def apply_vectors(hub: np.ndarray, vectors: np.ndarray, dimension: int) -> np.ndarray:
    """``R v``: directions turn and do not move."""
    return rotate(split(hub, dimension)[0], vectors, dimension)


# Dual quaternions: d = t r / 2, so t = 2 d r*. Both products are bilinear, written out per component.


def dual_from_translation(q: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The dual part ``t q / 2`` (N, 4) of rotations ``q`` (N, 4) and translations ``t`` (N, 3)."""
    w, x, y, z = q.T
    tx, ty, tz = t.T * 0.5
    dual = np.empty((q.shape[0], 4))
    dual[:, 0] = -(tx * x + ty * y + tz * z)
    dual[:, 1] = tx * w + ty * z - tz * y
    dual[:, 2] = ty * w + tz * x - tx * z
    dual[:, 3] = tz * w + tx * y - ty * x
    return dual


def translation_from_dual(q: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The vector part of ``2 d q*`` (N, 3): the translation of the unit dual quaternion ``q + eps d``.

    Only the vector part counts, so a dual part with a component along ``q`` (a blend's) is read as Kavan
    et al. read it.
    """
    w, x, y, z = q.T
    dw, dx, dy, dz = d.T
    t = np.empty((q.shape[0], 3))
    t[:, 0] = dx * w - dw * x - dy * z + dz * y
    t[:, 1] = dy * w - dw * y - dz * x + dx * z
    t[:, 2] = dz * w - dw * z - dx * y + dy * x
    t *= 2.0
    return t


# Exponential coordinates


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def _series(angle: np.ndarray, closed: np.ndarray, terms: tuple[float, ...]) -> np.ndarray:
    """``closed`` where the angle is at least SERIES_ANGLE, else the series in ``angle^2`` with ``terms``."""
    small = angle < SERIES_ANGLE
    if not small.any():
        return closed
    a2 = angle[small] ** 2
    value = np.full(a2.shape, terms[-1])
    for c in terms[-2::-1]:  # Horner, over the few terms
        value = value * a2 + c
    closed[small] = value
    return closed


def _v_coefficients(angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``B = (1 - cos a) / a^2`` and ``C = (a - sin a) / a^3`` of V."""
    with np.errstate(divide="ignore", invalid="ignore"):
        half = np.sin(angle * 0.5)
        b = 2 * half * half / (angle * angle)
        c = (angle - np.sin(angle)) / angle**3
    b = _series(angle, b, (1 / 2, -1 / 24, 1 / 720, -1 / 40320, 1 / 3628800))
    c = _series(angle, c, (1 / 6, -1 / 120, 1 / 5040, -1 / 362880, 1 / 39916800))
    return b, c


def _v_inverse_coefficient(angle: np.ndarray) -> np.ndarray:
    """``D = (1 - (a/2) cot(a/2)) / a^2`` of ``V^-1 = I - K/2 + D K^2``; infinite at a full turn."""
    with np.errstate(divide="ignore", invalid="ignore"):
        half = angle * 0.5
        d = (1 - half / np.tan(half)) / (angle * angle)
    return _series(angle, d, (1 / 12, 1 / 720, 1 / 30240, 1 / 1209600, 1 / 47900160))


def translation_from_twist(omega: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``t = V(omega) v = v + B omega x v + C omega x (omega x v)`` for rotation vectors and twists (N, 3)."""
    b, c = _v_coefficients(row_norms(omega, rescale=False))
    first = _cross(omega, v)
    second = _cross(omega, first)
    t: np.ndarray = v + b[:, None] * first + c[:, None] * second
    return t


def twist_from_translation(omega: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``v = V(omega)^-1 t = t - omega x t / 2 + D omega x (omega x t)``; ``|omega|`` below a full turn."""
    d = _v_inverse_coefficient(row_norms(omega, rescale=False))
    first = _cross(omega, t)
    second = _cross(omega, first)
    v: np.ndarray = t - 0.5 * first + d[:, None] * second
    return v


def embed(hub: np.ndarray) -> np.ndarray:
    """2D hub rows (N, 4) as 3D ones (N, 7): the turn about +z, the translation with z = 0."""
    z, t = split(hub, 2)
    return join(quaternion_from_complex(z), np.concatenate([t, np.zeros((t.shape[0], 1))], axis=1))


def project(hub: np.ndarray) -> np.ndarray:
    """3D hub rows known to turn about z and move in the plane as 2D rows (N, 4)."""
    w, z = hub[:, 0], hub[:, 3]
    n2 = w * w + z * z
    rotation = np.stack([(w * w - z * z) / n2, 2 * w * z / n2], axis=1)
    rotation /= row_norms(rotation, rescale=False)[:, None]
    return join(rotation, hub[:, 4:6])
