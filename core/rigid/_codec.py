"""Every rigid-transform format to and from the hub, through one table (``TRANSFORM_FORMATS``).

The hub is a row ``(w, x, y, z, tx, ty, tz)`` per 3D transform and ``(cos a, sin a, tx, ty)`` per 2D one
(``core.rigid._se3``). Any-to-any conversion is decode then encode, with a 2D <-> 3D step between hubs
when the dimensions differ: 2D embeds as a turn about +z and a move in the xy plane; 3D converts to 2D only
when it is one (tilt and z translation within the tolerance).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from .. import _codec as rotations
from .._arrays import DEFAULT_TOLERANCE, as_batch, first_index, row_norms
from .._axis_angle import quaternion_from_rotation_vector, rotation_vector_from_quaternion
from .._errors import ConventionError, DimensionError, InvalidRotationError, ShapeError
from .._matrix import MATRIX_CONVENTIONS, quaternion_from_matrix
from .._planar import complex_from_matrix_2d, complex_from_quaternion, matrix_2d_from_complex
from .._quaternion import QUATERNION_ORDERS, canonical_sign, matrix_from_quaternion
from .._table import Convention, Decoded, Decoding, Encoded, Spec, ValueField
from . import _se3
from ._table import EncodedTransforms, TransformFormat, TransformSpec

_XYZW_PAIR = np.array([3, 0, 1, 2, 7, 4, 5, 6])  # wxyz halves of an xyzw dual quaternion
_WXYZ_PAIR = np.array([1, 2, 3, 0, 5, 6, 7, 4])  # xyzw halves of a wxyz one


def _last_row(m: np.ndarray, tolerance: float, row_vectors: bool) -> None:
    """Refuse matrices (N, d, d), in the column-vector layout, whose last row is not (0, ..., 0, 1)."""
    d = m.shape[1]
    expected = np.zeros(d)
    expected[-1] = 1.0
    off = np.abs(m[:, -1, :] - expected).max(axis=1)
    bad = off > tolerance
    if bad.any():
        i = first_index(bad)
        where = "last column" if row_vectors else "last row"
        got = np.round(m[i, -1, :], 17).tolist()
        raise InvalidRotationError(
            f"Expected the {where} of a rigid transform matrix to be {expected.tolist()} (within {tolerance:g}), "
            f"got {got}",
            field="matrix",
            index=i,
        )


def _matrix_in(values: Mapping[str, Any], spec: TransformSpec, d: int, tolerance: float) -> tuple[np.ndarray, bool]:
    m, single = as_batch(values["matrix"], (d, d), "matrix")
    row_vectors = spec["convention"] == "row_vectors"
    if row_vectors:
        m = m.transpose(0, 2, 1)
    _last_row(m, tolerance, row_vectors)
    return m, single


def _decode_matrix(values: Mapping[str, Any], spec: TransformSpec, tolerance: float, normalize: bool) -> Decoding:
    m, single = _matrix_in(values, spec, 4, tolerance)
    q, defect, _ = quaternion_from_matrix(
        np.ascontiguousarray(m[:, :3, :3]), tolerance=tolerance, normalize=normalize, name="matrix"
    )
    return _se3.join(q, m[:, :3, 3]), single, defect, None


def _decode_matrix_2d(values: Mapping[str, Any], spec: TransformSpec, tolerance: float, normalize: bool) -> Decoding:
    m, single = _matrix_in(values, spec, 3, tolerance)
    z, defect, _ = complex_from_matrix_2d(
        np.ascontiguousarray(m[:, :2, :2]), tolerance=tolerance, normalize=normalize, name="matrix"
    )
    return _se3.join(z, m[:, :2, 2]), single, defect, None


def _decode_pose(values: Mapping[str, Any], spec: TransformSpec, tolerance: float, normalize: bool) -> Decoding:
    assert spec.rotation is not None  # a pose's spec always has its rotation's
    rotation = rotations.decode(spec.rotation, values["rotation"], tolerance=tolerance, normalize=normalize)
    d = spec.format.dimension
    t, single = as_batch(values["translation"], (d,), "translation")
    if single != rotation.single or t.shape[0] != rotation.hub.shape[0]:
        raise ShapeError(
            "Expected `rotation` and `translation` to hold the same number of transforms, got "
            f"{'one rotation' if rotation.single else f'{rotation.hub.shape[0]} rotations'} and "
            f"{'one translation' if single else f'{t.shape[0]} translations'}",
            field="translation",
        )
    return _se3.join(rotation.hub, t), single, rotation.defect, rotation.radians_look_like_degrees


def _decode_dual_quaternion(
    values: Mapping[str, Any], spec: TransformSpec, tolerance: float, normalize: bool
) -> Decoding:
    dq, single = as_batch(values["dual_quaternion"], (8,), "dual_quaternion")
    if spec["order"] == "xyzw":
        dq = dq[:, _XYZW_PAIR]
    real, dual = dq[:, :4], dq[:, 4:]
    norm = row_norms(real)
    zero = norm == 0
    if zero.any():
        i = first_index(zero)
        raise InvalidRotationError(
            "Expected a dual quaternion with a non-zero real part, got |real| = 0", field="dual_quaternion", index=i
        )
    r = real / norm[:, None]
    d = dual / norm[:, None]
    dot = np.einsum("ij,ij->i", r, d)
    defect = np.maximum(np.abs(norm - 1.0), np.abs(np.einsum("ij,ij->i", real, dual)))
    if not normalize:
        _refuse_dual(norm, np.einsum("ij,ij->i", real, dual), tolerance)
    d -= dot[:, None] * r  # the dual part's component along the real part is what keeps it off a rigid motion
    return _se3.join(r, _se3.translation_from_dual(r, d)), single, defect, None


def _refuse_dual(norm: np.ndarray, dot: np.ndarray, tolerance: float) -> None:
    off_norm = np.abs(norm - 1.0) > tolerance
    if off_norm.any():
        i = first_index(off_norm)
        raise InvalidRotationError(
            f"Expected a unit dual quaternion (|real| = 1 ± {tolerance:g}), got |real| = {norm[i]:.17g}",
            field="dual_quaternion",
            index=i,
        )
    off_dot = np.abs(dot) > tolerance
    if off_dot.any():
        i = first_index(off_dot)
        raise InvalidRotationError(
            f"Expected a unit dual quaternion (real . dual = 0 ± {tolerance:g}), got real . dual = {dot[i]:.17g}",
            field="dual_quaternion",
            index=i,
        )


def _decode_exp_coords(values: Mapping[str, Any], spec: TransformSpec, tolerance: float, normalize: bool) -> Decoding:
    xi, single = as_batch(values["exp_coords"], (6,), "exp_coords")
    omega, v = np.ascontiguousarray(xi[:, :3]), xi[:, 3:]
    q, angle = quaternion_from_rotation_vector(omega, with_angle=True)
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused below
        t = _se3.translation_from_twist(omega, v)
    overflow = ~(np.isfinite(angle) & np.isfinite(t).all(axis=1))
    if overflow.any():
        raise InvalidRotationError(
            "Expected exponential coordinates whose transform fits a 64-bit float, got an overflow",
            field="exp_coords",
            index=first_index(overflow),
        )
    return _se3.join(q, t), single, None, None


# Encoders: (hub, spec) -> (values, nested rotation)


def _encode_matrix(hub: np.ndarray, spec: TransformSpec) -> tuple[dict[str, np.ndarray], Encoded | None]:
    q, t = _se3.split(hub, 3)
    m = np.zeros((hub.shape[0], 4, 4))
    m[:, :3, :3] = matrix_from_quaternion(np.ascontiguousarray(q))
    m[:, :3, 3] = t
    m[:, 3, 3] = 1.0
    return {"matrix": m.transpose(0, 2, 1) if spec["convention"] == "row_vectors" else m}, None


def _encode_matrix_2d(hub: np.ndarray, spec: TransformSpec) -> tuple[dict[str, np.ndarray], Encoded | None]:
    z, t = _se3.split(hub, 2)
    m = np.zeros((hub.shape[0], 3, 3))
    m[:, :2, :2] = matrix_2d_from_complex(z)
    m[:, :2, 2] = t
    m[:, 2, 2] = 1.0
    return {"matrix": m.transpose(0, 2, 1) if spec["convention"] == "row_vectors" else m}, None


def _encode_pose(hub: np.ndarray, spec: TransformSpec) -> tuple[dict[str, np.ndarray], Encoded | None]:
    assert spec.rotation is not None
    d = spec.format.dimension
    r, t = _se3.split(hub, d)
    rotation = rotations.encode(np.ascontiguousarray(r), d, spec.rotation)
    return {"translation": np.ascontiguousarray(t)}, rotation


def _encode_dual_quaternion(hub: np.ndarray, spec: TransformSpec) -> tuple[dict[str, np.ndarray], Encoded | None]:
    q, t = _se3.split(hub, 3)
    sign = canonical_sign(q)
    dq = np.empty((hub.shape[0], 8))
    np.multiply(q, sign[:, None], out=dq[:, :4])
    dq[:, 0][dq[:, 0] == 0] = 0.0  # -0.0 reads as 0
    dq[:, 4:] = _se3.dual_from_translation(dq[:, :4], t)
    return {"dual_quaternion": dq[:, _WXYZ_PAIR] if spec["order"] == "xyzw" else dq}, None


def _encode_exp_coords(hub: np.ndarray, spec: TransformSpec) -> tuple[dict[str, np.ndarray], Encoded | None]:
    q, t = _se3.split(hub, 3)
    omega = rotation_vector_from_quaternion(np.ascontiguousarray(q))
    xi = np.empty((hub.shape[0], 6))
    xi[:, :3] = omega
    xi[:, 3:] = _se3.twist_from_translation(omega, t)
    return {"exp_coords": xi}, None


_MATRIX_CONVENTION = Convention(
    "convention",
    "MatrixConvention",
    MATRIX_CONVENTIONS,
    "column_vectors",
    "column_vectors: p' = M p for p = [x, y, z, 1], the translation in the last column and the last row "
    "[0, 0, 0, 1]. row_vectors: p' = p M, the transpose: the translation in the last row.",
)
_ORDER = Convention(
    "order",
    "QuaternionOrder",
    QUATERNION_ORDERS,
    "wxyz",
    "Component order of both halves: wxyz (scalar first) or xyzw (scalar last); the real part comes first.",
)
_AXES = replace(
    rotations._AXES,
    description="The coordinate frame the transform is in, its rotation and its translation alike: three letters "
    "saying where +x, +y, +z point, as a rotation's `axes` (FLU for ROS, RUF for Unity). Optional: a transform "
    "without it is in the request's frame (see the README's Frames and presets).",
)
_FRAMED = (_AXES, rotations._PRESET)  # a preset gives its axes, and the format's other conventions it has
_TRANSLATION_3D = ValueField("translation", (3,), "(3,) or (N, 3): [x, y, z], applied after the rotation")
_TRANSLATION_2D = ValueField("translation", (2,), "(2,) or (N, 2): [x, y], applied after the rotation")
_MATRIX_RANGE = "rotation block orthogonal with det = +1 (from the canonical quaternion)"

TRANSFORM_FORMATS: dict[str, TransformFormat] = {
    f.name: f
    for f in [
        TransformFormat(
            "transform_matrix",
            "TransformMatrix",
            3,
            "A 4x4 homogeneous matrix as a list of rows: [[R, t], [0, 0, 0, 1]] for column vectors.",
            (ValueField("matrix", (4, 4), "(4, 4) or (N, 4, 4)"),),
            (_MATRIX_CONVENTION, *_FRAMED),
            {"matrix": _MATRIX_RANGE + "; last row exactly [0, 0, 0, 1]"},
            "|R^T R - I| of the rotation block",
            {
                "matrix": [[0, -1, 0, 1], [1, 0, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]],
                "convention": "column_vectors",
            },
            _decode_matrix,
            _encode_matrix,
        ),
        TransformFormat(
            "pose",
            "Pose",
            3,
            "A rotation object (any 3D rotation format) and a translation: p' = R p + t.",
            (_TRANSLATION_3D,),
            (),
            {"rotation": "as its format's output", "translation": "as computed"},
            "the rotation's defect",
            {
                "rotation": {"format": "axis_angle", "axis": [0, 0, 1], "angle": 90, "unit": "deg"},
                "translation": [1, 2, 3],
            },
            _decode_pose,
            _encode_pose,
            rotation=True,
        ),
        TransformFormat(
            "dual_quaternion",
            "DualQuaternion",
            3,
            "A unit dual quaternion r + eps d, 8 numbers, the real part r (the rotation) first, then d = t r / 2; "
            "r + eps d and -(r + eps d) are the same transform.",
            (
                ValueField(
                    "dual_quaternion", (8,), "(8,) or (N, 8): the real part, then the dual part, each in `order`"
                ),
            ),
            (_ORDER, *_FRAMED),
            {
                "dual_quaternion": "|real| = 1, real . dual = 0; the real part canonical (w > 0, or w = 0 and the "
                "first non-zero of x, y, z positive)"
            },
            "max(| |real| - 1 |, |real . dual|)",
            {
                "dual_quaternion": [
                    0.7071067811865476,
                    0,
                    0,
                    0.7071067811865476,
                    -1.0606601717798212,
                    1.0606601717798212,
                    0.3535533905932738,
                    1.0606601717798212,
                ],
                "order": "wxyz",
            },
            _decode_dual_quaternion,
            _encode_dual_quaternion,
        ),
        TransformFormat(
            "exp_coords",
            "ExpCoords",
            3,
            "Exponential coordinates, the twist [rx, ry, rz, vx, vy, vz] of scipy's RigidTransform.from_exp_coords: "
            "the rotation vector (radians), then v with t = V(r) v.",
            (ValueField("exp_coords", (6,), "(6,) or (N, 6): rotation vector (rad), then the translational part"),),
            _FRAMED,
            {"exp_coords": "|[rx, ry, rz]| <= pi, as the rotation_vector format's output"},
            None,
            {"exp_coords": [0, 0, 1.5707963267948966, 2.356194490192345, 0.7853981633974483, 3]},
            _decode_exp_coords,
            _encode_exp_coords,
        ),
        TransformFormat(
            "transform_matrix_2d",
            "TransformMatrix2D",
            2,
            "A 3x3 homogeneous matrix as a list of rows: [[c, -s, x], [s, c, y], [0, 0, 1]] for column vectors.",
            (ValueField("matrix", (3, 3), "(3, 3) or (N, 3, 3)"),),
            (_MATRIX_CONVENTION,),
            {"matrix": _MATRIX_RANGE + "; last row exactly [0, 0, 1]"},
            "|R^T R - I| of the rotation block",
            {"matrix": [[0, -1, 1], [1, 0, 2], [0, 0, 1]], "convention": "column_vectors"},
            _decode_matrix_2d,
            _encode_matrix_2d,
        ),
        TransformFormat(
            "pose_2d",
            "Pose2D",
            2,
            "A 2D rotation object (any 2D rotation format) and a translation: p' = R p + t.",
            (_TRANSLATION_2D,),
            (),
            {"rotation": "as its format's output", "translation": "as computed"},
            "the rotation's defect",
            {"rotation": {"format": "angle_2d", "angle": 90, "unit": "deg"}, "translation": [1, 2]},
            _decode_pose,
            _encode_pose,
            rotation=True,
        ),
    ]
}


def get_transform_format(name: str) -> TransformFormat:
    try:
        return TRANSFORM_FORMATS[name]
    except (KeyError, TypeError):
        raise ConventionError(
            f"Expected `format` to be one of {', '.join(repr(n) for n in TRANSFORM_FORMATS)}, got {name!r}",
            field="format",
        ) from None


def _hub_rotation(dimension: int) -> Spec:
    """The default rotation of a pose: the rotation hub's own format."""
    return rotations.spec("quaternion" if dimension == 3 else "complex_2d")


