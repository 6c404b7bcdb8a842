"""The v1 rotation endpoints. Each is model -> array -> core -> JSON, with no math here.

Each endpoint is a row of ``service.pipeline.OPERATIONS``: a work function
from a validated request to its JSON document, and the sizes of its batch
dimensions. ``service.gateway`` serves them by path, inline for small
requests and in a worker process for big ones. The FastAPI routes built
from the same rows (``router``) document them in OpenAPI, and serve them
when the app is used without the gateway.
"""

from __future__ import annotations

import secrets
from collections.abc import Callable
from typing import TYPE_CHECKING, Annotated, Any

import numpy as np
from fastapi import APIRouter, Body, Request

import core
from service import rotations as glue
from service.fastjson import OrjsonResponse
from service.models import (
    MAX_DRAWN_SEED,
    ApplyRequest,
    ApplyResponse,
    ChangeFrameRequest,
    ChangeFrameResponse,
    ComposeRequest,
    ConvertManyRequest,
    ConvertManyResponse,
    ConvertRequest,
    DistanceRequest,
    DistanceResponse,
    FormatsResponse,
    FromVectorsRequest,
    InterpolateRequest,
    InterpolateResponse,
    InverseRequest,
    MeanRequest,
    RandomRequest,
    RandomResponse,
    RotationResponse,
    vector_count,
    vector_dimension,
)
from service.pipeline import OPERATIONS, Operation, Sizes, check_sizes, operation
from service.problems import BATCH_TOO_LARGE, ProblemError, invalid_problem, rotation_problem, validation_problem
from service.settings import Settings

if TYPE_CHECKING:
    from service.models import Rotation, Target

#: Bezier's work budget, in slerps per sample-sized unit of MAX_BATCH.
BEZIER_WORK_PER_BATCH = 20

_PROBLEMS: dict[int | str, dict[str, Any]] = {
    400: {
        "description": "Malformed JSON (NaN, Infinity and numbers beyond a double are not JSON).",
        "content": {"application/problem+json": {}},
    },
    413: {
        "description": "A batch above MAX_BATCH (`batch-too-large`), or work beyond the worker's memory ceiling "
        "(MEMORY_LIMIT_MIB). It may also be a body above MAX_BODY_BYTES (`content-too-large`).",
        "content": {"application/problem+json": {}},
    },
    415: {
        "description": "A body whose Content-Type is not JSON, or that is compressed (Content-Encoding).",
        "content": {"application/problem+json": {}},
    },
    503: {
        "description": "The worker's budget for big requests is spent (POOL_BUDGET_MIB); retry after the "
        "Retry-After seconds.",
        "headers": {"Retry-After": {"description": "Seconds to wait before retrying.", "schema": {"type": "integer"}}},
        "content": {"application/problem+json": {}},
    },
    422: {
        "description": "An invalid rotation or field; `errors` names each offending field (at most 20).",
        "content": {"application/problem+json": {}},
    },
}

# The problems concern request bodies, so only the POST operations document them (_documented).
router = APIRouter(prefix="/v1")


@operation(
    "/v1/convert",
    ConvertRequest,
    RotationResponse,
    tags=("rotations",),
    summary="Convert rotations to another format or convention",
    sizes=lambda b: [(("rotation",), b.rotation.count())],
)
def convert(body: ConvertRequest, settings: Settings) -> dict[str, Any]:
    """Convert one rotation or a batch to the `to` format and conventions.

    2D rotations embed in 3D as turns about +z; a 3D rotation converts to 2D only when it is about z (its tilt
    is within the tolerance).
    """
    axes = glue.working_axes(body.to, body.rotation)
    decoded = glue.decode(body.rotation, ["body", "rotation"], settings, axes)
    return _reply_to_one(body.rotation, decoded, decoded.hub, glue.spec_of(body.to, axes), settings, body.to)


