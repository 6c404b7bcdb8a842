"""The fused C kernels (``core/_kernels.c``), when the install could build them, and the numpy fallback.

The library is plain C over float64 buffers, loaded with ctypes, which releases the GIL for each call. Each
kernel reads its inputs once and writes its output once; numpy's kernels (the reference) make a temporary per
step. ``KERNELS`` names the backend in use: ``"c"``, or ``"numpy"`` where the library is missing (an install
with no C compiler) or ``ROTATION_KERNELS=numpy`` asks for the reference.

Every wrapper takes C-contiguous float64 rows (it makes them so, without a copy when they are) and broadcasts a
batch of one with a row stride of 0. A batch of at least ``2 * MIN_ROWS_PER_THREAD`` rows is cut into one range
of rows per thread (``KERNEL_THREADS``), each range one kernel call: rows are independent, so the output is the
same bit for bit, and a memory-bound kernel gets the bandwidth of more than one core.
"""

from __future__ import annotations

import ctypes
import importlib.machinery
import math
import os
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

_I64 = ctypes.c_int64
_PTR = ctypes.c_void_p
_F8 = 8  # bytes per float64

#: A thread's range holds at least this many rows: below it, handing a range to a thread (tens of
#: microseconds) costs more than the range does (benchmarks/bench_core.py --threads).
MIN_ROWS_PER_THREAD = 65_536
#: glibc's largest mmap threshold (32 MiB on 64-bit): an allocation beyond it is a fresh mapping, faulted in anew.
FRESH_MAPPING_BYTES = 32 * 1024 * 1024
_MAX_THREADS = 64


def _cpu_quota() -> int | None:
    """The CPUs a cgroup v2 quota allows (``cpu.max``: "quota period", or "max"), rounded up; None if none."""
    try:
        quota, period = Path("/sys/fs/cgroup/cpu.max").read_text().split()[:2]
    except (OSError, ValueError):
        return None
    return None if quota == "max" else max(1, math.ceil(int(quota) / int(period)))


def _thread_count() -> int:
    raw = os.environ.get("ROTATION_KERNEL_THREADS", "").strip()
    if raw:
        if not raw.isdigit() or not 1 <= int(raw) <= _MAX_THREADS:
            raise ValueError(f"ROTATION_KERNEL_THREADS must be a whole number from 1 to {_MAX_THREADS}, got {raw!r}")
        return int(raw)
    # The CPUs this process may run on, and no more than its container's quota: more threads than that only
    # queue. At most 4 by default: the kernels are memory-bound, and a worker shares the machine with others.
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    quota = _cpu_quota()
    return max(1, min(4, cpus, quota or cpus))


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
    "rs_shepperd": ([_PTR, _PTR, _PTR, _PTR, _I64, _INT, _INT], _INT),
    "rs_all_finite": ([_PTR, _I64], _INT),
    "rs_quaternion_from_rotation_vector": ([_PTR, _PTR, _PTR, _I64], _INT),
    "rs_quaternion_from_mrp": ([_PTR, _PTR, _I64], _INT),
    "rs_quaternion_from_euler": ([_PTR, _PTR, _I64, _PTR], None),
    "rs_unit_rows": ([_PTR, _PTR, _PTR, _I64, _INT, _PTR, ctypes.c_double], _INT),
    "rs_arc": ([_PTR, _PTR, _PTR, _PTR, _I64, _PTR, _PTR, _I64, _INT], None),
    "rs_mrp_from_quaternion": ([_PTR, _PTR, _I64, ctypes.c_double, ctypes.c_double], None),
    "rs_atan2": ([_PTR, _PTR, _PTR, _I64], None),
    "rs_euler_from_quaternion": (
        [_PTR, _PTR, _PTR, _I64, _PTR, _PTR, _PTR, _INT, _INT, ctypes.c_double, ctypes.c_double, ctypes.c_double],
        None,
    ),
    "rs_rotation_vector_from_quaternion": ([_PTR, _PTR, _I64, ctypes.c_double, ctypes.c_double], None),
    "rs_axis_angle_from_quaternion": ([_PTR, _PTR, _PTR, _I64, ctypes.c_double, ctypes.c_double], None),
    # 2D, inverse and nlerp
    "rs_complex_multiply": ([_PTR, _I64, _PTR, _I64, _PTR, _I64], _INT),
    "rs_conjugate": ([_PTR, _PTR, _I64, _INT], None),
    "rs_matrix_2d_from_complex": ([_PTR, _PTR, _I64, _INT], None),
    "rs_complex_from_spinor": ([_PTR, _PTR, _I64], None),
    "rs_spinor_from_complex": ([_PTR, _PTR, _I64], None),
    "rs_complex_from_matrix_2d": ([_PTR, _PTR, _I64, _INT], None),
    "rs_complex_from_angle": ([_PTR, _PTR, _I64], None),
    "rs_angle_from_complex": ([_PTR, _PTR, _I64], None),
    "rs_nlerp": ([_PTR, _PTR, _PTR, _PTR, _I64, _PTR, _PTR, _I64, _INT], None),
    "rs_locate": ([_PTR, _I64, _PTR, _PTR, _PTR, _I64], None),
    "rs_complex_from_matrix_2d_checked": ([_PTR, _PTR, _PTR, _PTR, _I64, _INT], _INT),
    "rs_sincos": ([_PTR, _PTR, _PTR, _I64, _INT], None),
}
_LIBRARY = _load()
#: The backend of the hot kernels: "c" (core/_kernels.c) or "numpy" (the reference).
KERNELS = "c" if _LIBRARY is not None else "numpy"
#: Threads a large batch is cut across (``ROTATION_KERNEL_THREADS``, else the CPUs this process may use, at most 4).
KERNEL_THREADS = _thread_count()

