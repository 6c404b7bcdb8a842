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
import numpy.typing as npt

from . import _native
from ._arrays import (
    BLOCK_ROWS,
    DEFAULT_TOLERANCE,
    SMALL_BATCH,
    STREAM_BLOCK_ROWS,
    as_batch,
    first_index,
    row_blocks,
    row_norms,
    scale_columns,
    sum_squares,
    unit_rows,
)
from ._errors import ConventionError, InvalidRotationError
from ._matrix import check_convention

QUATERNION_ORDERS = ("wxyz", "xyzw")
_WXYZ = np.array([3, 0, 1, 2])  # wxyz components of an xyzw row

# Both products below are bilinear in their inputs, so each block of rows is
# one gather of the needed component products and one small matrix product
# with a constant table, instead of dozens of strided element-wise passes.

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
# The 10 distinct products q_a q_b (a <= b) and their (10, 9) tables: one gather of
# 20 columns, one multiply and one (B, 10) @ (10, 9) product per block.
_PAIRS = [(a, b) for a in range(4) for b in range(a, 4)]
_PAIR_COLUMNS = np.array([a for a, _ in _PAIRS] + [b for _, b in _PAIRS])
_MATRIX_FROM_PAIRS = {
    convention: np.array([table[4 * a + b] + (table[4 * b + a] if a != b else 0.0) for a, b in _PAIRS])
    for convention, table in (("column_vectors", _MATRIX_FROM_OUTER), ("row_vectors", _MATRIX_FROM_OUTER_ROWS))
}
# p q from the 16 products p_a q_b: columns a of p and b of q, flattened as 4 a + b
_LEFT = np.repeat(np.arange(4), 4)
_RIGHT = np.tile(np.arange(4), 4)

# Hamilton product p q = (p outer q).reshape(16) @ _PRODUCT_FROM_OUTER
_PRODUCT_FROM_OUTER = np.zeros((16, 4))
for _a, _b, _out, _sign in [
    (0, 0, 0, 1),
    (1, 1, 0, -1),
    (2, 2, 0, -1),
    (3, 3, 0, -1),
    (0, 1, 1, 1),
    (1, 0, 1, 1),
    (2, 3, 1, 1),
    (3, 2, 1, -1),
    (0, 2, 2, 1),
    (2, 0, 2, 1),
    (3, 1, 2, 1),
    (1, 3, 2, -1),
    (0, 3, 3, 1),
    (3, 0, 3, 1),
    (1, 2, 3, 1),
    (2, 1, 3, -1),
]:
    _PRODUCT_FROM_OUTER[4 * _a + _b, _out] = _sign


def check_order(order: str) -> str:
    if order not in QUATERNION_ORDERS:
        raise ConventionError(
            f"Expected `order` to be one of {', '.join(map(repr, QUATERNION_ORDERS))}, got {order!r}", field="order"
        )
    return order


