"""Operations on rigid transforms of either dimension, on the hub (see ``core.rigid._se3``).

Every function takes batches; a batch of length 1 broadcasts against one of length N.
"""

from __future__ import annotations

from typing import cast

import numpy as np
import numpy.typing as npt

from .._arrays import as_batch, first_index, row_norms, same_length
from .._errors import InvalidRotationError
from .._matrix import orthogonality_defect
from .._operations import _check_dimension, check_members
from .._operations import distance as rotation_distance
from .._operations import mean as rotation_mean
from .._planar import matrix_2d_from_complex
from .._quaternion import matrix_from_quaternion, scaled_weights
from . import _se3


def compose_transforms(transforms: list[np.ndarray], dimension: int) -> np.ndarray:
    """Compose hub transforms applied in list order: ``transforms[0]`` first (the matrix product T_n ... T_1).

    Each member has length 1 or a common N; length-1 members broadcast.
    """
    _check_dimension(dimension)
    check_members(transforms, "transform", "transforms")
    product = transforms[0]
    for t in transforms[1:]:  # a loop over the members of the list, each a whole batch
        product = _se3.compose_pair(product, t, dimension)
    return product


def inverse_transforms(hub: np.ndarray, dimension: int) -> np.ndarray:
    """``T^-1`` of each transform: rotation ``R^T``, translation ``-R^T t``."""
    return _se3.inverse(hub, _check_dimension(dimension))


