"""The fused C kernels (``core/_kernels.c``), when the install could build them, and the numpy fallback.

The library is plain C over float64 buffers, loaded with ctypes, which releases the GIL for each call. Each
kernel reads its inputs once and writes its output once; numpy's kernels (the reference) make a temporary per
step. ``KERNELS`` names the backend in use: ``"c"``, or ``"numpy"`` where the library is missing (an install
with no C compiler) or ``ROTATION_KERNELS=numpy`` asks for the reference.

Every wrapper takes C-contiguous float64 rows (it makes them so, without a copy when they are) and broadcasts a
batch of one with a row stride of 0.
"""

from __future__ import annotations

import ctypes
import importlib.machinery
import os
from pathlib import Path

import numpy as np

_I64 = ctypes.c_int64
_PTR = ctypes.c_void_p


def _load() -> ctypes.CDLL | None:
    if os.environ.get("ROTATION_KERNELS", "").strip().lower() == "numpy":
        return None
    here = Path(__file__).resolve().parent
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        path = here / f"_kernels{suffix}"
        if path.is_file():
            library = ctypes.CDLL(str(path))
            try:
                for name, (arguments, result) in _SIGNATURES.items():
                    function = getattr(library, name)
                    function.argtypes = arguments
                    function.restype = result
            except AttributeError:  # a library built from older sources: reinstall to rebuild it
                return None
            return library
    return None


_INT = ctypes.c_int
#: Each kernel's argument types and its result: None, or an int status (0 for done; see core/_kernels.c).
_SIGNATURES: dict[str, tuple[list[type], type[ctypes.c_int] | None]] = {
    "rs_compose": ([_PTR, _I64, _PTR, _I64, _PTR, _I64], None),
    "rs_matrix_from_quaternion": ([_PTR, _PTR, _I64, _INT], None),
    "rs_rotate": ([_PTR, _I64, _PTR, _I64, _PTR, _I64], _INT),
    "rs_shepperd": ([_PTR, _PTR, _PTR, _PTR, _I64, _INT], _INT),
    "rs_all_finite": ([_PTR, _I64], _INT),
    "rs_quaternion_from_rotation_vector": ([_PTR, _PTR, _PTR, _PTR, _I64], None),
    "rs_quaternion_from_mrp": ([_PTR, _PTR, _I64], _INT),
    "rs_quaternion_from_euler": ([_PTR, _PTR, _PTR, _I64], None),
    "rs_unit_rows": ([_PTR, _PTR, _PTR, _I64, _INT, _PTR, ctypes.c_double], _INT),
    "rs_arc": ([_PTR, _PTR, _PTR, _PTR, _PTR, _PTR, _I64, _INT], None),
    "rs_mrp_from_quaternion": ([_PTR, _PTR, _I64, ctypes.c_double, ctypes.c_double], None),
    # 2D, inverse and nlerp
    "rs_complex_multiply": ([_PTR, _I64, _PTR, _I64, _PTR, _I64], _INT),
    "rs_conjugate": ([_PTR, _PTR, _I64, _INT], None),
    "rs_matrix_2d_from_complex": ([_PTR, _PTR, _I64, _INT], None),
    "rs_complex_from_spinor": ([_PTR, _PTR, _I64], None),
    "rs_spinor_from_complex": ([_PTR, _PTR, _I64], None),
    "rs_complex_from_matrix_2d": ([_PTR, _PTR, _I64, _INT], None),
    "rs_complex_from_angle": ([_PTR, _PTR, _I64], None),
    "rs_angle_from_complex": ([_PTR, _PTR, _I64], None),
    "rs_nlerp": ([_PTR, _PTR, _PTR, _PTR, _PTR, _PTR, _I64, _INT], None),
    "rs_complex_from_matrix_2d_checked": ([_PTR, _PTR, _PTR, _PTR, _I64, _INT], _INT),
}
_LIBRARY = _load()
#: The backend of the hot kernels: "c" (core/_kernels.c) or "numpy" (the reference).
KERNELS = "c" if _LIBRARY is not None else "numpy"