@operation(
    "/v1/convert-many",
    ConvertManyRequest,
    ConvertManyResponse,
    tags=("rotations",),
    summary="Convert rotations to several formats at once",
    sizes=lambda b: [(("rotation",), b.rotation.count()), (("to",), b.rotation.count() * len(b.to))],
)
def convert_many(body: ConvertManyRequest, settings: Settings) -> dict[str, Any]:
    """Convert one rotation or a batch to each target of `to`, decoding it once: one request where a page would
    send one convert per format.

    The input's own warnings (`normalized`, `angle_looks_like_degrees`) come once, beside the results. Each
    result has its target's rotation and warnings (`gimbal_lock`), or the problem that a convert to that target
    alone would send, located as it locates it (a 3D rotation not about z has no 2D form: `body.rotation[k]`), the
    result's place naming the target, while the other targets still convert. An invalid input fails the whole
    request, as in convert.
    """
    decoded = glue.decode(body.rotation, ["body", "rotation"], settings)  # in the rotation's own frame, if any
    source = body.rotation.spec().get("axes")
    results = [
        _convert_to(decoded, source, target, ["body", "rotation"], body.rotation, settings) for target in body.to
    ]
    return {"results": results, "warnings": glue.input_warnings(decoded, body.rotation.format, settings)}


def _convert_to(
    decoded: core.Decoded,
    source: str | None,
    target: Target,
    loc: list[str | int],
    rotation: Rotation,
    settings: Settings,
) -> dict[str, Any]:
    """One target's result of convert-many: its rotation and warnings, or its problem. Each target takes the
    frame a convert to it alone would (its own, else the rotation's) and its own ``continuous``."""
    axes = glue.working_axes(target, rotation)
    hub = core.change_frame(decoded.hub, decoded.dimension, source, axes)
    try:
        encoded = glue.encode(
            hub,
            decoded.dimension,
            glue.spec_of(target, axes),
            single=decoded.single,
            loc=loc,
            settings=settings,
            continuous=target.unwraps(),
        )
        result = glue.rotation_json(encoded, loc)
    except ProblemError as error:
        problem = {"type": error.type, "title": error.title, "status": error.status, "detail": error.detail}
        return {"rotation": None, "warnings": [], "problem": {**problem, "errors": error.errors or []}}
    warnings = glue.cap_warnings(glue.output_warnings(encoded, decoded.single))
    return {"rotation": result, "warnings": warnings, "problem": None}


@operation(
    "/v1/compose",
    ComposeRequest,
    RotationResponse,
    tags=("rotations",),
    summary="Compose rotations, the first applied first",
    sizes=lambda b: [(("rotations", i), r.count()) for i, r in enumerate(b.rotations)],
    blame=lambda b, e: glue.locate(["body", "rotations"], e),
)
def compose(body: ComposeRequest, settings: Settings) -> dict[str, Any]:
    """Compose `rotations` in list order: `rotations[0]` is applied first (in 3D the result is q_n ... q_1).

    Members hold one rotation or a batch of one common N; single members broadcast. All must have one
    dimension. `to` defaults to the first rotation's format and conventions.
    """
    axes = glue.working_axes(body.to, *body.rotations)
    decoded = glue.decode_members(body.rotations, lambda i: ["body", "rotations", i], settings, axes)
    dimensions = {d.dimension for d in decoded}
    if len(dimensions) > 1:
        first_other = next(i for i, d in enumerate(decoded) if d.dimension != decoded[0].dimension)
        message = (
            f"Expected every rotation to have dimension {decoded[0].dimension}, got dimension "
            f"{decoded[first_other].dimension} at rotations[{first_other}]"
        )
        raise invalid_problem(["body", "rotations", first_other], message)
    dimension = decoded[0].dimension
    hub = core.compose([d.hub for d in decoded], dimension)
    single = all(d.single for d in decoded)
    target = body.to or body.rotations[0]
    spec = glue.spec_of(target, axes)
    encoded = glue.encode(
        hub,
        dimension,
        spec,
        single=single,
        loc=["body", "to"],
        settings=settings,
        continuous=target.unwraps(),
        row="composed rotation",
    )
    warnings = [
        w
        for i, (d, r) in enumerate(zip(decoded, body.rotations, strict=True))
        for w in glue.input_warnings(d, r.format, settings, f"rotations[{i}]")
    ]
    return glue.rotation_response(encoded, single, warnings)


@operation(
    "/v1/inverse",
    InverseRequest,
    RotationResponse,
    tags=("rotations",),
    summary="Invert rotations",
    sizes=lambda b: [(("rotation",), b.rotation.count())],
)
def inverse(body: InverseRequest, settings: Settings) -> dict[str, Any]:
    """The inverse of each rotation. `to` defaults to the rotation's format and conventions."""
    target = body.to or body.rotation
    axes = glue.working_axes(target, body.rotation)
    decoded = glue.decode(body.rotation, ["body", "rotation"], settings, axes)
    hub = core.inverse(decoded.hub, decoded.dimension)
    return _reply_to_one(body.rotation, decoded, hub, glue.spec_of(target, axes), settings, target)


