"""One rotation in Python floats: the codec's scalar path.

A dozen numpy calls on arrays of one row cost 1 to 3 us each, several times the same arithmetic on floats
(docs/benchmarks.md, N = 1). Each function here takes one rotation's value, as a list (JSON) or an array of one
row, and returns what the codec's array path returns for it: the same formulas in the same order, so the two
agree to an ulp or two (libm's sine and cosine against numpy's tangent-based ones), and exactly where no
transcendental function is involved. ``tests/core/test_one.py`` compares them.

Anything unusual returns None and takes the array path, which refuses or projects it with the full error: a
batch of more than one, a value that is not plain numbers, a non-finite or extreme number, a norm beyond the
tolerance. So the scalar path never decides an error.

Conventions are those of the array path: hub quaternions are ``(w, x, y, z)``, unit, not canonicalised;
output is canonical (``w > 0``, or the first non-zero of ``x, y, z`` positive at ``w = 0``), with half turns
snapped as in :mod:`core._axis_angle`.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from ._axis_angle import _HALF_TURN_W, HALF_TURN_TOLERANCE
from ._euler import _euler_of_one, _product_table
from ._matrix import _REFINE_DEFECT
from ._table import Decoding, Encoding

_DEG = math.pi / 180.0  # numpy's deg2rad multiplies by this constant, and rad2deg by its converse
_RAD = 180.0 / math.pi
_DEGREES_HINT = 2 * math.pi
#: Beyond this, squares and sums may overflow: such input takes the array path's rescaled, careful route.
_LARGE = 1e150


def _numbers(value: object, width: int) -> list[float] | None:
    if type(value) is not list or len(value) != width:
        return None
    for item in value:
        if (type(item) is not float and type(item) is not int) or not -_LARGE < item < _LARGE:
            return None  # bools, strings, None, NaN, infinities, huge numbers: the array path names them
    return value


def row(value: object, width: int) -> tuple[list[float], bool] | None:
    """One rotation's ``width`` numbers, and whether they came as one rotation (True) or a batch of one.

    Takes ``[a, b, ...]``, ``[[a, b, ...]]``, or a float64 array of shape ``(width,)`` or ``(1, width)``;
    anything else (and any number that is not finite, or beyond 1e150 in size) gives None.
    """
    if type(value) is list:
        numbers = _numbers(value, width)
        if numbers is not None:
            return numbers, True
        if len(value) == 1:
            numbers = _numbers(value[0], width)
            return None if numbers is None else (numbers, False)
        return None
    if isinstance(value, np.ndarray) and value.dtype == np.float64 and value.size == width and value.ndim <= 2:
        if value.shape == (width,) or value.shape == (1, width):
            numbers = value.ravel().tolist()
            return (numbers, value.ndim == 1) if _numbers(numbers, width) is not None else None
    return None


def _number(value: object) -> tuple[float, bool] | None:
    """One angle: a number, or an array of shape () or (1,), finite and within 1e150 in size."""
    if type(value) is float or type(value) is int:
        return (value, True) if -_LARGE < value < _LARGE else None
    if isinstance(value, np.ndarray) and value.dtype == np.float64 and value.shape in ((), (1,)):
        angle = float(value.reshape(-1)[0])
        return (angle, value.ndim == 0) if -_LARGE < angle < _LARGE else None
    if type(value) is list and len(value) == 1:
        inner = _number(value[0])
        return None if inner is None or not inner[1] else (inner[0], False)
    return None


def _hub(w: float, x: float, y: float, z: float) -> np.ndarray:
    return np.array([[w, x, y, z]])


def _hint(angle: float, unit: str) -> np.ndarray | None:
    return np.array([abs(angle) > _DEGREES_HINT]) if unit == "rad" else None


# Decoders: (value(s), conventions, tolerance) -> core._table.Decoding, or None for the array path.


def decode_quaternion(value: object, order: str, tolerance: float) -> Decoding | None:
    """Unit ``(w, x, y, z)`` of one quaternion given in ``order``, within ``tolerance`` of unit norm."""
    got = row(value, 4)
    if got is None:
        return None
    (a, b, c, d), single = got
    w, x, y, z = (a, b, c, d) if order == "wxyz" else (d, a, b, c)
    squares = a * a + b * b + c * c + d * d  # in the order given, as the array path adds them
    if not 1e-300 < squares < 1e300:  # zero or extreme: the careful path
        return None
    norm = math.sqrt(squares)
    defect = abs(norm - 1.0)
    if not defect <= tolerance:
        return None
    return _hub(w / norm, x / norm, y / norm, z / norm), single, np.array([defect]), None


def decode_axis_angle(axis_value: object, angle_value: object, unit: str, tolerance: float) -> Decoding | None:
    """``(cos h, sin h axis)`` with ``h`` half the angle, for a unit axis within ``tolerance``."""
    got, angle_got = row(axis_value, 3), _number(angle_value)
    if got is None or angle_got is None or got[1] != angle_got[1]:
        return None
    (x, y, z), single = got
    squares = x * x + y * y + z * z
    if not 1e-300 < squares < 1e300:
        return None
    norm = math.sqrt(squares)
    defect = abs(norm - 1.0)
    if not defect <= tolerance:
        return None
    angle = angle_got[0]
    half = (angle * _DEG if unit == "deg" else angle) * 0.5
    sin = math.sin(half)
    return (
        _hub(math.cos(half), x / norm * sin, y / norm * sin, z / norm * sin),
        single,
        np.array([defect]),
        _hint(angle, unit),
    )


def decode_rotation_vector(value: object, unit: str) -> Decoding | None:
    """``(cos h, sin h r / |r|)`` with ``h = |r| / 2``, the rotation vector ``r`` taken to radians."""
    got = row(value, 3)
    if got is None:
        return None
    (x, y, z), single = got
    if unit == "deg":
        x, y, z = x * _DEG, y * _DEG, z * _DEG
    angle = math.sqrt(x * x + y * y + z * z)
    half = angle * 0.5
    scale = math.sin(half) / angle if angle > 0 else 0.5  # sin(h) / |r|, 1/2 at the identity
    return _hub(math.cos(half), x * scale, y * scale, z * scale), single, None, _hint(angle, unit)


def decode_mrp(value: object) -> Decoding | None:
    """``((1 - |p|^2), 2 p) / (1 + |p|^2)`` of one set of modified Rodrigues parameters."""
    got = row(value, 3)
    if got is None:
        return None
    (x, y, z), single = got
    s = x * x + y * y + z * z
    if not s < 1e300:  # the shadow set's path of the array form
        return None
    inv = 1 / (1 + s)
    w = (1 - s) * inv
    inv *= 2
    return _hub(w, x * inv, y * inv, z * inv), single, None, None


_SHEPPERD = ((0, 4, 5, 6), (4, 1, 7, 8), (5, 7, 2, 9), (6, 8, 9, 3))


def _matrix_entries(value: object) -> tuple[list[float], bool] | None:
    """One 3x3 matrix's 9 entries, row-major, as :func:`row` reads a vector (nested lists or an array)."""
    if type(value) is list and len(value) == 1 and type(value[0]) is list and len(value[0]) == 3:
        inner = _matrix_entries(value[0])
        return None if inner is None or not inner[1] else (inner[0], False)
    if type(value) is list and len(value) == 3:
        entries: list[float] = []
        for line in value:
            numbers = _numbers(line, 3)
            if numbers is None:
                return None
            entries += numbers
        return entries, True
    if isinstance(value, np.ndarray) and value.shape in ((3, 3), (1, 3, 3)):
        got = row(value.reshape(9), 9) if value.dtype == np.float64 else None
        return None if got is None else (got[0], value.ndim == 2)
    return None


