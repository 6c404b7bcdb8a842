"""Every format to and from the hub, through one table.

Each format is one row of :data:`FORMATS` (see ``core._table``): its fields,
conventions, output ranges, defect, lerp rule, decoder (format -> hub) and
encoder (hub -> format). n formats need 2n conversions; any-to-any conversion
is decode then encode, with a 2D <-> 3D step between hubs when the dimensions
differ. Conventions are resolved and checked once, by :func:`spec`; the
decoders and encoders trust the :class:`Spec` they are given.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from typing import Any, cast

import numpy as np
import numpy.typing as npt

from . import _one
from ._arrays import DEFAULT_TOLERANCE, UNITS, as_batch, from_radians, row_norms, to_radians
from ._axis_angle import (
    HALF_TURN_TOLERANCE,
    axis_angle_from_quaternion,
    mrp_from_quaternion,
    quaternion_from_axis_angle,
    quaternion_from_mrp,
    quaternion_from_rotation_vector,
    rotation_vector_from_quaternion,
)
from ._errors import ConventionError, InterpolationError, InvalidRotationError, ShapeError
from ._euler import FRAMES, SEQUENCES, euler_of_spec, quaternion_of_spec
from ._frames import check_axes, frame_of, quaternions_in_frame
from ._matrix import MATRIX_CONVENTIONS, quaternion_from_matrix
from ._planar import (
    angle_from_complex,
    complex_from_angle,
    complex_from_components,
    complex_from_matrix_2d,
    complex_from_quaternion,
    complex_from_spinor,
    matrix_2d_from_complex,
    quaternion_from_complex,
    spinor_from_complex,
)
from ._presets import PRESETS
from ._quaternion import (
    QUATERNION_ORDERS,
    components_from_quaternion,
    matrix_from_quaternion,
    normalize_rows,
    quaternion_from_components,
)
from ._table import Convention, Decoded, Decoding, Encoded, Encoding, Format, LerpRule, Row, Spec, ValueField
from .interpolate._base import _check_keyframe_times, _check_path, _check_values
from .interpolate.own_format import gram_schmidt, lerp_rows, unit_axis, unit_rows

#: A radian angle beyond this magnitude is more likely meant in degrees.
DEGREES_HINT = 2 * np.pi


def _degrees_hint(angles: np.ndarray, unit: str) -> np.ndarray | None:
    return np.abs(angles) > DEGREES_HINT if unit == "rad" else None


# Decoders (core._table.Decoder): (values, spec, tolerance, normalize) -> (hub, single, defect, degrees hint)


def _decode_angle_2d(values: Mapping[str, Any], spec: Spec, tolerance: float, normalize: bool) -> Decoding:
    angle, single = as_batch(values["angle"], (), "angle")
    unit = spec["unit"]
    return complex_from_angle(to_radians(angle, unit)), single, None, _degrees_hint(angle, unit)


def _decode_complex_2d(values: Mapping[str, Any], spec: Spec, tolerance: float, normalize: bool) -> Decoding:
    z, defect, single = complex_from_components(values["complex"], tolerance=tolerance, normalize=normalize)
    return z, single, defect, None


def _decode_spinor_2d(values: Mapping[str, Any], spec: Spec, tolerance: float, normalize: bool) -> Decoding:
    s, single = as_batch(values["spinor"], (2,), "spinor")
    s, defect = normalize_rows(s, name="spinor", what="spinor", tolerance=tolerance, normalize=normalize)
    return complex_from_spinor(s), single, defect, None


def _decode_matrix_2d(values: Mapping[str, Any], spec: Spec, tolerance: float, normalize: bool) -> Decoding:
    z, defect, single = complex_from_matrix_2d(
        values["matrix"], convention=spec["convention"], tolerance=tolerance, normalize=normalize
    )
    return z, single, defect, None


def _decode_quaternion(values: Mapping[str, Any], spec: Spec, tolerance: float, normalize: bool) -> Decoding:
    one = _one.decode_quaternion(values["quaternion"], spec["order"], tolerance)
    if one is not None:
        return one
    q, defect, single = quaternion_from_components(
        values["quaternion"], order=spec["order"], tolerance=tolerance, normalize=normalize
    )
    return q, single, defect, None


def _decode_matrix(values: Mapping[str, Any], spec: Spec, tolerance: float, normalize: bool) -> Decoding:
    one = _one.decode_matrix(values["matrix"], spec["convention"], tolerance)
    if one is not None:
        return one
    q, defect, single = quaternion_from_matrix(
        values["matrix"], convention=spec["convention"], tolerance=tolerance, normalize=normalize
    )
    return q, single, defect, None


def _decode_euler(values: Mapping[str, Any], spec: Spec, tolerance: float, normalize: bool) -> Decoding:
    signs = _signs(spec)
    # the scalar path knows no signs (Unreal's): with any `-`, the array path applies them
    one = (
        None
        if signs is not None
        else _one.decode_euler(values["angles"], spec["sequence"], spec["frame"], spec["unit"])
    )
    if one is not None:
        return one
    angles, single = as_batch(values["angles"], (3,), "angles")
    unit = spec["unit"]
    radians = to_radians(angles, unit)
    q = quaternion_of_spec(radians if signs is None else radians * signs, spec["sequence"], spec["frame"])
    hint = _degrees_hint(angles, unit)
    # a reduction of (N, 3) along axis 1 is an array (N,), never numpy's scalar bool
    return q, single, None, None if hint is None else cast(np.ndarray, hint.any(axis=1))


def _decode_axis_angle(values: Mapping[str, Any], spec: Spec, tolerance: float, normalize: bool) -> Decoding:
    one = _one.decode_axis_angle(values["axis"], values["angle"], spec["unit"], tolerance)
    if one is not None:
        return one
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
    unit = spec["unit"]
    return quaternion_from_axis_angle(axis, to_radians(angle, unit)), single, defect, _degrees_hint(angle, unit)


def _decode_rotation_vector(values: Mapping[str, Any], spec: Spec, tolerance: float, normalize: bool) -> Decoding:
    one = _one.decode_rotation_vector(values["rotation_vector"], spec["unit"])
    if one is not None:
        return one
    rotvec, single = as_batch(values["rotation_vector"], (3,), "rotation_vector")
    unit = spec["unit"]
    q, angle = quaternion_from_rotation_vector(to_radians(rotvec, unit), with_angle=True)
    overflow = ~np.isfinite(angle)
    if overflow.any():
        i = int(np.argmax(overflow))
        raise InvalidRotationError(
            "Expected a rotation vector whose norm (the angle) fits a 64-bit float, got an overflow",
            field="rotation_vector",
            index=i,
        )
    return q, single, None, _degrees_hint(angle, unit)


def _decode_mrp(values: Mapping[str, Any], spec: Spec, tolerance: float, normalize: bool) -> Decoding:
    one = _one.decode_mrp(values["mrp"])
    if one is not None:
        return one
    mrp, single = as_batch(values["mrp"], (3,), "mrp")
    return quaternion_from_mrp(mrp), single, None, None


# Encoders (core._table.Encoder): (hub, spec) -> (values, gimbal_locked)


def _encode_angle_2d(z: np.ndarray, spec: Spec) -> Encoding:
    return {"angle": from_radians(angle_from_complex(z), spec["unit"])}, None


def _encode_complex_2d(z: np.ndarray, spec: Spec) -> Encoding:
    return {"complex": z}, None


def _encode_spinor_2d(z: np.ndarray, spec: Spec) -> Encoding:
    return {"spinor": spinor_from_complex(z)}, None


def _encode_matrix_2d(z: np.ndarray, spec: Spec) -> Encoding:
    return {"matrix": matrix_2d_from_complex(z, convention=spec["convention"])}, None


def _encode_quaternion(q: np.ndarray, spec: Spec) -> Encoding:
    if q.shape[0] == 1:
        return _one.encode_quaternion(q, spec["order"])
    return {"quaternion": components_from_quaternion(q, order=spec["order"])}, None


def _encode_matrix(q: np.ndarray, spec: Spec) -> Encoding:
    if q.shape[0] == 1:
        return _one.encode_matrix(q, spec["convention"])
    return {"matrix": matrix_from_quaternion(q, convention=spec["convention"])}, None


def _signs(spec: Spec) -> np.ndarray | None:
    """The Euler ``signs`` as a (3,) array of +-1, or None when all are +."""
    text = spec.get("signs", "+++")
    return None if text == "+++" else np.array([1.0 if c == "+" else -1.0 for c in text])


def _encode_euler(q: np.ndarray, spec: Spec) -> Encoding:
    signs = _signs(spec)
    if q.shape[0] == 1 and signs is None:  # as in _decode_euler: signs take the array path
        return _one.encode_euler(q, spec["sequence"], spec["frame"], spec["unit"])
    angles, locked = euler_of_spec(q, spec["sequence"], spec["frame"])
    if signs is not None:
        angles = angles * signs + 0.0  # + 0.0: a negated zero reads as 0.0
        # a negated pi is -pi: keep the outer angles in (-pi, pi]
        angles[:, [0, 2]] = np.where(angles[:, [0, 2]] == -np.pi, np.pi, angles[:, [0, 2]])
    return {"angles": from_radians(angles, spec["unit"])}, locked


def _encode_axis_angle(q: np.ndarray, spec: Spec) -> Encoding:
    one = _one.encode_axis_angle(q, spec["unit"]) if q.shape[0] == 1 else None
    if one is not None:
        return one
    axis, angle = axis_angle_from_quaternion(q)
    return {"axis": axis, "angle": from_radians(angle, spec["unit"])}, None


def _encode_rotation_vector(q: np.ndarray, spec: Spec) -> Encoding:
    if q.shape[0] == 1:
        return _one.encode_rotation_vector(q, spec["unit"])
    return {"rotation_vector": from_radians(rotation_vector_from_quaternion(q), spec["unit"])}, None


def _encode_mrp(q: np.ndarray, spec: Spec) -> Encoding:
    if q.shape[0] == 1:
        return _one.encode_mrp(q)
    return {"mrp": mrp_from_quaternion(q)}, None


# Conventions, shared by the formats that have them

_UNIT = Convention("unit", "AngleUnit", UNITS, "rad", "Unit of every angle of this rotation: radians or degrees.")
_MATRIX_CONVENTION = Convention(
    "convention",
    "MatrixConvention",
    MATRIX_CONVENTIONS,
    "column_vectors",
    "column_vectors: v' = M v. row_vectors: v' = v M, the transpose (as in the source talk).",
)
_ORDER = Convention(
    "order", "QuaternionOrder", QUATERNION_ORDERS, "wxyz", "Component order: wxyz (scalar first) or xyzw (scalar last)."
)
_SEQUENCE = Convention(
    "sequence",
    "EulerSequence",
    SEQUENCES,
    None,
    "The three axes in order, any case (case carries no meaning); angles[i] is about sequence[i]. "
    "Tait-Bryan: XYZ XZY YXZ YZX ZXY ZYX. Proper Euler: XYX XZX YXY YZY ZXZ ZYZ.",
)
_FRAME = Convention(
    "frame",
    "EulerFrame",
    FRAMES,
    None,
    "intrinsic: turns about the rotating body's axes (R = Ra Rb Rc). extrinsic: about the fixed world "
    "axes (R = Rc Rb Ra).",
)

_SIGNS = Convention(
    "signs",
    "EulerSigns",
    tuple(a + b + c for a in "+-" for b in "+-" for c in "+-"),
    None,
    "The sign of each angle's turn: with `-` at i, angles[i] turns the other way about sequence[i] (Unreal's "
    "pitch and roll). Optional: absent is +++. A `-` mirrors that angle's output range (a proper Euler middle "
    "angle in [-180, 0]); the outer angles stay in (-180, 180].",
    optional=True,
)
_AXES = Convention(
    "axes",
    "Axes",
    (),
    None,
    "The coordinate frame the rotation is in: three letters saying where +x, +y, +z point, from F/B (forward, "
    "back), L/R (left, right), U/D (up, down), or N/E/S/W (= F/R/B/L): FLU (ROS), RUF (Unity, left-handed), NED. "
    "Optional: a rotation without it is in the request's frame (see the README's Frames and presets).",
    optional=True,
    check=check_axes,
)
_PRESET = Convention(
    "preset",
    "Preset",
    tuple(PRESETS),
    None,
    "An ecosystem's frame and storage conventions (see GET /v1/formats, `presets`): it fills in `axes` and the "
    "conventions of this format that it has; fields given explicitly override it.",
    optional=True,
)

_HALF_OPEN = "(-180, 180] deg / (-pi, pi] rad"
# Within HALF_TURN_TOLERANCE of a half turn, v and -v are one rotation: the output is the exact half turn,
# its axis signed by one rule.
_HALF_TURN = f"within {HALF_TURN_TOLERANCE:g} rad of a half turn"
_FIRST_POSITIVE = f"first component beyond +-{HALF_TURN_TOLERANCE:g} positive"


# Lerp rules: the raw rows (angles in radians, matrices for column vectors, quaternions wxyz) of each format


def _raw_fields(values: Mapping[str, np.ndarray], spec: Spec) -> np.ndarray:
    """The value fields side by side, one row per keyframe, angular ones in radians."""
    unit = spec.get("unit", "rad")
    columns = [to_radians(values[f.name], unit) if f.angular else values[f.name] for f in spec.format.fields]
    rows: np.ndarray = np.concatenate([c.reshape(c.shape[0], -1) for c in columns], axis=1)
    return rows


def _raw_matrix(values: Mapping[str, np.ndarray], spec: Spec) -> np.ndarray:
    m = values["matrix"]
    return (m.transpose(0, 2, 1) if spec["convention"] == "row_vectors" else m).reshape(m.shape[0], -1)


def _raw_unit(values: Mapping[str, np.ndarray], spec: Spec) -> np.ndarray:
    rows = _raw_fields(values, spec)
    unit: np.ndarray = rows / row_norms(rows)[:, None]
    return unit


def _raw_quaternion(values: Mapping[str, np.ndarray], spec: Spec) -> np.ndarray:
    rows = _raw_unit(values, spec)
    return rows[:, [3, 0, 1, 2]] if spec["order"] == "xyzw" else rows


def _raw_axis_angle(values: Mapping[str, np.ndarray], spec: Spec) -> np.ndarray:
    rows = _raw_fields(values, spec)
    rows[:, :3] /= row_norms(rows[:, :3])[:, None]
    return rows


FORMATS: dict[str, Format] = {
    f.name: f
    for f in [
        Format(
            "angle_2d",
            "Angle2D",
            2,
            "A 2D rotation by a counter-clockwise angle.",
            (ValueField("angle", (), "number, or (N,) numbers", angular=True, wraps=True),),
            (_UNIT, _PRESET),
            {"angle": _HALF_OPEN},
            None,
            LerpRule(raw={"unit": "rad"}),
            {"angle": 30, "unit": "deg"},
            _decode_angle_2d,
            _encode_angle_2d,
        ),
        Format(
            "complex_2d",
            "Complex2D",
            2,
            "A 2D rotation as the unit complex number [cos t, sin t]; multiplication composes and rotates.",
            (ValueField("complex", (2,), "(2,) or (N, 2): [re, im] = [cos t, sin t]"),),
            (_PRESET,),
            {"complex": "unit norm"},
            "| |z| - 1 |",
            LerpRule(before=_raw_unit, hub=2),
            {"complex": [0.8660254037844387, 0.5]},
            _decode_complex_2d,
            _encode_complex_2d,
        ),
        Format(
            "spinor_2d",
            "Spinor2D",
            2,
            "A 2D rotation as the half-angle complex number s = [cos t/2, sin t/2], rotating p as s p s*; s and -s "
            "are the same rotation.",
            (ValueField("spinor", (2,), "(2,) or (N, 2): [cos t/2, sin t/2]"),),
            (_PRESET,),
            {"spinor": "unit norm; re > 0, or re = 0 and im > 0"},
            "| |s| - 1 |",
            LerpRule(before=_raw_unit, project=unit_rows, double_cover=True),
            {"spinor": [0.9659258262890683, 0.25881904510252074]},
            _decode_spinor_2d,
            _encode_spinor_2d,
        ),
        Format(
            "matrix_2d",
            "Matrix2D",
            2,
            "A 2x2 rotation matrix as a list of rows: [[c, -s], [s, c]] for column vectors.",
            (ValueField("matrix", (2, 2), "(2, 2) or (N, 2, 2)"),),
            (_MATRIX_CONVENTION, _PRESET),
            {"matrix": "orthogonal, det = +1"},
            "|M^T M - I|",
            LerpRule(before=_raw_matrix, project=gram_schmidt, raw={"convention": "column_vectors"}),
            {"matrix": [[0.8660254037844387, -0.5], [0.5, 0.8660254037844387]], "convention": "column_vectors"},
            _decode_matrix_2d,
            _encode_matrix_2d,
        ),
        Format(
            "quaternion",
            "Quaternion",
            3,
            "A unit Hamilton quaternion (cos t/2, sin t/2 axis), components in `order`; "
            "q and -q are the same rotation.",
            (ValueField("quaternion", (4,), "(4,) or (N, 4), components in `order`"),),
            (_ORDER, _AXES, _PRESET),
            {"quaternion": "unit norm; w > 0, or w = 0 and the first non-zero of x, y, z positive"},
            "| |q| - 1 |",
            LerpRule(before=_raw_quaternion, hub=3, double_cover=True),
            {"quaternion": [0.7071067811865476, 0, 0, 0.7071067811865476], "order": "wxyz"},
            _decode_quaternion,
            _encode_quaternion,
        ),
        Format(
            "matrix",
            "Matrix",
            3,
            "A 3x3 rotation matrix as a list of rows (orthogonal, det = +1).",
            (ValueField("matrix", (3, 3), "(3, 3) or (N, 3, 3)"),),
            (_MATRIX_CONVENTION, _AXES, _PRESET),
            {"matrix": "orthogonal, det = +1"},
            "|M^T M - I|",
            LerpRule(before=_raw_matrix, project=gram_schmidt, raw={"convention": "column_vectors"}),
            {"matrix": [[0, -1, 0], [1, 0, 0], [0, 0, 1]], "convention": "column_vectors"},
            _decode_matrix,
            _encode_matrix,
        ),
        Format(
            "euler",
            "Euler",
            3,
            "Euler angles: three turns about coordinate axes, angles[i] about sequence[i], applied first to last; all "
            "12 sequences, intrinsic or extrinsic. At gimbal lock angles[2] is set to 0 and a `gimbal_lock` warning "
            "says so.",
            (
                ValueField(
                    "angles",
                    (3,),
                    "(3,) or (N, 3); angles[i] is about sequence[i]",
                    angular=True,
                    wraps=True,
                    unwrap=(0, 2),
                ),
            ),
            (_SEQUENCE, _FRAME, _UNIT, _SIGNS, _AXES, _PRESET),
            {
                "angles[0]": _HALF_OPEN,
                "angles[2]": _HALF_OPEN,
                "angles[1]": "[-90, 90] deg for Tait-Bryan sequences, [0, 180] deg for proper Euler ones",
            },
            None,
            LerpRule(raw={"unit": "rad"}),
            {"angles": [90, 0, 0], "sequence": "ZYX", "frame": "intrinsic", "unit": "deg"},
            _decode_euler,
            _encode_euler,
        ),
        Format(
            "axis_angle",
            "AxisAngle",
            3,
            "A unit axis and a right-handed angle about it.",
            (
                ValueField("axis", (3,), "(3,) or (N, 3), unit"),
                ValueField("angle", (), "number, or (N,) numbers", angular=True, wraps=True),
            ),
            (_UNIT, _AXES, _PRESET),
            {
                "angle": f"[0, 180] deg / [0, pi] rad; {_HALF_TURN}, exactly 180 deg / pi rad",
                "axis": f"unit; +x for the identity; at 180 deg its {_FIRST_POSITIVE}",
            },
            "| |axis| - 1 |",
            LerpRule(before=_raw_axis_angle, project=unit_axis, raw={"unit": "rad"}),
            {"axis": [0, 0, 1], "angle": 90, "unit": "deg"},
            _decode_axis_angle,
            _encode_axis_angle,
        ),
        Format(
            "rotation_vector",
            "RotationVector",
            3,
            "The unit axis times the angle.",
            (ValueField("rotation_vector", (3,), "(3,) or (N, 3): axis times angle", angular=True),),
            (_UNIT, _AXES, _PRESET),
            {
                "rotation_vector": f"norm <= 180 deg / pi rad; {_HALF_TURN}, norm exactly 180 deg / pi rad and the "
                f"direction's {_FIRST_POSITIVE} (the norm of the rounded components can pass it by a few ulps)"
            },
            None,
            LerpRule(raw={"unit": "rad"}),
            {"rotation_vector": [0, 0, 1.5707963267948966], "unit": "rad"},
            _decode_rotation_vector,
            _encode_rotation_vector,
        ),
        Format(
            "mrp",
            "Mrp",
            3,
            "Modified Rodrigues parameters: the unit axis times tan(angle/4).",
            (ValueField("mrp", (3,), "(3,) or (N, 3): axis times tan(angle/4)"),),
            (_AXES, _PRESET),
            {
                "mrp": f"norm <= 1; {_HALF_TURN}, norm 1 and the {_FIRST_POSITIVE} (the rounded components' norm can "
                "pass 1 by an ulp)"
            },
            None,
            LerpRule(),
            {"mrp": [0, 0, 0.41421356237309503]},
            _decode_mrp,
            _encode_mrp,
        ),
    ]
}


def get_format(name: str) -> Format:
    try:
        return FORMATS[name]
    except (KeyError, TypeError):
        raise ConventionError(
            f"Expected `format` to be one of {', '.join(repr(n) for n in FORMATS)}, got {name!r}", field="format"
        ) from None


def spec(fmt: str | Spec, conventions: Mapping[str, Any] | None = None) -> Spec:
    """The :class:`Spec` of ``fmt`` with ``conventions``: every convention checked, defaults filled in.

    This is the one check of conventions; a Spec passes through as it is.
    Euler sequences take any case and come out upper case. Cached, as
    single-rotation calls resolve the same few over and over.
    """
    if isinstance(fmt, Spec):
        if conventions:
            raise ConventionError(
                f"Expected no conventions beside a resolved spec, got {dict(conventions)!r}",
                field=next(iter(conventions)),
            )
        return fmt
    try:
        return _spec_cached(fmt, tuple(sorted((conventions or {}).items())))
    except TypeError:  # unhashable values: resolve (and refuse) them directly
        return _resolve(get_format(fmt), conventions or {})


@lru_cache(maxsize=1024)
def _spec_cached(name: str, items: tuple[tuple[str, Any], ...]) -> Spec:
    return _resolve(get_format(name), dict(items))


def _resolve(fmt: Format, conventions: Mapping[str, Any]) -> Spec:
    return Spec(fmt, resolve_conventions(fmt, conventions))


def resolve_conventions(fmt: Row, conventions: Mapping[str, Any]) -> dict[str, str]:
    """``conventions`` of the row ``fmt`` checked, its preset's filled in, then the defaults, in the row's order.

    Any row with ``name``, ``conventions`` and ``convention(name)`` (a rotation format, or a transform format
    of ``core.rigid``): one resolution for both tables. Optional conventions not given are left out.
    """
    known = {c.name for c in fmt.conventions}
    unknown = sorted(set(conventions) - known)
    if unknown:
        name = unknown[0]
        raise ConventionError(f"Expected no `{name}` for format {fmt.name!r}, got {conventions[name]!r}", field=name)
    conventions = {**_preset_conventions(fmt, conventions.get("preset")), **conventions}
    resolved = {}
    for c in fmt.conventions:
        value = conventions.get(c.name, c.default)
        if value is None:
            if c.optional:
                continue
            raise ConventionError(f"Expected `{c.name}` for format {fmt.name!r}, got none", field=c.name)
        resolved[c.name] = _checked(c, value)
    return resolved


def _checked(c: Convention, value: Any) -> str:
    """The canonical value of convention ``c`` (Euler sequences upper case), or a ConventionError."""
    if c.check is not None:
        return c.check(value)
    canonical = value.upper() if c.kind == "EulerSequence" and isinstance(value, str) else value
    if canonical not in c.values:
        raise ConventionError(
            f"Expected `{c.name}` to be one of {', '.join(map(repr, c.values))}, got {value!r}", field=c.name
        )
    return str(canonical)


def _preset_conventions(fmt: Row, name: Any) -> dict[str, str]:
    """The conventions of ``fmt`` that the preset ``name`` fills in (none without a preset)."""
    if name is None:
        return {}
    preset = PRESETS.get(name) if isinstance(name, str) else None
    if preset is None:
        raise ConventionError(
            f"Expected `preset` to be one of {', '.join(map(repr, PRESETS))}, got {name!r}", field="preset"
        )
    return {key: value for key, value in preset.conventions.items() if fmt.convention(key) is not None}


def with_axes(resolved: Spec, axes: str | None) -> Spec:
    """``resolved`` in the frame ``axes`` when it states none and its format has one; else as it is."""
    if axes is None or "axes" in resolved.conventions or resolved.format.convention("axes") is None:
        return resolved
    return spec(resolved.format.name, {**resolved.conventions, "axes": axes})


def change_frame(hub: np.ndarray, dimension: int, source: str | None, target: str | None) -> np.ndarray:
    """Hub rotations given in the frame ``source``, as rotations in ``target`` (see ``core._frames``).

    Unchanged when either frame is unstated (None), the frames share a basis, or the rotations are 2D (about
    +z in any frame; 2D formats have no frame).
    """
    if source is None or target is None or dimension != 3:
        return hub
    a, b = frame_of(source), frame_of(target)
    if np.array_equal(a.basis, b.basis):
        return hub
    return quaternions_in_frame(hub, a, b)


def decode(
    fmt: str | Spec,
    values: Mapping[str, Any],
    conventions: Mapping[str, Any] | None = None,
    *,
    tolerance: float = DEFAULT_TOLERANCE,
    normalize: bool = False,
) -> Decoded:
    """Validate rotations given in ``fmt`` and take them to the hub.

    Parameters
    ----------
    fmt : str or Spec
        A key of :data:`FORMATS` (with ``conventions``), or a resolved :class:`Spec`.
    values : mapping
        The format's value fields (see ``FORMATS[fmt].fields``), each one
        rotation or a batch with a leading axis.
    conventions : mapping, optional
        The format's conventions; missing ones take their default, and
        required ones (Euler ``sequence`` and ``frame``) must be given.
    tolerance : float
        Accepted norm or orthogonality defect; such input is projected exactly.
    normalize : bool
        Project input beyond the tolerance instead of refusing it.
    """
    resolved = spec(fmt, conventions)
    row = resolved.format
    missing = [f.name for f in row.fields if f.name not in values]
    if missing:
        raise ShapeError(f"Expected the field `{missing[0]}` for format {row.name!r}, got none", field=missing[0])
    hub, single, defect, hint = row.decode(values, resolved, tolerance, normalize)
    return Decoded(hub, row.dimension, single, defect, hint)


def to_dimension(hub: np.ndarray, source: int, target: int, *, tolerance: float = DEFAULT_TOLERANCE) -> np.ndarray:
    """Move hub rotations between dimensions: 2D embeds as a turn about +z; 3D to 2D must be about z."""
    if source == target:
        return hub
    if source == 2:
        return quaternion_from_complex(hub)
    return complex_from_quaternion(hub, tolerance=tolerance)


def encode(
    hub: np.ndarray,
    dimension: int,
    fmt: str | Spec,
    conventions: Mapping[str, Any] | None = None,
    *,
    single: bool = False,
    tolerance: float = DEFAULT_TOLERANCE,
    continuous: bool = False,
) -> Encoded:
    """Express hub rotations of ``dimension`` in ``fmt`` (a format name with ``conventions``, or a :class:`Spec`).

    The dimension is converted if needed; ``single`` drops the batch axis from every value (for one rotation).
    ``continuous`` unwraps the angles the row marks (``ValueField.unwrap``: Euler's outer angles) along the
    batch, so that consecutive rows never differ by more than a half turn: the same rotations, outside the
    output ranges. Formats with nothing to unwrap ignore it.
    """
    resolved = spec(fmt, conventions)
    row = resolved.format
    hub = to_dimension(hub, dimension, row.dimension, tolerance=tolerance)
    values, locked = row.encode(hub, resolved)
    unwrapped = continuous and row.continuous
    if unwrapped:
        values = _unwrapped(row, values, resolved.get("unit", "rad"))
    if single:
        values = {name: value[0] for name, value in values.items()}
    return Encoded(row.name, values, dict(resolved.conventions), locked, unwrapped)


def _unwrapped(row: Format, values: dict[str, np.ndarray], unit: str) -> dict[str, np.ndarray]:
    """``values`` with the components each field marks unwrapped along the batch (period a full turn in ``unit``)."""
    period = 2 * np.pi if unit == "rad" else 360.0
    out = dict(values)
    for f in row.fields:
        if f.unwrap:
            flat = values[f.name].reshape(values[f.name].shape[0], -1).copy()
            columns = list(f.unwrap)
            flat[:, columns] = np.unwrap(flat[:, columns], axis=0, period=period)
            out[f.name] = flat.reshape(values[f.name].shape)
    return out


def convert(
    fmt: str | Spec,
    values: Mapping[str, Any],
    to: str | Spec,
    *,
    conventions: Mapping[str, Any] | None = None,
    to_conventions: Mapping[str, Any] | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
    normalize: bool = False,
) -> Encoded:
    """Convert rotations from one format to another: :func:`decode` then :func:`encode`."""
    decoded = decode(fmt, values, conventions, tolerance=tolerance, normalize=normalize)
    return encode(decoded.hub, decoded.dimension, to, to_conventions, single=decoded.single, tolerance=tolerance)


# lerp in the keyframes' own format: raw rows by the row's LerpRule, lerped, then decoded as usual.


def _stack(values: list[Mapping[str, Any]], field: ValueField) -> np.ndarray:
    rows = [as_batch(v[field.name], field.shape, field.name) for v in values]
    if any(not single for _, single in rows):
        raise ShapeError(
            f"Expected one rotation per keyframe, got a batch in `{field.name}`",
            field="keyframes",
            index=next(i for i, (_, single) in enumerate(rows) if not single),
        )
    return np.concatenate([r for r, _ in rows])


def _split(fmt: Format, rows: np.ndarray) -> dict[str, np.ndarray]:
    """Raw rows (M, width) back into the value fields, each (M, *shape)."""
    out, start = {}, 0
    for f in fmt.fields:
        out[f.name] = rows[:, start : start + f.width].reshape(rows.shape[0], *f.shape)
        start += f.width
    return out


def lerp_keyframes(
    fmt: str | Spec,
    values: list[Mapping[str, Any]],
    conventions: Mapping[str, Any] | None,
    times: npt.ArrayLike,
    t: npt.ArrayLike,
    *,
    path: str = "shortest",
) -> np.ndarray:
    """Lerp keyframes component-wise in their own format, as the source talk does, and return hub rotations.

    Parameters
    ----------
    fmt : str or Spec
        The format all keyframes share (with ``conventions``, or a resolved :class:`Spec`).
    values : list of mappings
        Each keyframe's value fields (one rotation each), already validated by :func:`decode`.
    conventions : mapping or None
        The conventions all keyframes share; the row's :class:`LerpRule` says how the values become raw rows.
    times, t : array-like
        Keyframe times (K,) and sample times (M,).

    Returns
    -------
    ndarray, shape (M, 4) or (M, 2)
        The hub rotations of the lerped values.
    """
    resolved = spec(fmt, conventions)
    row, rule = resolved.format, resolved.format.lerp
    stacked = {f.name: _stack(values, f) for f in row.fields}
    rows = lerp_rows(
        rule,
        (rule.before or _raw_fields)(stacked, resolved),
        _angle_columns(row),
        times,
        t,
        path=path,
        what=f"{row.name} values",
    )
    if rule.hub is not None:
        return rows  # the raw rows are the hub: lerp_rows gave nlerp
    canonical = spec(row.name, {**resolved.conventions, **rule.raw})
    # lerp_rows returns rotations already; normalize only absorbs rounding
    return decode(canonical, _split(row, rows), normalize=True).hub


def _angle_columns(fmt: Format) -> np.ndarray:
    return np.concatenate([np.full(f.width, f.wraps) for f in fmt.fields])


def raw_shape(fmt: Format) -> tuple[int, ...]:
    """The shape of one raw lerp value: the field's own shape for one field, else the fields side by side."""
    return fmt.fields[0].shape if len(fmt.fields) == 1 else (sum(f.width for f in fmt.fields),)


def lerp_values(
    format_name: str, values: npt.ArrayLike, times: npt.ArrayLike, t: npt.ArrayLike, *, path: str = "shortest"
) -> np.ndarray:
    """Lerp raw values of a format (the rows its :class:`LerpRule` works on) and project them to rotations.

    ``values`` (K, *raw_shape): angles in radians, matrices for column vectors, quaternions (w, x, y, z),
    ``axis_angle`` as (x, y, z, angle). Returns the lerped raw values (M, *raw_shape), each a rotation; see
    ``core.interpolate.own_format`` for the rules.
    """
    fmt = FORMATS.get(format_name) if isinstance(format_name, str) else None
    if fmt is None:
        raise InterpolationError(
            f"Expected a format to lerp, one of {', '.join(map(repr, FORMATS))}, got {format_name!r}", field="format"
        )
    shape = raw_shape(fmt)
    _check_path(path)
    array = _check_values(values, shape, _check_keyframe_times(times).shape[0], f"{fmt.name} values")
    rows = lerp_rows(
        fmt.lerp, array.reshape(array.shape[0], -1), _angle_columns(fmt), times, t, path=path, what=f"{fmt.name} values"
    )
    return rows.reshape(rows.shape[0], *shape)


__all__ = [
    "DEGREES_HINT",
    "FORMATS",
    "PRESETS",
    "Convention",
    "Decoded",
    "Encoded",
    "Format",
    "LerpRule",
    "Spec",
    "ValueField",
    "convert",
    "decode",
    "encode",
    "get_format",
    "lerp_keyframes",
    "lerp_values",
    "raw_shape",
    "spec",
    "to_dimension",
    "change_frame",
    "with_axes",
]