def _reply_to_one(
    rotation: Rotation,
    decoded: core.Decoded,
    hub: np.ndarray,
    spec: core.Spec,
    settings: Settings,
    target: Target,
) -> dict[str, Any]:
    """The reply of an operation on one input, ``body.rotation``, whose result ``hub`` has one rotation per input."""
    encoded = glue.encode(
        hub,
        decoded.dimension,
        spec,
        single=decoded.single,
        loc=["body", "rotation"],
        settings=settings,
        continuous=target.unwraps(),
    )
    warnings = glue.input_warnings(decoded, rotation.format, settings)
    return glue.rotation_response(encoded, decoded.single, warnings, loc=["body", "rotation"])


@operation(
    "/v1/apply",
    ApplyRequest,
    ApplyResponse,
    tags=("rotations",),
    summary="Rotate vectors",
    sizes=lambda b: [(("rotation",), b.rotation.count()), (("vectors",), vector_count(b.vectors))],
    blame=lambda b, e: glue.locate(["body", "vectors"], e),
)
def apply(body: ApplyRequest, settings: Settings) -> dict[str, Any]:
    """Rotate `vectors` by `rotation` (active rotation, v' = R v): one rotation with N vectors, N with N, or N
    with one. Vectors are [x, y] for 2D rotations and [x, y, z] for 3D ones.
    """
    decoded = glue.decode(body.rotation, ["body", "rotation"], settings)
    points, single_vector = glue.vectors(body.vectors, decoded.dimension, ["body", "vectors"])
    rotated = core.apply(decoded.hub, points, decoded.dimension)
    glue.finite(rotated, ["body", "vectors"])
    warnings = glue.cap_warnings(glue.input_warnings(decoded, body.rotation.format, settings))
    return {"vectors": rotated[0] if single_vector and decoded.single else rotated, "warnings": warnings}


@operation(
    "/v1/distance",
    DistanceRequest,
    DistanceResponse,
    tags=("rotations",),
    summary="Angle between rotations",
    sizes=lambda b: [(("a",), b.a.count()), (("b",), b.b.count())],
    blame=lambda b, e: glue.locate(["body", "b"], e),
)
def distance(body: DistanceRequest, settings: Settings) -> dict[str, Any]:
    """The geodesic angle between `a` and `b`, in [0, pi] rad or [0, 180] deg. Batches pair up one to one; a
    single rotation broadcasts. Both must have one dimension.
    """
    axes = glue.working_axes(None, body.a, body.b)
    a = glue.decode(body.a, ["body", "a"], settings, axes)
    b = glue.decode(body.b, ["body", "b"], settings, axes)
    if a.dimension != b.dimension:
        message = f"Expected `b` to have the dimension of `a` ({a.dimension}), got {b.dimension}"
        raise invalid_problem(["body", "b"], message)
    angle = core.from_radians(core.distance(a.hub, b.hub, a.dimension), body.unit)
    warnings = glue.input_warnings(a, body.a.format, settings, "rotation `a`")
    warnings += glue.input_warnings(b, body.b.format, settings, "rotation `b`")
    single = a.single and b.single
    return {"angle": float(angle[0]) if single else angle, "unit": body.unit, "warnings": glue.cap_warnings(warnings)}