def decode_matrix(value: object, convention: str, tolerance: float) -> Decoding | None:
    """Shepperd's unit quaternion of one rotation matrix, with its determinant and orthogonality defect:
    core/_kernels.c's ``rs_shepperd``, term for term. Declines what the array path must refuse, project,
    rescale or refine (a defect above 1e-14)."""
    got = _matrix_entries(value)
    if got is None:
        return None
    a, single = got
    if not max(map(abs, a)) <= 1e100 or not max(map(abs, a)) >= 1e-100:
        return None
    m = a if convention == "column_vectors" else [a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8]]
    det = (m[4] * m[8] - m[7] * m[5]) * m[0] + (m[7] * m[2] - m[1] * m[8]) * m[3] + (m[1] * m[5] - m[4] * m[2]) * m[6]
    diagonal = 0.0
    for k in range(3):  # the columns, not rotations
        e = m[k] * m[k] + m[3 + k] * m[3 + k] + m[6 + k] * m[6 + k] - 1.0
        diagonal = diagonal + e * e if k else e * e
    total = diagonal
    for u, v in ((0, 1), (0, 2), (1, 2)):
        e = m[u] * m[v] + m[3 + u] * m[3 + v] + m[6 + u] * m[6 + v]
        e *= e
        total += e + e
    defect = math.sqrt(max(total, diagonal))
    if not det > 0 or not defect <= min(tolerance, _REFINE_DEFECT):
        return None
    s = (
        m[0] + m[4] + m[8] + 1.0,
        m[0] - m[4] - m[8] + 1.0,
        -m[0] + m[4] - m[8] + 1.0,
        -m[0] - m[4] + m[8] + 1.0,
        -m[5] + m[7],
        m[2] - m[6],
        -m[1] + m[3],
        m[1] + m[3],
        m[2] + m[6],
        m[5] + m[7],
    )
    low, high = max(s[0], s[1]), max(s[2], s[3])
    pivot = (3 if s[3] > s[2] else 2) if high > low else (1 if s[1] > s[0] else 0)
    w, x, y, z = (s[k] for k in _SHEPPERD[pivot])
    scale = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
    return _hub(w * scale, x * scale, y * scale, z * scale), single, np.array([defect]), None


