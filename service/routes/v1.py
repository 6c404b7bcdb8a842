"""The v1 rotation endpoints. Each is model -> array -> core -> JSON, with no math here.

Small requests run on the event loop: the thread-pool hop costs more than
microseconds of numpy. Batches above ``INLINE_LIMIT`` rotations run in the
thread pool so they do not stall other requests, within a per-worker budget
of items in flight (``MAX_INFLIGHT_ITEMS``) that bounds memory.
"""

from __future__ import annotations

from typing import Any, Callable, TypeVar

import numpy as np
from fastapi import APIRouter, Request
from starlette.concurrency import run_in_threadpool

import core
from service import rotations as glue
from service.fastjson import OrjsonResponse, OrjsonRoute
from service.models import (ApplyRequest, ApplyResponse, ComposeRequest, ConvertRequest, DistanceRequest,
                            DistanceResponse, FormatsResponse, FromVectorsRequest, InterpolateRequest,
                            InterpolateResponse, InverseRequest, Keyframe, MeanRequest, RotationResponse)
from service.problems import ProblemError
from service.settings import Settings

#: Rotations above which a request's core work leaves the event loop.
INLINE_LIMIT = 2048

#: Bezier's work budget, in slerps per sample-sized unit of MAX_BATCH.
BEZIER_WORK_PER_BATCH = 20

_PROBLEMS = {
    400: {"description": "Malformed JSON (NaN, Infinity and numbers beyond a double are not JSON).",
          "content": {"application/problem+json": {}}},
    413: {"description": "A batch above MAX_BATCH, or a body above MAX_BODY_BYTES.",
          "content": {"application/problem+json": {}}},
    415: {"description": "A body whose Content-Type is not JSON.", "content": {"application/problem+json": {}}},
    503: {"description": "Too many batch items in flight in this worker (MAX_INFLIGHT_ITEMS); retry after the "
                         "Retry-After seconds.", "content": {"application/problem+json": {}}},
    422: {"description": "An invalid rotation or field; `errors` names each offending field.",
          "content": {"application/problem+json": {}}},
}

router = APIRouter(prefix="/v1", route_class=OrjsonRoute, responses=_PROBLEMS)
T = TypeVar("T")


class WorkBudget:
    """Batch items in flight in this worker, capped at MAX_INFLIGHT_ITEMS so that memory stays bounded.

    Small requests (up to INLINE_LIMIT items) are not counted. A request that would pass the cap while others
    are in flight gets 503 with Retry-After; one alone may use the whole cap (MAX_BATCH bounds it). Reservations
    happen on the event loop, so no lock is needed.
    """

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self.in_flight = 0

    async def run(self, size: int, work: Callable[[], T]) -> T:
        if size <= INLINE_LIMIT:
            return work()
        if self.in_flight and self.in_flight + size > self.limit:
            raise ProblemError(
                503, "Server busy",
                f"Expected at most {self.limit} batch items in flight in this worker (MAX_INFLIGHT_ITEMS), got "
                f"{self.in_flight} in flight and {size} more; retry later",
                headers={"Retry-After": "1"}, type="urn:rotation-service:problem:busy")
        self.in_flight += size
        try:
            return await run_in_threadpool(work)
        finally:
            self.in_flight -= size


def _context(request: Request) -> tuple[Settings, WorkBudget]:
    """The app's settings and work budget, from its state.

    Read here rather than through ``Depends``: each dependency costs a
    resolution step on every request, measurable on single rotations.
    """
    state = request.app.state
    budget = getattr(state, "work_budget", None)
    if budget is None:
        budget = state.work_budget = WorkBudget(state.settings.max_inflight_items)
    return state.settings, budget


def _respond(body: dict[str, Any]) -> OrjsonResponse:
    return OrjsonResponse(body)


@router.post("/convert", response_model=RotationResponse, tags=["rotations"], name="convert",
             summary="Convert rotations to another format or convention")
