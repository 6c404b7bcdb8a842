"""Axis-angle, rotation vectors and modified Rodrigues parameters.

Conventions
-----------
* ``axis_angle``: a unit axis ``r`` (N, 3) and an angle ``theta`` (N,),
  counter-clockwise about ``r`` by the right-hand rule. Output: ``theta`` in
  [0, pi]; for the identity the axis is +x (any axis would do).
* ``rotation_vector``: ``theta r`` (N, 3). Output norm <= pi.
* ``mrp``: modified Rodrigues parameters ``r tan(theta/4)`` (N, 3).
  Output is the canonical (non-shadow) set, norm <= 1.

At a half turn ``r`` and ``-r`` are one rotation in all three (``p`` and
``-p`` at MRP norm 1). Output within :data:`HALF_TURN_TOLERANCE` of a half
turn is the exact half turn, and its axis has its first non-zero component
positive (as a quaternion's ``x, y, z`` at ``w = 0``), components within
the tolerance of zero counting as zero.
"""

from __future__ import annotations

import math
from typing import Literal, overload

import numpy as np

from . import _native
from ._arrays import STREAM_BLOCK_ROWS, cos_sin, row_blocks, row_norms, scale_columns, sum_squares, unit_rows
from ._quaternion import canonical_sign

#: Distance in rad from pi within which an output rotation is taken as the exact half turn, whose
#: axis and its negation are one rotation. Far above float noise: half turns made through every format,
#: by composition or by conjugation land at most 1.6e-15 rad from pi, on either side (so [1, 0, 0] and
#: [-1, 0, 0] at pi both decode to w = +6e-17, and only a rule can pick the axis's sign). Far below any
#: difference a user means: snapping moves a rotation by at most this, so round trips stay within their
#: 1e-12 rad target, as with GIMBAL_LOCK_TOLERANCE. The same bound says which axis components count as
#: zero when the sign is picked: the axis of a composed half turn about (0, 0.6, -0.8) has x = +-1e-17.
HALF_TURN_TOLERANCE = 1e-13
#: |w| = sin(d / 2) of a rotation d rad from a half turn, at d = HALF_TURN_TOLERANCE.
_HALF_TURN_W = math.sin(HALF_TURN_TOLERANCE / 2)


