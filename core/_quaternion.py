"""Unit quaternions: the hub of every 3D format.

Conventions
-----------
* Hamilton quaternions, stored as ``(w, x, y, z)`` (scalar first) in every
  internal array, shape ``(N, 4)``. The order ``xyzw`` exists only at the
  edge (:func:`quaternion_from_components`, :func:`components_from_quaternion`).
* A rotation by angle ``theta`` about the unit axis ``r`` is
  ``(cos(theta/2), sin(theta/2) r)``; it rotates a vector ``p`` as
  ``q p q*`` (active rotation, right-handed, column vectors ``p' = R p``).
* ``q`` and ``-q`` are the same rotation. Output is canonical: ``w > 0``, or
  ``w == 0`` and the first non-zero of ``x, y, z`` positive (as scipy's
  ``canonical=True``).
* ``quaternion_multiply(p, q)`` is ``p q``: it applies ``q`` first.
"""

from __future__ import annotations

import numpy as np

from ._arrays import DEFAULT_TOLERANCE, as_batch, first_index, unit_rows
from ._errors import ConventionError, InvalidRotationError

QUATERNION_ORDERS = ("wxyz", "xyzw")

# Both products below are bilinear in their inputs, so each is one small
# matrix product over the flattened outer product: a single BLAS call instead
# of dozens of strided element-wise passes.

# matrix (row-major 3x3, column-vector convention) = (q outer q).reshape(16) @ _MATRIX_FROM_OUTER
_MATRIX_FROM_OUTER = np.zeros((16, 9))


def _fill_matrix_table() -> None:
    w, x, y, z = range(4)
    terms = {
        0: [(w, w, 1), (x, x, 1), (y, y, -1), (z, z, -1)],
        1: [(x, y, 2), (w, z, -2)],
        2: [(x, z, 2), (w, y, 2)],
        3: [(x, y, 2), (w, z, 2)],
        4: [(w, w, 1), (x, x, -1), (y, y, 1), (z, z, -1)],
        5: [(y, z, 2), (w, x, -2)],
        6: [(x, z, 2), (w, y, -2)],
        7: [(y, z, 2), (w, x, 2)],
        8: [(w, w, 1), (x, x, -1), (y, y, -1), (z, z, 1)],
    }
    for out, items in terms.items():
        for a, b, c in items:
            if a == b:
                _MATRIX_FROM_OUTER[4 * a + b, out] += c
            else:  # split symmetric terms over both halves of the outer product
                _MATRIX_FROM_OUTER[4 * a + b, out] += c / 2
                _MATRIX_FROM_OUTER[4 * b + a, out] += c / 2


_fill_matrix_table()
_MATRIX_FROM_OUTER_ROWS = _MATRIX_FROM_OUTER[:, [0, 3, 6, 1, 4, 7, 2, 5, 8]].copy()

# Hamilton product p q = (p outer q).reshape(16) @ _PRODUCT_FROM_OUTER
_PRODUCT_FROM_OUTER = np.zeros((16, 4))
for _a, _b, _out, _sign in [
    (0, 0, 0, 1), (1, 1, 0, -1), (2, 2, 0, -1), (3, 3, 0, -1),
    (0, 1, 1, 1), (1, 0, 1, 1), (2, 3, 1, 1), (3, 2, 1, -1),
    (0, 2, 2, 1), (2, 0, 2, 1), (3, 1, 2, 1), (1, 3, 2, -1),
    (0, 3, 3, 1), (3, 0, 3, 1), (1, 2, 3, 1), (2, 1, 3, -1),
]:
    _PRODUCT_FROM_OUTER[4 * _a + _b, _out] = _sign


def check_order(order: str) -> str:
    if order not in QUATERNION_ORDERS:
        raise ConventionError(f"Expected `order` to be one of 'wxyz', 'xyzw', got {order!r}", field="order")
    return order


def normalize_rows(values: np.ndarray, *, name: str, what: str, tolerance: float, normalize: bool):
    """Divide each row by its norm, after checking the norm.

    Returns ``(unit_rows, defect)`` where ``defect = | |v| - 1 |`` per row.
    A zero norm is always refused. A defect above ``tolerance`` is refused
    unless ``normalize`` is true. Within it the row is projected exactly.
    """
    unit, norm = unit_rows(values)
    zero = norm == 0
    if zero.any():
        i = first_index(zero)
        raise InvalidRotationError(f"Expected a non-zero {what}, got |{name}| = 0", field=name, index=i)
    defect = np.abs(norm - 1.0)
    if not normalize:
        bad = defect > tolerance
        if bad.any():
            i = first_index(bad)
            raise InvalidRotationError(
                f"Expected a unit {what} (|{name}| = 1 ± {tolerance:g}), got |{name}| = {norm[i]:.17g}",
                field=name,
                index=i,
            )
    return unit, defect


def quaternion_from_components(components, *, order: str = "wxyz", tolerance: float = DEFAULT_TOLERANCE,
                               normalize: bool = False, name: str = "quaternion"):
    """Validate quaternion components and return unit ``(w, x, y, z)`` rows.

    Parameters
    ----------
    components : array-like, shape (4,) or (N, 4)
        Quaternion components in ``order``.
    order : {'wxyz', 'xyzw'}
        Component order of the input (scalar first or scalar last).
    tolerance : float
        Accepted ``| |q| - 1 |``; such input is divided by its norm.
    normalize : bool
        Divide by the norm whatever its size (zero norm is still refused).

    Returns
    -------
    quaternion : ndarray, shape (N, 4)
        Unit quaternions ``(w, x, y, z)``, not canonicalised.
    defect : ndarray, shape (N,)
        Measured ``| |q| - 1 |`` of the input.
    single : bool
        True when the input was one quaternion of shape (4,).
    """
    check_order(order)
    q, single = as_batch(components, (4,), name)
    if order == "xyzw":
        q = q[:, [3, 0, 1, 2]]
    unit, defect = normalize_rows(q, name=name, what="quaternion", tolerance=tolerance, normalize=normalize)
    return unit, defect, single


