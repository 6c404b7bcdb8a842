"""Rigid transforms in another coordinate frame: the rotation conjugated, the translation mapped.

A transform ``T(p) = R p + t`` given in frame A is, in frame B (the frames share their origin; ``C`` the
change of basis of ``core._frames``, ``p_B = C p_A``)::

    T_B(p_B) = C T_A(C^T p_B) = (C R_A C^T) p_B + C t_A

so ``R_B = C R_A C^T`` (``core.change_frame`` on the hub quaternion) and ``t_B = C t_A``: as 4x4 matrices,
``T_B = diag(C, 1) T_A diag(C, 1)^T``. Both parts are signed permutations of the hub's numbers, so the change
is exact. Applying then changing frame is changing frame then applying: ``T_B(C p) = C T_A(p)``.
"""

from __future__ import annotations

import numpy as np

from .. import _codec as rotations
from .._frames import frame_of, vectors_in_frame
from ._table import TransformSpec


def change_frame_transforms(hub: np.ndarray, dimension: int, source: str | None, target: str | None) -> np.ndarray:
    """Hub transforms (N, 7) given in the frame ``source``, as transforms in ``target``.

    Unchanged (the same array) when either frame is unstated (None), the frames share a basis, or the
    transforms are 2D (2D has no frame), as ``core.change_frame`` leaves rotations.
    """
    if dimension != 3:
        return hub
    rotation = hub[:, :4]
    q = rotations.change_frame(rotation, dimension, source, target)
    if q is rotation:
        return hub
    assert source is not None and target is not None  # something changed: both are frames
    out = np.empty_like(hub)
    out[:, :4] = q
    out[:, 4:] = vectors_in_frame(hub[:, 4:], frame_of(source), frame_of(target))
    return out


def spec_with_axes(spec: TransformSpec, axes: str | None) -> TransformSpec:
    """``spec`` in the frame ``axes`` when it states none and its format has one (a pose: through its rotation,
    as ``core.with_axes``); else as it is. A target without a frame keeps the request's."""
    if axes is None or spec.axes is not None or not spec.format.framed:
        return spec
    if spec.rotation is not None:
        return TransformSpec(spec.format, spec.conventions, rotations.with_axes(spec.rotation, axes))
    given = {**spec.conventions, "axes": axes}
    return TransformSpec(spec.format, {c.name: given[c.name] for c in spec.format.conventions if c.name in given}, None)


__all__ = ["change_frame_transforms", "spec_with_axes"]