@cache
def _euler_terms(sequence: str, frame: str) -> tuple[tuple[int, float], ...]:
    """For each of the 8 triple products of half-angle cosines and sines, its component and sign in ``q``."""
    table = _product_table(sequence, frame)
    return tuple((int(np.flatnonzero(r)[0]), float(r[np.flatnonzero(r)[0]])) for r in table)


def decode_euler(value: object, sequence: str, frame: str, unit: str) -> Decoding | None:
    """The quaternion of three Euler angles, through their convention's product table (core._euler)."""
    got = row(value, 3)
    if got is None:
        return None
    angles, single = got
    if unit == "deg":
        angles = [angle * _DEG for angle in angles]
    c0, c1, c2 = (math.cos(angle * 0.5) for angle in angles)
    s0, s1, s2 = (math.sin(angle * 0.5) for angle in angles)
    products = (c0 * c1 * c2, c0 * c1 * s2, c0 * s1 * c2, c0 * s1 * s2, s0 * c1 * c2, s0 * c1 * s2, s0 * s1 * c2)
    q = [0.0, 0.0, 0.0, 0.0]
    for (component, sign), product in zip(_euler_terms(sequence, frame), (*products, s0 * s1 * s2), strict=True):
        q[component] += sign * product  # the 8 terms, not rotations; each component sums two of them
    hint = np.array([max(map(abs, angles)) > _DEGREES_HINT]) if unit == "rad" else None
    return _hub(*q), single, None, hint


# Encoders: the hub (1, 4) and conventions -> core._table.Encoding, with values of one row (shape (1, ...)).


def _canonical(w: float, x: float, y: float, z: float) -> tuple[float, float, float, float]:
    """``q`` with its canonical sign (core._quaternion.canonical_sign); zeros read as +0.0."""
    if w == 0:
        lead = x if x != 0 else y if y != 0 else z
        sign = -1.0 if lead < 0 else 1.0
        return 0.0, x * sign + 0.0, y * sign + 0.0, z * sign + 0.0
    sign = math.copysign(1.0, w)
    return w * sign, x * sign + 0.0, y * sign + 0.0, z * sign + 0.0