async def convert(body: ConvertRequest, request: Request) -> OrjsonResponse:
    """Convert one rotation or a batch to the `to` format and conventions.

    2D rotations embed in 3D as turns about +z; a 3D rotation converts to 2D only when it is about z (its tilt
    is within the tolerance).
    """
    settings, budget = _context(request)

    def work() -> dict[str, Any]:
        decoded = glue.decode(body.rotation, ["body", "rotation"], settings)
        encoded = glue.encode(decoded.hub, decoded.dimension, glue.spec_of(body.to), single=decoded.single,
                              loc=["body", "rotation"], settings=settings)
        return glue.rotation_response(encoded, decoded.single,
                                      glue.input_warnings(decoded, body.rotation.format, settings),
                                      loc=["body", "rotation"])

    return _respond(await budget.run(body.rotation.count(), work))


@router.post("/compose", response_model=RotationResponse, tags=["rotations"], name="compose",
             summary="Compose rotations, the first applied first")
async def compose(body: ComposeRequest, request: Request) -> OrjsonResponse:
    """Compose `rotations` in list order: `rotations[0]` is applied first (in 3D the result is q_n ... q_1).

    Members hold one rotation or a batch of one common N; single members broadcast. All must have one
    dimension. `to` defaults to the first rotation's format and conventions.
    """
    settings, budget = _context(request)

    def work() -> dict[str, Any]:
        decoded = [glue.decode(r, ["body", "rotations", i], settings) for i, r in enumerate(body.rotations)]
        dimensions = {d.dimension for d in decoded}
        if len(dimensions) > 1:
            first_other = next(i for i, d in enumerate(decoded) if d.dimension != decoded[0].dimension)
            message = (f"Expected every rotation to have dimension {decoded[0].dimension}, got dimension "
                       f"{decoded[first_other].dimension} at rotations[{first_other}]")
            raise glue.invalid(["body", "rotations", first_other], message)
        dimension = decoded[0].dimension
        with glue.core_errors(["body", "rotations"]):
            hub = core.compose([d.hub for d in decoded], dimension)
        single = all(d.single for d in decoded)
        spec = glue.spec_of(body.to or body.rotations[0])
        encoded = glue.encode(hub, dimension, spec, single=single, loc=["body", "to"], settings=settings)
        warnings = [w for i, (d, r) in enumerate(zip(decoded, body.rotations)) for w in glue.input_warnings(d, r.format, settings, f"rotations[{i}]")]
        return glue.rotation_response(encoded, single, warnings)

    return _respond(await budget.run(sum(r.count() for r in body.rotations), work))


@router.post("/inverse", response_model=RotationResponse, tags=["rotations"], name="inverse",
             summary="Invert rotations")
async def inverse(body: InverseRequest, request: Request) -> OrjsonResponse:
    """The inverse of each rotation. `to` defaults to the rotation's format and conventions."""
    settings, budget = _context(request)

    def work() -> dict[str, Any]:
        decoded = glue.decode(body.rotation, ["body", "rotation"], settings)
        hub = core.inverse(decoded.hub, decoded.dimension)
        encoded = glue.encode(hub, decoded.dimension, glue.spec_of(body.to or body.rotation),
                              single=decoded.single, loc=["body", "rotation"], settings=settings)
        return glue.rotation_response(encoded, decoded.single,
                                      glue.input_warnings(decoded, body.rotation.format, settings),
                                      loc=["body", "rotation"])

    return _respond(await budget.run(body.rotation.count(), work))


@router.post("/apply", response_model=ApplyResponse, tags=["rotations"], name="apply",
             summary="Rotate vectors")
async def apply(body: ApplyRequest, request: Request) -> OrjsonResponse:
    """Rotate `vectors` by `rotation` (active rotation, v' = R v): one rotation with N vectors, N with N, or N
    with one. Vectors are [x, y] for 2D rotations and [x, y, z] for 3D ones.
    """
    settings, budget = _context(request)

    def work() -> dict[str, Any]:
        decoded = glue.decode(body.rotation, ["body", "rotation"], settings)
        points, single_vector = glue.vectors(body.vectors, decoded.dimension, ["body", "vectors"], settings)
        with glue.core_errors(["body", "vectors"]):
            rotated = core.apply(decoded.hub, points, decoded.dimension)
        glue.finite(rotated, ["body", "vectors"])
        return {"vectors": rotated[0] if single_vector and decoded.single else rotated}

    return _respond(await budget.run(body.rotation.count() + len(body.vectors), work))


@router.post("/distance", response_model=DistanceResponse, tags=["rotations"], name="distance",
             summary="Angle between rotations")
