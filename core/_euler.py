"""Euler angles: all 12 sequences, intrinsic or extrinsic.

Conventions
-----------
* ``sequence`` is three axis letters from x, y, z (any case; case carries no
  meaning), with no two neighbours equal: six Tait–Bryan sequences (all three
  axes: xyz, xzy, yxz, yzx, zxy, zyx) and six proper Euler ones (first and
  last equal: xyx, xzx, yxy, yzy, zxz, zyz).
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

import numpy as np

from ._arrays import wrap_angle
from ._errors import ConventionError
from ._quaternion import quaternion_multiply

FRAMES = ("intrinsic", "extrinsic")
TAIT_BRYAN = ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx")
PROPER_EULER = ("xyx", "xzx", "yxy", "yzy", "zxz", "zyz")
SEQUENCES = TAIT_BRYAN + PROPER_EULER

#: Distance in rad of the middle angle from its singular value below which a
#: rotation counts as gimbal-locked and its third angle is set to zero. Zeroing
#: moves the rotation by at most about this much times pi, so Euler round
#: trips stay within 1e-12 rad (scipy's 1e-7 costs about 2e-9 rad).
GIMBAL_LOCK_TOLERANCE = 1e-13

_AXIS = {"x": 0, "y": 1, "z": 2}


def check_sequence(sequence: str) -> str:
    """Lower-cased ``sequence`` after checking it is one of the 12."""
    seq = sequence.lower() if isinstance(sequence, str) else sequence
    if seq not in SEQUENCES:
        raise ConventionError(
            f"Expected `sequence` to be one of the 12 Euler sequences ({', '.join(s.upper() for s in SEQUENCES)}), "
            f"got {sequence!r}",
            field="sequence",
        )
    return seq


def check_frame(frame: str) -> str:
    if frame not in FRAMES:
        raise ConventionError(f"Expected `frame` to be one of 'intrinsic', 'extrinsic', got {frame!r}", field="frame")
    return frame


def _elementary(axis: int, angle: np.ndarray) -> np.ndarray:
    q = np.zeros((angle.shape[0], 4))
    half = angle / 2
    q[:, 0] = np.cos(half)
    q[:, axis + 1] = np.sin(half)
    return q


def quaternion_from_euler(angles: np.ndarray, sequence: str, frame: str) -> np.ndarray:
    """Unit quaternions (N, 4) of Euler angles (N, 3) in radians (see the module conventions)."""
    seq = check_sequence(sequence)
    check_frame(frame)
    a, b, c = (_elementary(_AXIS[seq[k]], angles[:, k]) for k in range(3))
    if frame == "intrinsic":
        return quaternion_multiply(quaternion_multiply(a, b), c)
    return quaternion_multiply(c, quaternion_multiply(b, a))


def euler_from_quaternion(q: np.ndarray, sequence: str, frame: str):
    """Euler angles of unit quaternions (N, 4).

    Returns
    -------
    angles : ndarray, shape (N, 3)
        Radians, in the ranges of the module docstring.
    locked : ndarray of bool, shape (N,)
        True where the rotation is gimbal-locked and ``angles[:, 2]`` was set to zero.
    """
    seq = check_sequence(sequence)
    extrinsic = check_frame(frame) == "extrinsic"
    # The method is written for extrinsic sequences; an intrinsic one is the
    # reversed extrinsic sequence with the angles reversed.
    alg = seq if extrinsic else seq[::-1]
    i, j, k = (_AXIS[ch] for ch in alg)
    proper = i == k
    if proper:
        k = 3 - i - j
    sign = (i - j) * (j - k) * (k - i) // 2  # +1 for an even permutation, -1 for odd
    w, v = q[:, 0], q[:, 1:]
    if proper:
        a, b, c, d = w, v[:, i], v[:, j], v[:, k] * sign
    else:
        a, b, c, d = w - v[:, j], v[:, i] + v[:, k] * sign, v[:, j] + w, v[:, k] * sign - v[:, i]

    middle = 2 * np.arctan2(np.hypot(c, d), np.hypot(a, b))
    half_sum = np.arctan2(b, a)
    half_diff = np.arctan2(d, c)
    first = half_sum - half_diff
    third = half_sum + half_diff

    at_zero = middle <= GIMBAL_LOCK_TOLERANCE
    at_pi = middle >= np.pi - GIMBAL_LOCK_TOLERANCE
    locked = at_zero | at_pi
    if locked.any():
        # Only first + third (at zero) or third - first (at pi) is defined. The
        # user's third angle is the algorithm's third when extrinsic and its
        # first when intrinsic (the sequence was reversed); that one becomes 0.
        if extrinsic:
            first = np.where(at_zero, 2 * half_sum, np.where(at_pi, -2 * half_diff, first))
            third = np.where(locked, 0.0, third)
        else:
            third = np.where(at_zero, 2 * half_sum, np.where(at_pi, 2 * half_diff, third))
            first = np.where(locked, 0.0, first)
    if not proper:
        third = third * sign
        middle = middle - np.pi / 2
    if not extrinsic:
        first, third = third, first
    angles = np.stack([wrap_angle(first), middle, wrap_angle(third)], axis=1)
    return angles, locked


__all__ = ["FRAMES", "GIMBAL_LOCK_TOLERANCE", "PROPER_EULER", "SEQUENCES", "TAIT_BRYAN", "check_frame",
           "check_sequence", "euler_from_quaternion", "quaternion_from_euler"]
