"""Glue between the transform models and ``core.rigid``: model to hub, core errors to problems, hub to JSON.

The routes of ``service.routes.transforms`` call these so they stay thin. Nothing here does the math.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np

import core
from core import rigid
from service.problems import invalid_problem, rotation_problem
from service.rotations import _listed, cap_warnings, encoding_problem, finite, locate, output_warnings, rotation_json
from service.settings import Settings

if TYPE_CHECKING:
    from service.transform_models import AnyTransform, TransformTarget

Loc = Sequence[str | int]


def where(transform: AnyTransform, loc: Loc, error: core.RotationError) -> list[str | int]:
    """Where a core error lies: a pose's rotation errors under its `rotation`, the rest on the transform."""
    row = transform.row
    if row.rotation and error.field not in (*row.field_names, "rotation"):
        return locate([*loc, "rotation"], error, single=not transform.rotation.is_batch())
    return locate(loc, error, single=not transform.is_batch())


def working_axes(target: TransformTarget | None, *transforms: TransformTarget) -> str | None:
    """The frame a request works and replies in: the target's, else the first input's that states one (a pose
    states it through its rotation), as ``service.rotations.working_axes``. None: no object states a frame."""
    for model in (target, *transforms):
        axes = model.spec().axes if model is not None else None
        if axes is not None:
            return axes
    return None


def decode(transform: AnyTransform, loc: Loc, settings: Settings, axes: str | None = None) -> core.Decoded:
    """Validate a transform model with the core and take it to its hub, in the frame ``axes`` if both state one
    (R_B = C R_A C^T, t_B = C t_A); errors name the field at ``loc``."""
    try:
        spec = transform.spec()
        decoded = rigid.decode_transforms(
            spec, transform.values(), tolerance=settings.tolerance, normalize=transform.normalizes()
        )
    except core.RotationError as error:
        raise rotation_problem(error, where(transform, loc, error)) from None
    hub = rigid.change_frame_transforms(decoded.hub, decoded.dimension, spec.axes, axes)
    return decoded if hub is decoded.hub else replace(decoded, hub=hub)


def spec_of(model: TransformTarget, axes: str | None = None) -> rigid.TransformSpec:
    """The resolved format and conventions of a transform or target model, in the frame ``axes`` if it states
    none (a target without a frame keeps the request's)."""
    return rigid.spec_with_axes(model.spec(), axes)


def stated_axes(model: TransformTarget, loc: Loc) -> str:
    """The frame ``model`` states (a pose: its rotation's ``axes`` or preset); a 422 at ``loc`` when none."""
    axes = model.spec().axes
    if axes is not None:
        return axes
    if not model.row.framed:
        where, what = [*loc, "format"], f"a 3D transform format (2D {model.row.name!r} has no frame)"
        raise invalid_problem(where, f"Expected `axes` or a `preset` stating the frame, with {what}, got neither")
    if model.row.rotation:
        where, what = [*loc, "rotation", "axes"], "on the pose's rotation"
    else:
        where, what = [*loc, "axes"], f"on the {model.row.name!r} transform"
    raise invalid_problem(where, f"Expected `axes` or a `preset` stating the frame {what}, got neither")


def encode(
    hub: np.ndarray,
    dimension: int,
    spec: rigid.TransformSpec,
    *,
    single: bool,
    loc: Loc,
    settings: Settings,
    row: str | None = None,
) -> rigid.EncodedTransforms:
    """``hub`` in ``spec``; a row's problem is at ``loc`` and its index, or with ``row`` at ``loc`` alone, named
    in the message (as ``service.rotations.encode``)."""
    try:
        return rigid.encode_transforms(hub, dimension, spec, single=single, tolerance=settings.tolerance)
    except core.RotationError as error:
        raise encoding_problem(error, loc, single=single, row=row) from None


def transform_json(encoded: rigid.EncodedTransforms, loc: Loc = ("body",)) -> dict[str, Any]:
    """A transform object with every convention explicit (a pose's rotation too): valid in a request."""
    body: dict[str, Any] = {"format": encoded.format}
    if encoded.rotation is not None:
        body["rotation"] = rotation_json(encoded.rotation, loc)
    for name, value in encoded.values.items():
        finite(np.asarray(value), loc)
        body[name] = np.ascontiguousarray(value)
    body.update(encoded.conventions)
    return body


def input_warnings(
    decoded: core.Decoded, transform: AnyTransform, settings: Settings, what: str = "transform"
) -> list[dict[str, Any]]:
    """`normalized` and `angle_looks_like_degrees` warnings for one decoded transform input."""
    found: list[dict[str, Any]] = []
    row = transform.row
    defect_text = core.FORMATS[transform.rotation.format].defect if row.rotation else row.defect
    if decoded.defect is not None and (beyond := decoded.defect > settings.tolerance).any():
        defect = decoded.defect
        found += _listed(
            "normalized",
            np.flatnonzero(beyond),
            decoded.single,
            lambda i: (
                f"The {what} was normalized: {defect_text} = {defect[i]:.6g} exceeded the tolerance "
                f"{settings.tolerance:g}"
            ),
        )
    hint = decoded.radians_look_like_degrees
    if hint is not None and hint.any():
        found += _listed(
            "angle_looks_like_degrees",
            np.flatnonzero(hint),
            decoded.single,
            lambda i: f"The {what} has an angle above 2 pi in `unit: rad`; if it is in degrees, send `unit: deg`",
        )
    return found


def transform_response(
    encoded: rigid.EncodedTransforms, single: bool, warnings: list[dict[str, Any]], loc: Loc = ("body",)
) -> dict[str, Any]:
    locked = output_warnings(encoded.rotation, single) if encoded.rotation is not None else []
    return {"transform": transform_json(encoded, loc), "warnings": cap_warnings(warnings + locked)}


def same_dimension(decoded: Sequence[core.Decoded], where: Sequence[Loc]) -> int:
    """The one dimension of several decoded inputs; a 422 at the first of another."""
    first = decoded[0].dimension
    for d, loc in zip(decoded, where, strict=True):
        if d.dimension != first:
            raise invalid_problem(loc, f"Expected every transform to have dimension {first}, got {d.dimension}")
    return first


def not_rigid_warnings(det: np.ndarray, defect: np.ndarray, settings: Settings) -> list[dict[str, Any]]:
    """A `not_rigid` warning for each linearly blended matrix whose rotation block is no rotation (not capped:
    a reply caps its warnings once, with ``cap_warnings``)."""
    off = (np.abs(det - 1) > settings.tolerance) | (defect > settings.tolerance)
    return _listed(
        "not_rigid",
        np.flatnonzero(off),
        False,
        lambda i: (
            f"The linear blend of row {i} is no rigid transform: det = {det[i]:.6g}, |A^T A - I| = "
            f"{defect[i]:.6g} (a rotation has 1 and 0)"
        ),
    )


__all__ = [
    "cap_warnings",
    "decode",
    "encode",
    "finite",
    "input_warnings",
    "not_rigid_warnings",
    "rotation_problem",
    "same_dimension",
    "spec_of",
    "stated_axes",
    "transform_json",
    "transform_response",
    "where",
    "working_axes",
]