@operation(
    "/v1/from-vectors",
    FromVectorsRequest,
    RotationResponse,
    tags=("rotations",),
    summary="The smallest rotation taking one direction onto another",
    sizes=lambda b: [(("source",), vector_count(b.source)), (("target",), vector_count(b.target))],
    blame=lambda b, e: glue.locate(
        ["body"], e, single=e.field in ("source", "target") and vector_count(getattr(b, e.field)) == 1
    ),
)
def from_vectors(body: FromVectorsRequest, settings: Settings) -> dict[str, Any]:
    """The smallest rotation taking the direction of `source` onto that of `target` (Melax's method). Exactly
    opposite vectors give a half turn about `source x e_k` normalised, `e_k` the coordinate axis along which
    `source` is smallest. 2D vectors give a 2D rotation. `to` defaults to a wxyz quaternion (3D) or a complex
    number (2D). Batches of N pairs work too; a single vector broadcasts.
    """
    dimension = vector_dimension(body.source)
    source, single_source = glue.vectors(body.source, dimension, ["body", "source"])
    target_dimension = vector_dimension(body.target)
    target, single_target = glue.vectors(body.target, target_dimension, ["body", "target"])
    hub = core.from_two_vectors(source, target)
    single = single_source and single_target
    spec = glue.spec_of(body.to) if body.to else _hub_spec(dimension)
    continuous = body.to is not None and body.to.unwraps()
    encoded = glue.encode(
        hub, dimension, spec, single=single, loc=["body", "to"], settings=settings, continuous=continuous, row="pair"
    )
    return glue.rotation_response(encoded, single, [])


def _hub_spec(dimension: int) -> core.Spec:
    """The default target: the hub's own format, a wxyz quaternion in 3D and a complex number in 2D."""
    return core.spec("quaternion" if dimension == 3 else "complex_2d")


@operation(
    "/v1/random",
    RandomRequest,
    RandomResponse,
    tags=("rotations",),
    summary="Uniformly distributed random rotations, reproducible by seed",
    sizes=lambda b: [(("count",), 1 if b.count is None else b.count)],
)
def random(body: RandomRequest, settings: Settings) -> dict[str, Any]:
    """Rotations drawn uniformly: in 3D uniform on SO(3) (normalised 4D Gaussians as quaternions; the rotation
    angle has the density (1 - cos t) / pi, the axis is uniform on the sphere), in 2D by a uniform angle.

    The same `seed`, `count`, `dimension` and `to` give the same reply, in any worker or process. Without a
    `seed` the server draws one and returns it in `seed`, so the call can be repeated. The stream is numpy's
    PCG64 `Generator`; numpy may change it in a new version (NEP 19), so a seed is tied to the service's numpy
    version.

    `to` defaults to a wxyz quaternion (3D) or a complex number (2D), and `dimension` to the dimension of `to`
    (3 without it). A 3D `to` with dimension 2 gives turns about z, as 2D rotations embed in 3D; a 2D `to`
    with dimension 3 is refused, since a 3D rotation converts to 2D only if it is about z.
    """
    spec = glue.spec_of(body.to) if body.to else None
    dimension = body.dimension or (spec.format.dimension if spec else 3)
    if spec is not None and spec.format.dimension < dimension:
        wanted = ", ".join(repr(name) for name, row in core.FORMATS.items() if row.dimension == dimension)
        message = (
            f"Expected a {dimension}D format for dimension {dimension} ({wanted}), got {spec.format.name!r} "
            f"({spec.format.dimension}D): random {dimension}D rotations are not about z; for "
            f"{spec.format.dimension}D rotations send dimension {spec.format.dimension} or none"
        )
        raise validation_problem([{"type": "value_error", "loc": ("to", "format"), "msg": message}], prefix=("body",))
    seed = secrets.randbelow(MAX_DRAWN_SEED + 1) if body.seed is None else body.seed
    count, single = (1, True) if body.count is None else (body.count, False)
    hub = core.random(count, dimension, seed)
    encoded = glue.encode(
        hub,
        dimension,
        spec or _hub_spec(dimension),
        single=single,
        loc=["body", "to"],
        settings=settings,
        continuous=body.to is not None and body.to.unwraps(),
        row="rotation",
    )
    return {**glue.rotation_response(encoded, single, []), "seed": seed}


@operation(
    "/v1/mean",
    MeanRequest,
    RotationResponse,
    tags=("rotations",),
    summary="The mean rotation of a batch",
    sizes=lambda b: [
        (("rotation",), b.rotation.count()),
        *([(("weights",), len(b.weights))] if b.weights is not None else []),
    ],
)
def mean(body: MeanRequest, settings: Settings) -> dict[str, Any]:
    """The chordal L2 mean of the rotations, optionally weighted: the rotation nearest (in the Frobenius norm of
    matrices) to the weighted mean of their matrices, as scipy's `Rotation.mean`. Never a mean of Euler angles.
    `to` defaults to the rotation's format and conventions.
    """
    axes = glue.working_axes(body.to, body.rotation)
    decoded = glue.decode(body.rotation, ["body", "rotation"], settings, axes)
    hub = core.mean(decoded.hub, decoded.dimension, body.weights)
    encoded = glue.encode(
        hub,
        decoded.dimension,
        glue.spec_of(body.to or body.rotation, axes),
        single=True,
        loc=["body", "rotation"],
        settings=settings,
    )
    return glue.rotation_response(encoded, True, glue.input_warnings(decoded, body.rotation.format, settings))


