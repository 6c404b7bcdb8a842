"""3x3 rotation matrices.

Conventions
-----------
* ``convention='column_vectors'`` (default): ``v' = M v``, vectors are columns.
* ``convention='row_vectors'``: ``v' = v M``, vectors are rows, as in the
  source talk; such a matrix is the transpose of the column-vector one.
* A rotation matrix is orthogonal with determinant +1. The orthogonality
  defect is the Frobenius norm of ``M^T M - I``.
"""

from __future__ import annotations

import itertools

import numpy as np
import numpy.typing as npt

from . import _native
from ._arrays import (
    DEFAULT_TOLERANCE,
    SMALL_BATCH,
    as_batch,
    first_index,
    require_finite,
    row_blocks,
    row_norms,
    scale_columns,
    sum_squares,
)
from ._errors import ConventionError, InvalidRotationError

MATRIX_CONVENTIONS = ("column_vectors", "row_vectors")

#: Orthogonality defect above which Shepperd's quaternion (off by about half
#: the defect) is refined onto the exact polar factor; below it the error is
#: already at rounding level.
_REFINE_DEFECT = 1e-14

# Shepperd's method: of the four algebraically equal formulas for q, each
# row uses the one whose pivot (4 q_k^2) is largest, so no division is by a
# small number. Symbols: 0-3 the pivots for w, x, y, z; 4-6 antisymmetric
# differences; 7-9 symmetric sums. Row k of the table lists, for pivot k,
# which symbol gives w, x, y, z (each is 4 q_k times the component).
_SHEPPERD = np.array(
    [
        [0, 4, 5, 6],
        [4, 1, 7, 8],
        [5, 7, 2, 9],
        [6, 8, 9, 3],
    ]
)

# Shepperd's 10 symbols are affine in the 9 entries (flat index 3 r + c of a
# column-vector matrix): one (9, 10) product and a constant per block.
_SYMBOLS_LINEAR = np.zeros((9, 10))
_SYMBOLS_CONSTANT = np.array([1.0, 1, 1, 1, 0, 0, 0, 0, 0, 0])
for _symbol, _terms in enumerate(
    [
        {0: 1, 4: 1, 8: 1},
        {0: 1, 4: -1, 8: -1},
        {0: -1, 4: 1, 8: -1},
        {0: -1, 4: -1, 8: 1},  # 1 + trace, 1 + 2 m_kk - trace
        {7: 1, 5: -1},
        {2: 1, 6: -1},
        {3: 1, 1: -1},  # m21 - m12, m02 - m20, m10 - m01
        {1: 1, 3: 1},
        {2: 1, 6: 1},
        {5: 1, 7: 1},  # m01 + m10, m02 + m20, m12 + m21
    ]
):
    for _entry, _coefficient in _terms.items():
        _SYMBOLS_LINEAR[_entry, _symbol] = _coefficient
# flat index of entry 3 r + c of the column-vector matrix, for each input convention
_LAYOUT = {"column_vectors": np.arange(9), "row_vectors": np.array([0, 3, 6, 1, 4, 7, 2, 5, 8])}


def check_convention(convention: str) -> str:
    if convention not in MATRIX_CONVENTIONS:
        raise ConventionError(
            f"Expected `convention` to be one of {', '.join(map(repr, MATRIX_CONVENTIONS))}, got {convention!r}",
            field="convention",
        )
    return convention