def transform_spec(
    fmt: str | TransformSpec, conventions: Mapping[str, Any] | None = None, *, rotation: Spec | None = None
) -> TransformSpec:
    """The :class:`TransformSpec` of ``fmt``: conventions checked, a preset's filled in, then the defaults, a pose's
    rotation resolved. Checked as a rotation's conventions are (``core.spec``): one resolution for both tables.

    ``rotation`` is a pose's rotation format and conventions (a resolved :class:`core.Spec`), by default the
    hub's own (a wxyz quaternion in 3D, a complex number in 2D); other formats refuse one.
    """
    if isinstance(fmt, TransformSpec):
        return fmt
    row = get_transform_format(fmt)
    resolved = rotations.resolve_conventions(row, conventions or {})
    if not row.rotation:
        if rotation is not None:
            raise ConventionError(f"Expected no `rotation` for format {row.name!r}, got one", field="rotation")
        return TransformSpec(row, resolved, None)
    rotation = rotation if rotation is not None else _hub_rotation(row.dimension)
    if rotation.format.dimension != row.dimension:
        raise DimensionError(
            f"Expected a {row.dimension}D rotation in a {row.name!r}, got {rotation.format.name!r} "
            f"({rotation.format.dimension}D)",
            field="rotation",
        )
    return TransformSpec(row, resolved, rotation)