async def distance(body: DistanceRequest, request: Request) -> OrjsonResponse:
    """The geodesic angle between `a` and `b`, in [0, pi] rad or [0, 180] deg. Batches pair up one to one; a
    single rotation broadcasts. Both must have one dimension.
    """
    settings, budget = _context(request)

    def work() -> dict[str, Any]:
        a = glue.decode(body.a, ["body", "a"], settings)
        b = glue.decode(body.b, ["body", "b"], settings)
        if a.dimension != b.dimension:
            message = f"Expected `b` to have the dimension of `a` ({a.dimension}), got {b.dimension}"
            raise glue.invalid(["body", "b"], message)
        with glue.core_errors(["body", "b"]):
            angle = core.from_radians(core.distance(a.hub, b.hub, a.dimension), body.unit)
        return {"angle": float(angle[0]) if a.single and b.single else angle, "unit": body.unit}

    return _respond(await budget.run(body.a.count() + body.b.count(), work))


@router.post("/from-vectors", response_model=RotationResponse, tags=["rotations"], name="from_vectors",
             summary="The smallest rotation taking one direction onto another")
async def from_vectors(body: FromVectorsRequest, request: Request) -> OrjsonResponse:
    """The smallest rotation taking the direction of `source` onto that of `target` (Melax's method). Exactly
    opposite vectors give a half turn about `source x e_k` normalised, `e_k` the coordinate axis along which
    `source` is smallest. 2D vectors give a 2D rotation. `to` defaults to a wxyz quaternion (3D) or a complex
    number (2D). Batches of N pairs work too; a single vector broadcasts.
    """
    settings, budget = _context(request)

    def work() -> dict[str, Any]:
        dimension = len(body.source[0]) if isinstance(body.source[0], list) else len(body.source)
        source, single_source = glue.vectors(body.source, dimension, ["body", "source"], settings)
        target_dimension = len(body.target[0]) if isinstance(body.target[0], list) else len(body.target)
        target, single_target = glue.vectors(body.target, target_dimension, ["body", "target"], settings)
        with glue.core_errors(["body"], single={"source": single_source, "target": single_target}):
            hub = core.from_two_vectors(source, target)
        single = single_source and single_target
        spec = glue.spec_of(body.to) if body.to else ("quaternion" if dimension == 3 else "complex_2d", {})
        encoded = glue.encode(hub, dimension, spec, single=single, loc=["body", "to"], settings=settings)
        return glue.rotation_response(encoded, single, [])

    return _respond(await budget.run(len(body.source) + len(body.target), work))


@router.post("/mean", response_model=RotationResponse, tags=["rotations"], name="mean",
             summary="The mean rotation of a batch")
async def mean(body: MeanRequest, request: Request) -> OrjsonResponse:
    """The chordal L2 mean of the rotations, optionally weighted: the rotation nearest (in the Frobenius norm of
    matrices) to the weighted mean of their matrices, as scipy's `Rotation.mean`. Never a mean of Euler angles.
    `to` defaults to the rotation's format and conventions.
    """
    settings, budget = _context(request)

    def work() -> dict[str, Any]:
        decoded = glue.decode(body.rotation, ["body", "rotation"], settings)
        with glue.core_errors(["body"], single={"weights": False}):
            hub = core.mean(decoded.hub, decoded.dimension, body.weights)
        encoded = glue.encode(hub, decoded.dimension, glue.spec_of(body.to or body.rotation), single=True,
                              loc=["body", "rotation"], settings=settings)
        return glue.rotation_response(encoded, True, glue.input_warnings(decoded, body.rotation.format, settings))

    return _respond(await budget.run(body.rotation.count(), work))


@router.get("/formats", response_model=FormatsResponse, tags=["catalogue"], name="formats",
            summary="The catalogue of formats, conventions and interpolation methods")
async def formats() -> OrjsonResponse:
    """Every format with its dimension, value fields, conventions (values and default; null when required),
    output ranges, and the interpolation methods."""
    return _respond(_CATALOGUE)


def _catalogue() -> dict[str, Any]:
    methods = core.INTERPOLATION_METHODS
    return {
        "formats": [{
            "name": f.name, "dimension": f.dimension, "description": f.description, "fields": f.fields,
            "conventions": {name: {"values": list(c.values), "default": c.default, "description": c.description}
                            for name, c in f.conventions.items()},
            "output_ranges": f.output_ranges, "normalizable": f.normalizable,
        } for f in core.FORMATS.values()],
        "interpolation_methods": list(methods),
    }