def canonical(q: np.ndarray) -> np.ndarray:
    """Pick the canonical sign of each unit quaternion of ``q`` (shape (N, 4)).

    ``w > 0``, or ``w == 0`` and the first non-zero of ``x, y, z`` positive.
    """
    lead = q[:, 0]
    for k in (1, 2, 3):  # a loop over the 3 components, not over rotations
        lead = np.where(lead == 0, q[:, k], lead)
    return np.where((lead < 0)[:, None], -q, q)


def components_from_quaternion(q: np.ndarray, *, order: str = "wxyz") -> np.ndarray:
    """Canonical components of unit quaternions ``q`` (N, 4) in ``order``."""
    check_order(order)
    q = canonical(q)
    return q[:, [1, 2, 3, 0]] if order == "xyzw" else q


def quaternion_multiply(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product ``p q`` of (N, 4) or (1, 4) arrays; ``q`` is applied first."""
    return (p[:, :, None] * q[:, None, :]).reshape(-1, 16) @ _PRODUCT_FROM_OUTER


def quaternion_conjugate(q: np.ndarray) -> np.ndarray:
    """Conjugate ``(w, -x, -y, -z)``: the inverse of a unit quaternion."""
    out = -q
    out[:, 0] = q[:, 0]
    return out


def matrix_from_quaternion(q: np.ndarray, *, convention: str = "column_vectors") -> np.ndarray:
    """Rotation matrices (N, 3, 3) of unit quaternions ``q`` (N, 4).

    ``convention='column_vectors'`` gives ``M`` with ``v' = M v``;
    ``'row_vectors'`` gives its transpose, with ``v' = v M``.
    Every entry is quadratic in ``q``, so one product with a constant (16, 9)
    table turns the outer products into matrices.
    """
    from ._matrix import check_convention

    table = _MATRIX_FROM_OUTER if check_convention(convention) == "column_vectors" else _MATRIX_FROM_OUTER_ROWS
    outer = (q[:, :, None] * q[:, None, :]).reshape(-1, 16)
    return (outer @ table).reshape(-1, 3, 3)


def rotate_vectors(q: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Rotate 3D vectors by unit quaternions: ``v' = R(q) v``.

    ``q`` (N, 4) and ``vectors`` (N, 3) pair up one to one; either may have
    length 1 and broadcasts against the other.
    """
    if q.shape[0] == 1:
        return vectors @ matrix_from_quaternion(q)[0].T
    matrices = matrix_from_quaternion(q)
    if vectors.shape[0] == 1:
        return matrices @ vectors[0]
    return np.matmul(matrices, vectors[:, :, None])[:, :, 0]


def quaternion_angle(q: np.ndarray) -> np.ndarray:
    """Rotation angle in [0, pi] of each unit quaternion (N, 4).

    ``2 atan2(|v|, |w|)`` is accurate at every angle, unlike ``2 acos(w)``
    which loses half the digits near the identity.
    """
    return 2 * np.arctan2(np.sqrt(np.einsum("ij,ij->i", q[:, 1:], q[:, 1:])), np.abs(q[:, 0]))


def quaternion_distance(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Geodesic angle in [0, pi] between rotations ``p`` and ``q`` (N, 4)."""
    return quaternion_angle(quaternion_multiply(quaternion_conjugate(p), q))


def random_quaternions(count: int, seed: int | None) -> np.ndarray:
    """``count`` uniformly distributed unit quaternions (Haar measure on SO(3)).

    Normalised 4D Gaussian samples are uniform on the 3-sphere; the generator
    is NumPy's PCG64 seeded by ``seed``, so a seed always gives the same output.
    """
    rng = np.random.default_rng(seed)
    q = rng.standard_normal((count, 4))
    norm = np.sqrt(np.einsum("ij,ij->i", q, q))
    while (norm == 0).any():  # probability zero; keeps the promise of unit output
        q[norm == 0] = rng.standard_normal(((norm == 0).sum(), 4))
        norm = np.sqrt(np.einsum("ij,ij->i", q, q))
    return q / norm[:, None]


def quaternions_equal(p: np.ndarray, q: np.ndarray, *, atol: float = 1e-9) -> np.ndarray:
    """True where ``p`` and ``q`` are the same rotation up to the double cover.

    Compares ``min(|p - q|, |p + q|) <= atol`` component-wise per row.
    """
    same = np.all(np.abs(p - q) <= atol, axis=1)
    opposite = np.all(np.abs(p + q) <= atol, axis=1)
    return same | opposite


def quaternion_mean(q: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """Chordal L2 mean of unit quaternions (N, 4), as scipy's ``Rotation.mean``.

    The mean is the eigenvector of ``sum_i w_i q_i q_i^T`` with the largest
    eigenvalue (Markley et al. 2007): the rotation minimising the weighted
    sum of squared chordal (Frobenius) distances to the inputs. It is
    insensitive to the sign of each ``q_i``. Returns shape (1, 4).
    """
    weighted = q if weights is None else q * weights[:, None]
    k = weighted.T @ q
    _, vectors = np.linalg.eigh(k)
    return vectors[:, -1][None, :]


__all__ = [
    "QUATERNION_ORDERS", "canonical", "check_order", "components_from_quaternion", "matrix_from_quaternion",
    "normalize_rows", "quaternion_angle", "quaternion_conjugate", "quaternion_distance",
    "quaternion_from_components", "quaternion_mean", "quaternion_multiply", "quaternions_equal",
    "random_quaternions", "rotate_vectors",
]
