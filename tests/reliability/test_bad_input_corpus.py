"""Gate 2: a table of malformed requests, each with its expected status, message fragment and field.

Every entry must answer a 4xx ``application/problem+json`` with ``type``, ``title``, ``status`` and
``detail``, never a 5xx. ``fragment`` must occur in ``detail``. ``loc`` lists names that must appear, in
order, in the ``loc`` of one of the ``errors`` (a 422 also carries the union tags pydantic adds, such as
``quaternion`` or ``single``, between them); a 400 for unparsable JSON names the byte position instead.

Duplicate keys: like every common JSON parser (orjson, Python's json, JavaScript's JSON.parse) the service
keeps the *last* occurrence of a key. That is the documented behaviour (docs/reliability.md), tested below
both ways: a valid first and an invalid last value fails; an invalid first and a valid last succeeds.

The ``/v1/interpolate`` entries activate by themselves once the app has that route.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import pytest
from fastapi import FastAPI

from service.app import create_app
from service.settings import Settings

from ._client import InProcessClient

pytestmark = [pytest.mark.reliability]

PROBLEM = "application/problem+json"
#: The app for entries that need small limits: 4 KiB bodies and batches of at most 10.
SMALL = {"max_body_bytes": 4096, "max_batch": 10}

Q = {"format": "quaternion", "quaternion": [1, 0, 0, 0]}
TO_MATRIX = {"format": "matrix"}
KEYFRAMES = [
    {"time": 0, "rotation": Q},
    {"time": 1, "rotation": {"format": "axis_angle", "axis": [0, 0, 1], "angle": 90, "unit": "deg"}},
]


def convert(rotation: Any, to: Any = TO_MATRIX, **extra: Any) -> dict[str, Any]:
    return {"rotation": rotation, "to": to, **extra}


def quaternion(value: Any, **extra: Any) -> dict[str, Any]:
    return {"format": "quaternion", "quaternion": value, **extra}


def matrix(value: Any) -> dict[str, Any]:
    return {"format": "matrix", "matrix": value}


def euler(**fields: Any) -> dict[str, Any]:
    return {"format": "euler", "angles": [10, 20, 30], "sequence": "ZYX", "frame": "intrinsic", "unit": "deg", **fields}


def interpolate(**fields: Any) -> dict[str, Any]:
    return {"keyframes": KEYFRAMES, "samples": 5, **fields}


@dataclass(frozen=True)
class Bad:
    """One malformed request and what it must get back."""

    id: str
    path: str
    body: Any  # JSON-serialisable, or raw bytes sent as they are
    status: int
    fragment: str
    loc: tuple[str | int, ...] | None = None
    headers: dict[str, str] = field(default_factory=dict)
    settings: dict[str, int] = field(default_factory=dict)
    chunked: bool = False

    def content(self) -> bytes:
        return self.body if isinstance(self.body, bytes) else json.dumps(self.body).encode()


NAN = b'{"rotation": {"format": "quaternion", "quaternion": [NaN, 0, 0, 0]}, "to": {"format": "matrix"}}'
NOT_JSON = "JSON has no NaN or Infinity"

CORPUS = [
    # Literals that are not JSON numbers: refused by the parser (400), position given.
    Bad("nan-literal", "/v1/convert", NAN, 400, NOT_JSON, ("body",)),
    Bad(
        "infinity-literal",
        "/v1/convert",
        b'{"rotation": {"format": "angle_2d", "angle": Infinity}, "to": {"format": "matrix_2d"}}',
        400,
        NOT_JSON,
    ),
    Bad(
        "minus-infinity-literal",
        "/v1/apply",
        b'{"rotation": {"format": "quaternion", "quaternion": [1, 0, 0, 0]}, "vectors": [-Infinity, 0, 0]}',
        400,
        NOT_JSON,
    ),
    Bad(
        "1e400-overflows-double",
        "/v1/convert",
        b'{"rotation": {"format": "quaternion", "quaternion": [1e400, 0, 0, 0]}, "to": {"format": "matrix"}}',
        400,
        "number is infinity",
    ),
    Bad(
        "nan-in-weights",
        "/v1/mean",
        b'{"rotation": {"format": "quaternion", "quaternion": [[1, 0, 0, 0], [1, 0, 0, 0]]}, "weights": [1, NaN]}',
        400,
        NOT_JSON,
    ),
    # Strings and booleans where numbers belong.
    Bad(
        "string-quaternion-component",
        "/v1/convert",
        convert(quaternion(["1", 0, 0, 0])),
        422,
        "Expected a number at `body.rotation.quaternion[0]`, got '1'",
        ("body", "rotation", "quaternion", 0),
    ),
    Bad(
        "string-angle",
        "/v1/convert",
        convert({"format": "angle_2d", "angle": "30"}, {"format": "matrix_2d"}),
        422,
        "Expected a number at `body.rotation.angle`, got '30'",
        ("body", "rotation", "angle"),
    ),
    Bad(
        "string-matrix-entry",
        "/v1/convert",
        convert(matrix([[1, 0, 0], [0, "1", 0], [0, 0, 1]]), {"format": "quaternion"}),
        422,
        "Expected a number",
        ("body", "rotation", "matrix", 1, 1),
    ),
    Bad(
        "boolean-component",
        "/v1/convert",
        convert(quaternion([True, 0, 0, 0])),
        422,
        "Expected a number",
        ("body", "rotation", "quaternion", 0),
    ),
    Bad(
        "string-vector",
        "/v1/apply",
        {"rotation": Q, "vectors": ["1", "0", "0"]},
        422,
        "Expected a number",
        ("body", "vectors", 0),
    ),
    Bad(
        "string-weight",
        "/v1/mean",
        {"rotation": quaternion([[1, 0, 0, 0], [1, 0, 0, 0]]), "weights": [1, "2"]},
        422,
        "Expected a number at `body.weights[1]`, got '2'",
        ("body", "weights", 1),
    ),
    Bad(
        "null-quaternion",
        "/v1/convert",
        convert(quaternion(None)),
        422,
        "Expected a list at `body.rotation.quaternion`, got null",
        ("body", "rotation", "quaternion"),
    ),
    # Nesting of the wrong depth or size.
    Bad(
        "quaternion-too-deep",
        "/v1/convert",
        convert(quaternion([[[1, 0, 0, 0]]])),
        422,
        "Expected a number",
        ("body", "rotation", "quaternion"),
    ),
    Bad(
        "matrix-flat",
        "/v1/convert",
        convert(matrix([1, 0, 0, 0, 1, 0, 0, 0, 1]), {"format": "quaternion"}),
        422,
        "Expected exactly 3 items at `body.rotation.matrix`, got 9",
        ("body", "rotation", "matrix"),
    ),
    Bad(
        "quaternion-three-components",
        "/v1/convert",
        convert(quaternion([1, 0, 0])),
        422,
        "Expected exactly 4 items at `body.rotation.quaternion`, got 3",
        ("body", "rotation", "quaternion"),
    ),
    Bad(
        "matrix-3x2",
        "/v1/convert",
        convert(matrix([[1, 0], [0, 1], [0, 0]]), {"format": "quaternion"}),
        422,
        "Expected exactly 3 items",
        ("body", "rotation", "matrix"),
    ),
    Bad(
        "vectors-too-deep",
        "/v1/apply",
        {"rotation": Q, "vectors": [[[1, 0, 0]]]},
        422,
        "Expected a number",
        ("body", "vectors"),
    ),
    Bad(
        "ragged-vectors",
        "/v1/apply",
        {"rotation": Q, "vectors": [[1, 0, 0], [1, 0]]},
        422,
        "Expected exactly 3 items",
        ("body", "vectors", 1),
    ),
    Bad("body-is-array", "/v1/convert", [1, 2], 422, "Expected an object, got [1,2]", ("body",)),
    Bad("body-is-null", "/v1/convert", None, 422, "Expected an object, got null", ("body",)),
    Bad("empty-body", "/v1/convert", b"", 422, "Expected a JSON request body, got none", ("body",)),
    # Empty batches.
    Bad(
        "empty-quaternion-batch",
        "/v1/convert",
        convert(quaternion([])),
        422,
        "Expected exactly 4 items",
        ("body", "rotation", "quaternion"),
    ),
    Bad(
        "empty-inner-batch",
        "/v1/convert",
        convert(quaternion([[]])),
        422,
        "Expected exactly 4 items",
        ("body", "rotation", "quaternion", 0),
    ),
    Bad("empty-compose", "/v1/compose", {"rotations": []}, 422, "Expected at least 1 item", ("body", "rotations")),
    Bad(
        "empty-vectors",
        "/v1/apply",
        {"rotation": Q, "vectors": []},
        422,
        "Expected exactly 3 items",
        ("body", "vectors"),
    ),
    Bad(
        "empty-angle-batch",
        "/v1/convert",
        convert({"format": "axis_angle", "axis": [0, 0, 1], "angle": []}),
        422,
        "at least 1 item",
        ("body", "rotation", "angle"),
    ),
    Bad(
        "empty-weights",
        "/v1/mean",
        {"rotation": quaternion([[1, 0, 0, 0], [1, 0, 0, 0]]), "weights": []},
        422,
        "at least 1 item",
        ("body", "weights"),
    ),
    # Batches of mismatched lengths.
    Bad(
        "axis-angle-lengths",
        "/v1/convert",
        convert({"format": "axis_angle", "axis": [[0, 0, 1], [0, 1, 0]], "angle": [1, 2, 3]}),
        422,
        "same number of rotations, got 2 axes and 3 angles",
        ("body", "rotation", "angle"),
    ),
    Bad(
        "compose-lengths",
        "/v1/compose",
        {"rotations": [quaternion([[1, 0, 0, 0]] * 2), quaternion([[1, 0, 0, 0]] * 3)]},
        422,
        "got lengths [2, 3]",
        ("body", "rotations"),
    ),
    Bad(
        "apply-lengths",
        "/v1/apply",
        {"rotation": quaternion([[1, 0, 0, 0]] * 2), "vectors": [[1, 0, 0]] * 3},
        422,
        "got 2 and 3",
        ("body", "vectors"),
    ),
    Bad(
        "distance-lengths",
        "/v1/distance",
        {"a": quaternion([[1, 0, 0, 0]] * 2), "b": quaternion([[1, 0, 0, 0]] * 3)},
        422,
        "got 2 and 3",
        ("body", "b"),
    ),
    Bad(
        "from-vectors-lengths",
        "/v1/from-vectors",
        {"source": [[1, 0, 0]] * 2, "target": [[0, 1, 0]] * 3},
        422,
        "got 2 and 3",
        ("body", "target"),
    ),
    Bad(
        "mean-weights-length",
        "/v1/mean",
        {"rotation": quaternion([[1, 0, 0, 0]] * 2), "weights": [1, 1, 1]},
        422,
        "one weight per rotation (2), got 3",
        ("body", "weights"),
    ),
    # Values that are no rotation.
    Bad(
        "zero-quaternion",
        "/v1/convert",
        convert(quaternion([0, 0, 0, 0])),
        422,
        "Expected a non-zero quaternion",
        ("body", "rotation", "quaternion"),
    ),
    Bad(
        "zero-quaternion-in-batch",
        "/v1/convert",
        convert(quaternion([[1, 0, 0, 0], [0, 0, 0, 0]])),
        422,
        "non-zero quaternion",
        ("body", "rotation", "quaternion", 1),
    ),
    Bad(
        "non-unit-quaternion",
        "/v1/convert",
        convert(quaternion([2, 0, 0, 0])),
        422,
        "Expected a unit quaternion",
        ("body", "rotation", "quaternion"),
    ),
    Bad(
        "non-orthogonal-matrix",
        "/v1/convert",
        convert(matrix([[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]), {"format": "quaternion"}),
        422,
        "Expected an orthogonal matrix",
        ("body", "rotation", "matrix"),
    ),
    Bad(
        "reflecting-matrix",
        "/v1/convert",
        convert(matrix([[1, 0, 0], [0, 1, 0], [0, 0, -1]]), {"format": "quaternion"}),
        422,
        "(a reflection)",
        ("body", "rotation", "matrix"),
    ),
    Bad(
        "rotation-vector-norm-overflows",
        "/v1/convert",
        convert({"format": "rotation_vector", "rotation_vector": [[0, 0, 1], [1.5e308, 1.5e308, 0]]}),
        422,
        "norm (the angle) fits a 64-bit float, got an overflow",
        ("body", "rotation", "rotation_vector", 1),
    ),
    Bad(
        "singular-matrix",
        "/v1/convert",
        convert(matrix([[0, 0, 0], [0, 0, 0], [0, 0, 0]]), {"format": "quaternion"}),
        422,
        "(a singular matrix)",
        ("body", "rotation", "matrix"),
    ),
    Bad(
        "reflecting-matrix-2d",
        "/v1/convert",
        convert({"format": "matrix_2d", "matrix": [[1, 0], [0, -1]]}, {"format": "angle_2d"}),
        422,
        "(a reflection)",
        ("body", "rotation", "matrix"),
    ),
    Bad(
        "zero-complex",
        "/v1/convert",
        convert({"format": "complex_2d", "complex": [0, 0]}, {"format": "angle_2d"}),
        422,
        "non-zero complex",
        ("body", "rotation", "complex"),
    ),
    Bad(
        "zero-axis",
        "/v1/convert",
        convert({"format": "axis_angle", "axis": [0, 0, 0], "angle": 1}),
        422,
        "non-zero axis",
        ("body", "rotation", "axis"),
    ),
    Bad(
        "zero-source-vector",
        "/v1/from-vectors",
        {"source": [0, 0, 0], "target": [0, 1, 0]},
        422,
        "non-zero `source`",
        ("body", "source"),
    ),
    Bad(
        "negative-weight",
        "/v1/mean",
        {"rotation": quaternion([[1, 0, 0, 0]] * 2), "weights": [1, -1]},
        422,
        "non-negative weights",
        ("body", "weights", 1),
    ),
    Bad(
        "all-zero-weights",
        "/v1/mean",
        {"rotation": quaternion([[1, 0, 0, 0]] * 2), "weights": [0, 0]},
        422,
        "at least one positive weight",
        ("body", "weights"),
    ),
    Bad(
        "mean-cancels-out",
        "/v1/mean",
        {"rotation": {"format": "angle_2d", "angle": [0, 3.141592653589793]}},
        422,
        "they cancel out",
        ("body",),
    ),
    # Conventions that do not exist.
    Bad(
        "sequence-XXY",
        "/v1/convert",
        convert(euler(sequence="XXY")),
        422,
        "got 'XXY'",
        ("body", "rotation", "sequence"),
    ),
    Bad("frame-local", "/v1/convert", convert(euler(frame="local")), 422, "got 'local'", ("body", "rotation", "frame")),
    Bad(
        "unit-grad",
        "/v1/convert",
        convert({"format": "angle_2d", "angle": 1, "unit": "grad"}, {"format": "matrix_2d"}),
        422,
        "got 'grad'",
        ("body", "rotation", "unit"),
    ),
    Bad("distance-unit-grad", "/v1/distance", {"a": Q, "b": Q, "unit": "grad"}, 422, "got 'grad'", ("body", "unit")),
    Bad(
        "order-xyz",
        "/v1/convert",
        convert(quaternion([1, 0, 0, 0], order="xyz")),
        422,
        "got 'xyz'",
        ("body", "rotation", "order"),
    ),
    Bad(
        "target-sequence-XXY",
        "/v1/convert",
        convert(Q, {"format": "euler", "sequence": "XXY", "frame": "intrinsic"}),
        422,
        "got 'XXY'",
        ("body", "to", "sequence"),
    ),
    Bad(
        "unknown-format",
        "/v1/convert",
        convert({"format": "quaternions", "quaternion": [1, 0, 0, 0]}),
        422,
        "'quaternions'",
        ("body", "rotation"),
    ),
    Bad(
        "missing-format",
        "/v1/convert",
        convert({"quaternion": [1, 0, 0, 0]}),
        422,
        "Expected the field `format` at `body.rotation.format`, got none",
        ("body", "rotation"),
    ),
    Bad(
        "missing-sequence",
        "/v1/convert",
        convert({"format": "euler", "angles": [1, 2, 3], "frame": "intrinsic"}),
        422,
        "Expected the field `sequence`",
        ("body", "rotation", "sequence"),
    ),
    Bad(
        "missing-target",
        "/v1/convert",
        {"rotation": Q},
        422,
        "Expected the field `to` at `body.to`, got none",
        ("body", "to"),
    ),
    # Unknown fields and duplicate keys.
    Bad(
        "unknown-top-level-field",
        "/v1/convert",
        convert(Q, extra=1),
        422,
        "Expected no field `extra` at `body.extra`, got 1",
        ("body", "extra"),
    ),
    Bad(
        "unknown-rotation-field",
        "/v1/convert",
        convert({**Q, "foo": 1}),
        422,
        "Expected no field `foo`",
        ("body", "rotation", "foo"),
    ),
    Bad(
        "values-in-target",
        "/v1/convert",
        convert(Q, {"format": "quaternion", "quaternion": [1, 0, 0, 0]}),
        422,
        "Expected no field `quaternion` at `body.to.quaternion`, got [1,0,0,0]",
        ("body", "to", "quaternion"),
    ),
    Bad(
        "misspelled-vectors",
        "/v1/apply",
        {"rotation": Q, "vector": [1, 0, 0]},
        422,
        "Expected the field `vectors`",
        ("body", "vectors"),
    ),
    Bad(
        "duplicate-key-last-invalid",
        "/v1/convert",
        b'{"rotation": {"format": "quaternion", "quaternion": [1, 0, 0, 0]}, '
        b'"rotation": {"format": "quaternion", "quaternion": [0, 0, 0, 0]}, "to": {"format": "matrix"}}',
        422,
        "non-zero quaternion",
        ("body", "rotation", "quaternion"),
    ),
    # 2D mixed with 3D.
    Bad(
        "compose-2d-3d",
        "/v1/compose",
        {"rotations": [{"format": "angle_2d", "angle": 1}, Q]},
        422,
        "got dimension 3 at rotations[1]",
        ("body", "rotations", 1),
    ),
    Bad(
        "distance-2d-3d",
        "/v1/distance",
        {"a": {"format": "angle_2d", "angle": 1}, "b": Q},
        422,
        "dimension of `a` (2), got 3",
        ("body", "b"),
    ),
    Bad(
        "apply-3d-rotation-2d-vector",
        "/v1/apply",
        {"rotation": Q, "vectors": [1, 2]},
        422,
        "shape (3,) or (N, 3), got (2,)",
        ("body", "vectors"),
    ),
    Bad(
        "from-vectors-2d-3d",
        "/v1/from-vectors",
        {"source": [1, 0], "target": [0, 1, 0]},
        422,
        "of one dimension, got 2 and 3",
        ("body", "target"),
    ),
    Bad(
        "tilted-3d-to-2d",
        "/v1/convert",
        convert({"format": "axis_angle", "axis": [1, 0, 0], "angle": 1}, {"format": "angle_2d"}),
        422,
        "rotation about the z axis",
        ("body", "rotation"),
    ),
    # Sizes: body above MAX_BODY_BYTES (4 KiB here), batches above MAX_BATCH (10 here) under that body limit.
    Bad(
        "oversized-body",
        "/v1/convert",
        convert(quaternion([[1, 0, 0, 0]] * 500)),
        413,
        "at most 4096 bytes, got Content-Length",
        settings=SMALL,
    ),
    Bad(
        "oversized-chunked-body",
        "/v1/convert",
        convert(quaternion([[1, 0, 0, 0]] * 500)),
        413,
        "at most 4096 bytes",
        settings=SMALL,
        chunked=True,
    ),
    Bad(
        "oversized-quaternion-batch",
        "/v1/convert",
        convert(quaternion([[1, 0, 0, 0]] * 11)),
        413,
        "at most 10 items (MAX_BATCH), got 11",
        ("body", "rotation"),
        settings=SMALL,
    ),
    Bad(
        "oversized-vector-batch",
        "/v1/apply",
        {"rotation": Q, "vectors": [[1, 0, 0]] * 11},
        413,
        "got 11",
        ("body", "vectors"),
        settings=SMALL,
    ),
    Bad(
        "oversized-compose-member",
        "/v1/compose",
        {"rotations": [Q, quaternion([[1, 0, 0, 0]] * 11)]},
        413,
        "got 11",
        ("body", "rotations", 1),
        settings=SMALL,
    ),
    # Transport: content type, truncation, encoding, depth.
    Bad(
        "content-type-text",
        "/v1/convert",
        convert(Q),
        415,
        "Send Content-Type: application/json",
        headers={"content-type": "text/plain"},
    ),
    Bad(
        "content-type-form",
        "/v1/convert",
        b"rotation=1",
        415,
        "Send Content-Type: application/json",
        headers={"content-type": "application/x-www-form-urlencoded"},
    ),
    Bad(
        "content-type-latin1-json",
        "/v1/convert",
        convert(Q),
        415,
        "Send Content-Type: application/json",
        headers={"content-type": "application/json; charset=latin-1"},
    ),
    Bad(
        "truncated-body",
        "/v1/convert",
        b'{"rotation": {"format": "quaternion", "quaternion": [1, 0,',
        400,
        "unexpected end of data",
        ("body",),
    ),
    Bad("invalid-utf8", "/v1/convert", b'\xff\xfe{"rotation": 1}', 400, "Expected valid JSON", ("body",)),
    Bad("nested-arrays-10000", "/v1/convert", b"[" * 10_000 + b"]" * 10_000, 400, "depth limit exceeded", ("body",)),
    Bad(
        "nested-objects-10000",
        "/v1/convert",
        b'{"a":' * 10_000 + b"1" + b"}" * 10_000,
        400,
        "depth limit exceeded",
        ("body",),
    ),
    Bad(
        "nested-value-10000",
        "/v1/convert",
        b'{"rotation": {"format": "quaternion", "quaternion": ' + b"[" * 10_000 + b"]" * 10_000 + b"}}",
        400,
        "depth limit exceeded",
        ("body",),
    ),
    # Interpolation (active once the route exists).
    Bad(
        "interpolate-samples-1",
        "/v1/interpolate",
        interpolate(samples=1),
        422,
        "Expected a number >= 2 at `body.samples`, got 1",
        ("body", "samples"),
    ),
    Bad(
        "interpolate-samples-float",
        "/v1/interpolate",
        interpolate(samples=5.0),
        422,
        "Expected an integer at `body.samples`, got 5.0",
        ("body", "samples"),
    ),
    Bad(
        "interpolate-time-out-of-range",
        "/v1/interpolate",
        interpolate(samples=None, times=[0.5, 1.5]),
        422,
        "Expected every time in [0, 1], got 1.5",
        ("body", "times"),
    ),
    Bad(
        "interpolate-time-before-start",
        "/v1/interpolate",
        interpolate(samples=None, times=[-0.1]),
        422,
        "Expected every time in [0, 1]",
        ("body", "times"),
    ),
    Bad(
        "interpolate-equal-keyframe-times",
        "/v1/interpolate",
        interpolate(keyframes=[{"time": 0, "rotation": Q}, {"time": 0, "rotation": Q}]),
        422,
        "strictly increasing keyframe times",
        ("body", "keyframes"),
    ),
    Bad(
        "interpolate-decreasing-keyframe-times",
        "/v1/interpolate",
        interpolate(keyframes=[{"time": 1, "rotation": Q}, {"time": 0, "rotation": Q}]),
        422,
        "strictly increasing keyframe times",
        ("body", "keyframes"),
    ),
    Bad(
        "interpolate-one-keyframe",
        "/v1/interpolate",
        interpolate(keyframes=[{"time": 0, "rotation": Q}]),
        422,
        "Expected at least 2 items at `body.keyframes`, got 1",
        ("body", "keyframes"),
    ),
    Bad(
        "interpolate-samples-and-times",
        "/v1/interpolate",
        interpolate(times=[0.5]),
        422,
        "Expected exactly one of `samples` and `times`, got both",
        ("body",),
    ),
    Bad(
        "interpolate-2d-3d-keyframes",
        "/v1/interpolate",
        interpolate(
            keyframes=[{"time": 0, "rotation": {"format": "angle_2d", "angle": 0}}, {"time": 1, "rotation": Q}]
        ),
        422,
        "dimension",
        ("body", "keyframes"),
    ),
    Bad(
        "interpolate-samples-over-max-batch",
        "/v1/interpolate",
        interpolate(samples=11),
        413,
        "got 11",
        ("body", "samples"),
        settings=SMALL,
    ),
]
CORPUS_BY_ID = {bad.id: bad for bad in CORPUS}


def _app_routes(app: FastAPI) -> set[str]:
    return set(app.openapi()["paths"])


_APPS: dict[tuple[tuple[str, int], ...], FastAPI] = {}


def app_for(settings: dict[str, int]) -> FastAPI:
    key = tuple(sorted(settings.items()))
    if key not in _APPS:
        _APPS[key] = create_app(Settings(**settings))
    return _APPS[key]


@pytest.fixture(scope="module")
def clients() -> Iterator[dict[tuple[tuple[str, int], ...], InProcessClient]]:
    opened: dict[tuple[tuple[str, int], ...], InProcessClient] = {}
    yield opened
    for client in opened.values():
        client.close()


def client_for(clients: dict, settings: dict[str, int]) -> InProcessClient:
    key = tuple(sorted(settings.items()))
    if key not in clients:
        clients[key] = InProcessClient(app_for(settings))
    return clients[key]


def _has_subsequence(loc: list[Any], names: tuple[Any, ...]) -> bool:
    position = 0
    for part in loc:
        if position < len(names) and part == names[position]:
            position += 1
    return position == len(names)


def send(client: InProcessClient, bad: Bad):
    headers = {"content-type": "application/json", **bad.headers}
    return client.request(
        "POST", bad.path, content=bad.content(), headers=headers, chunk_size=1024 if bad.chunked else None
    )


def test_corpus_is_large_enough() -> None:
    assert len(CORPUS) >= 50
    assert len(CORPUS_BY_ID) == len(CORPUS), "corpus ids must be unique"


@pytest.mark.parametrize("bad", CORPUS, ids=[bad.id for bad in CORPUS])
def test_malformed_request_gets_a_located_problem(bad: Bad, clients: dict) -> None:
    client = client_for(clients, bad.settings)
    if bad.path not in _app_routes(client.app):
        pytest.skip(f"{bad.path} is not a route of the app yet")
    response = send(client, bad)

    assert response.status_code < 500, f"server error for {bad.id}: {response.text[:500]}"
    assert response.status_code == bad.status, response.text[:500]
    assert response.headers["content-type"] == PROBLEM
    problem = response.json()
    assert {"type", "title", "status", "detail"} <= problem.keys()
    assert problem["status"] == bad.status
    assert problem["type"].startswith("urn:rotation-service:problem:")
    assert bad.fragment in problem["detail"], problem["detail"]
    if bad.loc is not None:
        locs = [error["loc"] for error in problem.get("errors", [])]
        assert locs, f"expected `errors` naming {bad.loc}, got {problem}"
        assert all(loc and loc[0] == "body" for loc in locs)
        assert any(_has_subsequence(loc, bad.loc) for loc in locs), f"expected a loc with {bad.loc}, got {locs}"
        assert all(error["message"] for error in problem["errors"])


def test_duplicate_keys_keep_the_last_value(clients: dict) -> None:
    """An invalid first ``rotation`` and a valid last one: the last wins, as in every common JSON parser."""
    body = (
        b'{"rotation": {"format": "quaternion", "quaternion": [0, 0, 0, 0]}, '
        b'"rotation": {"format": "quaternion", "quaternion": [1, 0, 0, 0]}, "to": {"format": "matrix"}}'
    )
    response = client_for(clients, {}).request(
        "POST", "/v1/convert", content=body, headers={"content-type": "application/json"}
    )
    assert response.status_code == 200, response.text
    assert response.json()["rotation"]["matrix"] == [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]


@pytest.mark.parametrize(
    "method, path, status", [("GET", "/v1/convert", 405), ("POST", "/v1/nowhere", 404), ("DELETE", "/healthz", 405)]
)
def test_wrong_path_or_method_is_a_problem(method: str, path: str, status: int, clients: dict) -> None:
    response = client_for(clients, {}).request(method, path)
    assert response.status_code == status
    assert response.headers["content-type"] == PROBLEM
    assert response.json()["status"] == status
