"""One v1 request, bytes in and bytes out: parse, validate, check sizes, compute, serialize.

Nothing here touches the network or the event loop, so the same function
serves a small request inline and a big one in a pool process
(``service.pool``). Each operation is a row of ``OPERATIONS``: its path, its
request and response models, the sizes of its batch dimensions (checked
against MAX_BATCH before any work) and its work function (model -> JSON
document, the route's body). ``service.routes.v1`` fills the table.

The costs are bounded before they are paid: JSON is parsed by orjson (C,
linear in the bytes); validation fails fast (see ``service.models``); the
problem lists at most ``MAX_ERRORS`` errors; and every batch dimension is
compared with MAX_BATCH before the core decodes anything.
"""

from __future__ import annotations

import inspect
import mmap
import os
import resource
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import orjson
from pydantic import BaseModel, ValidationError

import core
from service import binary
from service.fastjson import dumps
from service.models import FAST_ARRAY_MIN, FAST_ARRAYS
from service.problems import (
    BATCH_TOO_LARGE,
    MALFORMED_JSON,
    MAX_ERRORS,
    PROBLEM_MEDIA_TYPE,
    ProblemError,
    malformed_json_message,
    problem_body,
    rotation_problem,
    validation_problem,
)
from service.rotations import locate
from service.settings import Settings

JSON_MEDIA_TYPE = "application/json"

#: Work items (rotations, vectors, samples...) up to which a request is computed on the event loop.
INLINE_ITEMS = 2048


#: Bodies longer than this are weighed before orjson parses them; a shorter one's objects take 36 MiB at most.
WEIGH_ABOVE_BYTES = 1024 * 1024
#: At most what orjson's Python objects take (measured at the process's peak, over two million of each) per JSON
#: byte of each kind: an object or list opened (a dict or list, and its place in its parent: 2M `{}` took 206 MiB),
#: a comma (a value: 4M floats took 339 MiB), a colon (a member), a double quote (half a string) and a digit (a
#: long integer: 2M of 11 digits took 352 MiB). A body whose weight passes the room left under the process's
#: address-space ceiling is refused before parsing: orjson crashes the process, rather than raising MemoryError,
#: when an allocation fails.
_WEIGHTS = ((b"{", 112), (b"[", 112), (b",", 96), (b":", 112), (b'"', 96))
_DIGIT_WEIGHT = 10
_DIGITS = bytes.maketrans(b"0123456789", b"0" * 10)
#: Address space kept free beyond a body's weight, for the allocator's own rounding.
_SLACK_BYTES = 32 * 1024 * 1024
_PAGE_BYTES = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096


def parsed_weight(body: bytes) -> int:
    """An upper bound on the bytes of the Python objects that orjson makes of ``body`` (``_WEIGHTS``)."""
    weight = _WEIGHTS[2][1] + _DIGIT_WEIGHT * body.translate(_DIGITS).count(b"0")
    return weight + sum(cost * body.count(byte) for byte, cost in _WEIGHTS)


def statm_bytes(field: int) -> int | None:
    """Field ``field`` of /proc/self/statm in bytes (0: the address space mapped, 1: resident), or None where it
    is missing (not Linux)."""
    try:
        with open("/proc/self/statm", "rb") as statm:
            return int(statm.read().split()[field]) * _PAGE_BYTES
    except OSError:
        return None


def free_address_space() -> int | None:
    """Bytes this process may still map under its address-space ceiling (RLIMIT_AS: a pool process), or None."""
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    mapped = statm_bytes(0)
    return None if soft == resource.RLIM_INFINITY or mapped is None else soft - mapped


def _too_heavy(body: bytes, settings: Settings) -> ProblemError | None:
    """413 for a body whose parsed objects would not fit under this process's ceiling, before it is parsed."""
    free = free_address_space()
    if free is None:
        return None
    weight = parsed_weight(body)
    if weight + _SLACK_BYTES <= free:
        return None
    mib = 1024 * 1024
    message = (
        f"Expected a JSON body whose parsed values fit this worker's memory ceiling (MEMORY_LIMIT_MIB = "
        f"{settings.memory_limit_mib}), got {len(body)} bytes that would take about {weight // mib} MiB, where "
        f"{max(free - _SLACK_BYTES, 0) // mib} MiB are free: send a smaller batch, or its arrays as a binary batch"
    )
    return ProblemError.of(BATCH_TOO_LARGE, message, errors=[{"loc": ["body"], "message": message}])


