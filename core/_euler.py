"""Euler angles: all 12 sequences, intrinsic or extrinsic.

Conventions
-----------
* ``sequence`` is three axis letters from X, Y, Z, with no two neighbours
  equal: six Tait–Bryan sequences (all three axes: XYZ, XZY, YXZ, YZX, ZXY,
  ZYX) and six proper Euler ones (first and last equal: XYX, XZX, YXY, YZY,
  ZXZ, ZYZ). Upper case is canonical; :func:`check_sequence` takes any case,
  which carries no meaning (unlike scipy, where case picks the frame).
* ``angles[i]`` is the angle about ``sequence[i]``, and ``sequence[0]`` is
  applied first.
* ``frame='intrinsic'``: each turn is about the axes of the rotating body,
  ``R = R_a(angles[0]) R_b(angles[1]) R_c(angles[2])``.
  ``frame='extrinsic'``: each turn is about the fixed world axes,
  ``R = R_c(angles[2]) R_b(angles[1]) R_a(angles[0])``. So intrinsic ``ZYX``
  with angles (a, b, c) equals extrinsic ``XYZ`` with angles (c, b, a).
* Output ranges: ``angles[0]`` and ``angles[2]`` in (-pi, pi]; ``angles[1]``
  in [-pi/2, pi/2] for Tait–Bryan and [0, pi] for proper Euler sequences.
* Gimbal lock (middle angle at ±pi/2 for Tait–Bryan, 0 or pi for proper
  Euler) leaves only the sum or difference of the outer angles defined;
  ``angles[2]`` is then set to zero and ``angles[0]`` carries the whole turn.
  Which rotations were locked is returned as data.

The conversion to angles is the direct method of Bernardes and Viollet,
"Quaternion to Euler angles conversion: a direct, general and
computationally efficient method", PLoS ONE 17(11), 2022, as in scipy.
"""

from __future__ import annotations

import itertools
import math
from functools import cache

import numpy as np

from . import _native
from ._arrays import STREAM_BLOCK_ROWS, cos_sin, row_blocks
from ._errors import ConventionError
from ._quaternion import quaternion_multiply

FRAMES = ("intrinsic", "extrinsic")
TAIT_BRYAN = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
PROPER_EULER = ("XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ")
SEQUENCES = TAIT_BRYAN + PROPER_EULER

#: Distance in rad of the middle angle from its singular value below which a
#: rotation counts as gimbal-locked and its third angle is set to zero. Zeroing
#: moves the rotation by at most about this much times pi, so Euler round
#: trips stay within 1e-12 rad (scipy's 1e-7 costs about 2e-9 rad).
GIMBAL_LOCK_TOLERANCE = 1e-13

_AXIS = {"X": 0, "Y": 1, "Z": 2}


def check_sequence(sequence: str) -> str:
    """``sequence`` in its canonical upper case, after checking it is one of the 12 (in any case)."""
    seq = sequence.upper() if isinstance(sequence, str) else sequence
    if seq not in SEQUENCES:
        raise ConventionError(
            f"Expected `sequence` to be one of {', '.join(map(repr, SEQUENCES))}, got {sequence!r}", field="sequence"
        )
    return seq


def check_frame(frame: str) -> str:
    if frame not in FRAMES:
        raise ConventionError(
            f"Expected `frame` to be one of {', '.join(map(repr, FRAMES))}, got {frame!r}", field="frame"
        )
    return frame


def _product_table(sequence: str, frame: str) -> np.ndarray:
    """(8, 4) table ``T`` with ``q = t @ T`` for the Euler product of ``sequence`` in ``frame``.

    With ``c_k, s_k`` the cosine and sine of half of ``angles[k]``, each
    elementary turn is ``c_k + s_k e_k`` and the product of three is
    trilinear: ``t`` holds the 8 products ``(c or s)_0 (c or s)_1 (c or s)_2``
    (index ``4 a + 2 b + c``, 0 for cosine and 1 for sine), and ``T`` holds the
    product of the matching unit quaternions (``1`` or ``e_k``), in the order
    of the frame. Each output component is a sum of two of those products.
    """
    key = (sequence, frame)
    table = _TABLES.get(key)
    if table is None:
        units = []
        for ch in sequence:
            unit = np.zeros((2, 1, 4))
            unit[0, 0, 0] = 1.0
            unit[1, 0, 1 + _AXIS[ch]] = 1.0
            units.append(unit)
        rows = []
        for a, b, c in itertools.product(range(2), repeat=3):
            qa, qb, qc = units[0][a], units[1][b], units[2][c]
            if frame == "intrinsic":
                rows.append(quaternion_multiply(quaternion_multiply(qa, qb), qc)[0])
            else:
                rows.append(quaternion_multiply(qc, quaternion_multiply(qb, qa))[0])
        table = _TABLES[key] = np.array(rows)
    return table