def orthogonality_defect(m: np.ndarray) -> np.ndarray:
    """Frobenius norm of ``M^T M - I`` for matrices of shape (N, d, d).

    A few matrices take one stacked product for the Gram matrix ``M^T M``; more
    take its distinct entries as dot products of columns, as numpy loops slowly
    over many tiny matrix products.
    """
    if m.shape[0] < SMALL_BATCH:
        with np.errstate(invalid="ignore"):  # the NaN of inf - inf, as below
            gram = np.matmul(m.transpose(0, 2, 1), m)
        gram -= np.eye(m.shape[1])
        defect = row_norms(gram, rescale=False)
        # Products beyond the float range can make an entry inf - inf = NaN: with fused multiply-adds a BLAS
        # kernel's sums stay inf, without them (a CPU with no FMA) they do not. The diagonal, sums of squares, is
        # inf then, and so is the norm; a NaN input leaves the diagonal NaN.
        if np.isnan(defect).any():
            diagonal = np.diagonal(gram, axis1=1, axis2=2)
            defect = np.where(np.isnan(defect), np.sqrt(np.einsum("ni,ni->n", diagonal, diagonal)), defect)
        return defect
    columns = [m[:, :, k] for k in range(m.shape[1])]  # (N, d) views
    diagonal = np.einsum("ij,ij->i", columns[0], columns[0]) - 1
    diagonal *= diagonal
    for c in columns[1:]:  # (c_k . c_k - 1)^2
        e = np.einsum("ij,ij->i", c, c) - 1
        e *= e
        diagonal += e
    total: np.ndarray | None = None
    for a, b in itertools.combinations(columns, 2):  # 2 (c_k . c_l)^2 for each entry above the diagonal
        e = np.einsum("ij,ij->i", a, b)
        e *= e
        e += e
        if total is None:
            total = diagonal + e
        else:
            total += e
    assert total is not None  # d >= 2: at least one pair of columns
    # products beyond the float range can make an entry inf - inf = NaN; the diagonal then is inf, as is the norm
    np.fmax(total, diagonal, out=total)
    np.sqrt(total, out=total)
    return total


# The six terms of the Leibniz formula: flat indices 3 r + c of their first, second and third
# factors (six of each, in that order), and their signs.
_DET_FACTORS = np.array([[0, 4, 8], [1, 5, 6], [2, 3, 7], [2, 4, 6], [1, 3, 8], [0, 5, 7]]).T.ravel()
_DET_SIGNS = np.array([1.0, 1.0, 1.0, -1.0, -1.0, -1.0])


def _det3(m: np.ndarray) -> np.ndarray:
    """Determinants of matrices (N, 3, 3).

    A few matrices take the Leibniz formula: one gather of its 18 factors, two
    products and one matrix-vector product, the fewest calls. More take the
    cofactor expansion along the first column on views of the entries, which
    skips the gather's copy.
    """
    f = m.reshape(-1, 9)
    if f.shape[0] < SMALL_BATCH:
        factors = f[:, _DET_FACTORS]
        terms = factors[:, :6] * factors[:, 6:12]
        terms *= factors[:, 12:]
        leibniz: np.ndarray = terms @ _DET_SIGNS
        return leibniz
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = f.T  # (N,) views
    det: np.ndarray = m11 * m22
    det -= m21 * m12
    det *= m00
    t = m21 * m02
    t -= m01 * m22
    t *= m10
    det += t
    np.multiply(m01, m12, out=t)
    t -= m11 * m02
    t *= m20
    det += t
    return det


def project_to_rotation(m: np.ndarray) -> np.ndarray:
    """Nearest rotation in the Frobenius norm to each matrix of ``m`` (N, d, d) with det > 0.

    The orthogonal polar factor ``U V^T`` of the SVD ``M = U S V^T``; as
    det(M) > 0 it already has det +1.
    """
    u, _, vt = np.linalg.svd(m)
    polar: np.ndarray = u @ vt
    return polar