#: Each batch dimension of a request: its location and its size.
Sizes = list[tuple[tuple[str | int, ...], int]]
#: An operation's work: a validated request (the model of its row) and the settings in, the JSON document out.
Work = Callable[[Any, Settings], dict[str, Any]]


@dataclass(frozen=True)
class Operation:
    """A row of the operation table: one v1 endpoint.

    ``sizes`` maps each batch dimension of a validated request to its
    location, for the MAX_BATCH check; their sum is the request's work.
    ``run`` is the endpoint itself: a validated request and the settings in,
    the JSON document out (numpy arrays allowed). ``blame`` locates a core
    error that ``run`` let through (the inputs' own errors are located as
    they are decoded): the request and the error in, the ``loc`` out.
    """

    name: str
    path: str
    request: type[BaseModel]
    response: type[BaseModel]
    sizes: Callable[[Any], Sizes]
    run: Work
    summary: str
    tags: tuple[str, ...]
    blame: Callable[[Any, core.RotationError], list[str | int]]
    description: str = field(default="", repr=False)
    #: Work beyond the sizes, in work items (bezier's slerps), for where it runs and what the pool admits.
    work: Callable[[Any], int] | None = field(default=None, repr=False)


OPERATIONS: dict[str, Operation] = {}


def _blame_body(body: Any, error: core.RotationError) -> list[str | int]:
    return locate(["body"], error)


def operation(
    path: str,
    request: type[BaseModel],
    response: type[BaseModel],
    *,
    sizes: Callable[[Any], Sizes],
    summary: str,
    tags: tuple[str, ...],
    blame: Callable[[Any, core.RotationError], list[str | int]] = _blame_body,
    work: Callable[[Any], int] | None = None,
) -> Callable[[Work], Work]:
    """Register ``run`` as the operation at ``path`` (``/v1/convert``); its docstring documents it. ``work``:
    its work beyond the sizes (``Operation.work``)."""

    def register(run: Work) -> Work:
        OPERATIONS[path] = Operation(
            run.__name__,
            path,
            request,
            response,
            sizes,
            run,
            summary,
            tags,
            blame,
            inspect.cleandoc(run.__doc__ or ""),
            work,
        )
        return run

    return register


@dataclass(frozen=True)
class Reply:
    """An HTTP reply, ready to send."""

    status: int
    body: bytes
    media_type: str = JSON_MEDIA_TYPE
    headers: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class Parsed:
    """A request that passed validation and the MAX_BATCH checks; ``work`` is its total size."""

    model: Any
    work: int


def problem_reply(problem: ProblemError, *, instance: str, request_id: str | None) -> Reply:
    """The reply of ``problem``, for ``instance`` (the request path)."""
    body = problem_body(instance, request_id, problem)
    headers = tuple((name.lower(), value) for name, value in (problem.headers or {}).items())
    return Reply(problem.status, orjson.dumps(body), PROBLEM_MEDIA_TYPE, headers)