def apply_transforms(
    hub: np.ndarray, dimension: int, points: np.ndarray | None = None, vectors: np.ndarray | None = None
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Move ``points`` (``R p + t``) and turn ``vectors`` (``R v``, directions do not translate).

    Either is (N, d) or (1, d) against N transforms or one.
    """
    _check_dimension(dimension)
    moved = turned = None
    if points is not None:
        same_length("transform", hub, "points", points)
        moved = _se3.apply_points(hub, points, dimension)
    if vectors is not None:
        same_length("transform", hub, "vectors", vectors)
        turned = _se3.apply_vectors(hub, vectors, dimension)
    return moved, turned


def distance_transforms(a: np.ndarray, b: np.ndarray, dimension: int) -> tuple[np.ndarray, np.ndarray]:
    """The rotation angle in [0, pi] of ``a^-1 b`` and the length of its translation, ``|t_b - t_a|``: inf where
    that passes the float range (finite translations 1.5e308 and -1.5e308 are 3e308 apart)."""
    same_length("a", a, "b", b)
    ra, ta = _se3.split(a, dimension)
    rb, tb = _se3.split(b, dimension)
    angle = rotation_distance(np.ascontiguousarray(ra), np.ascontiguousarray(rb), dimension)
    with np.errstate(over="ignore"):  # a difference beyond the float range is inf, and so is its length
        difference = tb - ta
    within = np.isfinite(difference).all(axis=1)
    if within.all():
        return angle, row_norms(difference)
    length = np.full(difference.shape[0], np.inf)
    length[within] = row_norms(difference[within])
    return angle, length


def mean_transforms(hub: np.ndarray, dimension: int, weights: npt.ArrayLike | None = None) -> np.ndarray:
    """The mean transform (1, width): the chordal L2 mean of the rotations and the weighted mean of the
    translations, as scipy's ``RigidTransform.mean``. ``weights`` are checked as by ``core.mean``."""
    r, t = _se3.split(hub, dimension)
    rotation = rotation_mean(np.ascontiguousarray(r), dimension, weights)
    if weights is None:
        translation = t.mean(axis=0)
    else:
        w = scaled_weights(as_batch(weights, (), "weights")[0])
        translation = (w / w.sum()) @ t
    return _se3.join(rotation, translation[None, :])


# Blending, for skinning


BLEND_METHODS = ("dlb", "linear")


def check_blend_weights(weights: npt.ArrayLike, bones: int) -> np.ndarray:
    """Weights (M, K) for K bones: finite, non-negative, each row not all zero; returned scaled to sum 1.

    Only the ratios within a row count: each row is divided by its largest weight, then by its sum, so no
    sum overflows or underflows (as ``core.mean`` treats its weights).
    """
    w, _ = as_batch(weights, (bones,), "weights")
    negative = w < 0
    if negative.any():
        i = first_index(cast(np.ndarray, negative.any(axis=1)))  # (M, K) along axis 1: an array
        raise InvalidRotationError(
            f"Expected non-negative weights, got {w[i][negative[i]][0]:g}", field="weights", index=i
        )
    largest = w.max(axis=1)
    zero = largest == 0
    if zero.any():
        raise InvalidRotationError(
            "Expected at least one positive weight in each row, got all zero", field="weights", index=first_index(zero)
        )
    w = w / largest[:, None]
    scaled: np.ndarray = w / w.sum(axis=1)[:, None]
    return scaled


def blend_dlb(bones: np.ndarray, weights: np.ndarray, dimension: int) -> np.ndarray:
    """Dual-quaternion linear blending (Kavan et al. 2007) of K bone transforms with weights (M, K): (M, width).

    Each row's pivot is its bone of the largest weight (the first, on ties); every other bone's dual
    quaternion is flipped into the pivot's hemisphere (real parts with a non-negative dot product), the
    dual quaternions are summed with the weights and divided by the norm of the real part. The translation
    is the vector part of ``2 d r*``. The sum's real part has a dot product with the pivot's of at least the
    pivot's weight, so it is never zero. 2D bones blend as turns about z, which stay about z.
    """
    hub = bones if dimension == 3 else _se3.embed(bones)
    q, t = _se3.split(hub, 3)
    dq = np.concatenate([q, _se3.dual_from_translation(q, t)], axis=1)
    pivot = np.argmax(weights, axis=1)
    signs = np.where((q @ q.T)[pivot] < 0, -1.0, 1.0)  # (M, K): bone k's sign in row m
    blended = (weights * signs) @ dq
    norm = row_norms(blended[:, :4], rescale=False)
    real = blended[:, :4] / norm[:, None]
    dual = blended[:, 4:] / norm[:, None]
    out = _se3.join(real, _se3.translation_from_dual(real, dual))
    return out if dimension == 3 else _se3.project(out)


def blend_linear(bones: np.ndarray, weights: np.ndarray, dimension: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The weighted sum of the bones' homogeneous matrices (column vectors), (M, d + 1, d + 1), as it is.

    Returns the matrices, the determinants (M,) of their rotation blocks and those blocks' orthogonality
    defects |A^T A - I| (M,): a blend of different rotations is in general no rotation (the "candy-wrapper").
    """
    q, t = _se3.split(bones, dimension)
    d = dimension
    m = np.zeros((bones.shape[0], d + 1, d + 1))
    if d == 3:
        m[:, :3, :3] = matrix_from_quaternion(np.ascontiguousarray(q))
    else:
        m[:, :2, :2] = matrix_2d_from_complex(q)
    m[:, :d, d] = t
    m[:, d, d] = 1.0
    blended = (weights @ m.reshape(m.shape[0], -1)).reshape(-1, d + 1, d + 1)
    block = np.ascontiguousarray(blended[:, :d, :d])
    return blended, np.linalg.det(block), orthogonality_defect(block)


def skin_linear(matrices: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``A_m p_m + b_m`` for blended matrices (M, d + 1, d + 1) and points (M, d) or (1, d)."""
    d = points.shape[1]
    same_length("weights", matrices, "points", points)
    moved: np.ndarray = np.einsum("mij,mj->mi", matrices[:, :d, :d], np.broadcast_to(points, (matrices.shape[0], d)))
    moved += matrices[:, :d, d]
    return moved


__all__ = [
    "BLEND_METHODS",
    "apply_transforms",
    "blend_dlb",
    "blend_linear",
    "check_blend_weights",
    "compose_transforms",
    "distance_transforms",
    "inverse_transforms",
    "mean_transforms",
    "skin_linear",
]