def _change_frame_sizes(body: ChangeFrameRequest) -> Sizes:
    sizes: Sizes = [(("rotation",), body.rotation.count())]
    for name in ("vectors", "points"):
        value = getattr(body, name)
        if value is not None:
            sizes.append(((name,), vector_count(value)))
    return sizes


@operation(
    "/v1/change-frame",
    ChangeFrameRequest,
    ChangeFrameResponse,
    tags=("frames",),
    summary="The same rotations, directions and points, in another coordinate frame",
    sizes=_change_frame_sizes,
    blame=lambda b, e: glue.locate(["body"], e),
)
def change_frame(body: ChangeFrameRequest, settings: Settings) -> dict[str, Any]:
    """Express `rotation`, and the optional `vectors` (directions) and `points`, given in frame A (the
    rotation's `axes` or `preset`), in frame B (the `axes` or `preset` of `to`), in the `to` format.

    With C the change of basis (p_B = C p_A, in the reply), rotations map as R_B = C R_A C^T, a proper rotation
    even when one frame is left-handed and the other right-handed; points and vectors map as p_B = C p_A (the
    frames share their origin, so the two map alike). In a left-handed frame a positive angle turns by the
    left-hand rule.
    """
    source = glue.stated_axes(body.rotation, ["body", "rotation"])
    target = glue.stated_axes(body.to, ["body", "to"])
    decoded = glue.decode(body.rotation, ["body", "rotation"], settings, target)  # 3D: both state a frame
    reply = _reply_to_one(body.rotation, decoded, decoded.hub, glue.spec_of(body.to), settings, body.to)
    moved = {
        name: glue.vectors_in_frame(value, source, target, ["body", name])
        for name in ("vectors", "points")
        if (value := getattr(body, name)) is not None
    }
    return {
        "rotation": reply["rotation"],
        "vectors": moved.get("vectors"),
        "points": moved.get("points"),
        "change_of_basis": core.change_of_basis(core.frame_of(source), core.frame_of(target)),
        "warnings": reply["warnings"],
    }


@router.get(
    "/formats",
    response_model=FormatsResponse,
    tags=["catalogue"],
    name="formats",
    summary="The catalogue of formats, conventions and interpolation methods",
)
async def formats(request: Request) -> OrjsonResponse:
    """Every format with its dimension, value fields and their shapes, conventions (values and default; null when
    required), output ranges; the interpolation methods; and this server's limits."""
    return OrjsonResponse(catalogue(request.app.state.settings))


def catalogue(settings: Settings) -> dict[str, Any]:
    """The catalogue, with the limits of ``settings``."""
    limits = {
        "max_batch": settings.max_batch,
        "max_body_bytes": settings.max_body_bytes,
        "max_binary_body_bytes": settings.binary_body_bytes,
        "tolerance": settings.tolerance,
    }
    return {**_CATALOGUE, "limits": limits, "kernels": core.KERNELS, "kernel_threads": core.KERNEL_THREADS}


def _catalogue() -> dict[str, Any]:
    methods = core.INTERPOLATION_METHODS
    return {
        "formats": [
            {
                "name": f.name,
                "dimension": f.dimension,
                "description": f.description,
                "fields": {v.name: v.description for v in f.fields},
                "value_shapes": {v.name: list(v.shape) for v in f.fields},
                "conventions": {
                    c.name: {
                        "values": list(c.values),
                        "default": c.default,
                        "optional": c.optional,
                        "description": c.description,
                    }
                    for c in f.conventions
                },
                "output_ranges": f.output_ranges,
                "normalizable": f.normalizable,
            }
            for f in core.FORMATS.values()
        ],
        "presets": [
            {
                "name": p.name,
                "description": p.description,
                "conventions": dict(p.conventions),
                "handedness": "right" if core.frame_of(p.axes).right_handed else "left",
                "sources": list(p.sources),
                "notes": p.notes,
            }
            for p in core.PRESETS.values()
        ],
        "frame_letters": dict(core.FRAME_LETTERS),
        "interpolation_methods": list(methods),
    }