def _canonical_vector(q: np.ndarray) -> tuple[float, float, float, float, float]:
    """``(sign, |w|, x, y, z)`` of a unit quaternion, half turns snapped as core._axis_angle._snap_half_turns."""
    w, x, y, z = q[0].tolist()
    if w == 0:
        lead = x if x != 0 else y if y != 0 else z
        sign = -1.0 if lead < 0 else 1.0
    else:
        sign = math.copysign(1.0, w)
    w = abs(w)
    if w <= _HALF_TURN_W:
        lead = x
        for component in (y, z):
            if abs(lead) <= HALF_TURN_TOLERANCE:
                lead = component
        flip = -1.0 if lead < 0 else 1.0
        x, y, z = x * flip + 0.0, y * flip + 0.0, z * flip + 0.0
        w, sign = 0.0, 1.0
    return sign, w, x, y, z


def encode_quaternion(q: np.ndarray, order: str) -> Encoding:
    w, x, y, z = _canonical(*q[0].tolist())
    return {"quaternion": np.array([[w, x, y, z] if order == "wxyz" else [x, y, z, w]])}, None


def encode_axis_angle(q: np.ndarray, unit: str) -> Encoding | None:
    sign, w, x, y, z = _canonical_vector(q)
    norm = math.sqrt(x * x + y * y + z * z)
    if norm < 1e-150 and (x or y or z):  # |v|^2 underflows: the array path's rescaled norm
        return None
    angle = 2 * math.atan2(norm, w)
    scale = sign / norm if norm else 0.0
    axis = [1.0, 0.0, 0.0] if norm == 0 else [x * scale + 0.0, y * scale + 0.0, z * scale + 0.0]  # no -0.0
    return {"axis": np.array([axis]), "angle": np.array([angle * _RAD if unit == "deg" else angle])}, None


def encode_rotation_vector(q: np.ndarray, unit: str) -> Encoding:
    sign, w, x, y, z = _canonical_vector(q)
    norm = math.sqrt(x * x + y * y + z * z)
    scale = (2 * math.atan2(norm, w) / norm if norm > 0 else 0.0) * sign
    rotvec = [x * scale + 0.0, y * scale + 0.0, z * scale + 0.0]  # + 0.0: no negative zeros
    return {"rotation_vector": np.array([[r * _RAD for r in rotvec] if unit == "deg" else rotvec])}, None


def encode_mrp(q: np.ndarray) -> Encoding:
    sign, w, x, y, z = _canonical_vector(q)
    scale = sign / (w + 1)
    return {"mrp": np.array([[x * scale + 0.0, y * scale + 0.0, z * scale + 0.0]])}, None


def encode_euler(q: np.ndarray, sequence: str, frame: str, unit: str) -> Encoding:
    angles, locked = _euler_of_one(q[0].tolist(), sequence, frame)
    return {"angles": angles * _RAD if unit == "deg" else angles}, locked


def matrix_of(q: np.ndarray) -> list[float]:
    """The 9 entries, row-major, of the matrix of one unit quaternion (1, 4), column-vector convention
    (``v' = M v``): core/_kernels.c's ``matrix_of``, term for term."""
    w, x, y, z = q[0].tolist()
    ww, xx, yy, zz = w * w, x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    return [
        ww + xx - yy - zz,
        2.0 * xy - 2.0 * wz,
        2.0 * xz + 2.0 * wy,
        2.0 * xy + 2.0 * wz,
        ww - xx + yy - zz,
        2.0 * yz - 2.0 * wx,
        2.0 * xz - 2.0 * wy,
        2.0 * yz + 2.0 * wx,
        ww - xx - yy + zz,
    ]


def encode_matrix(q: np.ndarray, convention: str) -> Encoding:
    m = matrix_of(q)
    if convention == "row_vectors":  # v' = v M: the transpose
        m = [m[0], m[3], m[6], m[1], m[4], m[7], m[2], m[5], m[8]]
    return {"matrix": np.array(m).reshape(1, 3, 3)}, None


def rotate(q: np.ndarray, vector: np.ndarray) -> np.ndarray | None:
    """``R(q) v`` for one rotation (1, 4) and one vector (1, 3); None where a sum is not finite (the caller's
    careful path rescales)."""
    m = matrix_of(q)
    x, y, z = vector[0].tolist()
    out = [m[0] * x + m[1] * y + m[2] * z, m[3] * x + m[4] * y + m[5] * z, m[6] * x + m[7] * y + m[8] * z]
    return np.array([out]) if math.isfinite(out[0] * out[0] + out[1] * out[1] + out[2] * out[2]) else None
