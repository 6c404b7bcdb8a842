"""The rigid-transform endpoints, ``/v1/transforms/...``: model -> hub -> ``core.rigid`` -> JSON, no math here.

Separate routes rather than the rotation routes taking the new formats: a transform is not a rotation
(it moves points, a rotation's reply shape, `vectors`, would be ambiguous for it), a request mixing both
kinds would need rules of its own, and blending has no rotation counterpart. Each endpoint is a row of
``service.pipeline.OPERATIONS``, so the gateway, the pool, MAX_BATCH, binary bodies and the OpenAPI
examples treat it as every v1 operation.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from fastapi import APIRouter

import core
from core import rigid
from service import transforms as glue
from service.models import vector_count
from service.pipeline import OPERATIONS, Sizes, operation
from service.problems import VALIDATION_ERROR, ProblemError, invalid_problem
from service.rotations import check_keyframe_times, locate, vectors_in_frame
from service.rotations import vectors as checked_vectors
from service.routes.v1 import document
from service.settings import Settings
from service.transform_models import (
    AnyTransform,
    BlendRequest,
    BlendResponse,
    TransformApplyRequest,
    TransformApplyResponse,
    TransformChangeFrameRequest,
    TransformChangeFrameResponse,
    TransformComposeRequest,
    TransformConvertRequest,
    TransformDistanceRequest,
    TransformDistanceResponse,
    TransformInterpolateRequest,
    TransformInterpolateResponse,
    TransformInverseRequest,
    TransformMeanRequest,
    TransformResponse,
)

PREFIX = "/v1/transforms"
TAGS = ("transforms",)
router = APIRouter(prefix=PREFIX)


def _one(
    transform: AnyTransform, decoded: core.Decoded, hub: np.ndarray, to: Any, axes: str | None, settings: Settings
) -> dict[str, Any]:
    """The reply of an operation on the one input ``body.transform``, in the frame ``axes``."""
    spec = glue.spec_of(to or transform, axes)
    loc = ["body", "transform"]
    encoded = glue.encode(hub, decoded.dimension, spec, single=decoded.single, loc=loc, settings=settings)
    return glue.transform_response(encoded, decoded.single, glue.input_warnings(decoded, transform, settings), loc)


@operation(
    f"{PREFIX}/convert",
    TransformConvertRequest,
    TransformResponse,
    tags=TAGS,
    summary="Convert rigid transforms to another format or convention",
    sizes=lambda b: [(("transform",), b.transform.count())],
)
def convert(body: TransformConvertRequest, settings: Settings) -> dict[str, Any]:
    """Convert one transform or a batch to the `to` format and conventions (a pose's rotation too).

    2D transforms embed in 3D as turns about +z and moves in the xy plane; a 3D transform converts to 2D only
    when it is one (tilt and z translation within the tolerance). A `to` stating another frame (its `axes` or
    `preset`; a pose's through its rotation) gets the same physical transform: R_B = C R_A C^T, t_B = C t_A.
    """
    axes = glue.working_axes(body.to, body.transform)
    decoded = glue.decode(body.transform, ["body", "transform"], settings, axes)
    return _one(body.transform, decoded, decoded.hub, body.to, axes, settings)


@operation(
    f"{PREFIX}/compose",
    TransformComposeRequest,
    TransformResponse,
    tags=TAGS,
    summary="Compose rigid transforms, the first applied first",
    sizes=lambda b: [(("transforms", i), t.count()) for i, t in enumerate(b.transforms)],
    blame=lambda b, e: locate(["body", "transforms"], e),
)
def compose(body: TransformComposeRequest, settings: Settings) -> dict[str, Any]:
    """Compose `transforms` in list order: `transforms[0]` is applied first (the matrix product T_n ... T_1).

    Members hold one transform or a batch of one common N; single members broadcast. All must have one
    dimension. `to` defaults to the first transform's format and conventions.
    """
    where: list[list[str | int]] = [["body", "transforms", i] for i in range(len(body.transforms))]
    axes = glue.working_axes(body.to, *body.transforms)
    decoded = [glue.decode(t, loc, settings, axes) for t, loc in zip(body.transforms, where, strict=True)]
    dimension = glue.same_dimension(decoded, where)
    hub = rigid.compose_transforms([d.hub for d in decoded], dimension)
    single = all(d.single for d in decoded)
    spec = glue.spec_of(body.to or body.transforms[0], axes)
    encoded = glue.encode(
        hub, dimension, spec, single=single, loc=["body", "to"], settings=settings, row="composed transform"
    )
    warnings = [
        w
        for i, (d, t) in enumerate(zip(decoded, body.transforms, strict=True))
        for w in glue.input_warnings(d, t, settings, f"transforms[{i}]")
    ]
    return glue.transform_response(encoded, single, warnings)


@operation(
    f"{PREFIX}/inverse",
    TransformInverseRequest,
    TransformResponse,
    tags=TAGS,
    summary="Invert rigid transforms",
    sizes=lambda b: [(("transform",), b.transform.count())],
)
def inverse(body: TransformInverseRequest, settings: Settings) -> dict[str, Any]:
    """The inverse of each transform: rotation R^T, translation -R^T t. `to` defaults to the transform's format."""
    axes = glue.working_axes(body.to or body.transform, body.transform)
    decoded = glue.decode(body.transform, ["body", "transform"], settings, axes)
    hub = rigid.inverse_transforms(decoded.hub, decoded.dimension)
    return _one(body.transform, decoded, hub, body.to, axes, settings)


def _transform_and_vector_sizes(body: TransformApplyRequest | TransformChangeFrameRequest) -> Sizes:
    """The batch sizes of a transform with optional ``points`` and ``vectors`` (apply, change-frame)."""
    sizes: Sizes = [(("transform",), body.transform.count())]
    for name in ("points", "vectors"):
        value = getattr(body, name)
        if value is not None:
            sizes.append(((name,), vector_count(value)))
    return sizes


@operation(
    f"{PREFIX}/apply",
    TransformApplyRequest,
    TransformApplyResponse,
    tags=TAGS,
    summary="Move points and turn vectors",
    sizes=_transform_and_vector_sizes,
    blame=lambda b, e: locate(["body"], e),
)
def apply(body: TransformApplyRequest, settings: Settings) -> dict[str, Any]:
    """Move `points` by the whole transform (R p + t) and turn `vectors` (R v: directions do not translate).

    One transform with N points, N with N, or N with one; [x, y] for 2D transforms, [x, y, z] for 3D ones.
    Points and vectors are in the transform's frame (its `axes` or `preset`, if it states one), and so are the
    results; /v1/transforms/change-frame takes them to another.
    """
    decoded = glue.decode(body.transform, ["body", "transform"], settings)
    reply: dict[str, Any] = {}
    for name in ("points", "vectors"):
        value = getattr(body, name)
        if value is None:
            reply[name] = None
            continue
        rows, single_row = checked_vectors(value, decoded.dimension, ["body", name])
        moved = rigid.apply_transforms(decoded.hub, decoded.dimension, **{name: rows})[name == "vectors"]
        assert moved is not None
        glue.finite(moved, ["body", name])
        reply[name] = moved[0] if single_row and decoded.single else moved
    reply["warnings"] = glue.cap_warnings(glue.input_warnings(decoded, body.transform, settings))
    return reply


@operation(
    f"{PREFIX}/distance",
    TransformDistanceRequest,
    TransformDistanceResponse,
    tags=TAGS,
    summary="Rotation angle and translation length between rigid transforms",
    sizes=lambda b: [(("a",), b.a.count()), (("b",), b.b.count())],
    blame=lambda b, e: locate(["body", "b"], e),
)
def distance(body: TransformDistanceRequest, settings: Settings) -> dict[str, Any]:
    """The rotation angle of a^-1 b, in [0, pi] rad or [0, 180] deg, and the length of its translation,
    |t_b - t_a|. Batches pair up one to one; a single transform broadcasts. Both must have one dimension.
    When both state frames, `b` is changed into the frame of `a` first (both numbers are the same in any frame).
    """
    axes = glue.working_axes(None, body.a, body.b)
    a = glue.decode(body.a, ["body", "a"], settings, axes)
    b = glue.decode(body.b, ["body", "b"], settings, axes)
    glue.same_dimension([a, b], [["body", "a"], ["body", "b"]])
    angle, length = rigid.distance_transforms(a.hub, b.hub, a.dimension)
    glue.finite(length, ["body", "b"])  # |t_b - t_a| beyond the float range: JSON would carry null
    angle = core.from_radians(angle, body.unit)
    single = a.single and b.single
    warnings = glue.input_warnings(a, body.a, settings, "transform `a`")
    warnings += glue.input_warnings(b, body.b, settings, "transform `b`")
    return {
        "angle": float(angle[0]) if single else angle,
        "translation": float(length[0]) if single else length,
        "unit": body.unit,
        "warnings": glue.cap_warnings(warnings),
    }


@operation(
    f"{PREFIX}/mean",
    TransformMeanRequest,
    TransformResponse,
    tags=TAGS,
    summary="The mean rigid transform of a batch",
    sizes=lambda b: [
        (("transform",), b.transform.count()),
        *([(("weights",), len(b.weights))] if b.weights is not None else []),
    ],
)
def mean(body: TransformMeanRequest, settings: Settings) -> dict[str, Any]:
    """The chordal L2 mean of the rotations and the weighted mean of the translations, as scipy's
    `RigidTransform.mean`. Weights are checked as by /v1/mean. `to` defaults to the transform's format.
    """
    axes = glue.working_axes(body.to, body.transform)
    decoded = glue.decode(body.transform, ["body", "transform"], settings, axes)
    if body.weights is not None and len(body.weights) != body.transform.count():
        message = f"Expected one weight per transform ({body.transform.count()}), got {len(body.weights)} weights"
        raise invalid_problem(["body", "weights"], message)
    try:
        hub = rigid.mean_transforms(decoded.hub, decoded.dimension, body.weights)
    except core.RotationError as error:
        if error.field == "rotation":
            error.field = "transform"
        raise
    spec = glue.spec_of(body.to or body.transform, axes)
    encoded = glue.encode(hub, decoded.dimension, spec, single=True, loc=["body", "transform"], settings=settings)
    return glue.transform_response(encoded, True, glue.input_warnings(decoded, body.transform, settings))


@operation(
    f"{PREFIX}/change-frame",
    TransformChangeFrameRequest,
    TransformChangeFrameResponse,
    tags=TAGS,
    summary="The same rigid transforms, points and directions, in another coordinate frame",
    sizes=_transform_and_vector_sizes,
    blame=lambda b, e: locate(["body"], e),
)
def change_frame(body: TransformChangeFrameRequest, settings: Settings) -> dict[str, Any]:
    """Express `transform`, and the optional `points` and `vectors` (directions), given in frame A (a pose's
    rotation's `axes` or `preset`, or the transform's own), in frame B (stated by `to` alike), in the `to` format.

    With C the change of basis (p_B = C p_A, in the reply), a transform maps as R_B = C R_A C^T and t_B = C t_A,
    T_B = diag(C, 1) T_A diag(C, 1)^T as 4x4 matrices: a rigid transform even when the handedness flips. Points
    and vectors map as p_B = C p_A (the frames share their origin), so applying then changing frame is changing
    frame then applying, as /v1/change-frame does for rotations.
    """
    source = glue.stated_axes(body.transform, ["body", "transform"])
    target = glue.stated_axes(body.to, ["body", "to"])
    decoded = glue.decode(body.transform, ["body", "transform"], settings, target)
    reply = _one(body.transform, decoded, decoded.hub, body.to, target, settings)
    moved = {
        name: vectors_in_frame(value, source, target, ["body", name])
        for name in ("points", "vectors")
        if (value := getattr(body, name)) is not None
    }
    return {
        "transform": reply["transform"],
        "points": moved.get("points"),
        "vectors": moved.get("vectors"),
        "change_of_basis": core.change_of_basis(core.frame_of(source), core.frame_of(target)),
        "warnings": reply["warnings"],
    }


def _interpolation_sizes(body: TransformInterpolateRequest) -> Sizes:
    keys: Sizes = (
        [(("keyframes",), len(body.keyframes))] if body.keyframes is not None else [(("start",), 1), (("end",), 1)]
    )
    samples = body.samples if body.samples is not None else len(body.times or ())
    return [*keys, (("samples",) if body.samples is not None else ("times",), samples)]


def _stacked(values: list[dict[str, Any]]) -> dict[str, Any]:
    """The keyframes' value fields as batches (a pose's rotation's fields too)."""
    first = values[0]
    return {
        name: _stacked([v[name] for v in values]) if isinstance(first[name], dict) else [v[name] for v in values]
        for name in first
    }


def _keyframe_inputs(
    body: TransformInterpolateRequest,
) -> tuple[list[AnyTransform], np.ndarray, Callable[[int], list[str | int]]]:
    """The keyframe transforms, their times, and where keyframe i sits in the request."""
    if body.keyframes is not None:
        transforms = [k.transform for k in body.keyframes]
        times = np.array([k.time for k in body.keyframes])
        return transforms, times, lambda i: ["body", "keyframes", i, "transform"]
    assert body.start is not None and body.end is not None  # without keyframes, the validator requires both
    return [body.start, body.end], np.array([0.0, 1.0]), lambda i: ["body", ("start", "end")[i]]


def _keyframes(
    transforms: list[AnyTransform], where: Callable[[int], list[str | int]], settings: Settings, axes: str | None
) -> tuple[np.ndarray, int, list[dict[str, Any]]]:
    """The keyframes' hub rows (one batch per format and conventions), in the frame ``axes`` (keyframes that
    state another are changed into it), their dimension and their input warnings."""
    groups: dict[tuple[rigid.TransformSpec, bool], list[int]] = {}
    for i, transform in enumerate(transforms):
        if transform.is_batch():
            message = f"Expected one transform per keyframe, got a batch of {transform.count()}"
            raise invalid_problem(where(i), message, interpolation=True)
        groups.setdefault((transform.spec(), transform.normalizes()), []).append(i)
    hub: np.ndarray | None = None
    dimension = transforms[0].row.dimension
    warnings: list[dict[str, Any]] = []
    for (spec, normalize), members in groups.items():
        if spec.format.dimension != dimension:
            i = members[0]
            message = f"Expected every keyframe to have dimension {dimension}, got dimension {spec.format.dimension}"
            raise invalid_problem(where(i), message, interpolation=True)
        try:
            decoded = rigid.decode_transforms(
                spec,
                _stacked([transforms[i].values() for i in members]),
                tolerance=settings.tolerance,
                normalize=normalize,
            )
        except core.RotationError as error:
            i = members[error.index or 0]
            error.index = None
            raise glue.rotation_problem(error, glue.where(transforms[i], where(i), error)) from None
        hub = np.empty((len(transforms), decoded.hub.shape[1])) if hub is None else hub
        hub[members] = rigid.change_frame_transforms(decoded.hub, dimension, spec.axes, axes)
        for k, i in enumerate(members):
            one = core.Decoded(
                decoded.hub[k : k + 1], dimension, True, None if decoded.defect is None else decoded.defect[k : k + 1]
            )
            warnings += glue.input_warnings(one, transforms[i], settings, f"keyframe {i}")
    assert hub is not None
    return hub, dimension, warnings


@operation(
    f"{PREFIX}/interpolate",
    TransformInterpolateRequest,
    TransformInterpolateResponse,
    tags=TAGS,
    summary="Interpolate rigid transforms between keyframes: screw motion, or slerp with lerp",
    sizes=_interpolation_sizes,
    blame=lambda b, e: locate(["body"], e, rename={"times": "samples"} if b.samples is not None else {}),
)
def interpolate(body: TransformInterpolateRequest, settings: Settings) -> dict[str, Any]:
    """Sample `sclerp` (the constant-speed screw motion from key to key) or `slerp` (the rotation by slerp,
    the translation by lerp) through `keyframes`, or from `start` at time 0 to `end` at time 1, at `samples`
    evenly spaced times over [first, last] time, endpoints included, or at the given `times`, as
    /v1/interpolate samples. `to` defaults to the first keyframe's format and conventions.
    """
    transforms, times, where = _keyframe_inputs(body)
    axes = glue.working_axes(body.to or transforms[0], *transforms)
    keys, dimension, warnings = _keyframes(transforms, where, settings, axes)
    check_keyframe_times(times, body.keyframes is not None)
    samples = np.linspace(times[0], times[-1], body.samples) if body.samples is not None else np.array(body.times)
    hub = rigid.TransformInterpolator(body.method, times, keys, dimension=dimension, path=body.path)(samples)
    spec = glue.spec_of(body.to or transforms[0], axes)
    encoded = glue.encode(hub, dimension, spec, single=False, loc=["body", "to"], settings=settings, row="sample")
    reply = glue.transform_response(encoded, False, warnings)
    return {
        "times": samples,
        "transforms": reply["transform"],
        "method": body.method,
        "path": body.path,
        "warnings": reply["warnings"],
    }


def _blend_sizes(body: BlendRequest) -> Sizes:
    rows = len(body.weights)
    cells = rows * (len(body.weights[0]) if rows else 0)
    sizes: Sizes = [(("bones",), body.bones.count()), (("weights",), cells)]
    if body.points is not None:
        sizes.append((("points",), vector_count(body.points)))
    return sizes


@operation(
    f"{PREFIX}/blend",
    BlendRequest,
    BlendResponse,
    tags=TAGS,
    summary="Blend bone transforms for skinning: dual-quaternion (DLB) or linear",
    sizes=_blend_sizes,
    blame=lambda b, e: locate(["body"], e),
)
def blend(body: BlendRequest, settings: Settings) -> dict[str, Any]:
    """Blend the K `bones` with each row of the (M, K) `weights`: M blended transforms, or with `points`, the M
    skinned points (one point per row, or one for all).

    Weights are finite and non-negative, each row not all zero; only their ratios within a row count (each
    row is scaled to sum 1). `dlb` is Kavan et al.'s dual-quaternion linear blending: each bone is flipped
    into the hemisphere of the row's heaviest bone, the dual quaternions are summed and normalized; it never
    collapses. `linear` sums the bones' homogeneous matrices: the blend of two different rotations is no
    rotation (the candy-wrapper collapse), so the matrices come back as they are, with the determinant of
    each rotation block and a `not_rigid` warning for each row that is no rigid transform.

    The work is in one frame, `to`'s if it states one, else the bones': `points` are given in it, and skinned
    points, matrices and blended transforms come back in it.
    """
    axes = glue.working_axes(body.to, body.bones)
    bones = glue.decode(body.bones, ["body", "bones"], settings, axes)
    weights = rigid.check_blend_weights(body.weights, bones.hub.shape[0])
    points = None
    if body.points is not None:
        points, _ = checked_vectors(body.points, bones.dimension, ["body", "points"])
        if points.shape[0] not in (1, weights.shape[0]) and weights.shape[0] != 1:  # one point per row of weights
            message = (
                f"Expected `weights` and `points` to hold the same number of rows or one of them a single row, "
                f"got {weights.shape[0]} and {points.shape[0]}"
            )
            raise ProblemError.of(VALIDATION_ERROR, message, errors=[{"loc": ["body", "points"], "message": message}])
    reply: dict[str, Any] = {"method": body.method, "transforms": None, "matrices": None, "determinants": None}
    warnings = glue.input_warnings(bones, body.bones, settings, "bones")
    if body.method == "linear":
        matrices, det, defect = rigid.blend_linear(bones.hub, weights, bones.dimension)
        reply["determinants"] = det
        reply["points"] = None if points is None else glue.finite(rigid.skin_linear(matrices, points), ["body"])
        if points is None:
            reply["matrices"] = glue.finite(matrices, ["body", "bones"])
        return {**reply, "warnings": glue.cap_warnings(warnings + glue.not_rigid_warnings(det, defect, settings))}
    blended = rigid.blend_dlb(bones.hub, weights, bones.dimension)
    if points is not None:
        moved, _ = rigid.apply_transforms(blended, bones.dimension, points)
        assert moved is not None
        return {**reply, "points": glue.finite(moved, ["body", "points"]), "warnings": glue.cap_warnings(warnings)}
    spec = glue.spec_of(body.to or body.bones, axes)
    encoded = glue.encode(
        blended, bones.dimension, spec, single=False, loc=["body", "to"], settings=settings, row="blended transform"
    )
    response = glue.transform_response(encoded, False, warnings)
    return {**reply, "transforms": response["transform"], "points": None, "warnings": response["warnings"]}


for _op in [op for path, op in OPERATIONS.items() if path.startswith(PREFIX)]:
    document(router, _op, PREFIX, f"transforms_{_op.name}")