_CATALOGUE = _catalogue()


def _interpolation_sizes(body: InterpolateRequest) -> Sizes:
    if body.keyframes is not None:
        sizes: Sizes = [(("keyframes",), sum(k.rotation.count() for k in body.keyframes))]
    else:
        assert body.start is not None and body.end is not None  # without keyframes, the validator requires both
        sizes = [(("start",), body.start.count()), (("end",), body.end.count())]
    return [*sizes, (("samples",) if body.samples is not None else ("times",), _sample_count(body))]


#: Slerps of bezier's construction that cost about one work item (a rotation converted): 20M slerps took 2.65 s,
#: a million quaternions converted 1.4 s.
SLERPS_PER_ITEM = 10


def _bezier_slerps(body: InterpolateRequest) -> int:
    """De Casteljau's slerps of a bezier request, K (K - 1) / 2 a sample; 0 for the other methods."""
    if body.method != "bezier":
        return 0
    keyframes = len(body.keyframes) if body.keyframes is not None else 2
    return _sample_count(body) * keyframes * (keyframes - 1) // 2


def _sample_count(body: InterpolateRequest) -> int:
    """`samples`, or how many `times` (the validator requires exactly one of them)."""
    if body.samples is not None:
        return body.samples
    assert body.times is not None
    return len(body.times)


@operation(
    "/v1/interpolate",
    InterpolateRequest,
    InterpolateResponse,
    tags=("interpolation",),
    summary="Interpolate between keyframes, sampled at the times asked for",
    sizes=_interpolation_sizes,
    blame=lambda b, e: glue.locate(["body"], e, rename={"times": "samples"} if b.samples is not None else {}),
    work=lambda b: _bezier_slerps(b) // SLERPS_PER_ITEM,
)
def interpolate(body: InterpolateRequest, settings: Settings) -> dict[str, Any]:
    """Sample an interpolation through `keyframes` (or from `start` at time 0 to `end` at time 1) at `samples`
    evenly spaced times over [first, last] time, endpoints included, or at the given `times`.

    `path: shortest` flips each quaternion or spinor into the hemisphere of the one before it; `direct` keeps
    the signs as given. In 2D only spinors carry a sign: with `direct` and spinor keyframes the interpolation runs
    on the spinors, as on quaternions about z (2D nlerp is then the spinors' nlerp), and consecutive opposite
    spinors (a full turn either way) are refused. `lerp` needs every keyframe in one format and convention. `to`
    defaults to the first keyframe's format and conventions. See the README's interpolation section for each
    method.
    """
    rotations, times, where = _keyframes(body)
    if body.method == "bezier":
        _check_bezier_work(_sample_count(body), len(rotations), settings)
    glue.check_keyframe_times(times, body.keyframes is not None)
    samples = np.linspace(times[0], times[-1], body.samples) if body.samples is not None else np.array(body.times)
    first = rotations[0]
    target = body.to or first
    axes = glue.working_axes(target, *rotations)
    keys = glue.decode_keyframes(rotations, where, settings, axes)
    if body.method == "lerp":
        hub = _lerp(body, rotations, where, times, samples, axes)
    elif (
        keys.dimension == 2
        and body.path == "direct"
        and any(core.FORMATS[r.format].lerp.double_cover for r in rotations)
    ):
        hub = _direct_spinors(body.method, rotations, keys.hub, times, samples, where)
    else:
        hub = core.make_interpolator(body.method, times, keys.hub, dimension=keys.dimension, path=body.path)(samples)
    encoded = glue.encode(
        hub,
        keys.dimension,
        glue.spec_of(target, axes),
        single=False,
        loc=["body", "to"],
        settings=settings,
        continuous=target.unwraps(),
        row="sample",
    )
    response = glue.rotation_response(encoded, False, keys.warnings)
    return {
        "times": samples,
        "rotations": response["rotation"],
        "method": body.method,
        "path": body.path,
        "warnings": response["warnings"],
    }


