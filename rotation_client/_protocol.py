"""The client without I/O: each call is a generator that yields HTTP requests and is sent their responses.

``RotationClient`` and ``AsyncRotationClient`` drive the same generators; only their transport differs. A call
is a ``Plan``: the request document for a slice of its batch (``build``), the batch length of each operand that
splits alike, and how to read the reply. ``execute`` picks the wire form (binary from ``binary_threshold``
numbers), splits a batch beyond the server's limits into consecutive chunks, and merges their replies in order.
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Mapping
from dataclasses import dataclass
from typing import Any, Generic, TypeAlias, TypeVar

import httpx
import numpy as np

from rotation_client import _wire
from rotation_client._errors import RotationServiceError
from rotation_client._model import (
    VALUE_SHAPES,
    Catalogue,
    ConventionInfo,
    FormatInfo,
    Limits,
    Rotations,
    Target,
)

T = TypeVar("T")

#: Bytes a number takes in a JSON body, as estimated for splitting; in a binary body it takes 8.
JSON_BYTES_PER_NUMBER = 25
#: The share of a body limit kept free for what the estimate misses (brackets, longer numbers): 25 bytes a
#: number is at most 3% short, for the longest reprs ("-1.2345678901234567e-308,") in rows of brackets.
BODY_MARGIN = 1 / 32
#: The longest wait a ``Retry-After`` can ask for, in seconds.
MAX_RETRY_AFTER = 30.0


@dataclass(frozen=True)
class Request:
    """An HTTP request to send: ``pieces`` is the body (None for none), with its headers."""

    method: str
    path: str
    headers: Mapping[str, str]
    pieces: tuple[_wire.Piece, ...] | None = None


Exchange: TypeAlias = Generator[Request, httpx.Response, T]


@dataclass
class Session:
    """What a client keeps between calls: its binary threshold and the catalogue, once fetched."""

    binary_threshold: int
    catalogue: Catalogue | None = None


@dataclass(frozen=True)
class Plan(Generic[T]):
    """One call: ``build(None)`` is its whole request document and ``build(slice)`` that of a chunk, whose batch
    operands are cut to the slice (single rotations broadcast). ``lengths`` holds the batch length of each operand
    (None for a single one); it is empty for an operation that cannot be split."""

    path: str
    build: Callable[[slice | None], dict[str, Any]]
    parse: Callable[[dict[str, Any]], T]
    lengths: tuple[int | None, ...] = ()
    json_only: tuple[str, ...] = ()


def execute(plan: Plan[T], session: Session) -> Exchange[T]:
    """Send the plan's request, split when the server's limits need it, and read the reply.

    The catalogue (for its limits) is fetched once, and only for a request of at least ``binary_threshold``
    numbers, or one that a server refused as too large (413) before the limits were known.
    """
    document = plan.build(None)
    binary = _wire.count_numbers(document) >= session.binary_threshold
    if binary and plan.lengths and session.catalogue is None:
        yield from catalogue(session)
    try:
        return plan.parse((yield from _send_split(plan, document, binary, session)))
    except RotationServiceError as error:
        if error.status != 413 or not plan.lengths or session.catalogue is not None:
            raise
        yield from catalogue(session)
        if _slices(plan, document, binary, session.catalogue) is None:
            raise
        return plan.parse((yield from _send_split(plan, document, binary, session)))


def _send_split(plan: Plan[Any], document: dict[str, Any], binary: bool, session: Session) -> Exchange[Any]:
    slices = _slices(plan, document, binary, session.catalogue)
    if slices is None:
        return (yield from round_trip("POST", plan.path, document, binary, plan.json_only))
    replies = []
    for part in slices:
        replies.append((yield from round_trip("POST", plan.path, plan.build(part), binary, plan.json_only)))
    return merge(replies, [part.start for part in slices])


def _slices(plan: Plan[Any], document: dict[str, Any], binary: bool, catalogue: Catalogue | None) -> list[slice] | None:
    """Consecutive slices of the batch, each within the server's batch and body limits; None for one request."""
    batch = {n for n in plan.lengths if n is not None}
    if catalogue is None or len(batch) != 1:
        return None  # limits unknown, nothing to split, or lengths that disagree (the server says which)
    (total,) = batch
    limits = catalogue.limits
    envelope = plan.build(slice(0, 0))
    per_number = 8 if binary else JSON_BYTES_PER_NUMBER
    per_item = per_number * (_wire.count_numbers(document) - _wire.count_numbers(envelope)) / total
    fixed = (_wire.multipart_body(envelope, plan.json_only) if binary else _wire.json_body(envelope)).length
    limit = limits.max_binary_body_bytes if binary else limits.max_body_bytes
    room = limit * (1 - BODY_MARGIN) - fixed
    size = max(1, min(limits.max_batch, int(room // per_item) if per_item else total))
    if total <= size:
        return None
    return [slice(start, min(start + size, total)) for start in range(0, total, size)]


def round_trip(
    method: str, path: str, document: dict[str, Any] | None, binary: bool, json_only: tuple[str, ...] = ()
) -> Exchange[dict[str, Any]]:
    """One request and its reply document; a non-2xx reply raises RotationServiceError."""
    headers: dict[str, str] = {}
    pieces = None
    if document is not None:
        body = _wire.multipart_body(document, json_only) if binary else _wire.json_body(document)
        headers = {"Content-Type": body.content_type, "Content-Length": str(body.length)}
        if binary:
            headers["Accept"] = _wire.MULTIPART
        pieces = body.pieces
    response = yield Request(method, path, headers, pieces)
    if not response.is_success:
        raise RotationServiceError.of(response)
    return read_reply(response)


def read_reply(response: httpx.Response) -> dict[str, Any]:
    """The reply's document, JSON or multipart by its Content-Type, with its number arrays as float64 arrays."""
    content_type = response.headers.get("content-type", "")
    if content_type.lower().startswith(_wire.MULTIPART):
        _, document = _wire.from_multipart(content_type, response.content)
    else:
        document = _wire.from_json(response.content)
    if not isinstance(document, dict):
        raise ValueError(f"Expected a JSON object in the reply, got {type(document).__name__}")
    return document


def retry_delay(response: httpx.Response, attempt: int, max_retries: int) -> float | None:
    """Seconds to wait before retrying after ``response`` on attempt ``attempt`` (0 first), or None: only a 503
    with a ``Retry-After`` in seconds is retried, at most ``max_retries`` times, after at most 30 s."""
    header = response.headers.get("retry-after")
    if response.status_code != 503 or attempt >= max_retries or header is None:
        return None
    try:
        seconds = float(header)
    except ValueError:
        return None
    return min(max(seconds, 0.0), MAX_RETRY_AFTER)


def merge(replies: list[Any], offsets: list[int]) -> Any:
    """The reply of the whole batch from those of its chunks: arrays concatenated, warnings' indices shifted."""
    head = replies[0]
    if isinstance(head, np.ndarray):
        return np.concatenate(replies)
    if isinstance(head, dict):
        return {key: merge([reply[key] for reply in replies], offsets) for key in head}
    if isinstance(head, list):  # warnings: the only lists left once numbers are arrays
        return [
            {**item, "index": None if item.get("index") is None else item["index"] + offset}
            for reply, offset in zip(replies, offsets, strict=True)
            for item in reply
        ]
    return head


def catalogue(session: Session) -> Exchange[Catalogue]:
    """``GET /v1/formats``, fetched once per session; its value shapes also become known to ``Rotations.of``."""
    if session.catalogue is None:
        session.catalogue = parse_catalogue((yield from round_trip("GET", "/v1/formats", None, False)))
        for info in session.catalogue.formats.values():
            VALUE_SHAPES[info.name] = dict(info.value_shapes)
    return session.catalogue


def parse_catalogue(document: dict[str, Any]) -> Catalogue:
    formats = {
        f["name"]: FormatInfo(
            name=f["name"],
            dimension=int(f["dimension"]),
            description=f["description"],
            fields=dict(f["fields"]),
            value_shapes={name: tuple(int(n) for n in shape) for name, shape in f["value_shapes"].items()},
            conventions={
                name: ConventionInfo(tuple(c["values"]), c["default"], c["description"], bool(c.get("optional")))
                for name, c in f["conventions"].items()
            },
            output_ranges=dict(f["output_ranges"]),
            normalizable=bool(f["normalizable"]),
        )
        for f in document["formats"]
    }
    limits = document["limits"]
    return Catalogue(
        formats,
        tuple(document["interpolation_methods"]),
        Limits(
            int(limits["max_batch"]),
            int(limits["max_body_bytes"]),
            int(limits["max_binary_body_bytes"]),
            float(limits["tolerance"]),
        ),
        str(document.get("kernels", "unknown")),
    )


def rotation_json(rotation: Rotations, part: slice | None = None) -> dict[str, Any]:
    """A rotation object of a request: format, value fields (cut to ``part`` for a batch), conventions, normalize."""
    cut = part is not None and not rotation.single
    return {
        "format": rotation.format,
        **{name: values[part] if cut else values for name, values in rotation.values.items()},
        **rotation.conventions,
        "normalize": rotation.normalize,
    }


def target_json(target: Target) -> dict[str, Any]:
    return {"format": target.format, **target.conventions}


def batch_length(rotation: Rotations) -> int | None:
    return None if rotation.single else len(rotation)
