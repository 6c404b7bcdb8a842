"""Rigid motion: rotations with a translation, in 3D (SE(3)) and 2D (SE(2)). Pure, batched numpy.

Hubs: a 3D transform is one row ``(w, x, y, z, tx, ty, tz)``, a unit quaternion and a translation; a 2D one
``(cos a, sin a, tx, ty)``, a unit complex number and a translation. Every transform format of
:data:`TRANSFORM_FORMATS` (a table of its own, with rows shaped as those of ``core.FORMATS``) converts to
and from its hub; the operations work on hubs.

Conventions (details in ``core.rigid._se3``):

* a transform rotates, then translates: ``T(p) = R p + t`` (active rotation, column vectors);
* composition is in list order, the first applied first: ``[A, B]`` is the matrix product ``B A``;
* points move with the whole transform, vectors (directions) only turn;
* a unit dual quaternion is ``r + eps d`` with ``d = t r / 2`` (scipy's and pytransform3d's), 8 numbers,
  the real part first; output is canonical when its real part is (``w > 0``, ...);
* exponential coordinates are scipy's ``RigidTransform`` twist ``[rx, ry, rz, vx, vy, vz]``;
* a ``pose`` holds any rotation object of ``core.FORMATS`` of its dimension and a translation;
* frames (3D only): a pose is in its rotation's frame (``axes``, ``preset``), the other 3D formats state
  ``axes`` and ``preset`` of their own; in another frame ``R_B = C R_A C^T`` and ``t_B = C t_A``
  (``core.rigid._frames``).
"""

from ._codec import (
    TRANSFORM_FORMATS,
    decode_transforms,
    encode_transforms,
    get_transform_format,
    transform_spec,
    transforms_to_dimension,
)
from ._frames import change_frame_transforms, spec_with_axes
from ._interpolate import TRANSFORM_METHODS, TransformInterpolator
from ._operations import (
    BLEND_METHODS,
    apply_transforms,
    blend_dlb,
    blend_linear,
    check_blend_weights,
    compose_transforms,
    distance_transforms,
    inverse_transforms,
    mean_transforms,
    skin_linear,
)
from ._se3 import rotation_width, split, width
from ._table import EncodedTransforms, TransformFormat, TransformSpec

__all__ = [
    "BLEND_METHODS",
    "EncodedTransforms",
    "TRANSFORM_FORMATS",
    "TRANSFORM_METHODS",
    "TransformFormat",
    "TransformInterpolator",
    "TransformSpec",
    "apply_transforms",
    "blend_dlb",
    "blend_linear",
    "change_frame_transforms",
    "check_blend_weights",
    "compose_transforms",
    "decode_transforms",
    "distance_transforms",
    "encode_transforms",
    "get_transform_format",
    "inverse_transforms",
    "mean_transforms",
    "rotation_width",
    "skin_linear",
    "spec_with_axes",
    "split",
    "transform_spec",
    "transforms_to_dimension",
    "width",
]