_TABLES: dict[tuple[str, str], np.ndarray] = {}
# columns of [cos h0, cos h1, cos h2, sin h0, sin h1, sin h2] that make up t
_TRIG_COLUMNS = [np.array([3 * choice[k] + k for choice in itertools.product(range(2), repeat=3)]) for k in range(3)]


def quaternion_from_euler(angles: np.ndarray, sequence: str, frame: str) -> np.ndarray:
    """Unit quaternions (N, 4) of Euler angles (N, 3) in radians (see the module conventions).

    ``q`` is trilinear in the cosines and sines of the half angles, so each
    block is one tangent (:func:`cos_sin`), the 8 triple products and one
    small matrix product (:func:`_product_table`). The C kernel takes the
    cosines and sines from its vectorised sine and cosine, in one pass.
    """
    return quaternion_of_spec(angles, check_sequence(sequence), check_frame(frame))


def quaternion_of_spec(angles: np.ndarray, sequence: str, frame: str) -> np.ndarray:
    """:func:`quaternion_from_euler` for a checked, upper-case ``sequence`` and ``frame`` (a resolved spec)."""
    table = _product_table(sequence, frame)
    if _native.KERNELS == "c":
        return _native.quaternion_from_euler(angles, table)
    a, b, c = _TRIG_COLUMNS
    n = angles.shape[0]
    out = np.empty((n, 4))
    for rows in row_blocks(n):
        trig = np.concatenate(cos_sin(angles[rows] * 0.5), axis=1)
        t = trig[:, a]
        t *= trig[:, b]
        t *= trig[:, c]
        np.matmul(t, table, out=out[rows])
    return out


def _angle_tables(sequence: str, frame: str) -> tuple[np.ndarray, np.ndarray, bool, bool, float]:
    """Constant tables of :func:`euler_from_quaternion` for one convention, cached.

    Returns ``(linear, outer, proper, extrinsic, third_sign)``. ``q @ linear`` gives Bernardes and
    Viollet's ``(b, d, a, c)``, each a signed sum of quaternion components (w, x, y, z).
    ``halves @ outer`` maps the half sum and half difference of the outer angles to the user's
    ``(angles[0], angles[2])``, with ``third_sign`` (-1 for an odd Tait-Bryan permutation) folded into
    the algorithm's third angle.
    """
    key = (sequence, frame)
    tables = _ANGLE_TABLES.get(key)
    if tables is None:
        extrinsic = frame == "extrinsic"
        # The method is written for extrinsic sequences; an intrinsic one is the
        # reversed extrinsic sequence with the angles reversed.
        alg = sequence if extrinsic else sequence[::-1]
        i, j, k = (_AXIS[ch] for ch in alg)
        proper = i == k
        if proper:
            k = 3 - i - j
        sign = (i - j) * (j - k) * (k - i) // 2  # +1 for an even permutation, -1 for odd
        w, x = 0, [1 + i, 1 + j, 1 + k]
        vk = {x[2]: float(sign)}
        if proper:  # a = w, b = x_i, c = x_j, d = sign x_k
            a, b, c, d = {w: 1.0}, {x[0]: 1.0}, {x[1]: 1.0}, vk
        else:  # a = w - x_j, b = x_i + vk, c = x_j + w, d = vk - x_i
            a, b, c, d = {w: 1.0, x[1]: -1.0}, {x[0]: 1.0, **vk}, {x[1]: 1.0, w: 1.0}, {**vk, x[0]: -1.0}
        linear = np.zeros((4, 4))
        for column, terms in enumerate((b, d, a, c)):
            for component, coefficient in terms.items():
                linear[component, column] = coefficient
        third_sign = 1.0 if proper else float(sign)
        # algorithm's first = half_sum - half_diff, third = half_sum + half_diff (times the sign)
        algorithm = np.array([[1.0, third_sign], [-1.0, third_sign]])
        # the user's first and third angles are the algorithm's when extrinsic, swapped when intrinsic
        outer = algorithm if extrinsic else algorithm[:, ::-1].copy()
        tables = _ANGLE_TABLES[key] = (linear, outer, proper, extrinsic, third_sign)
    return tables


