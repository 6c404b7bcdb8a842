"""Axis-angle, rotation vectors and modified Rodrigues parameters.

Conventions
-----------
* ``axis_angle``: a unit axis ``r`` (N, 3) and an angle ``theta`` (N,),
  counter-clockwise about ``r`` by the right-hand rule. Output: ``theta`` in
  [0, pi]; for the identity the axis is +x (any axis would do).
* ``rotation_vector``: ``theta r`` (N, 3). Output norm <= pi.
* ``mrp``: modified Rodrigues parameters ``r tan(theta/4)`` (N, 3).
  Output is the canonical (non-shadow) set, norm <= 1.
"""

from __future__ import annotations

import numpy as np

from ._arrays import row_norms
from ._quaternion import canonical

# Below this angle the ratios theta / sin(theta/2) and sin(theta/2) / theta
# use their Taylor series; the first neglected term is below 1e-22.
_SMALL_ANGLE = 1e-3


def quaternion_from_axis_angle(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Unit quaternions (N, 4) of unit axes (N, 3) and angles (N,) in radians."""
    half = angle / 2
    q = np.empty((axis.shape[0], 4))
    q[:, 0] = np.cos(half)
    q[:, 1:] = axis * np.sin(half)[:, None]
    return q


def axis_angle_from_quaternion(q: np.ndarray):
    """Unit axes (N, 3) and angles (N,) in [0, pi] of unit quaternions (N, 4)."""
    q = canonical(q)
    norm = np.sqrt(np.einsum("ij,ij->i", q[:, 1:], q[:, 1:]))
    angle = 2 * np.arctan2(norm, q[:, 0])
    axis = np.zeros((q.shape[0], 3))
    axis[:, 0] = 1.0
    turned = norm > 0
    axis[turned] = q[turned, 1:] / norm[turned, None]
    return axis, angle


def quaternion_from_rotation_vector(rotvec: np.ndarray) -> np.ndarray:
    """Unit quaternions (N, 4) of rotation vectors (N, 3) in radians."""
    angle = row_norms(rotvec)
    small = angle < _SMALL_ANGLE
    a2 = angle * angle
    safe = np.where(small, 1.0, angle)
    # sin(theta/2) / theta: its series avoids 0/0 at the identity
    scale = np.where(small, 0.5 - a2 / 48 + a2 * a2 / 3840, np.sin(angle / 2) / safe)
    q = np.empty((rotvec.shape[0], 4))
    q[:, 0] = np.cos(angle / 2)
    q[:, 1:] = rotvec * scale[:, None]
    return q


def rotation_vector_from_quaternion(q: np.ndarray) -> np.ndarray:
    """Rotation vectors (N, 3), norm <= pi, of unit quaternions (N, 4)."""
    q = canonical(q)
    vector = q[:, 1:]
    norm = np.sqrt(np.einsum("ij,ij->i", vector, vector))
    angle = 2 * np.arctan2(norm, q[:, 0])
    small = angle < _SMALL_ANGLE
    a2 = angle * angle
    safe = np.where(small, 1.0, norm)
    # theta / sin(theta/2), with sin(theta/2) = |v| for a unit quaternion
    scale = np.where(small, 2 + a2 / 12 + 7 * a2 * a2 / 2880, angle / safe)
    return vector * scale[:, None]


def quaternion_from_mrp(mrp: np.ndarray) -> np.ndarray:
    """Unit quaternions (N, 4) of modified Rodrigues parameters (N, 3), any norm."""
    norm = row_norms(mrp)
    # |p| > 1 is the shadow set: in terms of m = 1/|p| the same formulas cannot overflow
    outside = norm > 1
    m = np.where(outside, 1 / np.where(outside, norm, 1.0), norm)
    m2 = m * m
    inv = 1 / (1 + m2)
    q = np.empty((mrp.shape[0], 4))
    q[:, 0] = np.where(outside, m2 - 1, 1 - m2) * inv
    direction_scale = np.where(outside, 2 * m * m * inv, 2 * inv)  # 2 m / (1 + m^2) / |p| when outside
    q[:, 1:] = mrp * direction_scale[:, None]
    return q


def mrp_from_quaternion(q: np.ndarray) -> np.ndarray:
    """Canonical modified Rodrigues parameters (N, 3), norm <= 1, of unit quaternions (N, 4)."""
    q = canonical(q)
    return q[:, 1:] / (1 + q[:, :1])


__all__ = ["axis_angle_from_quaternion", "mrp_from_quaternion", "quaternion_from_axis_angle",
           "quaternion_from_mrp", "quaternion_from_rotation_vector", "rotation_vector_from_quaternion"]