def decode_transforms(
    spec: TransformSpec, values: Mapping[str, Any], *, tolerance: float = DEFAULT_TOLERANCE, normalize: bool = False
) -> Decoded:
    """Validate transforms in ``spec``'s format and take them to the hub (N, 7) or (N, 4).

    ``values`` holds the row's value fields (and, for a pose, ``rotation``: the rotation's value fields).
    Within ``tolerance`` input is projected exactly; beyond it, it is refused unless ``normalize``.
    """
    row = spec.format
    names = [*(("rotation",) if row.rotation else ()), *row.field_names]
    missing = [name for name in names if name not in values]
    if missing:
        raise ShapeError(f"Expected the field `{missing[0]}` for format {row.name!r}, got none", field=missing[0])
    hub, single, defect, hint = row.decode(values, spec, tolerance, normalize)
    return Decoded(hub, row.dimension, single, defect, hint)


def transforms_to_dimension(
    hub: np.ndarray, source: int, target: int, *, tolerance: float = DEFAULT_TOLERANCE
) -> np.ndarray:
    """Move hub transforms between dimensions: 2D embeds in the xy plane; 3D to 2D must lie in it."""
    if source == target:
        return hub
    if source == 2:
        return _se3.embed(hub)
    complex_from_quaternion(hub[:, :4], tolerance=tolerance)  # refuses a tilt, naming `rotation`
    off = np.abs(hub[:, 6]) > tolerance
    if off.any():
        i = first_index(off)
        raise DimensionError(
            f"Expected a translation in the xy plane to convert to 2D (|z| <= {tolerance:g}), got z = {hub[i, 6]:.6g}",
            field="translation",
            index=i,
        )
    return _se3.project(hub)


def encode_transforms(
    hub: np.ndarray, dimension: int, spec: TransformSpec, *, single: bool = False, tolerance: float = DEFAULT_TOLERANCE
) -> EncodedTransforms:
    """Express hub transforms of ``dimension`` in ``spec``'s format; ``single`` drops the batch axis."""
    row = spec.format
    hub = transforms_to_dimension(hub, dimension, row.dimension, tolerance=tolerance)
    values, rotation = row.encode(hub, spec)
    if single:
        values = {name: value[0] for name, value in values.items()}
        if rotation is not None:
            rotation = Encoded(
                rotation.format,
                {name: value[0] for name, value in rotation.values.items()},
                rotation.conventions,
                rotation.gimbal_locked,
            )
    return EncodedTransforms(row.name, values, dict(spec.conventions), rotation)


__all__ = [
    "TRANSFORM_FORMATS",
    "decode_transforms",
    "encode_transforms",
    "get_transform_format",
    "transform_spec",
    "transforms_to_dimension",
]