def _rescale_extreme(m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Scale matrices (N, d, d) whose entries pass 1e100 (or all lie below 1e-100) by their largest entry.

    Their determinant would overflow (underflow); scaling keeps its sign and the
    nearest rotation. Returns ``(matrices, extreme mask, true defects of those or None)``.
    """
    if m.max() <= 1e100 and m.min() >= -1e100 and (np.abs(m.reshape(m.shape[0], -1)[:, 0]) >= 1e-100).all():
        # the common case, in passes that make no temporary: nothing large, and no row can be all tiny
        # (a matrix whose first entry is not tiny is not tiny)
        return m, np.zeros(m.shape[0], bool), None
    scale = np.abs(m).max(axis=(1, 2))
    extreme = (scale > 1e100) | ((scale < 1e-100) & (scale > 0))
    if not extreme.any():
        return m, extreme, None
    with np.errstate(over="ignore", under="ignore"):
        true_defect = orthogonality_defect(m[extreme])
    m = m.copy()
    m[extreme] /= scale[extreme, None, None]
    return m, extreme, true_defect


def check_rotation_matrices(
    m: np.ndarray, *, name: str, tolerance: float, normalize: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Refuse reflections and (unless ``normalize``) non-orthogonal matrices.

    Returns ``(matrices, defect)``. Matrices beyond ``tolerance`` are replaced by
    their nearest rotation when ``normalize`` is true; those within it are left
    to the conversion, which projects them onto a unit quaternion.
    """
    m, extreme, true_defect = _rescale_extreme(m)
    det = _det3(m) if m.shape[1] == 3 else m[:, 0, 0] * m[:, 1, 1] - m[:, 0, 1] * m[:, 1, 0]
    defect = orthogonality_defect(m)
    if true_defect is not None:
        defect[extreme] = true_defect
    beyond = _refuse_invalid(det, defect, name=name, tolerance=tolerance, normalize=normalize)
    if beyond.any():
        m = m.copy()
        m[beyond] = project_to_rotation(m[beyond])
    return m, defect


def _refuse_invalid(det: np.ndarray, defect: np.ndarray, *, name: str, tolerance: float, normalize: bool) -> np.ndarray:
    """Refuse det <= 0 always, and a defect beyond ``tolerance`` unless ``normalize``; return the rows beyond it."""
    bad = det <= 0
    if bad.any():
        i = first_index(bad)
        kind = "a singular matrix" if det[i] == 0 else "a reflection"
        raise InvalidRotationError(
            f"Expected a rotation matrix with det = +1, got det = {det[i]:.17g} ({kind})", field=name, index=i
        )
    beyond = defect > tolerance
    if beyond.any() and not normalize:
        i = first_index(beyond)
        raise InvalidRotationError(
            f"Expected an orthogonal matrix (|M^T M - I| <= {tolerance:g}), got |M^T M - I| = {defect[i]:.17g}",
            field=name,
            index=i,
        )
    return beyond


def quaternion_from_matrix(
    matrix: npt.ArrayLike,
    *,
    convention: str = "column_vectors",
    tolerance: float = DEFAULT_TOLERANCE,
    normalize: bool = False,
    name: str = "matrix",
) -> tuple[np.ndarray, np.ndarray, bool]:
    """Unit quaternions ``(w, x, y, z)`` of 3x3 rotation matrices.

    Parameters
    ----------
    matrix : array-like, shape (3, 3) or (N, 3, 3)
        Rotation matrices in ``convention`` ('column_vectors': ``v' = M v``;
        'row_vectors': ``v' = v M``).
    tolerance : float
        Accepted orthogonality defect ``|M^T M - I|_F``; such matrices are
        projected exactly onto their nearest rotation.
    normalize : bool
        Replace matrices beyond the tolerance by their nearest rotation (SVD).
        Reflections and singular matrices (det <= 0) are always refused.

    Returns
    -------
    quaternion : ndarray, shape (N, 4)
    defect : ndarray, shape (N,)
        The measured orthogonality defect of the input.
    single : bool

    The determinant, the defect and Shepperd's conversion are computed in one
    pass over blocks of rows; then reflections are refused, matrices beyond
    the tolerance refused or projected, and those with a measurable defect
    refined onto their polar factor.
    """
    m, single = as_batch(matrix, (3, 3), name, finite=_native.KERNELS == "numpy")
    convention = check_convention(convention)
    layout = _LAYOUT[convention]
    fused = _native.shepperd(m.reshape(-1, 9), convention == "row_vectors") if _native.KERNELS == "c" else None
    if fused is not None:  # all finite and in range, checked in the same pass
        flat = m.reshape(-1, 9)
        q, det, defect = fused
    else:
        require_finite(m, name)
        m, extreme, true_defect = _rescale_extreme(m)
        flat = m.reshape(-1, 9)
        q, det, defect = shepperd_with_checks_reference(flat, layout)
        if true_defect is not None:
            defect[extreme] = true_defect
    beyond = _refuse_invalid(det, defect, name=name, tolerance=tolerance, normalize=normalize)
    if beyond.any():
        projected = project_to_rotation(flat[beyond][:, layout].reshape(-1, 3, 3))
        q[beyond] = _shepperd_block(projected.reshape(-1, 9))
    rough = (defect > _REFINE_DEFECT) & ~beyond
    if rough.any():
        q[rough] = _refine_to_polar(flat[rough][:, layout], q[rough])
    return q, defect, single


def shepperd_with_checks_reference(flat: np.ndarray, layout: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Shepperd's quaternions (N, 4), determinants (N,) and orthogonality defects (N,) of flat matrices (N, 9),
    in numpy: the reference of the C kernel (``core._native.shepperd``), and the path for matrices it declines.

    ``layout`` gathers the entries of column-vector matrices from each row.
    All three are computed block by block, on the block's gathered copy (in
    either layout: later passes run faster on it than on a view of the input).
    """
    n = flat.shape[0]
    q = np.empty((n, 4))
    det = np.empty(n)
    defect = np.empty(n)
    for rows in row_blocks(n):
        f = flat[rows][:, layout]
        column = f.reshape(-1, 3, 3)
        det[rows] = _det3(column)
        defect[rows] = orthogonality_defect(column)
        q[rows] = _shepperd_block(f)
    return q, det, defect


_FEW_ROWS = np.arange(SMALL_BATCH)[:, None]  # row indices for the gather of a few rows (cheaper than take_along_axis)


def _shepperd_block(f: np.ndarray) -> np.ndarray:
    """Shepperd's unit quaternions of flat column-vector matrices (B, 9).

    The 10 symbols are one affine map of the entries. Each row then takes the
    4 symbols of its largest pivot; the choice is made component by component
    with masked copies (much cheaper in numpy than argmax and a fancy gather).
    """
    symbols = f @ _SYMBOLS_LINEAR
    symbols += _SYMBOLS_CONSTANT
    if f.shape[0] < SMALL_BATCH:  # a few rows: argmax and one gather are the fewest calls
        pivoted = symbols[_FEW_ROWS[: f.shape[0]], _SHEPPERD[np.argmax(symbols[:, :4], axis=1)]]
        unit: np.ndarray = pivoted / row_norms(pivoted, rescale=False)[:, None]
        return unit
    s0, s1, s2, s3 = symbols[:, 0], symbols[:, 1], symbols[:, 2], symbols[:, 3]
    low = np.maximum(s0, s1)
    high = np.maximum(s2, s3)
    use_high = high > low
    # the pivot (first largest): 0 where s0 >= s1 in the low pair, and so on
    masks = [
        ~use_high & (s1 > s0),  # pivot 1
        use_high & ~(s3 > s2),  # pivot 2
        use_high & (s3 > s2),  # pivot 3
    ]
    q = np.empty((f.shape[0], 4))
    for j in range(4):  # the 4 components, not rotations
        column = q[:, j]
        np.copyto(column, symbols[:, _SHEPPERD[0, j]])
        for pivot, mask in enumerate(masks, start=1):
            np.copyto(column, symbols[:, _SHEPPERD[pivot, j]], where=mask)
    return scale_columns(q, 1 / np.sqrt(sum_squares(q)), q)


def _refine_to_polar(f: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Move Shepperd's quaternions of not-quite-orthogonal matrices (flat, (K, 9)) onto their polar factor.

    Shepperd's row for pivot k is ``S e_k`` for the symmetric 4x4 matrix
    ``S = I + D`` whose top eigenvector is the quaternion of the orthogonal
    polar factor (Bar-Itzhack 2000: the rotation nearest in the Frobenius
    norm). ``S`` has eigenvalues about 4, 0, 0, 0 away by the defect ``d``, so
    each power-iteration step multiplies the error by about ``d / 4``; two steps
    take a 1e-6 defect (error ~1e-6 rad) below 1e-18.
    """
    symbols = f @ _SYMBOLS_LINEAR + _SYMBOLS_CONSTANT
    s = symbols[:, _SHEPPERD]
    for _ in range(2):  # two steps of power iteration, each on the whole batch
        q = np.einsum("nij,nj->ni", s, q)
        q /= row_norms(q, rescale=False)[:, None]
    return q


__all__ = [
    "MATRIX_CONVENTIONS",
    "check_convention",
    "orthogonality_defect",
    "project_to_rotation",
    "quaternion_from_matrix",
    "check_rotation_matrices",
]
