"""The examples of the OpenAPI document: every documented reply is one the server sends.

Only the requests are written here, as changes to each operation's request
example (its request model's ``examples``); the replies are made when the
document is built, with the default settings, by the code that answers
them: ``service.pipeline`` for a body (parse, validate, check sizes,
compute, serialize), the gateway's header check for a 415, the pool's
admission for a 503. ``tests/service/test_openapi_examples.py`` sends each
request to the app and compares its reply with the committed example, so
an example cannot drift from the server.

Each v1 operation documents:

* 200: the reply to its request example, and for each format of the table
  (``core.FORMATS``) the reply to a request that holds the format's example
  rotation, named by the format (operations that take a ``rotation``);
* 400, 413, 415, 503: one problem each; 422: a validation error and an
  invalid rotation (and, for interpolate, an invalid interpolation).

A 413 example is the size check's problem for a batch of MAX_BATCH + 1 at
the batch dimension its request fills (found on a batch of two), so that
building the document does not parse megabytes; the test sends the whole
batch.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from functools import cache
from typing import Any

import orjson

import core
from service import binary, pipeline
from service.fastjson import OrjsonResponse, dumps
from service.middleware import read_body_headers
from service.models import example_rotation
from service.pipeline import JSON_MEDIA_TYPE, OPERATIONS, Operation, Reply, problem_reply
from service.pool import MIB, WorkerPool, busy_reply
from service.problems import ProblemError
from service.routes import transforms as _transforms  # noqa: F401  (fills the operation table with /v1/transforms)
from service.routes.v1 import catalogue
from service.settings import Settings

#: The settings the examples are made with: the defaults, whatever the environment says.
DEFAULT_SETTINGS = Settings.model_construct()
#: The X-Request-ID of every example request, echoed in its problem's ``request_id``.
EXAMPLE_REQUEST_ID = "4bf92f3577b34da6a3ce929d0e0e4736"
#: What ``curl -d`` sends without ``-H 'Content-Type: application/json'``.
FORM_MEDIA_TYPE = "application/x-www-form-urlencoded"
#: The body of the 503 example, above the inline size, so that it needs the pool's budget.
BUSY_BODY_BYTES = MIB

#: A change to a request: the place (keys and indices) and the value put there.
Change = tuple[tuple[str | int, ...], Any]


@dataclass(frozen=True)
class Requests:
    """How one operation's documented requests are made from its request example.

    ``problems`` are the 422 examples by name, each a change to the request
    example; ``oversized(n)`` is a request with a batch of n; ``in_format(row)``
    is the request with the row's example rotation (None: the operation
    takes no rotation).
    """

    problems: Mapping[str, Change]
    oversized: Callable[[int], dict[str, Any]]
    in_format: Callable[[core.Format], dict[str, Any]] | None = None


def _angles(n: int) -> dict[str, Any]:
    """A batch of n 2D rotations, in the fewest bytes (two a rotation)."""
    return {"format": "angle_2d", "angle": [0] * n}


_ANGLE = {"format": "angle_2d", "angle": 0}


def _target(row: core.Format) -> dict[str, Any]:
    """The row's format as a target, with its example's conventions."""
    return {"format": row.name, **{c.name: row.example[c.name] for c in row.conventions if c.name in row.example}}


def _targets(dimension: int) -> list[dict[str, Any]]:
    """Every format of ``dimension`` as a target, with its example's conventions."""
    return [_target(row) for row in core.FORMATS.values() if row.dimension == dimension]


def _next_target(row: core.Format) -> dict[str, Any]:
    """The target of the row after ``row`` among those of its dimension (cyclically), with its example's conventions."""
    rows = [r for r in core.FORMATS.values() if r.dimension == row.dimension]
    return _target(rows[(rows.index(row) + 1) % len(rows)])


def _basis(dimension: int) -> list[list[int]]:
    """The first two unit vectors of ``dimension``."""
    return [[int(i == j) for j in range(dimension)] for i in range(2)]


def _poses_2d(n: int, batch: bool = True) -> dict[str, Any]:
    """n 2D poses (a batch, even of one, unless not ``batch``) at the identity, in few bytes."""
    if not batch:
        return {"format": "pose_2d", "rotation": _ANGLE, "translation": [0, 0]}
    return {"format": "pose_2d", "rotation": _angles(n), "translation": [[0, 0]] * n}


#: A 4x4 matrix whose last row is no (0, 0, 0, 1): no rigid transform.
_BAD_LAST_ROW = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [1, 0, 0, 1]]
#: A dual quaternion whose real and dual parts are not orthogonal: no rigid transform.
_OFF_DQ = [1, 0, 0, 0, 0.5, 0, 0, 0]