def normalize_rows(
    values: np.ndarray, *, name: str, what: str, tolerance: float, normalize: bool, columns: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Divide each row by its norm, after checking the norm.

    Returns ``(unit_rows, defect)`` where ``defect = | |v| - 1 |`` per row.
    A zero norm is always refused. A defect above ``tolerance`` is refused
    unless ``normalize`` is true. Within it the row is projected exactly.
    ``columns``, if given, reorders the output: its column k is input column
    ``columns[k]``. When every row is within the tolerance (the common case) that is one norm
    and one division; otherwise norms beyond 1e150 or below 1e-150 take
    :func:`unit_rows`' rescaled path, so no norm overflows or underflows.
    """
    n = values.shape[0]
    if n < SMALL_BATCH and tolerance < 1:  # a few rows: the fewest calls
        norm = row_norms(values, rescale=False)  # an extreme norm fails the check and takes the careful path
        defect = np.abs(norm - 1.0)
        if defect.max() <= tolerance:
            return (values if columns is None else values[:, columns]) / norm[:, None], defect
    elif tolerance < 1 and _native.KERNELS == "c":  # one pass: norm, check, scale
        fused = _native.unit_rows(values, columns, tolerance)
        if fused is not None:
            return fused
    elif tolerance < 1:  # block by block: norm, check, scale, while the block is in cache
        unit = np.empty(values.shape)
        defect = np.empty(n)
        for rows in row_blocks(n, STREAM_BLOCK_ROWS):
            block = values[rows]
            norm = np.sqrt(sum_squares(block))
            within = np.abs(np.subtract(norm, 1.0, out=defect[rows]), out=defect[rows])
            if within.max() > tolerance:
                break  # some row is refused, projected or extreme: the careful path below
            inverse = np.divide(1.0, norm, out=norm)
            if columns is None:
                scale_columns(block, inverse, unit[rows])
            else:
                target = unit[rows]
                for k, column in enumerate(columns):  # the components, not rotations
                    np.multiply(block[:, column], inverse, out=target[:, k])
        else:
            return unit, defect
    unit, norm = unit_rows(values)
    if columns is not None:
        unit = unit[:, columns]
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


def quaternion_from_components(
    components: npt.ArrayLike,
    *,
    order: str = "wxyz",
    tolerance: float = DEFAULT_TOLERANCE,
    normalize: bool = False,
    name: str = "quaternion",
) -> tuple[np.ndarray, np.ndarray, bool]:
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
    unit, defect = normalize_rows(
        q,
        name=name,
        what="quaternion",
        tolerance=tolerance,
        normalize=normalize,
        columns=_WXYZ if order == "xyzw" else None,
    )
    return unit, defect, single


def canonical_sign(q: np.ndarray) -> np.ndarray:
    """+1 or -1 per unit quaternion of ``q`` (N, 4): the sign that makes it canonical.

    ``w > 0``, or ``w == 0`` (either zero) and the first non-zero of ``x, y, z``
    positive. The rows with ``w == 0`` are rare and looked at apart.
    """
    w = q[:, 0]
    sign: np.ndarray = np.copysign(1.0, w)
    if not np.all(w):
        zero = w == 0
        rest = q[zero, 1:]
        lead = rest[:, 0]
        for k in (1, 2):  # a loop over the components, not over rotations
            lead = np.where(lead == 0, rest[:, k], lead)
        sign[zero] = np.where(lead < 0, -1.0, 1.0)
    return sign


def _canonical_into(q: np.ndarray, out: np.ndarray, columns: np.ndarray | None) -> None:
    # Adding +0.0 turns the -0.0 of a flipped zero into +0.0, so equal rotations print alike.
    if q.shape[0] < SMALL_BATCH:  # a few rows: one call
        np.multiply(q if columns is None else q[:, columns], canonical_sign(q)[:, None], out=out)
        out += 0.0
        return
    for rows in row_blocks(q.shape[0], STREAM_BLOCK_ROWS):
        block = q[rows]
        sign = canonical_sign(block)
        target = out[rows]
        if columns is None:  # contiguous rows of 4: here the broadcast is the faster
            np.multiply(block, sign[:, None], out=target)
        else:
            for k, column in enumerate(columns):  # the 4 components, not rotations
                np.multiply(block[:, column], sign, out=target[:, k])
        target += 0.0  # while the block is in cache


def canonical(q: np.ndarray) -> np.ndarray:
    """Pick the canonical sign of each unit quaternion of ``q`` (shape (N, 4)).

    ``w > 0``, or ``w == 0`` and the first non-zero of ``x, y, z`` positive.
    Returns a new array.
    """
    out = np.empty(q.shape)
    _canonical_into(q, out, None)
    return out


_XYZW = np.array([1, 2, 3, 0])  # xyzw components of a wxyz row


def components_from_quaternion(q: np.ndarray, *, order: str = "wxyz") -> np.ndarray:
    """Canonical components of unit quaternions ``q`` (N, 4) in ``order``."""
    out = np.empty(q.shape)
    _canonical_into(q, out, _XYZW if check_order(order) == "xyzw" else None)
    return out


def quaternion_multiply(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product ``p q`` of (N, 4) or (1, 4) arrays; ``q`` is applied first. A length-1 operand broadcasts."""
    if _native.KERNELS == "c":
        return _native.compose(p, q)
    return quaternion_multiply_reference(p, q)


def quaternion_multiply_reference(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``quaternion_multiply`` in numpy: the reference of the C kernel, and its fallback.

    Per block: the 16 products ``p_a q_b`` (two gathers, one multiply) times a
    constant (16, 4) sign table. A length-1 operand broadcasts.
    """
    n = max(p.shape[0], q.shape[0])
    out = np.empty((n, 4))
    for rows in row_blocks(n):
        left = p[:, _LEFT] if p.shape[0] == 1 else p[rows][:, _LEFT]
        right = q[:, _RIGHT] if q.shape[0] == 1 else q[rows][:, _RIGHT]
        np.matmul(left * right, _PRODUCT_FROM_OUTER, out=out[rows])
    return out


def quaternion_conjugate(q: np.ndarray) -> np.ndarray:
    """Conjugate ``(w, -x, -y, -z)``: the inverse of a unit quaternion."""
    if _native.KERNELS == "c":
        return _native.conjugate(q)
    return quaternion_conjugate_reference(q)


def quaternion_conjugate_reference(q: np.ndarray) -> np.ndarray:
    """``quaternion_conjugate`` in numpy: the reference of the C kernel, and its fallback."""
    out = np.empty(q.shape)
    for rows in row_blocks(q.shape[0], STREAM_BLOCK_ROWS):
        block = out[rows]
        np.negative(q[rows], out=block)
        block[:, 0] = q[rows, 0]
    return out


def matrix_from_quaternion(q: np.ndarray, *, convention: str = "column_vectors") -> np.ndarray:
    """Rotation matrices (N, 3, 3) of unit quaternions ``q`` (N, 4).

    ``convention='column_vectors'`` gives ``M`` with ``v' = M v``;
    ``'row_vectors'`` gives its transpose, with ``v' = v M``.
    """
    if _native.KERNELS == "c":
        return _native.matrix_from_quaternion(q, check_convention(convention) == "row_vectors")
    return matrix_from_quaternion_reference(q, convention=convention)


def matrix_from_quaternion_reference(q: np.ndarray, *, convention: str = "column_vectors") -> np.ndarray:
    """``matrix_from_quaternion`` in numpy: the reference of the C kernel, and its fallback.
    Every entry is quadratic in ``q`` (``w^2 + x^2 - y^2 - z^2``, ``2 (xy - wz)``, ...),
    so per block the 10 products ``q_a q_b`` meet a constant (10, 9) table.
    """
    table = _MATRIX_FROM_PAIRS[check_convention(convention)]
    n = q.shape[0]
    out = np.empty((n, 9))
    if n <= BLOCK_ROWS:  # one block: the fewest calls, a gather of the 20 factors
        pairs = q[:, _PAIR_COLUMNS]
        np.matmul(pairs[:, :10] * pairs[:, 10:], table, out=out)
        return out.reshape(n, 3, 3)
    # many blocks: the 10 products as rows of a contiguous (10, B) buffer, which
    # BLAS reads transposed (fewer bytes moved than the gather)
    products = np.empty((10, BLOCK_ROWS))
    for rows in row_blocks(n):
        block = q[rows]
        buffer = products[:, : block.shape[0]]
        for k, (a, b) in enumerate(_PAIRS):  # the 10 products, not rotations
            np.multiply(block[:, a], block[:, b], out=buffer[k])
        np.matmul(buffer.T, table, out=out[rows])
    return out.reshape(n, 3, 3)


def rotate_vectors(q: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Rotate 3D vectors by unit quaternions: ``v' = R(q) v``.

    ``q`` (N, 4) and ``vectors`` (N, 3) pair up one to one; either may have
    length 1 and broadcasts against the other.
    """
    if _native.KERNELS == "c":
        return _native.rotate(q, vectors)[0]
    return rotate_vectors_reference(q, vectors)


def rotate_vectors_reference(q: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """``rotate_vectors`` in numpy: the reference of the C kernel, and its fallback. Per block the rotations
    become matrices, which then meet the vectors.
    """
    if q.shape[0] == 1:
        # (3, 3) @ (3, N): BLAS runs this layout far faster than (N, 3) @ (3, 3)
        rotated: np.ndarray = (matrix_from_quaternion_reference(q)[0] @ vectors.T).T
        return rotated
    n = max(q.shape[0], vectors.shape[0])
    out = np.empty((n, 3))
    for rows in row_blocks(n):
        m = matrix_from_quaternion_reference(q[rows])
        if vectors.shape[0] == 1:
            np.matmul(m, vectors[0], out=out[rows])
        else:
            np.einsum("nij,nj->ni", m, vectors[rows], out=out[rows])
    return out


def quaternion_angle(q: np.ndarray) -> np.ndarray:
    """Rotation angle in [0, pi] of each unit quaternion (N, 4).

    ``2 atan2(|v|, |w|)`` is accurate at every angle, unlike ``2 acos(w)``
    which loses half the digits near the identity.
    """
    angle: np.ndarray = 2 * np.arctan2(row_norms(q[:, 1:], rescale=False), np.abs(q[:, 0]))
    return angle


def quaternion_distance(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Geodesic angle in [0, pi] between rotations ``p`` and ``q`` (N, 4)."""
    return quaternion_angle(quaternion_multiply(quaternion_conjugate(p), q))


def random_quaternions(count: int, seed: int | None) -> np.ndarray:
    """``count`` uniformly distributed unit quaternions (Haar measure on SO(3)).

    Normalised 4D Gaussian samples are uniform on the 3-sphere (the Gaussian
    is isotropic), and q and -q are equally likely, so the rotations are
    uniform. The generator is NumPy's PCG64 seeded by ``seed``: rows are drawn
    in order, four normals each, so a seed always gives the same output.
    """
    rng = np.random.default_rng(seed)
    q = rng.standard_normal((count, 4))
    norm = row_norms(q, rescale=False)
    while (norm == 0).any():  # probability zero; keeps the promise of unit output
        q[norm == 0] = rng.standard_normal(((norm == 0).sum(), 4))
        norm = row_norms(q, rescale=False)
    unit: np.ndarray = q / norm[:, None]
    return unit


def quaternions_equal(p: np.ndarray, q: np.ndarray, *, atol: float = 1e-9) -> np.ndarray:
    """True where ``p`` and ``q`` are the same rotation up to the double cover.

    Compares ``min(|p - q|, |p + q|) <= atol`` component-wise per row.
    """
    same = np.all(np.abs(p - q) <= atol, axis=1)
    opposite = np.all(np.abs(p + q) <= atol, axis=1)
    equal: np.ndarray = same | opposite
    return equal


#: Resolution of a mean, relative, per rotation averaged. ``K = sum_i w_i q_i q_i^T`` (in 2D the
#: sum ``sum_i w_i z_i``) adds N terms of total size ``W = sum_i w_i`` from inputs unit to an ulp or
#: two, so its rounding error is at most about ``N eps W`` (Higham's gamma_N bound on a sum of N
#: terms; the eigensolver's few ``eps ||K|| <= eps W`` are of the same order). By Weyl's inequality
#: each computed eigenvalue lies within that error of the exact one, so the computed gap between the
#: two largest lies within ``2 N eps W`` of the exact gap, and a measured gap below it may be an
#: exact tie (in 2D: a measured ``|sum|`` below ``N eps W`` may be an exact zero). The threshold is
#: ``MEAN_RESOLUTION * N * W``, that bound with a factor of 2 to spare. It is 8.9e-10 W for a million
#: rotations, while the gap of a cluster is of order W and that of N uniformly random rotations of
#: order W / sqrt(N) (6e-4 W at a million): ordinary means are never refused.
MEAN_RESOLUTION = 4 * np.finfo(float).eps


def scaled_weights(weights: np.ndarray) -> np.ndarray:
    """Non-negative weights divided by their largest: only their ratios count, and no sum overflows or underflows."""
    largest = weights.max()
    return weights / largest if largest > 0 else weights


def quaternion_mean(q: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """Chordal L2 mean of unit quaternions (N, 4), as scipy's ``Rotation.mean``.

    The mean is the eigenvector of ``sum_i w_i q_i q_i^T`` with the largest
    eigenvalue (Markley et al. 2007): the rotation minimising the weighted
    sum of squared chordal (Frobenius) distances to the inputs. It is
    insensitive to the sign of each ``q_i``. ``weights`` (N,) are finite,
    non-negative and not all zero (``core.mean`` checks them); only their
    ratios count, so they are divided by their largest first, and neither
    1e308 nor subnormal weights overflow or underflow. Returns the canonical
    unit quaternion, shape (1, 4).

    Raises InvalidRotationError when the mean is not unique: the two largest
    eigenvalues agree within ``MEAN_RESOLUTION * N * sum(w)`` (for example the
    identity and a half turn, equally weighted: every rotation about that
    axis is a mean).
    """
    if weights is None:
        k = q.T @ q
        total = float(q.shape[0])
    else:
        w = scaled_weights(weights)
        k = (q * w[:, None]).T @ q
        total = float(w.sum())
    values, vectors = np.linalg.eigh(k)
    gap = values[-1] - values[-2]
    resolution = MEAN_RESOLUTION * q.shape[0] * total
    if not gap > resolution:
        raise InvalidRotationError(
            f"Expected rotations with a unique mean, got the two largest eigenvalues of sum w q q^T "
            f"({values[-1]:.6g} and {values[-2]:.6g}, {gap:.3g} apart, weights scaled to a largest of 1) "
            f"equal within {resolution:.3g} (MEAN_RESOLUTION * N * sum w)",
            field="rotation",
        )
    mean = vectors[:, -1]
    return canonical((mean / np.sqrt(mean @ mean))[None, :])  # eigh's vectors are unit to a few ulps only


__all__ = [
    "QUATERNION_ORDERS",
    "canonical",
    "canonical_sign",
    "check_order",
    "components_from_quaternion",
    "matrix_from_quaternion",
    "normalize_rows",
    "quaternion_angle",
    "quaternion_conjugate",
    "quaternion_distance",
    "quaternion_from_components",
    "quaternion_mean",
    "quaternion_multiply",
    "quaternions_equal",
    "random_quaternions",
    "rotate_vectors",
    "scaled_weights",
]
