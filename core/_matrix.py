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

import numpy as np

from ._arrays import DEFAULT_TOLERANCE, as_batch, first_index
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
_SHEPPERD = np.array([
    [0, 4, 5, 6],
    [4, 1, 7, 8],
    [5, 7, 2, 9],
    [6, 8, 9, 3],
])


def check_convention(convention: str) -> str:
    if convention not in MATRIX_CONVENTIONS:
        raise ConventionError(
            f"Expected `convention` to be one of 'column_vectors', 'row_vectors', got {convention!r}",
            field="convention",
        )
    return convention


def orthogonality_defect(m: np.ndarray) -> np.ndarray:
    """Frobenius norm of ``M^T M - I`` for matrices of shape (N, d, d)."""
    gram = np.matmul(m.transpose(0, 2, 1), m)
    gram -= np.eye(m.shape[1])
    return np.sqrt(np.einsum("nij,nij->n", gram, gram))


def _det3(m: np.ndarray) -> np.ndarray:
    c0, c1, c2 = m[:, :, 0], m[:, :, 1], m[:, :, 2]
    return np.einsum("ij,ij->i", c0, np.cross(c1, c2))


def project_to_rotation(m: np.ndarray) -> np.ndarray:
    """Nearest rotation in the Frobenius norm to each matrix of ``m`` (N, d, d) with det > 0.

    The orthogonal polar factor ``U V^T`` of the SVD ``M = U S V^T``; as
    det(M) > 0 it already has det +1.
    """
    u, _, vt = np.linalg.svd(m)
    return u @ vt


def check_rotation_matrices(m: np.ndarray, *, name: str, tolerance: float, normalize: bool):
    """Refuse reflections and (unless ``normalize``) non-orthogonal matrices.

    Returns ``(matrices, defect)``. Matrices beyond ``tolerance`` are replaced by
    their nearest rotation when ``normalize`` is true; those within it are left
    to the conversion, which projects them onto a unit quaternion.
    """
    det = _det3(m) if m.shape[1] == 3 else m[:, 0, 0] * m[:, 1, 1] - m[:, 0, 1] * m[:, 1, 0]
    bad = det <= 0
    if bad.any():
        i = first_index(bad)
        kind = "a singular matrix" if det[i] == 0 else "a reflection"
        raise InvalidRotationError(
            f"Expected a rotation matrix with det = +1, got det = {det[i]:.17g} ({kind})", field=name, index=i
        )
    defect = orthogonality_defect(m)
    beyond = defect > tolerance
    if beyond.any():
        if not normalize:
            i = first_index(beyond)
            raise InvalidRotationError(
                f"Expected an orthogonal matrix (|M^T M - I| <= {tolerance:g}), got |M^T M - I| = {defect[i]:.17g}",
                field=name,
                index=i,
            )
        m = m.copy()
        m[beyond] = project_to_rotation(m[beyond])
    return m, defect


def quaternion_from_matrix(matrix, *, convention: str = "column_vectors", tolerance: float = DEFAULT_TOLERANCE,
                           normalize: bool = False, name: str = "matrix"):
    """Unit quaternions ``(w, x, y, z)`` of 3x3 rotation matrices.

    Parameters
    ----------
    matrix : array-like, shape (3, 3) or (N, 3, 3)
        Rotation matrices in ``convention`` ('column_vectors': ``v' = M v``;
        'row_vectors': ``v' = v M``).
    tolerance : float
        Accepted orthogonality defect ``|M^T M - I|_F``.
    normalize : bool
        Replace matrices beyond the tolerance by their nearest rotation (SVD).
        Reflections and singular matrices (det <= 0) are always refused.

    Returns
    -------
    quaternion : ndarray, shape (N, 4)
    defect : ndarray, shape (N,)
        The measured orthogonality defect of the input.
    single : bool
    """
    m, single = as_batch(matrix, (3, 3), name)
    if check_convention(convention) == "row_vectors":
        m = m.transpose(0, 2, 1)
    m, defect = check_rotation_matrices(m, name=name, tolerance=tolerance, normalize=normalize)
    q = quaternion_from_rotation_matrix(m)
    rough = defect > _REFINE_DEFECT
    if rough.any():
        q[rough] = _refine_to_polar(m[rough], q[rough])
    return q, defect, single


def _shepperd_symbols(m: np.ndarray) -> np.ndarray:
    flat = m.reshape(-1, 9)
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = flat.T
    symbols = np.empty((flat.shape[0], 10))
    trace = m00 + m11 + m22
    symbols[:, 0] = 1 + trace
    symbols[:, 1] = 1 + 2 * m00 - trace
    symbols[:, 2] = 1 + 2 * m11 - trace
    symbols[:, 3] = 1 + 2 * m22 - trace
    symbols[:, 4] = m21 - m12
    symbols[:, 5] = m02 - m20
    symbols[:, 6] = m10 - m01
    symbols[:, 7] = m01 + m10
    symbols[:, 8] = m02 + m20
    symbols[:, 9] = m12 + m21
    return symbols


def _refine_to_polar(m: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Move Shepperd's quaternions of not-quite-orthogonal matrices onto their polar factor.

    Shepperd's row for pivot k is ``S e_k`` for the symmetric 4x4 matrix
    ``S = I + D`` whose top eigenvector is the quaternion of the orthogonal
    polar factor (Bar-Itzhack 2000: the rotation nearest in the Frobenius
    norm). ``S`` has eigenvalues about 4, 0, 0, 0 away by the defect ``d``, so
    each power-iteration step multiplies the error by about ``d / 4``; two steps
    take a 1e-6 defect (error ~1e-6 rad) below 1e-18.
    """
    s = _shepperd_symbols(m)[:, _SHEPPERD]
    for _ in range(2):  # two steps of power iteration, each on the whole batch
        q = np.einsum("nij,nj->ni", s, q)
        q /= np.sqrt(np.einsum("ij,ij->i", q, q))[:, None]
    return q


def quaternion_from_rotation_matrix(m: np.ndarray) -> np.ndarray:
    """Shepperd's conversion of column-vector rotation matrices (N, 3, 3), assumed valid.

    The result is normalised, so a matrix within tolerance of orthogonal gives
    an exact unit quaternion, within about the defect of its nearest rotation.
    """
    symbols = _shepperd_symbols(m)
    pivot = np.argmax(symbols[:, :4], axis=1)
    q = np.take_along_axis(symbols, _SHEPPERD[pivot], axis=1)
    q /= np.sqrt(np.einsum("ij,ij->i", q, q))[:, None]
    return q


__all__ = ["MATRIX_CONVENTIONS", "check_convention", "orthogonality_defect", "project_to_rotation",
           "quaternion_from_matrix", "quaternion_from_rotation_matrix", "check_rotation_matrices"]