def _lerp(
    body: InterpolateRequest,
    rotations: list[Rotation],
    where: Callable[[int], list[str | int]],
    times: np.ndarray,
    samples: np.ndarray,
    axes: str | None,
) -> np.ndarray:
    """lerp in the keyframes' own format, conventions and frame (all must share them), then into ``axes``."""
    first = rotations[0].spec()
    for i, rotation in enumerate(rotations):
        if rotation.spec() != first:
            raise invalid_problem(
                where(i),
                "Expected every keyframe in the first one's format and conventions "
                f"for lerp ({first.format.name} {first.conventions}), got "
                f"{rotation.format} {rotation.spec().conventions}",
                interpolation=True,
            )
    hub = core.lerp_keyframes(first, [r.values() for r in rotations], None, times, samples, path=body.path)
    return core.change_frame(hub, first.format.dimension, first.get("axes"), axes)


def _direct_spinors(
    method: str,
    rotations: list[Rotation],
    hub: np.ndarray,
    times: np.ndarray,
    samples: np.ndarray,
    where: Callable[[int], list[str | int]],
) -> np.ndarray:
    """2D keyframes with `path: direct`, some of them in a double cover (spinors): ``core.interpolate_spinors`` on
    the spinors with their signs as given, the other keyframes taking the canonical spinor."""
    spinors = core.spinor_from_complex(hub)
    for i, rotation in enumerate(rotations):  # the keyframes' own values: the hub has lost their signs
        row = core.FORMATS[rotation.format]
        if row.lerp.double_cover:  # its one value field holds the spinor
            given = np.asarray(rotation.values()[row.fields[0].name], dtype=np.float64).reshape(2)
            spinors[i] *= -1.0 if np.dot(given, spinors[i]) < 0 else 1.0
    try:
        return core.interpolate_spinors(method, times, spinors, samples)
    except core.InterpolationError as error:
        if error.field != "spinors" or error.index is None:  # the others are the interpolator's, located as ever
            raise
        raise rotation_problem(error, where(error.index)) from None


def _keyframes(body: InterpolateRequest) -> tuple[list[Rotation], np.ndarray, Callable[[int], list[str | int]]]:
    """The keyframe rotations, their times, and where keyframe i sits in the request."""
    if body.keyframes is not None:
        return (
            [k.rotation for k in body.keyframes],
            np.array([k.time for k in body.keyframes]),
            lambda i: ["body", "keyframes", i, "rotation"],
        )
    assert body.start is not None and body.end is not None  # without keyframes, the validator requires both
    return [body.start, body.end], np.array([0.0, 1.0]), lambda i: ["body", ("start", "end")[i]]


def _check_bezier_work(samples: int, keyframes: int, settings: Settings) -> None:
    """Refuse bezier work beyond its budget: De Casteljau costs K (K - 1) / 2 slerps per sample."""
    slerps = samples * keyframes * (keyframes - 1) // 2
    if slerps > BEZIER_WORK_PER_BATCH * settings.max_batch:
        message = (
            f"Expected at most {BEZIER_WORK_PER_BATCH} x MAX_BATCH slerps for bezier (samples x K (K - 1) "
            f"/ 2 with K keyframes), got {slerps}: use fewer samples or keyframes"
        )
        raise ProblemError.of(BATCH_TOO_LARGE, message, errors=[{"loc": ["body", "keyframes"], "message": message}])


def document(router: APIRouter, op: Operation, prefix: str, name: str) -> None:
    """A FastAPI route on ``router`` (mounted at ``prefix``) for ``op``: its OpenAPI entry, and the endpoint when
    the app runs without the gateway."""

    async def endpoint(body: Any, request: Request) -> OrjsonResponse:
        settings = request.app.state.settings
        check_sizes(op, body, settings)
        return OrjsonResponse(op.run(body, settings))

    # The row's model, as a real object: this module's annotations are strings.
    endpoint.__annotations__ = {"body": Annotated[op.request, Body()], "request": Request, "return": OrjsonResponse}
    endpoint.__doc__ = op.description
    router.add_api_route(
        op.path.removeprefix(prefix),
        endpoint,
        methods=["POST"],
        response_model=op.response,
        tags=list(op.tags),
        name=name,
        summary=op.summary,
        description=op.description,
        responses=_PROBLEMS,
    )


for _path, _op in list(OPERATIONS.items()):
    if not _path.startswith("/v1/transforms/"):  # those are service.routes.transforms's
        document(router, _op, "/v1", _op.name)