_CATALOGUE = _catalogue()


@router.post("/interpolate", response_model=InterpolateResponse, tags=["interpolation"], name="interpolate",
             summary="Interpolate between keyframes, sampled at the times asked for")
async def interpolate(body: InterpolateRequest, request: Request) -> OrjsonResponse:
    """Sample an interpolation through `keyframes` (or from `start` at time 0 to `end` at time 1) at `samples`
    evenly spaced times over [first, last] time, endpoints included, or at the given `times`.

    `path: shortest` flips each quaternion or spinor into the hemisphere of the one before it; `direct` keeps
    the signs as given. `lerp` needs every keyframe in one format and convention. `to` defaults to the first
    keyframe's format and conventions. See the README's interpolation section for each method.
    """
    settings, budget = _context(request)
    keyframes = body.keyframes or [Keyframe(time=0.0, rotation=body.start), Keyframe(time=1.0, rotation=body.end)]
    count = body.samples if body.samples is not None else len(body.times)
    glue.check_batch(count, ["body", "samples" if body.times is None else "times"], settings)
    glue.check_batch(len(keyframes), ["body", "keyframes"], settings)
    if body.method == "bezier":
        # De Casteljau costs K (K - 1) / 2 slerps per sample
        slerps = count * len(keyframes) * (len(keyframes) - 1) // 2
        if slerps > BEZIER_WORK_PER_BATCH * settings.max_batch:
            message = (f"Expected at most {BEZIER_WORK_PER_BATCH} x MAX_BATCH slerps for bezier (samples x K (K - 1) "
                       f"/ 2 with K keyframes), got {slerps}: use fewer samples or keyframes")
            raise ProblemError(413, "Batch too large", message, errors=[{"loc": ["body", "keyframes"],
                                                                         "message": message}])

    def work() -> dict[str, Any]:
        where = (lambda i: ["body", "keyframes", i, "rotation"]) if body.keyframes else (
            lambda i: ["body", ("start", "end")[i]])
        decoded = [glue.decode(k.rotation, where(i), settings) for i, k in enumerate(keyframes)]
        for i, (d, k) in enumerate(zip(decoded, keyframes)):
            if not d.single:
                raise glue.invalid(where(i), f"Expected one rotation per keyframe, got a batch of {d.hub.shape[0]}")
            if d.dimension != decoded[0].dimension:
                raise glue.invalid(where(i), f"Expected every keyframe to have dimension {decoded[0].dimension}, "
                                             f"got dimension {d.dimension}")
        dimension = decoded[0].dimension
        times = np.array([k.time for k in keyframes])
        if body.samples is not None:
            samples = np.linspace(times[0], times[-1], body.samples)
        else:
            samples = np.array(body.times)
        first = keyframes[0].rotation
        rename = {"times": "samples"} if body.samples is not None else {}
        with glue.core_errors(["body"], rename=rename):
            if body.method == "lerp":
                for i, k in enumerate(keyframes):
                    if glue.spec_of(k.rotation) != glue.spec_of(first):
                        raise glue.invalid(where(i), "Expected every keyframe in the first one's format and "
                                           f"conventions for lerp ({first.format} {first.conventions()}), got "
                                           f"{k.rotation.format} {k.rotation.conventions()}")
                hub = core.lerp_keyframes(first.format, [k.rotation.values() for k in keyframes],
                                          first.conventions(), times, samples, path=body.path)
            else:
                hub = core.make_interpolator(body.method, times, np.concatenate([d.hub for d in decoded]),
                                             dimension=dimension, path=body.path)(samples)
        encoded = glue.encode(hub, dimension, glue.spec_of(body.to or first), single=False, loc=["body", "to"],
                              settings=settings)
        warnings = [w for i, (d, k) in enumerate(zip(decoded, keyframes))
                    for w in glue.input_warnings(d, k.rotation.format, settings, f"keyframe {i}")]
        response = glue.rotation_response(encoded, False, warnings)
        return {"times": samples, "rotations": response["rotation"], "method": body.method,
                "path": body.path, "warnings": response["warnings"]}

    return _respond(await budget.run(count, work))