_ANGLE_TABLES: dict[tuple[str, str], tuple[np.ndarray, np.ndarray, bool, bool, float]] = {}
# (b, d, a, c) squared -> (a^2 + b^2, c^2 + d^2), component-major
_PAIR_SUMS_T = np.array([[1.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, 1.0]])


def euler_from_quaternion(q: np.ndarray, sequence: str, frame: str) -> tuple[np.ndarray, np.ndarray]:
    """Euler angles of unit quaternions (N, 4).

    Each block is one product with a constant table for Bernardes and Viollet's
    four sums, one ``arctan2`` for the middle angle, one for both half angles and
    one product for the outer angles, so one rotation costs a dozen calls.

    Returns
    -------
    angles : ndarray, shape (N, 3)
        Radians, in the ranges of the module docstring.
    locked : ndarray of bool, shape (N,)
        True where the rotation is gimbal-locked and ``angles[:, 2]`` was set to zero.
    """
    return euler_of_spec(q, check_sequence(sequence), check_frame(frame))


def euler_of_spec(q: np.ndarray, sequence: str, frame: str) -> tuple[np.ndarray, np.ndarray]:
    """:func:`euler_from_quaternion` for a checked, upper-case ``sequence`` and ``frame`` (a resolved spec)."""
    n = q.shape[0]
    if n == 1:
        return _euler_of_one(q[0].tolist(), sequence, frame)
    if _native.KERNELS == "c":
        index, coefficient, outer, proper, extrinsic, third_sign = _kernel_tables(sequence, frame)
        bounds = (GIMBAL_LOCK_TOLERANCE, np.pi - GIMBAL_LOCK_TOLERANCE)
        return _native.euler_from_quaternion(q, index, coefficient, outer, proper, extrinsic, third_sign, bounds)
    return euler_of_spec_reference(q, sequence, frame)


@cache
def _kernel_tables(sequence: str, frame: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool, bool, float]:
    """:func:`_angle_tables` for the C kernel: each of ``(b, d, a, c)`` as two (component, coefficient) terms
    (coefficient 0 for none), then ``outer`` and the flags."""
    linear, outer, proper, extrinsic, third_sign = _angle_tables(sequence, frame)
    index, coefficient = np.zeros(8, dtype=np.int64), np.zeros(8)
    for k in range(4):
        for slot, component in enumerate(np.flatnonzero(linear[:, k])):
            index[2 * k + slot], coefficient[2 * k + slot] = component, linear[component, k]
    return index, coefficient, np.ascontiguousarray(outer), proper, extrinsic, third_sign


def euler_of_spec_reference(q: np.ndarray, sequence: str, frame: str) -> tuple[np.ndarray, np.ndarray]:
    """:func:`euler_of_spec` in numpy for N > 1: the reference of the C kernel, and its fallback."""
    linear, outer, proper, extrinsic, third_sign = _angle_tables(sequence, frame)
    n = q.shape[0]
    angles = np.empty((n, 3))
    locked = np.empty(n, dtype=bool)
    # Component-major (4, B) and (2, B) blocks: each row is contiguous, which numpy's
    # vectorised arctan2 and masked updates need to run at full speed.
    linear_t, outer_t = linear.T, outer.T
    for rows in row_blocks(n, STREAM_BLOCK_ROWS):
        bdac = linear_t @ q[rows].T
        # sqrt of the sum of squares, not np.hypot (much slower): the values are at
        # most sqrt(2), and squares below 1e-308 are far inside the lock
        norms = np.sqrt(_PAIR_SUMS_T @ np.square(bdac))
        middle = np.arctan2(norms[1], norms[0])
        middle *= 2
        halves = np.arctan2(bdac[:2], bdac[2:])  # (half_sum, half_diff) = (atan2(b, a), atan2(d, c))
        first_third = outer_t @ halves  # the user's (angles[0], angles[2])
        at_zero = middle <= GIMBAL_LOCK_TOLERANCE
        at_pi = middle >= np.pi - GIMBAL_LOCK_TOLERANCE
        lock = np.logical_or(at_zero, at_pi, out=locked[rows])
        if lock.any():
            # Only first + third (at zero) or third - first (at pi) is defined. The
            # user's third angle is the algorithm's third when extrinsic and its
            # first when intrinsic (the sequence was reversed); that one becomes 0.
            half_sum, half_diff = halves
            first, third = first_third
            if extrinsic:
                first[...] = np.where(at_zero, 2 * half_sum, np.where(at_pi, -2 * half_diff, first))
            else:
                first[...] = np.where(
                    at_zero, 2 * third_sign * half_sum, np.where(at_pi, 2 * third_sign * half_diff, first)
                )
            third[lock] = 0.0  # +0.0
        _wrap_once(first_third)
        out = angles[rows]
        out[:, 0] = first_third[0]
        out[:, 2] = first_third[1]
        if proper:
            out[:, 1] = middle
        else:
            np.subtract(middle, np.pi / 2, out=out[:, 1])
    return angles, locked