#: A quaternion of norm sqrt(2): no rotation.
_NOT_UNIT = [1, 0, 0, 1]

#: The documented requests of each v1 operation, by path.
REQUESTS: dict[str, Requests] = {
    "/v1/convert": Requests(
        {"validation_error": (("to", "unit"), "grad"), "invalid_rotation": (("rotation", "quaternion"), _NOT_UNIT)},
        lambda n: {"rotation": _angles(n), "to": {"format": "quaternion"}},
        lambda row: {"rotation": example_rotation(row), "to": _next_target(row)},
    ),
    "/v1/convert-many": Requests(
        {
            "validation_error": (("to", 1, "unit"), "grad"),
            "invalid_rotation": (("rotation", "quaternion"), _NOT_UNIT),
        },
        lambda n: {"rotation": _angles(n), "to": [{"format": "quaternion"}]},
        lambda row: {"rotation": example_rotation(row), "to": _targets(row.dimension)},
    ),
    "/v1/compose": Requests(
        {
            "validation_error": (("rotations", 0, "unit"), "degrees"),
            "invalid_rotation": (("rotations", 1, "axis"), [0, 0, 0]),
        },
        lambda n: {"rotations": [_angles(n), _ANGLE]},
        lambda row: {"rotations": [example_rotation(row), example_rotation(row)]},
    ),
    "/v1/inverse": Requests(
        {
            "validation_error": (("rotation", "frame"), "local"),
            "invalid_rotation": (("rotation",), {"format": "matrix", "matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}),
        },
        lambda n: {"rotation": _angles(n)},
        lambda row: {"rotation": example_rotation(row)},
    ),
    "/v1/apply": Requests(
        {
            "validation_error": (("vectors",), [[1, 0, 0], [0, 1]]),
            "invalid_rotation": (("rotation",), {"format": "quaternion", "quaternion": _NOT_UNIT}),
        },
        lambda n: {"rotation": _angles(n), "vectors": [1, 0]},
        lambda row: {"rotation": example_rotation(row), "vectors": _basis(row.dimension)},
    ),
    "/v1/distance": Requests(
        {"validation_error": (("unit",), "degrees"), "invalid_rotation": (("b",), {"format": "angle_2d", "angle": 1})},
        lambda n: {"a": _angles(n), "b": _ANGLE},
    ),
    "/v1/from-vectors": Requests(
        {"validation_error": (("to", "format"), "quaternions"), "invalid_rotation": (("source",), [0, 0, 0])},
        lambda n: {"source": [[1, 0]] * n, "target": [0, 1]},
    ),
    "/v1/mean": Requests(
        {
            "validation_error": (("rotation", "sequence"), "YPR"),
            "invalid_rotation": (("rotation",), {"format": "matrix", "matrix": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}),
        },
        lambda n: {"rotation": _angles(n)},
        lambda row: {"rotation": example_rotation(row)},
    ),
    "/v1/interpolate": Requests(
        {
            "validation_error": (("method",), "linear"),
            "invalid_rotation": (("keyframes", 0, "rotation"), {"format": "quaternion", "quaternion": _NOT_UNIT}),
            "invalid_interpolation": (("keyframes", 1, "time"), 0),
        },
        lambda n: {"start": _ANGLE, "end": _ANGLE, "samples": n},
    ),
    "/v1/change-frame": Requests(
        {"validation_error": (("to", "axes"), "FFU"), "invalid_rotation": (("rotation", "quaternion"), _NOT_UNIT)},
        lambda n: {
            "rotation": {"format": "mrp", "mrp": [0, 0, 0], "axes": "FLU"},
            "points": [[0, 0, 0]] * n,
            "to": {"format": "mrp", "axes": "RUF"},
        },
    ),
    "/v1/random": Requests(
        {"validation_error": (("to", "unit"), "grad")},
        lambda n: {"count": n},
        lambda row: {"count": 2, "seed": 42, "to": _target(row)},
    ),
    **{
        f"/v1/transforms/{name}": requests
        for name, requests in {
            "convert": Requests(
                {
                    "validation_error": (("to", "convention"), "columns"),
                    "invalid_rotation": (("transform",), {"format": "transform_matrix", "matrix": _BAD_LAST_ROW}),
                },
                lambda n: {"transform": _poses_2d(n), "to": {"format": "transform_matrix_2d"}},
            ),
            "compose": Requests(
                {
                    "validation_error": (("transforms", 0, "rotation", "unit"), "degrees"),
                    "invalid_rotation": (("transforms", 1), {"format": "dual_quaternion", "dual_quaternion": _OFF_DQ}),
                },
                lambda n: {"transforms": [_poses_2d(n), _poses_2d(1)]},
            ),
            "inverse": Requests(
                {
                    "validation_error": (("transform", "convention"), "rows"),
                    "invalid_rotation": (("transform", "matrix"), [[1, 0, 0], [0, -1, 0], [0, 0, 1]]),
                },
                lambda n: {"transform": _poses_2d(n)},
            ),
            "apply": Requests(
                {
                    "validation_error": (("points",), [[1, 0, 0], [0, 1]]),
                    "invalid_rotation": (
                        ("transform",),
                        {
                            "format": "pose_2d",
                            "rotation": {"format": "complex_2d", "complex": [0, 0]},
                            "translation": [0, 0],
                        },
                    ),
                },
                lambda n: {"transform": _poses_2d(n), "points": [0, 0]},
            ),
            "change-frame": Requests(
                {
                    "validation_error": (("to", "rotation", "axes"), "FFU"),
                    "invalid_rotation": (("transform", "rotation", "quaternion"), _NOT_UNIT),
                },
                lambda n: {
                    "transform": {"format": "exp_coords", "exp_coords": [0, 0, 0, 0, 0, 0], "axes": "FLU"},
                    "points": [[0, 0, 0]] * n,
                    "to": {"format": "exp_coords", "axes": "RUF"},
                },
            ),
            "distance": Requests(
                {"validation_error": (("unit",), "degrees"), "invalid_rotation": (("b",), _poses_2d(1))},
                lambda n: {"a": _poses_2d(n), "b": _poses_2d(1)},
            ),
            "mean": Requests(
                {
                    "validation_error": (("transform", "rotation", "unit"), "grad"),
                    "invalid_rotation": (("weights",), [1, -1]),
                },
                lambda n: {"transform": _poses_2d(n)},
            ),
            "interpolate": Requests(
                {
                    "validation_error": (("method",), "squad"),
                    "invalid_rotation": (("end",), {"format": "dual_quaternion", "dual_quaternion": _OFF_DQ}),
                },
                lambda n: {"start": _poses_2d(1, False), "end": _poses_2d(1, False), "samples": n},
            ),
            "blend": Requests(
                {"validation_error": (("method",), "lbs"), "invalid_rotation": (("weights",), [[1, -1]])},
                lambda n: {"bones": _poses_2d(1), "weights": [[1]] * n},
            ),
        }.items()
    },
}


@dataclass(frozen=True)
class Example:
    """One documented exchange: a request and the reply the server sends to it.

    ``request`` is the request's JSON when it is shown as a request example
    (the 200s); ``body`` makes the bytes sent, on demand (a 413's are
    megabytes). ``busy``: sent while other big requests hold the pool's
    whole budget.
    """

    name: str
    summary: str
    status: int
    media_type: str
    reply: Any
    body: Callable[[], bytes] = field(repr=False)
    method: str = "POST"
    request: Any = None
    content_type: str = JSON_MEDIA_TYPE
    busy: bool = False
    description: str = ""


def request_example(op: Operation) -> dict[str, Any]:
    """The first of the ``examples`` of ``op``'s request model."""
    extra = op.request.model_config.get("json_schema_extra")
    assert isinstance(extra, dict), f"{op.request.__name__} has no examples"
    examples = extra["examples"]
    assert isinstance(examples, list) and isinstance(examples[0], dict)
    return copy.deepcopy(examples[0])


def _changed(document: dict[str, Any], change: Change) -> dict[str, Any]:
    where, value = change
    changed = copy.deepcopy(document)
    node: Any = changed
    for key in where[:-1]:
        node = node[key]
    node[where[-1]] = copy.deepcopy(value)
    return changed


def _place(where: tuple[str | int, ...]) -> str:
    """``("rotations", 0, "unit")`` as ``rotations[0].unit``."""
    return "".join(f"[{k}]" if isinstance(k, int) else f".{k}" for k in where).lstrip(".")


def _served(op: Operation, body: bytes) -> Reply:
    """The reply to ``body``, as the gateway serves a small request: parse, then run."""
    parsed = pipeline.parse(op, body, DEFAULT_SETTINGS, request_id=EXAMPLE_REQUEST_ID)
    if isinstance(parsed, Reply):
        return parsed
    return pipeline.run(op, parsed, DEFAULT_SETTINGS, request_id=EXAMPLE_REQUEST_ID)


def _example(name: str, summary: str, reply: Reply, body: bytes | Callable[[], bytes], **fields: Any) -> Example:
    make = body if callable(body) else _constant(body)
    return Example(name, summary, reply.status, reply.media_type, orjson.loads(reply.body), make, **fields)


def _constant(body: bytes) -> Callable[[], bytes]:
    return lambda: body


def _successes(op: Operation, requests: Requests) -> list[Example]:
    """The reply to the request example, then one per format; each must be a 200."""
    shown = [("example", "The request example", "", request_example(op))]
    if requests.in_format is not None:
        shown += [
            (row.name, f"{row.name} ({row.dimension}D)", row.description, requests.in_format(row))
            for row in core.FORMATS.values()
        ]
    found = []
    for name, summary, description, request in shown:
        body = orjson.dumps(request)
        reply = _served(op, body)
        if reply.status != 200:
            raise ValueError(f"Expected a 200 for the {name!r} example of {op.path}, got {reply.body!r}")
        found.append(_example(name, summary, reply, body, request=request, description=description))
    return found


def _malformed(op: Operation) -> Example:
    """The request example with NaN for its first number: JSON has no NaN."""
    body, count = re.subn(rb"(?<=[\[:])-?[0-9][0-9.eE+-]*", b"NaN", orjson.dumps(request_example(op)), count=1)
    assert count == 1, f"the request example of {op.path} has no number"
    return _example("malformed_json", "NaN in the body: JSON has no NaN", _served(op, body), body)


def _invalid(op: Operation, name: str, change: Change) -> Example:
    body = orjson.dumps(_changed(request_example(op), change))
    reply = _served(op, body)
    title = orjson.loads(reply.body)["title"]
    summary = f"{title}: {_place(change[0])} = {orjson.dumps(change[1]).decode()}"
    return _example(name, summary, reply, body)


def _oversized(op: Operation, requests: Requests) -> Example:
    """A batch of MAX_BATCH + 1: the size check's problem at the dimension a batch of two fills."""
    model = op.request.model_validate(requests.oversized(2))
    loc = next(loc for loc, size in op.sizes(model) if size == 2)
    n = DEFAULT_SETTINGS.max_batch + 1
    try:
        pipeline.check_sizes(replace(op, sizes=lambda _: [(loc, n)]), None, DEFAULT_SETTINGS)
    except ProblemError as error:
        reply = problem_reply(error, instance=op.path, request_id=EXAMPLE_REQUEST_ID)
    else:
        raise AssertionError(f"a batch of {n} passed the size check of {op.path}")
    summary = f"A batch of {n} at {_place(loc)}, above MAX_BATCH"
    return _example("batch_too_large", summary, reply, lambda: orjson.dumps(requests.oversized(n)))


def _unsupported(op: Operation) -> Example:
    """The request example sent as a form, as ``curl -d`` does without a Content-Type."""
    body = orjson.dumps(request_example(op))
    headers = [(b"content-type", FORM_MEDIA_TYPE.encode()), (b"content-length", str(len(body)).encode())]
    rejection = read_body_headers(
        headers, DEFAULT_SETTINGS.max_body_bytes, DEFAULT_SETTINGS.binary_body_bytes
    ).rejection
    assert rejection is not None
    reply = problem_reply(rejection, instance=op.path, request_id=EXAMPLE_REQUEST_ID)
    return _example(
        "unsupported_media_type", f"Content-Type: {FORM_MEDIA_TYPE}", reply, body, content_type=FORM_MEDIA_TYPE
    )


def _busy(op: Operation) -> Example:
    """A big body (the request example padded with spaces) while other big requests hold the pool's whole budget."""
    example = orjson.dumps(request_example(op))
    pool = WorkerPool(DEFAULT_SETTINGS)
    assert pool.reserve(pool.budget) is None
    refused = pool.reserve(pool.cost(BUSY_BODY_BYTES))
    assert refused is not None
    summary = f"A {BUSY_BODY_BYTES // MIB} MiB body while the pool's budget is spent"
    reply = busy_reply(op.path, EXAMPLE_REQUEST_ID, refused)
    return _example("busy", summary, reply, lambda: example.ljust(BUSY_BODY_BYTES), busy=True)


@cache
def examples(path: str) -> tuple[Example, ...]:
    """The documented exchanges of the v1 path ``path``."""
    if path == "/v1/formats":
        reply = Reply(200, bytes(OrjsonResponse(catalogue(DEFAULT_SETTINGS)).body))
        return (_example("catalogue", "Every format of the table", reply, b"", method="GET"),)
    op, requests = OPERATIONS[path], REQUESTS[path]
    return (
        *_successes(op, requests),
        _malformed(op),
        _oversized(op, requests),
        _unsupported(op),
        *(_invalid(op, name, change) for name, change in requests.problems.items()),
        _busy(op),
    )


#: The v1 paths whose examples are documented: every operation, and the catalogue.
PATHS = ("/v1/formats", *OPERATIONS)


def add_examples(document: dict[str, Any]) -> None:
    """Give each v1 request and each of its documented responses the examples of ``examples(path)``.

    A reply whose status or media type the operation does not document is an error: the document would hide it.
    """
    for path in PATHS:
        for example in examples(path):
            operation = document["paths"][path][example.method.lower()]
            if example.request is not None:
                media = operation["requestBody"]["content"][JSON_MEDIA_TYPE]
                media.setdefault("examples", {})[example.name] = _entry(example, example.request)
            media = operation["responses"][str(example.status)]["content"][example.media_type]
            media.setdefault("examples", {})[example.name] = _entry(example, example.reply)


def binary_request(document: Any, place: str = "") -> tuple[Any, list[str]]:
    """A JSON request with each list of numbers made a reference to an .npy part named by its place."""
    if _numbers(document):
        return {"npy": place}, [place]
    names: list[str] = []
    if isinstance(document, dict):
        out = {}
        for key, value in document.items():
            out[key], inner = binary_request(value, f"{place}.{key}" if place else key)
            names += inner
        return out, names
    if isinstance(document, list):
        items = []
        for i, value in enumerate(document):
            item, inner = binary_request(value, f"{place}.{i}")
            items.append(item)
            names += inner
        return items, names
    return document, names


def _numbers(item: Any) -> bool:
    """Whether ``item`` is a non-empty list of numbers, or of such lists."""
    if not isinstance(item, list) or not item:
        return False
    return all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in item) or all(map(_numbers, item))


_NPY_PART = {
    "type": "string",
    "format": "binary",
    "description": "An .npy file (as np.save writes it) of little-endian float64 ('<f8'), in the shape of the field "
    "that references it.",
}


def add_binary_forms(document: dict[str, Any]) -> None:
    """Document the multipart (binary) form of each v1 operation's request and reply (``service.binary``)."""
    for path, op in OPERATIONS.items():
        operation = document["paths"][path]["post"]
        envelope, names = binary_request(request_example(op))
        request_part = {
            "type": "object",
            "description": f"The JSON request ({op.request.__name__}), in which any number array may be a reference "
            '{"npy": "<part name>"} to an .npy part.',
            "example": envelope,
        }
        operation["requestBody"]["content"][binary.MULTIPART_MEDIA_TYPE] = {
            "schema": {
                "type": "object",
                "required": [binary.REQUEST_PART, *names],
                "properties": {binary.REQUEST_PART: request_part, **{name: _NPY_PART for name in names}},
                "additionalProperties": _NPY_PART,
            },
            "encoding": {
                binary.REQUEST_PART: {"contentType": JSON_MEDIA_TYPE},
                **{name: {"contentType": binary.NPY_MEDIA_TYPE} for name in names},
            },
        }
        reply_part = {
            "type": "object",
            "description": f"The JSON reply ({op.response.__name__}), in which every array of numbers is a reference "
            '{"npy": "<part name>"} named by its place (rotation.matrix, vectors, times), to the .npy part after it.',
        }
        operation["responses"]["200"]["content"][binary.MULTIPART_MEDIA_TYPE] = {
            "examples": {"binary": _binary_reply_example(op)},
            "schema": {
                "type": "object",
                "required": [binary.RESPONSE_PART],
                "properties": {binary.RESPONSE_PART: reply_part},
                "additionalProperties": _NPY_PART,
            },
            "encoding": {binary.RESPONSE_PART: {"contentType": JSON_MEDIA_TYPE}},
        }


def _binary_reply_example(op: Operation) -> dict[str, Any]:
    """The multipart reply to the operation's first example: its JSON part as sent, and each array part's shape."""
    document = pipeline.execute_document(op.path, orjson.dumps(request_example(op)), DEFAULT_SETTINGS)
    assert not isinstance(document, Reply), document
    envelope, arrays = binary.references(document)
    value: dict[str, Any] = {binary.RESPONSE_PART: orjson.loads(dumps(envelope))}
    for name, array in arrays:
        value[name] = f"(.npy, float64, shape {array.shape})"
    return {"summary": "With Accept: multipart/form-data, the reply to the first example", "value": value}


def _entry(example: Example, value: Any) -> dict[str, Any]:
    """An OpenAPI Example Object; a copy, since the caller's document is its own."""
    entry = {"summary": example.summary, "value": copy.deepcopy(value)}
    if example.description:
        entry["description"] = example.description
    return entry