def parse(
    op: Operation,
    body: bytes | mmap.mmap,
    settings: Settings,
    *,
    request_id: str | None = None,
    content_type: bytes | None = None,
) -> Parsed | Reply:
    """Parse and validate ``body`` for ``op``, and check its sizes against MAX_BATCH; a Reply on failure.

    A multipart ``content_type`` makes ``body`` a binary batch (``service.binary``): its JSON part is parsed,
    and its references are replaced by the arrays of the other parts before validation.
    """
    parts: dict[str, memoryview] | None = None
    if binary.is_multipart(content_type):
        assert content_type is not None
        try:
            json_part, parts = binary.split(body, content_type)
        except ProblemError as error:
            return problem_reply(error, instance=op.path, request_id=request_id)
        body = bytes(json_part)
    elif isinstance(body, mmap.mmap):  # a big body from a pool process's file
        body = body[:]
    if not body:
        return problem_reply(validation_problem([], prefix=("body",)), instance=op.path, request_id=request_id)
    if len(body) > WEIGH_ABOVE_BYTES:
        heavy = _too_heavy(body, settings)
        if heavy is not None:
            return problem_reply(heavy, instance=op.path, request_id=request_id)
    try:
        document = orjson.loads(body)
    except SystemError as error:  # orjson met an allocation that failed, and returned with MemoryError set
        raise MemoryError(str(error)) from None
    except orjson.JSONDecodeError as error:
        if "memory" in error.msg:  # orjson could not allocate: the worker's memory ceiling, not the client's JSON
            raise MemoryError(error.msg) from None
        message = malformed_json_message(error.pos, error.msg, body)
        problem = ProblemError.of(MALFORMED_JSON, message, errors=[{"loc": ["body", error.pos], "message": message}])
        return problem_reply(problem, instance=op.path, request_id=request_id)
    # A body too short to hold a list of FAST_ARRAY_MIN numbers skips the count.
    fast = len(body) > 2 * FAST_ARRAY_MIN and body.count(b"true") + body.count(b"false") == _fields_of_bool(document)
    context = {FAST_ARRAYS: fast}
    try:
        if parts is not None:
            document = binary.resolve(document, parts)
        model = op.request.model_validate(document, context=context)
    except ProblemError as error:
        return problem_reply(error, instance=op.path, request_id=request_id)
    except ValidationError as error:
        count = error.error_count()
        raw = error.errors(include_url=False, include_context=True)[:MAX_ERRORS]
        return problem_reply(
            validation_problem(raw, count, prefix=("body",), model=op.request), instance=op.path, request_id=request_id
        )
    try:
        return Parsed(model, check_sizes(op, model, settings))
    except ProblemError as error:
        return problem_reply(error, instance=op.path, request_id=request_id)


def _fields_of_bool(document: Any) -> int:
    """How many object members of ``document`` are booleans (``"normalize": true``), not looking into number lists.

    When every ``true`` and ``false`` of the body is one of these, no boolean
    stands in a list of numbers, and numpy may read those lists
    (``service.models.numpy_batch``). A string that holds the word only makes
    the counts differ, and pydantic reads the lists then.
    """
    count = 0
    pending = [document]
    while pending:
        item = pending.pop()
        if isinstance(item, dict):
            for value in item.values():
                if isinstance(value, bool):
                    count += 1
                elif isinstance(value, (dict, list)):
                    pending.append(value)
        elif isinstance(item, list) and item and isinstance(item[0], dict):
            pending.extend(item)
    return count


def check_sizes(op: Operation, model: Any, settings: Settings) -> int:
    """Refuse any batch dimension above MAX_BATCH with 413, before any work; returns the total work."""
    work = 0
    for loc, size in op.sizes(model):
        if size > settings.max_batch:
            message = f"Expected at most {settings.max_batch} items (MAX_BATCH), got {size}"
            raise ProblemError.of(BATCH_TOO_LARGE, message, errors=[{"loc": ["body", *loc], "message": message}])
        work += size
    return work + (op.work(model) if op.work is not None else 0)


def run(
    op: Operation, parsed: Parsed, settings: Settings, *, request_id: str | None = None, multipart: bool = False
) -> Reply:
    """Compute a parsed request and serialize its reply (``multipart``: with its arrays as .npy parts); errors
    become problem replies."""
    document = compute(op, parsed, settings, request_id=request_id)
    if isinstance(document, Reply):
        return document
    if multipart:
        media_type, pieces = binary.reply(document)
        return Reply(200, b"".join(pieces), media_type)
    return Reply(200, dumps(document))


def compute(
    op: Operation, parsed: Parsed, settings: Settings, *, request_id: str | None = None
) -> dict[str, Any] | Reply:
    """The JSON document of a parsed request, or the problem reply of its failure."""
    try:
        return op.run(parsed.model, settings)
    except ProblemError as error:
        return problem_reply(error, instance=op.path, request_id=request_id)
    except core.RotationError as error:
        return problem_reply(
            rotation_problem(error, op.blame(parsed.model, error)), instance=op.path, request_id=request_id
        )


def execute_document(
    path: str,
    body: bytes | mmap.mmap,
    settings: Settings,
    request_id: str | None = None,
    content_type: bytes | None = None,
) -> dict[str, Any] | Reply:
    """The whole request, whatever its size: its JSON document, or a problem reply (what a pool process runs)."""
    op = OPERATIONS[path]
    parsed = parse(op, body, settings, request_id=request_id, content_type=content_type)
    if isinstance(parsed, Reply):
        return parsed
    return compute(op, parsed, settings, request_id=request_id)