def _snap_half_turns(q: np.ndarray, sign: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The vector parts (N, 3) and ``|w|`` (N,) of unit quaternions, half turns snapped.

    Rows within :data:`HALF_TURN_TOLERANCE` of a half turn get ``w = 0`` and the axis sign of
    :func:`_half_turn_axes` (``sign`` is set to +1 there, in place).
    """
    v = q[:, 1:]
    w = np.abs(q[:, 0])
    near = w <= _HALF_TURN_W
    if near.any():
        v = _half_turn_axes(v, near, sign)
        w[near] = 0.0
    return v, w


def _half_turn_axes(v: np.ndarray, near: np.ndarray, sign: np.ndarray) -> np.ndarray:
    """``v`` (N, 3) with the rows ``near`` (half turns, ``w`` taken as 0) turned so that their first
    component beyond :data:`HALF_TURN_TOLERANCE` is positive, and ``sign`` set to +1 there. A copy."""
    v = v.copy()
    half = v[near]
    lead = half[:, 0]
    for k in (1, 2):  # a loop over the components, not over rotations
        lead = np.where(np.abs(lead) <= HALF_TURN_TOLERANCE, half[:, k], lead)
    # + 0.0: a flipped zero is -0.0, which JSON writes as such; equal half turns give equal output
    v[near] = half * np.where(lead < 0, -1.0, 1.0)[:, None] + 0.0
    sign[near] = 1.0
    return v


# The ratios sin(theta/2) / theta and theta / sin(theta/2) are taken as the
# quotient of the two computed values: near zero both are accurate to an ulp
# or two relative, so the quotient is too (no series needed), and exactly at
# zero the limit (1/2, or a zero vector) is filled in.


def quaternion_from_axis_angle(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Unit quaternions (N, 4) of unit axes (N, 3) and angles (N,) in radians."""
    cos, sin = cos_sin(angle * 0.5)
    q = np.empty((axis.shape[0], 4))
    q[:, 0] = cos
    np.multiply(axis, sin[:, None], out=q[:, 1:])
    return q


def axis_angle_from_quaternion(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit axes (N, 3) and angles (N,) in [0, pi] of unit quaternions (N, 4).

    The canonical sign is applied through the axis: ``axis = sign v / |v|``,
    ``angle = 2 atan2(|v|, |w|)``. The identity has the axis +x; a half turn
    (within :data:`HALF_TURN_TOLERANCE`) has the angle pi and its canonical axis.
    """
    if _native.KERNELS == "c":
        return _native.axis_angle_from_quaternion(q, _HALF_TURN_W, HALF_TURN_TOLERANCE)
    return axis_angle_from_quaternion_reference(q)


def axis_angle_from_quaternion_reference(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`axis_angle_from_quaternion` in numpy: the reference of the C kernel, and its fallback."""
    sign = canonical_sign(q)
    v, w = _snap_half_turns(q, sign)
    norm = row_norms(v, rescale=False)  # a norm below 1e-150 takes unit_rows below
    angle = np.arctan2(norm, w)
    angle *= 2
    if norm.min() >= 1e-150:
        axis = v * (sign / norm)[:, None]
    else:  # the identity, or turns so small that |v|^2 underflows
        direction, length = unit_rows(v)
        axis = direction * sign[:, None]
        axis[length == 0] = (1.0, 0.0, 0.0)
    axis += 0.0  # no negative zeros: equal rotations print alike, as the rotation vector and MRP do
    return axis, angle


@overload
def quaternion_from_rotation_vector(rotvec: np.ndarray, *, with_angle: Literal[False] = False) -> np.ndarray: ...
@overload
def quaternion_from_rotation_vector(
    rotvec: np.ndarray, *, with_angle: Literal[True]
) -> tuple[np.ndarray, np.ndarray]: ...
def quaternion_from_rotation_vector(
    rotvec: np.ndarray, *, with_angle: bool = False
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Unit quaternions (N, 4) of rotation vectors (N, 3) in radians, any norm.

    With ``with_angle`` it returns ``(quaternions, angles)``, the angles being
    the norms (N,) it computed anyway. A norm beyond the float range gives an
    angle and a quaternion of NaN, for the caller to refuse.
    """
    if _native.KERNELS == "c":
        fused = _native.quaternion_from_rotation_vector(rotvec)
        if fused is not None:  # else |r|^2 may have overflowed: the careful path below
            return fused if with_angle else fused[0]
    n = rotvec.shape[0]
    q = np.empty((n, 4))
    angles = np.empty(n)
    for rows in row_blocks(n, STREAM_BLOCK_ROWS):
        r = rotvec[rows]
        angle = np.sqrt(sum_squares(r), out=angles[rows])
        if not angle.max() < 1e150:  # |r|^2 overflowed: take the rescaled norm
            angle[:] = row_norms(r)
            angle[np.isinf(angle)] = np.nan  # beyond the float range; NaN, unlike inf, passes the trig quietly
        out = q[rows]
        cos, sin = cos_sin(angle * 0.5)
        out[:, 0] = cos
        # sin(theta/2) / theta, 1/2 at the identity
        scale = np.divide(sin, angle, out=np.full(angle.shape, 0.5), where=angle > 0)
        scale_columns(r, scale, out[:, 1:])
    return (q, angles) if with_angle else q


def rotation_vector_from_quaternion(q: np.ndarray) -> np.ndarray:
    """Rotation vectors (N, 3), norm <= pi, of unit quaternions (N, 4).

    ``r = sign v theta / |v|`` with ``theta = 2 atan2(|v|, |w|)`` and the
    canonical sign, so the angle is in [0, pi]; ``|v| = 0`` gives zero. A half
    turn (within :data:`HALF_TURN_TOLERANCE`) has the norm pi and the canonical axis.
    """
    if _native.KERNELS == "c":
        return _native.rotation_vector_from_quaternion(q, _HALF_TURN_W, HALF_TURN_TOLERANCE)
    return rotation_vector_from_quaternion_reference(q)


def rotation_vector_from_quaternion_reference(q: np.ndarray) -> np.ndarray:
    """:func:`rotation_vector_from_quaternion` in numpy: the reference of the C kernel, and its fallback."""
    n = q.shape[0]
    rotvec = np.empty((n, 3))
    for rows in row_blocks(n, STREAM_BLOCK_ROWS):
        block = q[rows]
        sign = canonical_sign(block)
        v, w = _snap_half_turns(block, sign)
        norm = np.sqrt(sum_squares(v))
        angle = np.arctan2(norm, w)
        angle *= 2
        scale = np.divide(angle, norm, out=np.zeros(angle.shape), where=norm > 0)
        scale *= sign
        scale_columns(v, scale, rotvec[rows])
        rotvec[rows] += 0.0  # no negative zeros (the identity of w = -1): equal rotations print alike
    return rotvec


def quaternion_from_mrp(mrp: np.ndarray) -> np.ndarray:
    """Unit quaternions (N, 4) of modified Rodrigues parameters (N, 3), any norm.

    ``q = ((1 - |p|^2), 2 p) / (1 + |p|^2)``; where ``|p|^2`` would pass 1e300
    the shadow set is used instead, in terms of ``m = 1 / |p|``, so nothing overflows.
    """
    fused = _native.quaternion_from_mrp(mrp) if _native.KERNELS == "c" else None
    if fused is not None:
        return fused
    s = sum_squares(mrp)  # as the C kernel adds them
    if s.max() < 1e300:
        q = np.empty((mrp.shape[0], 4))
        for rows in row_blocks(mrp.shape[0], STREAM_BLOCK_ROWS):
            sb = s[rows]
            out = q[rows]
            inv = 1 / (1 + sb)
            np.multiply(1 - sb, inv, out=out[:, 0])
            inv *= 2
            scale_columns(mrp[rows], inv, out[:, 1:])
        return q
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
    """Canonical modified Rodrigues parameters (N, 3), norm <= 1, of unit quaternions (N, 4).

    ``p = sign v / (1 + |w|)`` with the canonical sign, so ``|p| = tan(theta/4) <= 1``. A half turn
    (within :data:`HALF_TURN_TOLERANCE`) has ``|p| = 1`` and the canonical axis.
    """
    if _native.KERNELS == "c":
        return _native.mrp_from_quaternion(q, _HALF_TURN_W, HALF_TURN_TOLERANCE)
    return mrp_from_quaternion_reference(q)


def mrp_from_quaternion_reference(q: np.ndarray) -> np.ndarray:
    """:func:`mrp_from_quaternion` in numpy: the reference of the C kernel, and its fallback."""
    n = q.shape[0]
    mrp = np.empty((n, 3))
    for rows in row_blocks(n, STREAM_BLOCK_ROWS):
        block = q[rows]
        scale = canonical_sign(block)
        v, w = _snap_half_turns(block, scale)
        w += 1
        scale /= w
        scale_columns(v, scale, mrp[rows])
        mrp[rows] += 0.0  # no negative zeros, as the C kernel
    return mrp


__all__ = [
    "HALF_TURN_TOLERANCE",
    "axis_angle_from_quaternion",
    "mrp_from_quaternion",
    "quaternion_from_axis_angle",
    "quaternion_from_mrp",
    "quaternion_from_rotation_vector",
    "rotation_vector_from_quaternion",
]