_POOL: ThreadPoolExecutor | None = None
_POOL_LOCK = threading.Lock()


def _forget_pool() -> None:  # a forked child has none of its parent's threads
    global _POOL, _POOL_LOCK
    _POOL, _POOL_LOCK = None, threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_pool)


def _pool() -> ThreadPoolExecutor:
    global _POOL
    with _POOL_LOCK:
        if _POOL is None:
            _POOL = ThreadPoolExecutor(KERNEL_THREADS - 1, thread_name_prefix="rotation-kernel")
        return _POOL


def _in_ranges(part: Callable[[int, int], int | None], n: int, *outputs: np.ndarray) -> int:
    """``part(lo, hi)`` over rows ``[0, n)``: one call, or one per thread on ranges of at least
    ``MIN_ROWS_PER_THREAD`` rows, the first in this thread. Returns the OR of the statuses (None counts as 0).

    An output beyond ``FRESH_MAPPING_BYTES`` makes it one call: glibc maps such an array afresh each time,
    numpy asks for huge pages, and two threads faulting those in at once took 7 to 37 ms for 1M matrices
    (72 MB) where one thread took 12, so a split buys nothing certain there."""
    ranges = min(KERNEL_THREADS, n // MIN_ROWS_PER_THREAD)
    if ranges > 1 and max((out.nbytes for out in outputs), default=0) > FRESH_MAPPING_BYTES:
        ranges = 1
    if ranges <= 1:
        return part(0, n) or 0
    bounds = [n * k // ranges for k in range(ranges + 1)]
    pending = [_pool().submit(part, bounds[k], bounds[k + 1]) for k in range(1, ranges)]
    status = part(bounds[0], bounds[1]) or 0
    for future in pending:
        status |= future.result() or 0
    return status


def _rows(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def _address(a: np.ndarray) -> int:
    address: int = a.ctypes.data
    return address


def _row_map(kernel: Callable[..., int | None], rows: np.ndarray, shape: tuple[int, ...], *extra: object) -> np.ndarray:
    """``kernel(in, out, n, *extra)`` over C-contiguous ``rows`` into a fresh output of row shape ``shape``, range by
    range: the kernels that read one array and write one."""
    assert _LIBRARY is not None
    rows = _rows(rows)
    n = rows.shape[0]
    out = np.empty((n, *shape))
    a, r = _address(rows), _address(out)
    read, write = (rows.nbytes // n, out.nbytes // n) if n else (0, 0)
    _in_ranges(lambda lo, hi: kernel(a + lo * read, r + lo * write, hi - lo, *extra), n, out)
    return out


def _pair_map(
    kernel: Callable[..., int | None], left: np.ndarray, right: np.ndarray, width: int
) -> tuple[np.ndarray, bool]:
    """``kernel(left, stride, right, stride, out, n)`` of two operands of N rows or one (a row stride of 0
    broadcasts it) into rows (N, width), and whether its status is 0 (for rs_rotate and rs_complex_multiply,
    every output component finite)."""
    left, right = _rows(left), _rows(right)
    n = max(left.shape[0], right.shape[0])
    out = np.empty((n, width))
    ls, rs = left.shape[1] * (left.shape[0] > 1), right.shape[1] * (right.shape[0] > 1)
    a, b, r = _address(left), _address(right), _address(out)
    status = _in_ranges(
        lambda lo, hi: kernel(a + lo * ls * _F8, ls, b + lo * rs * _F8, rs, r + lo * width * _F8, hi - lo), n, out
    )
    return out, status == 0


def compose(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton products ``p q`` of (N, 4) or (1, 4) quaternions (w, x, y, z)."""
    assert _LIBRARY is not None
    return _pair_map(_LIBRARY.rs_compose, p, q, 4)[0]


def matrix_from_quaternion(q: np.ndarray, rows: bool) -> np.ndarray:
    """Matrices (N, 3, 3) of unit quaternions (N, 4); ``rows``: the transpose, for row vectors."""
    assert _LIBRARY is not None
    return _row_map(_LIBRARY.rs_matrix_from_quaternion, q, (3, 3), int(rows))


def rotate(q: np.ndarray, vectors: np.ndarray) -> tuple[np.ndarray, bool]:
    """``v' = R(q) v`` for (N, 4) or (1, 4) quaternions and (N, 3) or (1, 3) vectors, and whether every output
    component is finite (checked in the same pass: a non-finite input or an overflowed sum leaves an inf or NaN)."""
    assert _LIBRARY is not None
    return _pair_map(_LIBRARY.rs_rotate, q, vectors, 3)


def _checked_decode(
    kernel: Callable[..., int], matrices: np.ndarray, width: int, rows: bool, *extra: object
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``kernel(in, out, det, defect, n, rows, *extra)`` of a matrix decoder: its rows (N, width), determinants and
    orthogonality defects, or None when its status is not 0 (the caller takes the careful path)."""
    matrices = _rows(matrices)
    n = matrices.shape[0]
    out, det, defect = np.empty((n, width)), np.empty(n), np.empty(n)
    m, r, d, e, transpose = _address(matrices), _address(out), _address(det), _address(defect), int(rows)
    read = matrices.nbytes // n if n else 0
    status = _in_ranges(
        lambda lo, hi: kernel(
            m + lo * read, r + lo * width * _F8, d + lo * _F8, e + lo * _F8, hi - lo, transpose, *extra
        ),
        n,
        out,
        det,
        defect,
    )
    return None if status else (out, det, defect)


def shepperd(flat: np.ndarray, rows: bool, lanes: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Shepperd's unit quaternions (N, 4), determinants (N,) and orthogonality defects (N,) of flat matrices
    (N, 9); ``rows``: the matrices are in the row-vector convention. None when a number is not finite or a
    matrix needs rescaling (``core._matrix._rescale_extreme``): the caller takes the careful path. ``lanes=2``
    forces the two-lane version (the widest otherwise)."""
    assert _LIBRARY is not None
    return _checked_decode(_LIBRARY.rs_shepperd, flat, 4, rows, lanes)


def all_finite(a: np.ndarray) -> bool | None:
    """Whether every number of ``a`` is finite, in one pass with no temporary; None when ``a`` is not contiguous
    float64 (the caller asks numpy then)."""
    if _LIBRARY is None or a.dtype != np.float64 or not a.flags.c_contiguous:
        return None
    start, kernel = _address(a), _LIBRARY.rs_all_finite
    return not _in_ranges(lambda lo, hi: 1 - kernel(start + lo * _F8, hi - lo), a.size)


def arc(start: np.ndarray, direction: np.ndarray, angle: np.ndarray, times: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Slerp at the sample times ``t`` (N,) among the keyframe ``times`` (K,): ``cos(f a) p + sin(f a) u`` per
    sample, of its segment's row of ``start``, ``direction`` and ``angle`` (K - 1 rows) at its fraction ``f``. The
    segments and fractions are ``locate``'s, the cosines and sines :func:`sin_cos`'s, a block at a time in scratch:
    one pass from the times to the points (the samples have passed ``_check_sample_times``)."""
    assert _LIBRARY is not None
    start, direction, angle, times, t = _rows(start), _rows(direction), _rows(angle), _rows(times), _rows(t)
    width, k = start.shape[1], times.shape[0]
    out = np.empty((t.shape[0], width))
    p, u, a, s, x, r, kernel = (
        _address(start),
        _address(direction),
        _address(angle),
        _address(times),
        _address(t),
        _address(out),
        _LIBRARY.rs_arc,
    )
    _in_ranges(
        lambda lo, hi: kernel(p, u, a, s, k, x + lo * _F8, r + lo * width * _F8, hi - lo, width), t.shape[0], out
    )
    return out


def quaternion_from_rotation_vector(rotvec: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Unit quaternions (N, 4) of rotation vectors (N, 3) and their norms, the angles (N,), in one pass; None when
    a norm reaches 1e150 or is NaN (the caller's careful path rescales)."""
    assert _LIBRARY is not None
    rotvec = _rows(rotvec)
    n = rotvec.shape[0]
    q, angles = np.empty((n, 4)), np.empty(n)
    v, r, a, kernel = _address(rotvec), _address(q), _address(angles), _LIBRARY.rs_quaternion_from_rotation_vector
    status = _in_ranges(lambda lo, hi: kernel(v + lo * 24, r + lo * 32, a + lo * _F8, hi - lo), n, q, angles)
    return None if status else (q, angles)


def quaternion_from_mrp(mrp: np.ndarray) -> np.ndarray | None:
    """Unit quaternions (N, 4) of MRPs (N, 3); None when ``|p|^2`` reaches 1e300 (the shadow set's path)."""
    assert _LIBRARY is not None
    mrp = _rows(mrp)
    q = np.empty((mrp.shape[0], 4))
    p, r, kernel = _address(mrp), _address(q), _LIBRARY.rs_quaternion_from_mrp
    return None if _in_ranges(lambda lo, hi: kernel(p + lo * 24, r + lo * 32, hi - lo), len(q), q) else q


def quaternion_from_euler(angles: np.ndarray, table: np.ndarray) -> np.ndarray:
    """Unit quaternions (N, 4) of Euler angles (N, 3, radians) through their convention's (8, 4) product table."""
    assert _LIBRARY is not None
    table = _rows(table)  # alive through the calls
    return _row_map(_LIBRARY.rs_quaternion_from_euler, angles, (4,), _address(table))


def mrp_from_quaternion(q: np.ndarray, half_w: float, tolerance: float) -> np.ndarray:
    """Canonical MRPs (N, 3) of unit quaternions (N, 4), half turns (``|w| <= half_w``) snapped with their axis's
    first component beyond ``tolerance`` positive."""
    assert _LIBRARY is not None
    return _row_map(_LIBRARY.rs_mrp_from_quaternion, q, (3,), half_w, tolerance)


def unit_rows(values: np.ndarray, columns: np.ndarray | None, tolerance: float) -> tuple[np.ndarray, np.ndarray] | None:
    """Rows (N, 2 to 4) divided by their norms, reordered by ``columns``, and their defects ``| |v| - 1 |``;
    None when some defect passes ``tolerance`` (the caller's careful path refuses, projects or rescales)."""
    assert _LIBRARY is not None
    values = _rows(values)
    n, width = values.shape
    out, defect = np.empty((n, width)), np.empty(n)
    order = None if columns is None else np.ascontiguousarray(columns, dtype=np.int64)
    v, r, d, kernel = _address(values), _address(out), _address(defect), _LIBRARY.rs_unit_rows
    c = None if order is None else _address(order)
    row = width * _F8
    beyond = _in_ranges(
        lambda lo, hi: kernel(v + lo * row, r + lo * row, d + lo * _F8, hi - lo, width, c, tolerance), n, out, defect
    )
    return None if beyond else (out, defect)


def atan2(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``atan2(y, x)`` elementwise (1-D), by the vectorised arctangent of the 3D encoders: within 1 ulp of libm's."""
    assert _LIBRARY is not None
    y, x = _rows(y), _rows(x)
    out = np.empty(y.shape[0])
    a, b, r, kernel = _address(y), _address(x), _address(out), _LIBRARY.rs_atan2
    _in_ranges(lambda lo, hi: kernel(a + lo * _F8, b + lo * _F8, r + lo * _F8, hi - lo), y.shape[0], out)
    return out


def euler_from_quaternion(
    q: np.ndarray,
    index: np.ndarray,
    coefficient: np.ndarray,
    outer: np.ndarray,
    proper: bool,
    extrinsic: bool,
    third_sign: float,
    bounds: tuple[float, float],
) -> tuple[np.ndarray, np.ndarray]:
    """Euler angles (N, 3) and gimbal-lock flags (N,) of unit quaternions (N, 4), for one convention's tables:
    ``(b, d, a, c)`` as two (component ``index``, ``coefficient``) terms each (int64 and float64, (8,)), ``outer``
    (2, 2), and the middle angle's lock ``bounds`` (at or below the first, at or above the second)."""
    assert _LIBRARY is not None
    q, outer = _rows(q), _rows(outer)
    n = q.shape[0]
    angles, locked = np.empty((n, 3)), np.empty(n, dtype=bool)
    a, r, flags, kernel = _address(q), _address(angles), _address(locked), _LIBRARY.rs_euler_from_quaternion
    tables = (_address(index), _address(coefficient), _address(outer), int(proper), int(extrinsic), third_sign)
    _in_ranges(
        lambda lo, hi: kernel(a + lo * 32, r + lo * 24, flags + lo, hi - lo, *tables, *bounds), n, angles, locked
    )
    return angles, locked


def rotation_vector_from_quaternion(q: np.ndarray, half_w: float, tolerance: float) -> np.ndarray:
    """Canonical rotation vectors (N, 3) of unit quaternions (N, 4), half turns (``|w| <= half_w``) snapped with
    their axis's first component beyond ``tolerance`` positive."""
    assert _LIBRARY is not None
    return _row_map(_LIBRARY.rs_rotation_vector_from_quaternion, q, (3,), half_w, tolerance)


def axis_angle_from_quaternion(q: np.ndarray, half_w: float, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """Canonical unit axes (N, 3) and angles (N,) of unit quaternions (N, 4), half turns snapped as in
    :func:`rotation_vector_from_quaternion`."""
    assert _LIBRARY is not None
    q = _rows(q)
    n = q.shape[0]
    axis, angle = np.empty((n, 3)), np.empty(n)
    a, u, t, kernel = _address(q), _address(axis), _address(angle), _LIBRARY.rs_axis_angle_from_quaternion
    _in_ranges(
        lambda lo, hi: kernel(a + lo * 32, u + lo * 24, t + lo * _F8, hi - lo, half_w, tolerance), n, axis, angle
    )
    return axis, angle


# 2D, inverse and nlerp


def complex_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Products ``a b`` of (N, 2) or (1, 2) complex rows (re, im)."""
    return rotate_points(a, b)[0]


def rotate_points(z: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, bool]:
    """Products ``z p`` of (N, 2) or (1, 2) complex rows and 2D points, and whether every output component is
    finite (checked in the same pass, as in :func:`rotate`)."""
    assert _LIBRARY is not None
    return _pair_map(_LIBRARY.rs_complex_multiply, z, points, 2)


def conjugate(rows: np.ndarray) -> np.ndarray:
    """Conjugates of (N, 4) quaternions or (N, 2) complex numbers: the first component kept, the others negated."""
    assert _LIBRARY is not None
    return _row_map(_LIBRARY.rs_conjugate, rows, rows.shape[1:], rows.shape[1])


def matrix_2d_from_complex(z: np.ndarray, rows: bool) -> np.ndarray:
    """Matrices (N, 2, 2) of unit complex numbers (N, 2); ``rows``: the transpose, for row vectors."""
    assert _LIBRARY is not None
    return _row_map(_LIBRARY.rs_matrix_2d_from_complex, z, (2, 2), int(rows))


def complex_from_spinor(s: np.ndarray) -> np.ndarray:
    """Complex numbers ``s^2`` (N, 2) of spinors (N, 2)."""
    assert _LIBRARY is not None
    return _row_map(_LIBRARY.rs_complex_from_spinor, s, (2,))


def spinor_from_complex(z: np.ndarray) -> np.ndarray:
    """Canonical half-angle spinors (N, 2) of unit complex numbers (N, 2)."""
    assert _LIBRARY is not None
    return _row_map(_LIBRARY.rs_spinor_from_complex, z, (2,))


def complex_from_matrix_2d(m: np.ndarray) -> np.ndarray:
    """Unit complex numbers (N, 2) of checked 2x2 matrices (N, 2, 2), column-vector convention. A transposed
    view (of row-vector matrices) is read in place, as its transpose."""
    assert _LIBRARY is not None
    transposed = m.transpose(0, 2, 1)
    rows = transposed.dtype == np.float64 and transposed.flags.c_contiguous
    m = transposed if rows else _rows(m)
    out = np.empty((m.shape[0], 2))
    a, r, transposed_rows, kernel = _address(m), _address(out), int(rows), _LIBRARY.rs_complex_from_matrix_2d
    _in_ranges(lambda lo, hi: kernel(a + lo * 32, r + lo * 16, hi - lo, transposed_rows), m.shape[0], out)
    return out


def complex_from_angle(theta: np.ndarray) -> np.ndarray:
    """Unit complex numbers (N, 2) of angles (N,) in radians, by the vectorised sine and cosine (:func:`sin_cos`)."""
    assert _LIBRARY is not None
    return _row_map(_LIBRARY.rs_complex_from_angle, theta, (2,))


def angle_from_complex(z: np.ndarray) -> np.ndarray:
    """Angles (N,) in (-pi, pi] of complex rows (N, 2), by the encoders' vectorised atan2 (libm's near +-pi)."""
    assert _LIBRARY is not None
    return _row_map(_LIBRARY.rs_angle_from_complex, z, ())


def locate(times: np.ndarray, t: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
    """Segment index (N,) of each sample time among the keyframe ``times`` (K,), or None when K = 2, and the
    fraction (N,) of its segment (``core.interpolate._base._locate``, whose checks the samples have passed)."""
    assert _LIBRARY is not None
    times, t = _rows(times), _rows(t)
    n, k = t.shape[0], times.shape[0]
    index = None if k == 2 else np.empty(n, dtype=np.int64)
    fraction = np.empty(n)
    s, x, f, kernel = _address(times), _address(t), _address(fraction), _LIBRARY.rs_locate
    i = None if index is None else _address(index)
    _in_ranges(
        lambda lo, hi: kernel(s, k, x + lo * _F8, None if i is None else i + lo * _F8, f + lo * _F8, hi - lo),
        n,
        fraction,
        *([] if index is None else [index]),
    )
    return index, fraction


def nlerp(keys: np.ndarray, chord: np.ndarray, blow: np.ndarray | None, times: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Normalised lerps at the sample times ``t`` (N,) among the keyframe ``times`` (K,): of the keys (K rows) of
    each sample's segment at its fraction (``locate``'s), given the segments' ``chord = |p + q|^2``; ``blow``: each
    segment's coefficient of Blow's corrected fraction (nlerp_blow). One pass from the times to the rows."""
    assert _LIBRARY is not None
    keys, chord, times, t = _rows(keys), _rows(chord), _rows(times), _rows(t)
    corrections = None if blow is None else _rows(blow)
    width, k = keys.shape[1], times.shape[0]
    out = np.empty((t.shape[0], width))
    q, c, s, x, r, kernel = (
        _address(keys),
        _address(chord),
        _address(times),
        _address(t),
        _address(out),
        _LIBRARY.rs_nlerp,
    )
    b = None if corrections is None else _address(corrections)
    _in_ranges(
        lambda lo, hi: kernel(q, c, b, s, k, x + lo * _F8, r + lo * width * _F8, hi - lo, width), t.shape[0], out
    )
    return out


def complex_from_matrix_2d_checked(m: np.ndarray, rows: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Unit complex numbers (N, 2), determinants (N,) and orthogonality defects (N,) of 2x2 matrices (N, 2, 2);
    ``rows``: the matrices are in the row-vector convention. None when a number is not finite or a matrix needs
    rescaling (``core._matrix._rescale_extreme``): the caller takes the careful path."""
    assert _LIBRARY is not None
    return _checked_decode(_LIBRARY.rs_complex_from_matrix_2d_checked, m, 2, rows)


def sin_cos(x: np.ndarray, lanes: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``sin(x)`` and ``cos(x)`` elementwise (1-D), by the vectorised sine and cosine of the 2D angle and slerp
    kernels: within 1 ulp of libm's. ``lanes=2`` forces the two-lane version (the widest otherwise)."""
    assert _LIBRARY is not None
    x = _rows(x)
    sine, cosine = np.empty(x.shape[0]), np.empty(x.shape[0])
    a, s, c, kernel = _address(x), _address(sine), _address(cosine), _LIBRARY.rs_sincos
    n = x.shape[0]
    _in_ranges(lambda lo, hi: kernel(a + lo * _F8, s + lo * _F8, c + lo * _F8, hi - lo, lanes), n, sine, cosine)
    return sine, cosine
