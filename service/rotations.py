"""Glue between the API models and the core: model to array, core errors to problems, array to JSON.

Routes call these so they stay thin. Nothing here does rotation math.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

import core
from service.problems import ProblemError, invalid_problem, rotation_problem
from service.settings import Settings

if TYPE_CHECKING:
    from service.models import Rotation, Target, Vectors

#: Warnings listed one by one per code; beyond this a single `more_warnings` entry counts the rest.
MAX_WARNINGS_PER_CODE = 20

Loc = Sequence[str | int]


def locate(
    loc: Loc, error: core.RotationError, *, single: bool = False, rename: dict[str, str] | None = None
) -> list[str | int]:
    """Where in the request a core error lies: ``loc``, then the error's field (renamed to the request field
    that carried it) and its batch index (none for a ``single`` input)."""
    where = [*loc]
    field = (rename or {}).get(error.field, error.field) if error.field else None
    # "rotation" names the whole input, which a nested loc already ends with
    if field and field != (where[-1] if where else None) and not (field == "rotation" and len(where) > 1):
        where.append(field)
    if error.index is not None and not single:
        where.append(error.index)
    return where


def working_axes(target: Target | None, *rotations: Target) -> str | None:
    """The frame a request works and replies in: the target's ``axes``, else the first input's that states one.

    An object without a frame is taken to be in this frame (nothing converts it); only stated frames that
    differ are converted (``core.change_frame``). None: no object states a frame.
    """
    for model in (target, *rotations):
        axes = model.spec().get("axes") if model is not None else None
        if axes is not None:
            return axes
    return None


def decode(rotation: Rotation, loc: Loc, settings: Settings, axes: str | None = None) -> core.Decoded:
    """Validate a rotation model with the core and take it to its hub, in the frame ``axes`` if both state one;
    errors name the field at ``loc``."""
    try:
        spec = rotation.spec()
        decoded = core.decode(spec, rotation.values(), tolerance=settings.tolerance, normalize=rotation.normalize)
    except core.RotationError as error:
        raise rotation_problem(error, locate(loc, error, single=not rotation.is_batch())) from None
    if rotation.unwraps() and decoded.radians_look_like_degrees is not None:
        # a reply's continuous angles, sent back: beyond 2 pi by design, not degrees in `unit: rad`
        decoded = replace(decoded, radians_look_like_degrees=None)
    hub = core.change_frame(decoded.hub, decoded.dimension, spec.get("axes"), axes)
    return decoded if hub is decoded.hub else replace(decoded, hub=hub)


#: A list of at least this many rotation objects decodes its one-rotation members a group at a time.
GROUP_DECODE_MIN = 16


def decode_members(
    rotations: Sequence[Rotation], where: Callable[[int], list[str | int]], settings: Settings, axes: str | None
) -> list[core.Decoded]:
    """``decode`` of each rotation object of a list (``where(i)`` locates member ``i``). In a long list the
    one-rotation members that share a format, conventions and ``normalize`` are decoded as one batch, and each
    gets its row: 400,000 members had taken 400,000 decodes. Errors and warnings name the member as before."""
    if len(rotations) < GROUP_DECODE_MIN:
        return [decode(r, where(i), settings, axes) for i, r in enumerate(rotations)]
    decoded: list[core.Decoded | None] = [None] * len(rotations)
    singles = []
    for i, rotation in enumerate(rotations):
        if rotation.is_batch():
            decoded[i] = decode(rotation, where(i), settings, axes)
        else:
            singles.append(i)
    for members, group in _decode_groups(rotations, singles, where, settings, axes):
        for k, i in enumerate(members):
            decoded[i] = replace(
                group,
                hub=group.hub[k : k + 1],
                single=True,
                defect=None if group.defect is None else group.defect[k : k + 1],
                radians_look_like_degrees=None
                if group.radians_look_like_degrees is None
                else group.radians_look_like_degrees[k : k + 1],
            )
    return [d for d in decoded if d is not None]


def vectors(value: Vectors, dimension: int, loc: Loc) -> tuple[np.ndarray, bool]:
    try:
        return core.check_vectors(value, dimension, name=str(loc[-1]))
    except core.RotationError as error:
        raise rotation_problem(error, locate(loc, error, single=True)) from None


def stated_axes(model: Target, loc: Loc) -> str:
    """The frame ``model`` states (its ``axes``, or its preset's); a 422 at ``loc`` when it states none."""
    axes = model.spec().get("axes")
    if axes is None:
        what = "3D format" if model.row.convention("axes") is not None else "3D format (this 2D one has no frame)"
        raise invalid_problem(
            [*loc, "axes"], f"Expected `axes` or a `preset` stating the frame, with a {what}, got neither"
        )
    return axes


def vectors_in_frame(value: Vectors, source: str, target: str, loc: Loc) -> np.ndarray:
    """3D vectors or points (one, or a batch) given in ``source``, in ``target``; the shape of ``value``."""
    array, single = vectors(value, 3, loc)
    moved = core.vectors_in_frame(array, core.frame_of(source), core.frame_of(target))
    return moved[0] if single else moved


def spec_of(model: Target, axes: str | None = None) -> core.Spec:
    """The resolved format and conventions of a rotation or target model, in the frame ``axes`` if it states
    none (a target without a frame keeps the request's)."""
    return core.with_axes(model.spec(), axes)


def encode(
    hub: np.ndarray,
    dimension: int,
    spec: core.Spec,
    *,
    single: bool,
    loc: Loc,
    settings: Settings,
    continuous: bool = False,
    row: str | None = None,
) -> core.Encoded:
    """``hub`` in ``spec``; a row that has no form there is a problem at ``loc`` and the row's index, or, with
    ``row`` (the rows are results, such as samples, which no place in the request holds), at ``loc`` alone, its
    message naming the row: "at sample 3"."""
    try:
        return core.encode(hub, dimension, spec, single=single, tolerance=settings.tolerance, continuous=continuous)
    except core.RotationError as error:
        raise encoding_problem(error, loc, single=single, row=row) from None


def encoding_problem(error: core.RotationError, loc: Loc, *, single: bool, row: str | None) -> ProblemError:
    """The problem of a row that has no form in the target (``encode``): at ``loc`` and the row's index, or with
    ``row`` at ``loc`` alone, the message naming the row."""
    if row is None or error.index is None or single:
        return rotation_problem(error, locate(loc, error, single=single))
    named = type(error)(f"{error.message} at {row} {error.index}", field=error.field)
    return rotation_problem(named, locate(loc, named, single=True))


def finite(values: np.ndarray, loc: Loc) -> np.ndarray:
    """Refuse a result that overflowed (finite inputs near the float limit): JSON would carry null."""
    if not np.isfinite(values).all():
        raise invalid_problem(loc, "Expected values whose result fits a 64-bit float, got an overflow")
    return values


def rotation_json(encoded: core.Encoded, loc: Loc = ("body",)) -> dict[str, Any]:
    """A rotation object with every convention explicit, values as contiguous arrays for orjson.

    ``loc`` names the input blamed if a value overflowed.
    """
    body: dict[str, Any] = {"format": encoded.format}
    for name, value in encoded.values.items():
        finite(np.asarray(value), loc)
        body[name] = np.ascontiguousarray(value) if isinstance(value, np.ndarray) and value.ndim else float(value)
    body.update(encoded.conventions)
    if encoded.continuous:
        body["continuous"] = True
    return body


def _listed(code: str, indices: np.ndarray, single: bool, message: Callable[[int], str]) -> list[dict[str, Any]]:
    """Warnings of ``code`` at ``indices``: the first ``MAX_WARNINGS_PER_CODE`` built, the rest counted."""
    if single:
        return [{"code": code, "index": None, "message": message(0)}] if indices.size else []
    shown = [{"code": code, "index": int(i), "message": message(int(i))} for i in indices[:MAX_WARNINGS_PER_CODE]]
    if indices.size > MAX_WARNINGS_PER_CODE:
        shown.append(_more(code, indices.size - MAX_WARNINGS_PER_CODE))
    return shown


def _more(code: str, rest: int) -> dict[str, Any]:
    # "_of" and "_rest" let cap_warnings add up the counts; rotation_response drops them.
    return {
        "code": "more_warnings",
        "index": None,
        "message": f"{rest} more `{code}` warnings are not listed",
        "_of": code,
        "_rest": rest,
    }


def cap_warnings(warnings: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """At most ``MAX_WARNINGS_PER_CODE`` warnings of each code across every input, and one count of the rest."""
    shown: list[dict[str, Any]] = []
    listed: dict[str, int] = {}
    rest: dict[str, int] = {}
    for warning in warnings:
        code = warning["code"]
        if code == "more_warnings":
            rest[warning["_of"]] = rest.get(warning["_of"], 0) + warning["_rest"]
        elif listed.get(code, 0) < MAX_WARNINGS_PER_CODE:
            listed[code] = listed.get(code, 0) + 1
            shown.append(warning)
        else:
            rest[code] = rest.get(code, 0) + 1
    for code, count in rest.items():
        more = _more(code, count)
        del more["_of"], more["_rest"]
        shown.append(more)
    return shown


def input_warnings(
    decoded: core.Decoded, format_name: str, settings: Settings, what: str = "rotation"
) -> list[dict[str, Any]]:
    """`normalized` and `angle_looks_like_degrees` warnings for one decoded input."""
    return _input_warnings(
        decoded.defect,
        decoded.radians_look_like_degrees,
        decoded.single,
        settings,
        lambda i: what,
        lambda i: format_name,
    )


def _input_warnings(
    defect: np.ndarray | None,
    degrees: np.ndarray | None,
    single: bool,
    settings: Settings,
    what: Callable[[int], str],
    format_of: Callable[[int], str],
) -> list[dict[str, Any]]:
    """The input warnings at each index: ``what(i)`` names the input, ``format_of(i)`` its format."""
    found: list[dict[str, Any]] = []
    if defect is not None and (beyond := defect > settings.tolerance).any():
        found += _listed(
            "normalized",
            np.flatnonzero(beyond),
            single,
            lambda i: (
                f"The {what(i)} was normalized: {core.FORMATS[format_of(i)].defect or 'its defect'} = "
                f"{defect[i]:.6g} exceeded the tolerance {settings.tolerance:g}"
            ),
        )
    if degrees is not None and degrees.any():
        found += _listed(
            "angle_looks_like_degrees",
            np.flatnonzero(degrees),
            single,
            lambda i: f"The {what(i)} has an angle above 2 pi in `unit: rad`; if it is in degrees, send `unit: deg`",
        )
    return found


def output_warnings(encoded: core.Encoded, single: bool) -> list[dict[str, Any]]:
    if encoded.gimbal_locked is None or not encoded.gimbal_locked.any():
        return []
    locked = np.flatnonzero(encoded.gimbal_locked)
    sequence = encoded.conventions.get("sequence", "")
    proper = sequence[0] == sequence[2] if sequence else False
    middle = "0 or 180 degrees" if proper else "+-90 degrees"
    return _listed(
        "gimbal_lock",
        locked,
        single,
        lambda i: (
            f"Gimbal lock: the middle angle is {middle}, so only the sum or difference of angles[0] and angles[2] "
            f"is defined; angles[2] (about {sequence[2] if sequence else '?'}) was set to 0"
        ),
    )


def rotation_response(
    encoded: core.Encoded, single: bool, warnings: list[dict[str, Any]], loc: Loc = ("body",)
) -> dict[str, Any]:
    return {
        "rotation": rotation_json(encoded, loc),
        "warnings": cap_warnings(warnings + output_warnings(encoded, single)),
    }


@dataclass(frozen=True)
class Keyframes:
    """Keyframe rotations decoded to their hub, (K, 4) or (K, 2), and their input warnings."""

    hub: np.ndarray
    dimension: int
    warnings: list[dict[str, Any]]


def _decode_groups(
    rotations: Sequence[Rotation],
    indices: Iterable[int],
    where: Callable[[int], list[str | int]],
    settings: Settings,
    axes: str | None,
) -> list[tuple[list[int], core.Decoded]]:
    """The one-rotation objects at ``indices``, decoded as one batch per format, conventions and ``normalize``
    (in the frame ``axes``): each group's indices and its rows. An error names its object (``where(i)``)."""
    groups: dict[tuple[core.Spec, bool], list[int]] = {}
    for i in indices:
        groups.setdefault((rotations[i].spec(), rotations[i].normalize), []).append(i)
    parts: list[tuple[list[int], core.Decoded]] = []
    for (spec, normalize), members in groups.items():
        values = {f.name: [getattr(rotations[i], f.name) for i in members] for f in spec.format.fields}
        try:
            decoded = core.decode(spec, values, tolerance=settings.tolerance, normalize=normalize)
        except core.RotationError as error:
            i = members[error.index] if error.index is not None else members[0]
            raise rotation_problem(error, locate(where(i), error, single=True)) from None
        hub = core.change_frame(decoded.hub, decoded.dimension, spec.get("axes"), axes)
        parts.append((members, replace(decoded, hub=hub)))
    return parts


def check_keyframe_times(times: np.ndarray, keyframes: bool) -> None:
    """Refuse keyframe times whose span overflows a double (such as -1.7e308 to 1.7e308): no sample fits between."""
    with np.errstate(over="ignore", invalid="ignore"):
        span = times - times[0]
    if keyframes and not np.isfinite(span).all():
        i = int(np.argmin(np.isfinite(span)))
        message = (
            f"Expected keyframe times whose span fits a 64-bit float, got {times[0]:g} to {times[i]:g}: "
            "shift or scale the times"
        )
        raise invalid_problem(["body", "keyframes", i, "time"], message, interpolation=True)


def decode_keyframes(
    rotations: Sequence[Rotation],
    where: Callable[[int], list[str | int]],
    settings: Settings,
    axes: str | None = None,
) -> Keyframes:
    """Decode one rotation per keyframe, as one batch per format and conventions, into one hub array, in the
    frame ``axes`` (keyframes that state another are converted).

    ``where(i)`` locates keyframe ``i`` in the request. Errors and warnings name the keyframe.
    """
    for i, rotation in enumerate(rotations):
        if rotation.is_batch():
            raise invalid_problem(
                where(i), f"Expected one rotation per keyframe, got a batch of {rotation.count()}", interpolation=True
            )
    count = len(rotations)
    parts = _decode_groups(rotations, range(count), where, settings, axes)
    dimension = core.FORMATS[rotations[0].format].dimension
    other = [i for members, d in parts if d.dimension != dimension for i in members]
    if other:
        i = min(other)
        raise invalid_problem(
            where(i),
            f"Expected every keyframe to have dimension {dimension}, got dimension "
            f"{core.FORMATS[rotations[i].format].dimension}",
            interpolation=True,
        )
    hub = np.empty((count, parts[0][1].hub.shape[1]))
    defect = np.zeros(count)
    degrees = np.zeros(count, dtype=bool)
    for members, decoded in parts:
        hub[members] = decoded.hub
        if decoded.defect is not None:
            defect[members] = decoded.defect
        if decoded.radians_look_like_degrees is not None:
            degrees[members] = decoded.radians_look_like_degrees
    warnings = _input_warnings(
        defect, degrees, False, settings, lambda i: f"keyframe {i}", lambda i: rotations[i].format
    )
    return Keyframes(hub, dimension, warnings)


__all__ = [
    "Keyframes",
    "cap_warnings",
    "check_keyframe_times",
    "decode",
    "decode_keyframes",
    "decode_members",
    "encode",
    "input_warnings",
    "locate",
    "rotation_response",
    "spec_of",
    "stated_axes",
    "vectors",
    "vectors_in_frame",
    "working_axes",
]