@cache
def _tables_of_one(sequence: str, frame: str) -> tuple[tuple[tuple[tuple[int, float], ...], ...], tuple[float, ...]]:
    """:func:`_angle_tables` as Python numbers: each of ``(b, d, a, c)`` as its (component, coefficient)
    terms, and ``outer`` row-major."""
    linear, outer, *_ = _angle_tables(sequence, frame)
    terms = tuple(tuple((i, float(linear[i, k])) for i in range(4) if linear[i, k]) for k in range(4))
    return terms, tuple(outer.ravel().tolist())


def _euler_of_one(q: list[float], sequence: str, frame: str) -> tuple[np.ndarray, np.ndarray]:
    """:func:`euler_from_quaternion`'s steps for one quaternion, in Python floats.

    A dozen numpy calls on arrays of one row cost several times the same
    arithmetic on floats (see docs/benchmarks.md, N = 1). The tables' entries
    are 0 and +-1, so the sums are exact either way; only ``atan2`` may round
    its last bit differently.
    """
    _, _, proper, extrinsic, third_sign = _angle_tables(sequence, frame)
    terms, (o00, o01, o10, o11) = _tables_of_one(sequence, frame)
    b, d, a, c = (sum(coefficient * q[i] for i, coefficient in column) for column in terms)
    middle = 2.0 * math.atan2(math.sqrt(d * d + c * c), math.sqrt(b * b + a * a))
    half_sum, half_diff = math.atan2(b, a), math.atan2(d, c)
    first = o00 * half_sum + o10 * half_diff
    third = o01 * half_sum + o11 * half_diff
    at_zero, at_pi = middle <= GIMBAL_LOCK_TOLERANCE, middle >= math.pi - GIMBAL_LOCK_TOLERANCE
    locked = at_zero or at_pi
    if locked:
        scale = 1.0 if extrinsic else third_sign
        if at_zero:
            first = 2.0 * scale * half_sum
        else:
            first = (-2.0 if extrinsic else 2.0 * third_sign) * half_diff
        third = 0.0
    first, third = (_wrap_one(first), _wrap_one(third))
    second = middle if proper else middle - math.pi / 2
    return np.array([[first, second, third]]), np.array([locked])


def _wrap_one(angle: float) -> float:
    """:func:`_wrap_once` for one float: (-pi, pi], exactly as the array form rounds."""
    if angle > math.pi:
        angle -= 2 * math.pi
    if angle <= -math.pi:
        angle += 2 * math.pi
    return angle + 0.0  # -0.0 becomes +0.0, as in the array form


def _wrap_once(angles: np.ndarray) -> np.ndarray:
    """Wrap angles in [-2 pi, 2 pi] into (-pi, pi], in place, by one turn at most.

    The subtraction of 2 pi is exact (Sterbenz), so a value just above pi
    lands just above -pi, never on it; exactly -pi becomes pi. Branch-free: the
    masked ``where=`` form is slower on mixed masks, and adding or
    subtracting 0.0 leaves every other value as it is (a -0.0 becomes +0.0).
    """
    angles -= (angles > np.pi) * (2 * np.pi)
    angles += (angles <= -np.pi) * (2 * np.pi)
    return angles


__all__ = [
    "FRAMES",
    "GIMBAL_LOCK_TOLERANCE",
    "PROPER_EULER",
    "SEQUENCES",
    "TAIT_BRYAN",
    "check_frame",
    "check_sequence",
    "euler_from_quaternion",
    "euler_of_spec",
    "quaternion_from_euler",
    "quaternion_of_spec",
]
