"""Every format to and from the hub, through one table.

Each format has one decoder (format -> hub) and one encoder (hub -> format),
so n formats need 2n conversions; any-to-any conversion is decode then
encode, with a 2D <-> 3D step between hubs when the dimensions differ. The
table also describes each format (fields, conventions, defaults, output
ranges) for the service's catalogue.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Callable, Mapping

import numpy as np

from ._arrays import DEFAULT_TOLERANCE, UNITS, as_batch, check_unit, from_radians, row_norms, to_radians
from ._axis_angle import (axis_angle_from_quaternion, mrp_from_quaternion, quaternion_from_axis_angle,
                          quaternion_from_mrp, quaternion_from_rotation_vector, rotation_vector_from_quaternion)
from ._errors import ConventionError, InvalidRotationError, ShapeError
from ._euler import FRAMES, SEQUENCES, check_frame, check_sequence, euler_from_quaternion, quaternion_from_euler
from ._matrix import MATRIX_CONVENTIONS, check_convention, quaternion_from_matrix
from ._planar import (angle_from_complex, complex_from_angle, complex_from_components, complex_from_matrix_2d,
                      complex_from_quaternion, complex_from_spinor, matrix_2d_from_complex, quaternion_from_complex,
                      spinor_from_complex)
from ._quaternion import (QUATERNION_ORDERS, check_order, components_from_quaternion, matrix_from_quaternion, normalize_rows,
                          quaternion_from_components)

#: A radian angle beyond this magnitude is more likely meant in degrees.
DEGREES_HINT = 2 * np.pi


@dataclass(frozen=True)
class Convention:
    """One convention of a format: its allowed values and default (None: required)."""

    values: tuple[str, ...]
    default: str | None
    description: str


@dataclass(frozen=True)
class Decoded:
    """Rotations decoded to the hub.

    Attributes
    ----------
    hub : ndarray, shape (N, 4) or (N, 2)
        Unit quaternions (w, x, y, z) in 3D, unit complex numbers in 2D.
    dimension : int
    single : bool
        The input held one rotation rather than a batch.
    defect : ndarray of shape (N,) or None
        Measured defect (norm or orthogonality) for formats that have one.
    radians_look_like_degrees : ndarray of bool, shape (N,), or None
        Radian angles above 2 pi in magnitude, probably degrees.
    """

    hub: np.ndarray
    dimension: int
    single: bool
    defect: np.ndarray | None = None
    radians_look_like_degrees: np.ndarray | None = None


@dataclass(frozen=True)
class Encoded:
    """Rotations in a target format, with every convention stated.

    ``values`` maps each value field to an array (batch axis first unless the
    input was single); ``conventions`` holds every convention of the format,
    defaults filled in; ``gimbal_locked`` flags Euler rotations whose third
    angle was set to zero.
    """

    format: str
    values: dict[str, np.ndarray]
    conventions: dict[str, str]
    gimbal_locked: np.ndarray | None = None


@dataclass(frozen=True)
class Format:
    """A row of the format table."""

    name: str
    dimension: int
    fields: dict[str, str]
    conventions: dict[str, Convention]
    output_ranges: dict[str, str]
    description: str
    #: Whether values can be off a rotation, and so be refused, or projected with ``normalize``.
    normalizable: bool
    decode: Callable[..., tuple[np.ndarray, bool, np.ndarray | None, np.ndarray | None]] = field(repr=False)
    encode: Callable[..., tuple[dict[str, np.ndarray], np.ndarray | None]] = field(repr=False)


_UNIT = Convention(UNITS, "rad", "Unit of every angle: radians or degrees.")
_MATRIX_CONVENTION = Convention(
    MATRIX_CONVENTIONS, "column_vectors",
    "column_vectors: v' = M v. row_vectors: v' = v M (the transpose).",
)


def _degrees_hint(angles: np.ndarray, unit: str) -> np.ndarray | None:
    return np.abs(angles) > DEGREES_HINT if unit == "rad" else None


# Decoders: (values, conventions, tolerance, normalize) -> (hub, single, defect, degrees hint)

def _decode_angle_2d(values, conv, tolerance, normalize):
    angle, single = as_batch(values["angle"], (), "angle")
    unit = conv["unit"]
    return complex_from_angle(to_radians(angle, unit)), single, None, _degrees_hint(angle, unit)


def _decode_complex_2d(values, conv, tolerance, normalize):
    z, defect, single = complex_from_components(values["complex"], tolerance=tolerance, normalize=normalize)
    return z, single, defect, None


def _decode_spinor_2d(values, conv, tolerance, normalize):
    s, single = as_batch(values["spinor"], (2,), "spinor")
    s, defect = normalize_rows(s, name="spinor", what="spinor", tolerance=tolerance, normalize=normalize)
    return complex_from_spinor(s), single, defect, None


def _decode_matrix_2d(values, conv, tolerance, normalize):
    z, defect, single = complex_from_matrix_2d(values["matrix"], convention=conv["convention"],
                                               tolerance=tolerance, normalize=normalize)
    return z, single, defect, None


def _decode_quaternion(values, conv, tolerance, normalize):
    q, defect, single = quaternion_from_components(values["quaternion"], order=conv["order"],
                                                   tolerance=tolerance, normalize=normalize)
    return q, single, defect, None


def _decode_matrix(values, conv, tolerance, normalize):
    q, defect, single = quaternion_from_matrix(values["matrix"], convention=conv["convention"],
                                               tolerance=tolerance, normalize=normalize)
    return q, single, defect, None


def _decode_euler(values, conv, tolerance, normalize):
    angles, single = as_batch(values["angles"], (3,), "angles")
    unit = conv["unit"]
    q = quaternion_from_euler(to_radians(angles, unit), conv["sequence"], conv["frame"])
    hint = _degrees_hint(angles, unit)
    return q, single, None, None if hint is None else hint.any(axis=1)


def _decode_axis_angle(values, conv, tolerance, normalize):
    axis, single = as_batch(values["axis"], (3,), "axis")
    angle, single_angle = as_batch(values["angle"], (), "angle")
    if single != single_angle or axis.shape[0] != angle.shape[0]:
        raise ShapeError(
            f"Expected `axis` and `angle` to hold the same number of rotations, got "
            f"{'one axis' if single else f'{axis.shape[0]} axes'} and "
            f"{'one angle' if single_angle else f'{angle.shape[0]} angles'}",
            field="angle",
        )
    axis, defect = normalize_rows(axis, name="axis", what="axis", tolerance=tolerance, normalize=normalize)
    unit = conv["unit"]
    return quaternion_from_axis_angle(axis, to_radians(angle, unit)), single, defect, _degrees_hint(angle, unit)


def _decode_rotation_vector(values, conv, tolerance, normalize):
    rotvec, single = as_batch(values["rotation_vector"], (3,), "rotation_vector")
    unit = conv["unit"]
    q, angle = quaternion_from_rotation_vector(to_radians(rotvec, unit), with_angle=True)
    overflow = ~np.isfinite(angle)
    if overflow.any():
        i = int(np.argmax(overflow))
        raise InvalidRotationError("Expected a rotation vector whose norm (the angle) fits a 64-bit float, got "
                                   "an overflow", field="rotation_vector", index=i)
    return q, single, None, _degrees_hint(angle, unit)


def _decode_mrp(values, conv, tolerance, normalize):
    mrp, single = as_batch(values["mrp"], (3,), "mrp")
    return quaternion_from_mrp(mrp), single, None, None


# Encoders: (hub, conventions) -> (values, gimbal_locked)

def _encode_angle_2d(z, conv):
    return {"angle": from_radians(angle_from_complex(z), conv["unit"])}, None


def _encode_complex_2d(z, conv):
    return {"complex": z}, None


def _encode_spinor_2d(z, conv):
    return {"spinor": spinor_from_complex(z)}, None


def _encode_matrix_2d(z, conv):
    return {"matrix": matrix_2d_from_complex(z, convention=conv["convention"])}, None


def _encode_quaternion(q, conv):
    return {"quaternion": components_from_quaternion(q, order=conv["order"])}, None


def _encode_matrix(q, conv):
    return {"matrix": matrix_from_quaternion(q, convention=conv["convention"])}, None


def _encode_euler(q, conv):
    angles, locked = euler_from_quaternion(q, conv["sequence"], conv["frame"])
    return {"angles": from_radians(angles, conv["unit"])}, locked


def _encode_axis_angle(q, conv):
    axis, angle = axis_angle_from_quaternion(q)
    return {"axis": axis, "angle": from_radians(angle, conv["unit"])}, None


def _encode_rotation_vector(q, conv):
    return {"rotation_vector": from_radians(rotation_vector_from_quaternion(q), conv["unit"])}, None


def _encode_mrp(q, conv):
    return {"mrp": mrp_from_quaternion(q)}, None


_EULER_CONVENTIONS = {
    "sequence": Convention(
        tuple(s.upper() for s in SEQUENCES), None,
        "Axes of the three turns, in order; any case, case carries no meaning. angles[i] is about sequence[i].",
    ),
    "frame": Convention(
        FRAMES, None,
        "intrinsic: about the rotating body's axes (R = Ra Rb Rc); extrinsic: about the fixed world axes "
        "(R = Rc Rb Ra).",
    ),
    "unit": _UNIT,
}

FORMATS: dict[str, Format] = {
    f.name: f
    for f in [
        Format("angle_2d", 2, {"angle": "number, or (N,) numbers"}, {"unit": _UNIT},
               {"angle": "(-180, 180] deg / (-pi, pi] rad"},
               "A counter-clockwise angle in the plane.", False, _decode_angle_2d, _encode_angle_2d),
        Format("complex_2d", 2, {"complex": "(2,) or (N, 2): [re, im] = [cos t, sin t]"}, {},
               {"complex": "unit norm"},
               "A unit complex number; multiplication composes and rotates.", True, _decode_complex_2d, _encode_complex_2d),
        Format("spinor_2d", 2, {"spinor": "(2,) or (N, 2): [cos t/2, sin t/2]"}, {},
               {"spinor": "unit norm; re > 0, or re = 0 and im > 0"},
               "The half-angle complex number s, rotating p as s p s*; s and -s are the same rotation.",
               True, _decode_spinor_2d, _encode_spinor_2d),
        Format("matrix_2d", 2, {"matrix": "(2, 2) or (N, 2, 2)"}, {"convention": _MATRIX_CONVENTION},
               {"matrix": "orthogonal, det = +1"},
               "A 2x2 rotation matrix [[c, -s], [s, c]] for column vectors.", True, _decode_matrix_2d, _encode_matrix_2d),
        Format("quaternion", 3, {"quaternion": "(4,) or (N, 4), components in `order`"},
               {"order": Convention(QUATERNION_ORDERS, "wxyz", "Component order: scalar first or scalar last.")},
               {"quaternion": "unit norm; w > 0, or w = 0 and the first non-zero of x, y, z positive"},
               "A unit Hamilton quaternion (cos t/2, sin t/2 r); q and -q are the same rotation.",
               True, _decode_quaternion, _encode_quaternion),
        Format("matrix", 3, {"matrix": "(3, 3) or (N, 3, 3)"}, {"convention": _MATRIX_CONVENTION},
               {"matrix": "orthogonal, det = +1"},
               "A 3x3 rotation matrix.", True, _decode_matrix, _encode_matrix),
        Format("euler", 3, {"angles": "(3,) or (N, 3); angles[i] is about sequence[i]"}, _EULER_CONVENTIONS,
               {"angles[0]": "(-180, 180] deg / (-pi, pi] rad", "angles[2]": "(-180, 180] deg / (-pi, pi] rad",
                "angles[1]": "[-90, 90] deg for Tait-Bryan sequences, [0, 180] deg for proper Euler ones"},
               "Three turns about coordinate axes, all 12 sequences, intrinsic or extrinsic. At gimbal lock the "
               "third angle is set to 0.", False, _decode_euler, _encode_euler),
        Format("axis_angle", 3, {"axis": "(3,) or (N, 3), unit", "angle": "number, or (N,) numbers"},
               {"unit": _UNIT}, {"angle": "[0, 180] deg / [0, pi] rad", "axis": "unit; +x for the identity"},
               "A unit axis and a right-handed angle about it.", True, _decode_axis_angle, _encode_axis_angle),
        Format("rotation_vector", 3, {"rotation_vector": "(3,) or (N, 3): axis times angle"}, {"unit": _UNIT},
               {"rotation_vector": "norm <= 180 deg / pi rad"},
               "The axis scaled by the angle.", False, _decode_rotation_vector, _encode_rotation_vector),
        Format("mrp", 3, {"mrp": "(3,) or (N, 3): axis times tan(angle/4)"}, {},
               {"mrp": "norm <= 1"},
               "Modified Rodrigues parameters.", False, _decode_mrp, _encode_mrp),
    ]
}


def get_format(name: str) -> Format:
    try:
        return FORMATS[name]
    except KeyError:
        raise ConventionError(
            f"Expected `format` to be one of {', '.join(repr(n) for n in FORMATS)}, got {name!r}", field="format"
        ) from None


def resolve_conventions(fmt: Format, conventions: Mapping[str, Any]) -> dict[str, str]:
    """Every convention of ``fmt``, from ``conventions`` or the default; checks each value.

    Cached per (format, conventions), as single-rotation calls resolve the same few over and over.
    """
    try:
        key = (fmt.name, tuple(sorted(conventions.items())))
        return dict(_resolve_cached(*key))
    except TypeError:  # unhashable values: resolve (and refuse) them directly
        return _resolve(fmt, conventions)


@lru_cache(maxsize=1024)
def _resolve_cached(name: str, items: tuple[tuple[str, Any], ...]) -> dict[str, str]:
    return _resolve(FORMATS[name], dict(items))


def _resolve(fmt: Format, conventions: Mapping[str, Any]) -> dict[str, str]:
    unknown = set(conventions) - set(fmt.conventions)
    if unknown:
        name = sorted(unknown)[0]
        raise ConventionError(f"Expected no `{name}` for format {fmt.name!r}, got {conventions[name]!r}", field=name)
    resolved = {}
    for name, convention in fmt.conventions.items():
        value = conventions.get(name, convention.default)
        if value is None:
            raise ConventionError(f"Expected `{name}` for format {fmt.name!r}, got none", field=name)
        resolved[name] = value
    if "sequence" in resolved:
        resolved["sequence"] = check_sequence(resolved["sequence"]).upper()
        check_frame(resolved["frame"])
    if "unit" in resolved:
        check_unit(resolved["unit"])
    if "order" in resolved:
        check_order(resolved["order"])
    if "convention" in resolved:
        check_convention(resolved["convention"])
    return resolved


def decode(format: str, values: Mapping[str, Any], conventions: Mapping[str, Any] | None = None, *,
           tolerance: float = DEFAULT_TOLERANCE, normalize: bool = False) -> Decoded:
    """Validate rotations given in ``format`` and take them to the hub.

    Parameters
    ----------
    format : str
        A key of :data:`FORMATS`.
    values : mapping
        The format's value fields (see ``FORMATS[format].fields``), each one
        rotation or a batch with a leading axis.
    conventions : mapping, optional
        The format's conventions; missing ones take their default, and
        required ones (Euler ``sequence`` and ``frame``) must be given.
    tolerance : float
        Accepted norm or orthogonality defect; such input is projected exactly.
    normalize : bool
        Project input beyond the tolerance instead of refusing it.
    """
    fmt = get_format(format)
    conv = resolve_conventions(fmt, conventions or {})
    missing = [name for name in fmt.fields if name not in values]
    if missing:
        raise ShapeError(f"Expected the field `{missing[0]}` for format {format!r}, got none", field=missing[0])
    hub, single, defect, hint = fmt.decode(values, conv, tolerance, normalize)
    return Decoded(hub, fmt.dimension, single, defect, hint)


def to_dimension(hub: np.ndarray, source: int, target: int, *, tolerance: float = DEFAULT_TOLERANCE) -> np.ndarray:
    """Move hub rotations between dimensions: 2D embeds as a turn about +z; 3D to 2D must be about z."""
    if source == target:
        return hub
    if source == 2:
        return quaternion_from_complex(hub)
    return complex_from_quaternion(hub, tolerance=tolerance)


def encode(hub: np.ndarray, dimension: int, format: str, conventions: Mapping[str, Any] | None = None, *,
           single: bool = False, tolerance: float = DEFAULT_TOLERANCE) -> Encoded:
    """Express hub rotations of ``dimension`` in ``format``, converting dimension if needed.

    ``single`` drops the batch axis from every value (for one rotation).
    """
    fmt = get_format(format)
    conv = resolve_conventions(fmt, conventions or {})
    hub = to_dimension(hub, dimension, fmt.dimension, tolerance=tolerance)
    values, locked = fmt.encode(hub, conv)
    if single:
        values = {name: value[0] for name, value in values.items()}
    return Encoded(fmt.name, values, conv, locked)


def convert(format: str, values: Mapping[str, Any], to: str, *, conventions: Mapping[str, Any] | None = None,
            to_conventions: Mapping[str, Any] | None = None, tolerance: float = DEFAULT_TOLERANCE,
            normalize: bool = False) -> Encoded:
    """Convert rotations from one format to another: :func:`decode` then :func:`encode`."""
    decoded = decode(format, values, conventions, tolerance=tolerance, normalize=normalize)
    return encode(decoded.hub, decoded.dimension, to, to_conventions, single=decoded.single, tolerance=tolerance)


# lerp in the keyframes' own format: raw values in radians and for column
# vectors, lerped by _interpolate.lerp_values, then decoded as usual.

def _stack(values: list[Mapping[str, Any]], name: str, trailing: tuple[int, ...]) -> np.ndarray:
    rows = [as_batch(v[name], trailing, name) for v in values]
    if any(not single for _, single in rows):
        raise ShapeError(f"Expected one rotation per keyframe, got a batch in `{name}`", field="keyframes",
                         index=next(i for i, (_, single) in enumerate(rows) if not single))
    return np.concatenate([r for r, _ in rows])


def _unit_rows(rows: np.ndarray) -> np.ndarray:
    return rows / row_norms(rows)[:, None]


def _raw_for_lerp(format: str, values: list[Mapping[str, Any]], conv: Mapping[str, str]) -> np.ndarray:
    unit = conv.get("unit", "rad")
    if format == "angle_2d":
        return to_radians(_stack(values, "angle", ()), unit)
    if format in ("matrix", "matrix_2d"):
        d = 3 if format == "matrix" else 2
        m = _stack(values, "matrix", (d, d))
        return m.transpose(0, 2, 1) if conv["convention"] == "row_vectors" else m
    if format == "euler":
        return to_radians(_stack(values, "angles", (3,)), unit)
    if format == "axis_angle":
        axis = _unit_rows(_stack(values, "axis", (3,)))
        return np.concatenate([axis, to_radians(_stack(values, "angle", ()), unit)[:, None]], axis=1)
    if format == "rotation_vector":
        return to_radians(_stack(values, "rotation_vector", (3,)), unit)
    field_name = next(iter(FORMATS[format].fields))
    width = {"quaternion": 4}.get(format, 2 if format in ("complex_2d", "spinor_2d") else 3)
    rows = _stack(values, field_name, (width,))
    if format == "quaternion" and conv["order"] == "xyzw":
        rows = rows[:, [3, 0, 1, 2]]
    return _unit_rows(rows) if format != "mrp" else rows


def lerp_keyframes(format: str, values: list[Mapping[str, Any]], conventions: Mapping[str, Any] | None, times,
                   t, *, path: str = "shortest") -> np.ndarray:
    """Lerp keyframes component-wise in their own format, as the source talk does, and return hub rotations.

    Parameters
    ----------
    format : str
        The format all keyframes share.
    values : list of mappings
        Each keyframe's value fields (one rotation each), already validated by :func:`decode`.
    conventions : mapping
        The conventions all keyframes share; angles are lerped in radians, matrices for column vectors.
    times, t : array-like
        Keyframe times (K,) and sample times (M,).

    Returns
    -------
    ndarray, shape (M, 4) or (M, 2)
        The hub rotations of the lerped values (see ``_interpolate.lerp_values`` for each format's rule).
    """
    from .interpolate import lerp_values

    fmt = get_format(format)
    conv = resolve_conventions(fmt, conventions or {})
    rows = lerp_values(format, _raw_for_lerp(format, values, conv), times, t, path=path)
    if format == "angle_2d":
        sampled = {"angle": rows}
    elif format == "axis_angle":
        sampled = {"axis": rows[:, :3], "angle": rows[:, 3]}
    elif format == "quaternion":
        return rows  # lerp_values gave nlerp on (w, x, y, z) rows
    else:
        sampled = {next(iter(fmt.fields)): rows}
    radians = {**conv, **({"unit": "rad"} if "unit" in conv else {}),
               **({"convention": "column_vectors"} if "convention" in conv else {}),
               **({"order": "wxyz"} if "order" in conv else {})}
    # lerp_values returns rotations already; normalize only absorbs rounding
    return decode(format, sampled, radians, normalize=True).hub
