"""Helpers shared by the core tests: reference metrics and hard cases, independent of the core's own math.

Everything here is plain numpy (or scipy), so a bug in the core cannot hide
in the yardstick used to measure it.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

#: Angular tolerance of every round trip, in rad (the issue's accuracy target).
ROUND_TRIP = 1e-12

#: Rotations compared with scipy: scipy's own rounding is a few ulps per step.
AGAINST_SCIPY = 1e-12

EULER_CONVENTIONS = [
    (seq, frame)
    for seq in ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx", "xyx", "xzx", "yxy", "yzy", "zxz", "zyz")
    for frame in ("intrinsic", "extrinsic")
]


def scipy_sequence(sequence: str, frame: str) -> str:
    """scipy's spelling: upper case is intrinsic, lower case extrinsic."""
    return sequence.upper() if frame == "intrinsic" else sequence.lower()


def unit_rows(a: np.ndarray) -> np.ndarray:
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


def quaternion_angle_between(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Rotation angle in rad between unit quaternions (N, 4), up to the sign of either.

    For unit vectors at angle phi on the 3-sphere, ``phi = 2 atan2(|p - q|, |p + q|)``
    (accurate at every angle), and the rotations differ by ``2 phi`` after choosing
    the sign of ``q`` that makes ``phi <= pi/2``.
    """
    p, q = np.atleast_2d(p), np.atleast_2d(q)
    sign = np.where(np.einsum("ij,ij->i", p, q) < 0, -1.0, 1.0)[:, None]
    q = q * sign
    return 4 * np.arctan2(np.linalg.norm(p - q, axis=1), np.linalg.norm(p + q, axis=1))


def matrix_angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation angle in rad between rotation matrices (N, 3, 3): ``|a - b|_F = 2 sqrt(2) sin(angle / 2)``.

    Exact for rotations and accurate for the small differences the tests look for.
    """
    chord = np.linalg.norm(np.asarray(a) - np.asarray(b), axis=(-2, -1)) / (2 * np.sqrt(2))
    return 2 * np.arcsin(np.minimum(chord, 1.0))


def rotation_angle_between(a, b) -> np.ndarray:
    """Angle in rad between two scipy Rotation batches (independent of the core)."""
    return quaternion_angle_between(a.as_quat(scalar_first=True), b.as_quat(scalar_first=True))


def to_scipy(q: np.ndarray) -> Rotation:
    return Rotation.from_quat(np.atleast_2d(q), scalar_first=True)


def rodrigues(axis: np.ndarray, angle: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Rodrigues' formula ``cos t p + (1 - cos t)(p . r) r + sin t (r x p)`` for unit axes r (N, 3)."""
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    dot = np.einsum("ij,ij->i", p, axis)[:, None]
    return c * p + (1 - c) * dot * axis + s * np.cross(axis, p)


def random_unit_vectors(rng: np.random.Generator, n: int, d: int = 3) -> np.ndarray:
    return unit_rows(rng.standard_normal((n, d)))


def random_quaternions(rng: np.random.Generator, n: int) -> np.ndarray:
    return unit_rows(rng.standard_normal((n, 4)))


def perpendicular_unit(rng: np.random.Generator, u: np.ndarray) -> np.ndarray:
    """Random unit vectors perpendicular to each unit row of ``u``."""
    p = np.cross(u, rng.standard_normal(u.shape))
    return unit_rows(p)


def hard_quaternions(rng: np.random.Generator) -> np.ndarray:
    """Scalar-first unit quaternions that break naive conversions.

    The identity; half turns about each axis and about random axes (w = 0, where
    matrix -> axis-angle is unstable); turns within 1e-9 rad of a half turn and of
    the identity; turns of +-90 deg about each axis; pairs of rotations whose axes
    are 1e-9 apart; and w = 0 quaternions whose first non-zero component is negative.
    """
    rows = [[1.0, 0.0, 0.0, 0.0], [-1.0, 0.0, 0.0, 0.0]]
    eye = np.eye(3)
    for k in range(3):
        for angle in (np.pi, -np.pi, np.pi / 2, -np.pi / 2, np.pi - 1e-9, 1e-9, -1e-9, 1e-15, np.pi - 1e-15):
            rows.append(np.r_[np.cos(angle / 2), np.sin(angle / 2) * eye[k]])
    axes = random_unit_vectors(rng, 20)
    for angle in (np.pi, np.pi - 1e-9, np.pi + 1e-9, 1e-9, 2 * np.pi - 1e-9):
        rows.extend(np.c_[np.full(20, np.cos(angle / 2)), np.sin(angle / 2) * axes])
    # axes 1e-9 apart, for a spread of angles
    near = unit_rows(axes + 1e-9 * perpendicular_unit(rng, axes))
    for angle in (0.5, 2.0, np.pi):
        rows.extend(np.c_[np.full(20, np.cos(angle / 2)), np.sin(angle / 2) * near])
    # w = 0 with the first non-zero component negative, and with leading zeros
    rows.extend(
        [
            [0.0, -1.0, 0.0, 0.0],
            [0.0, 0.0, -1.0, 0.0],
            [0.0, 0.0, 0.0, -1.0],
            [0.0, 0.0, -0.6, 0.8],
            [0.0, -0.6, 0.8, 0.0],
            [0.0, 0.6, -0.8, 0.0],
            [-0.0, 0.0, 0.0, 1.0],
            [0.0, -0.0, -0.0, -1.0],
        ]
    )
    return np.array(rows, dtype=float)


def gimbal_euler_angles(rng: np.random.Generator, sequence: str, n: int = 50) -> np.ndarray:
    """Euler triples at the lock (radians): middle +-pi/2 (Tait-Bryan) or 0 / pi (proper)."""
    proper = sequence[0] == sequence[2]
    middles = (0.0, np.pi) if proper else (np.pi / 2, -np.pi / 2)
    outer = rng.uniform(-np.pi, np.pi, (n, 2))
    blocks = [np.c_[outer[:, 0], np.full(n, m), outer[:, 1]] for m in middles]
    return np.concatenate(blocks)