def _rows(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def compose(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton products ``p q`` of (N, 4) or (1, 4) quaternions (w, x, y, z)."""
    assert _LIBRARY is not None
    p, q = _rows(p), _rows(q)
    n = max(p.shape[0], q.shape[0])
    out = np.empty((n, 4))
    _LIBRARY.rs_compose(p.ctypes.data, 4 * (p.shape[0] > 1), q.ctypes.data, 4 * (q.shape[0] > 1), out.ctypes.data, n)
    return out


def matrix_from_quaternion(q: np.ndarray, rows: bool) -> np.ndarray:
    """Matrices (N, 3, 3) of unit quaternions (N, 4); ``rows``: the transpose, for row vectors."""
    assert _LIBRARY is not None
    q = _rows(q)
    out = np.empty((q.shape[0], 3, 3))
    _LIBRARY.rs_matrix_from_quaternion(q.ctypes.data, out.ctypes.data, q.shape[0], int(rows))
    return out


def rotate(q: np.ndarray, vectors: np.ndarray) -> tuple[np.ndarray, bool]:
    """``v' = R(q) v`` for (N, 4) or (1, 4) quaternions and (N, 3) or (1, 3) vectors, and whether every output
    component is finite (checked in the same pass: a non-finite input or an overflowed sum leaves an inf or NaN)."""
    assert _LIBRARY is not None
    q, vectors = _rows(q), _rows(vectors)
    n = max(q.shape[0], vectors.shape[0])
    out = np.empty((n, 3))
    status = _LIBRARY.rs_rotate(
        q.ctypes.data, 4 * (q.shape[0] > 1), vectors.ctypes.data, 3 * (vectors.shape[0] > 1), out.ctypes.data, n
    )
    return out, status == 0


def shepperd(flat: np.ndarray, rows: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Shepperd's unit quaternions (N, 4), determinants (N,) and orthogonality defects (N,) of flat matrices
    (N, 9); ``rows``: the matrices are in the row-vector convention. None when a number is not finite or a
    matrix needs rescaling (``core._matrix._rescale_extreme``): the caller takes the careful path."""
    assert _LIBRARY is not None
    flat = _rows(flat)
    n = flat.shape[0]
    q, det, defect = np.empty((n, 4)), np.empty(n), np.empty(n)
    status = _LIBRARY.rs_shepperd(flat.ctypes.data, q.ctypes.data, det.ctypes.data, defect.ctypes.data, n, int(rows))
    return None if status else (q, det, defect)


def all_finite(a: np.ndarray) -> bool | None:
    """Whether every number of ``a`` is finite, in one pass with no temporary; None when ``a`` is not contiguous
    float64 (the caller asks numpy then)."""
    if _LIBRARY is None or a.dtype != np.float64 or not a.flags.c_contiguous:
        return None
    return bool(_LIBRARY.rs_all_finite(a.ctypes.data, a.size))


def arc(
    start: np.ndarray, direction: np.ndarray, angle: np.ndarray, index: np.ndarray | None, fraction: np.ndarray
) -> np.ndarray:
    """``cos(f a) p + sin(f a) u`` per sample, of segment ``index`` (None: the one segment) at ``fraction``."""
    assert _LIBRARY is not None
    start, direction, angle, fraction = _rows(start), _rows(direction), _rows(angle), _rows(fraction)
    positions = None if index is None else np.ascontiguousarray(index, dtype=np.int64)
    width = start.shape[1]
    out = np.empty((fraction.shape[0], width))
    _LIBRARY.rs_arc(
        start.ctypes.data,
        direction.ctypes.data,
        angle.ctypes.data,
        None if positions is None else positions.ctypes.data,
        fraction.ctypes.data,
        out.ctypes.data,
        fraction.shape[0],
        width,
    )
    return out


def quaternion_from_rotation_vector(rotvec: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Unit quaternions (N, 4) of rotation vectors (N, 3) and their norms ``angles`` (N,), each below 1e150."""
    assert _LIBRARY is not None
    rotvec, angles = _rows(rotvec), _rows(angles)
    tangents = np.tan(angles * 0.25)  # of the quarter angles: one vectorised numpy call
    q = np.empty((rotvec.shape[0], 4))
    _LIBRARY.rs_quaternion_from_rotation_vector(
        rotvec.ctypes.data, angles.ctypes.data, tangents.ctypes.data, q.ctypes.data, len(q)
    )
    return q


def quaternion_from_mrp(mrp: np.ndarray) -> np.ndarray | None:
    """Unit quaternions (N, 4) of MRPs (N, 3); None when ``|p|^2`` reaches 1e300 (the shadow set's path)."""
    assert _LIBRARY is not None
    mrp = _rows(mrp)
    q = np.empty((mrp.shape[0], 4))
    return None if _LIBRARY.rs_quaternion_from_mrp(mrp.ctypes.data, q.ctypes.data, len(q)) else q


def quaternion_from_euler(angles: np.ndarray, table: np.ndarray) -> np.ndarray:
    """Unit quaternions (N, 4) of Euler angles (N, 3) through their convention's (8, 4) product table."""
    assert _LIBRARY is not None
    tangents = np.tan(angles * 0.25)  # of the quarter angles: one vectorised numpy call
    table = _rows(table)
    q = np.empty((angles.shape[0], 4))
    _LIBRARY.rs_quaternion_from_euler(tangents.ctypes.data, table.ctypes.data, q.ctypes.data, angles.shape[0])
    return q


def mrp_from_quaternion(q: np.ndarray, half_w: float, tolerance: float) -> np.ndarray:
    """Canonical MRPs (N, 3) of unit quaternions (N, 4), half turns (``|w| <= half_w``) snapped with their axis's
    first component beyond ``tolerance`` positive."""
    assert _LIBRARY is not None
    q = _rows(q)
    out = np.empty((q.shape[0], 3))
    _LIBRARY.rs_mrp_from_quaternion(q.ctypes.data, out.ctypes.data, q.shape[0], half_w, tolerance)
    return out


def unit_rows(values: np.ndarray, columns: np.ndarray | None, tolerance: float) -> tuple[np.ndarray, np.ndarray] | None:
    """Rows (N, 2 to 4) divided by their norms, reordered by ``columns``, and their defects ``| |v| - 1 |``;
    None when some defect passes ``tolerance`` (the caller's careful path refuses, projects or rescales)."""
    assert _LIBRARY is not None
    values = _rows(values)
    n, width = values.shape
    out, defect = np.empty((n, width)), np.empty(n)
    order = None if columns is None else np.ascontiguousarray(columns, dtype=np.int64)
    beyond = _LIBRARY.rs_unit_rows(
        values.ctypes.data,
        out.ctypes.data,
        defect.ctypes.data,
        n,
        width,
        None if order is None else order.ctypes.data,
        tolerance,
    )
    return None if beyond else (out, defect)


# 2D, inverse and nlerp


def complex_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Products ``a b`` of (N, 2) or (1, 2) complex rows (re, im)."""
    return rotate_points(a, b)[0]


def rotate_points(z: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, bool]:
    """Products ``z p`` of (N, 2) or (1, 2) complex rows and 2D points, and whether every output component is
    finite (checked in the same pass, as in :func:`rotate`)."""
    assert _LIBRARY is not None
    z, points = _rows(z), _rows(points)
    n = max(z.shape[0], points.shape[0])
    out = np.empty((n, 2))
    status = _LIBRARY.rs_complex_multiply(
        z.ctypes.data, 2 * (z.shape[0] > 1), points.ctypes.data, 2 * (points.shape[0] > 1), out.ctypes.data, n
    )
    return out, status == 0


def conjugate(rows: np.ndarray) -> np.ndarray:
    """Conjugates of (N, 4) quaternions or (N, 2) complex numbers: the first component kept, the others negated."""
    assert _LIBRARY is not None
    rows = _rows(rows)
    out = np.empty(rows.shape)
    _LIBRARY.rs_conjugate(rows.ctypes.data, out.ctypes.data, rows.shape[0], rows.shape[1])
    return out


def matrix_2d_from_complex(z: np.ndarray, rows: bool) -> np.ndarray:
    """Matrices (N, 2, 2) of unit complex numbers (N, 2); ``rows``: the transpose, for row vectors."""
    assert _LIBRARY is not None
    z = _rows(z)
    out = np.empty((z.shape[0], 2, 2))
    _LIBRARY.rs_matrix_2d_from_complex(z.ctypes.data, out.ctypes.data, z.shape[0], int(rows))
    return out


def complex_from_spinor(s: np.ndarray) -> np.ndarray:
    """Complex numbers ``s^2`` (N, 2) of spinors (N, 2)."""
    assert _LIBRARY is not None
    s = _rows(s)
    out = np.empty((s.shape[0], 2))
    _LIBRARY.rs_complex_from_spinor(s.ctypes.data, out.ctypes.data, s.shape[0])
    return out


def spinor_from_complex(z: np.ndarray) -> np.ndarray:
    """Canonical half-angle spinors (N, 2) of unit complex numbers (N, 2)."""
    assert _LIBRARY is not None
    z = _rows(z)
    out = np.empty((z.shape[0], 2))
    _LIBRARY.rs_spinor_from_complex(z.ctypes.data, out.ctypes.data, z.shape[0])
    return out


def complex_from_matrix_2d(m: np.ndarray) -> np.ndarray:
    """Unit complex numbers (N, 2) of checked 2x2 matrices (N, 2, 2), column-vector convention. A transposed
    view (of row-vector matrices) is read in place, as its transpose."""
    assert _LIBRARY is not None
    transposed = m.transpose(0, 2, 1)
    rows = transposed.dtype == np.float64 and transposed.flags.c_contiguous
    m = transposed if rows else _rows(m)
    out = np.empty((m.shape[0], 2))
    _LIBRARY.rs_complex_from_matrix_2d(m.ctypes.data, out.ctypes.data, m.shape[0], int(rows))
    return out


def complex_from_angle(theta: np.ndarray) -> np.ndarray:
    """Unit complex numbers (N, 2) of angles (N,) in radians."""
    assert _LIBRARY is not None
    theta = _rows(theta)
    out = np.empty((theta.shape[0], 2))
    _LIBRARY.rs_complex_from_angle(theta.ctypes.data, out.ctypes.data, theta.shape[0])
    return out


def angle_from_complex(z: np.ndarray) -> np.ndarray:
    """Angles (N,) in (-pi, pi] of complex rows (N, 2)."""
    assert _LIBRARY is not None
    z = _rows(z)
    out = np.empty(z.shape[0])
    _LIBRARY.rs_angle_from_complex(z.ctypes.data, out.ctypes.data, z.shape[0])
    return out


def nlerp(
    keys: np.ndarray, chord: np.ndarray, blow: np.ndarray | None, index: np.ndarray | None, fraction: np.ndarray
) -> np.ndarray:
    """Normalised lerps of keys ``index`` and ``index + 1`` (None: 0 and 1) at ``fraction``, given the segments'
    ``chord = |p + q|^2``; ``blow``: each segment's coefficient of Blow's corrected fraction (nlerp_blow)."""
    assert _LIBRARY is not None
    keys, chord, fraction = _rows(keys), _rows(chord), _rows(fraction)
    corrections = None if blow is None else _rows(blow)
    positions = None if index is None else np.ascontiguousarray(index, dtype=np.int64)
    width = keys.shape[1]
    out = np.empty((fraction.shape[0], width))
    _LIBRARY.rs_nlerp(
        keys.ctypes.data,
        chord.ctypes.data,
        None if corrections is None else corrections.ctypes.data,
        None if positions is None else positions.ctypes.data,
        fraction.ctypes.data,
        out.ctypes.data,
        fraction.shape[0],
        width,
    )
    return out


def complex_from_matrix_2d_checked(m: np.ndarray, rows: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Unit complex numbers (N, 2), determinants (N,) and orthogonality defects (N,) of 2x2 matrices (N, 2, 2);
    ``rows``: the matrices are in the row-vector convention. None when a number is not finite or a matrix needs
    rescaling (``core._matrix._rescale_extreme``): the caller takes the careful path."""
    assert _LIBRARY is not None
    m = _rows(m)
    n = m.shape[0]
    z, det, defect = np.empty((n, 2)), np.empty(n), np.empty(n)
    status = _LIBRARY.rs_complex_from_matrix_2d_checked(
        m.ctypes.data, z.ctypes.data, det.ctypes.data, defect.ctypes.data, n, int(rows)
    )
    return None if status else (z, det, defect)
