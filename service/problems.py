"""RFC 9457 problem details (``application/problem+json``) for every error.

Each error response is one JSON object with ``type``, ``title``, ``status``,
``detail`` and ``instance`` (the request path), plus ``request_id`` when the
request has one and ``errors`` (a list of ``{"loc": [...], "message": str}``)
when particular inputs are at fault. Clients branch on ``type``, which is
stable; ``title`` is a fixed summary of the type and ``detail`` explains this
occurrence, reading "Expected <what>, got <actual>", as does every message
in ``errors`` (pydantic's own are reworded from their ``type`` and ``ctx``).
Each type has one status and one title, ``PROBLEM_TYPES``; raise
``ProblemError.of(TYPE, detail)`` and they follow.

==========================================================  ======  =========================================
``type``                                                    status  when
==========================================================  ======  =========================================
``urn:rotation-service:problem:malformed-json``             400     body is not JSON (also NaN, Infinity,
                                                                    numbers beyond a double such as 1e400)
``urn:rotation-service:problem:malformed-multipart``        400     a multipart (binary) body whose framing
                                                                    or part headers are broken
``urn:rotation-service:problem:not-found``                  404     no route has this path
``urn:rotation-service:problem:method-not-allowed``         405     path exists, method does not (``Allow``)
``urn:rotation-service:problem:request-timeout``            408     body did not arrive in time
``urn:rotation-service:problem:content-too-large``          413     body over ``MAX_BODY_BYTES`` (a multipart
                                                                    one over ``MAX_BINARY_BODY_BYTES``)
``urn:rotation-service:problem:unsupported-media-type``     415     body (or a part) sent with a Content-Type
                                                                    other than JSON (or multipart, or .npy)
``urn:rotation-service:problem:validation-error``           422     body, path or query fails the schema, or
                                                                    its batches' lengths do not pair up (the
                                                                    core's ``ShapeError``)
``urn:rotation-service:problem:invalid-rotation``           422     values are no valid rotation (the rest of
                                                                    the core's ``RotationError`` family)
``urn:rotation-service:problem:invalid-interpolation``      422     keyframes or times admit no interpolation
                                                                    (the core's ``InterpolationError``)
``urn:rotation-service:problem:batch-too-large``            413     a batch dimension over ``MAX_BATCH``,
                                                                    bezier work over 20 x ``MAX_BATCH``, or
                                                                    work beyond the worker's memory ceiling
``urn:rotation-service:problem:busy``                       503     the worker's pool is full; retry after
                                                                    ``Retry-After`` seconds
``urn:rotation-service:problem:internal-error``             500     a bug; the traceback is logged, not sent
``about:blank``                                             other   any other HTTP error; title is the
                                                                    status phrase
==========================================================  ======  =========================================
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from http import HTTPStatus
from typing import Any, cast

import orjson
from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from pydantic import BaseModel, ConfigDict, Field
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.responses import Response

from core import InterpolationError, RotationError, ShapeError
from service.models import public_loc

PROBLEM_MEDIA_TYPE = "application/problem+json"
_URN = "urn:rotation-service:problem:"

MALFORMED_JSON = _URN + "malformed-json"
MALFORMED_MULTIPART = _URN + "malformed-multipart"
NOT_FOUND = _URN + "not-found"
METHOD_NOT_ALLOWED = _URN + "method-not-allowed"
REQUEST_TIMEOUT = _URN + "request-timeout"
CONTENT_TOO_LARGE = _URN + "content-too-large"
UNSUPPORTED_MEDIA_TYPE = _URN + "unsupported-media-type"
VALIDATION_ERROR = _URN + "validation-error"
INVALID_ROTATION = _URN + "invalid-rotation"
INVALID_INTERPOLATION = _URN + "invalid-interpolation"
BATCH_TOO_LARGE = _URN + "batch-too-large"
BUSY = _URN + "busy"
INTERNAL_ERROR = _URN + "internal-error"
#: RFC 9457's type for a problem with no type of its own: its title is the status phrase.
ABOUT_BLANK = "about:blank"


@dataclass(frozen=True)
class ProblemType:
    """The fixed status and title of one problem type."""

    status: int
    title: str


#: Every problem type of the API (the table above, bar ``about:blank``).
PROBLEM_TYPES: dict[str, ProblemType] = {
    MALFORMED_JSON: ProblemType(400, "Malformed JSON"),
    MALFORMED_MULTIPART: ProblemType(400, "Malformed multipart body"),
    NOT_FOUND: ProblemType(404, "Not Found"),
    METHOD_NOT_ALLOWED: ProblemType(405, "Method Not Allowed"),
    REQUEST_TIMEOUT: ProblemType(408, "Request Timeout"),
    CONTENT_TOO_LARGE: ProblemType(413, "Content Too Large"),
    UNSUPPORTED_MEDIA_TYPE: ProblemType(415, "Unsupported Media Type"),
    VALIDATION_ERROR: ProblemType(422, "Invalid request"),
    INVALID_ROTATION: ProblemType(422, "Invalid rotation"),
    INVALID_INTERPOLATION: ProblemType(422, "Invalid interpolation"),
    BATCH_TOO_LARGE: ProblemType(413, "Batch too large"),
    BUSY: ProblemType(503, "Server busy"),
    INTERNAL_ERROR: ProblemType(500, "Internal Server Error"),
}

# The type of an error that has only a status: Starlette's own HTTP errors.
_BY_STATUS: dict[int, str] = {
    404: NOT_FOUND,
    405: METHOD_NOT_ALLOWED,
    408: REQUEST_TIMEOUT,
    413: CONTENT_TOO_LARGE,
    415: UNSUPPORTED_MEDIA_TYPE,
    422: VALIDATION_ERROR,
    500: INTERNAL_ERROR,
    503: BUSY,
}

#: Offending inputs listed in a validation problem; the detail counts the rest.
MAX_ERRORS = 20


def _status_phrase(status: int) -> str:
    try:
        return HTTPStatus(status).phrase
    except ValueError:
        return "Error"


class ProblemError(StarletteHTTPException):
    """An error that the service reports as one problem+json response.

    Raise ``ProblemError.of(TYPE, detail)``: the type's status and title come
    from ``PROBLEM_TYPES``, so no call site writes them. ``ProblemError.untyped(status, detail)``
    is an ``about:blank`` problem, titled by the status phrase.

    It is a Starlette ``HTTPException``, so that one raised while FastAPI
    reads a body (the body guards) reaches its handler as it is.

    Attributes
    ----------
    type, status, title : str, int, str
        The problem type URI and, from the table, its status and title.
    detail : str
        This occurrence, "Expected <what>, got <actual>".
    errors : list of dict or None
        Offending inputs, each ``{"loc": [...], "message": str}``.
    headers : mapping or None
        Response headers, such as ``Retry-After``.
    """

    def __init__(
        self,
        problem_type: str,
        status: int,
        title: str,
        detail: str,
        *,
        errors: list[dict[str, Any]] | None = None,
        headers: Mapping[str, str] | None = None,
    ) -> None:
        super().__init__(status, detail, dict(headers) if headers is not None else None)
        self.type = problem_type
        self.status = status
        self.title = title
        self.errors = errors

    @classmethod
    def of(
        cls,
        problem_type: str,
        detail: str,
        *,
        errors: list[dict[str, Any]] | None = None,
        headers: Mapping[str, str] | None = None,
    ) -> ProblemError:
        """The problem of ``problem_type`` (a key of ``PROBLEM_TYPES``), with its status and title."""
        kind = PROBLEM_TYPES[problem_type]
        return cls(problem_type, kind.status, kind.title, detail, errors=errors, headers=headers)

    @classmethod
    def untyped(
        cls,
        status: int,
        detail: str,
        *,
        errors: list[dict[str, Any]] | None = None,
        headers: Mapping[str, str] | None = None,
    ) -> ProblemError:
        """An ``about:blank`` problem: its title is the status phrase."""
        return cls(ABOUT_BLANK, status, _status_phrase(status), detail, errors=errors, headers=headers)

    def __str__(self) -> str:
        return self.detail

    def __repr__(self) -> str:
        return f"{type(self).__name__}(status={self.status!r}, title={self.title!r}, detail={self.detail!r})"


def problem_of(error: StarletteHTTPException) -> ProblemError:
    """``error`` as a problem: a ProblemError as it is, any other HTTP error by its status."""
    if isinstance(error, ProblemError):
        return error
    detail = error.detail if isinstance(error.detail, str) else str(error.detail)
    type_ = _BY_STATUS.get(error.status_code)
    if type_ is not None:
        return ProblemError.of(type_, detail, headers=error.headers)
    return ProblemError.untyped(error.status_code, detail, headers=error.headers)


def rotation_problem(error: RotationError, loc: Sequence[str | int] | None = None) -> ProblemError:
    """The 422 problem of a core error found at ``loc`` (by default ``body``, its field and its index).

    This is the one mapping from the core's errors to problems: an ``InterpolationError`` is an
    invalid interpolation, a ``ShapeError`` (a wrong shape, or batches of lengths that do not pair up) a
    validation error, any other ``RotationError`` an invalid rotation.
    """
    if loc is None:
        loc = ["body"] + ([error.field] if error.field else []) + ([error.index] if error.index is not None else [])
    if isinstance(error, ShapeError):  # the request's lengths, not its rotations
        return ProblemError.of(VALIDATION_ERROR, error.message, errors=[{"loc": [*loc], "message": error.message}])
    return invalid_problem([*loc], error.message, interpolation=isinstance(error, InterpolationError))


def invalid_problem(loc: Sequence[str | int], message: str, *, interpolation: bool = False) -> ProblemError:
    """A 422 problem for an invalid rotation (or interpolation) at ``loc``."""
    return ProblemError.of(
        INVALID_INTERPOLATION if interpolation else INVALID_ROTATION,
        message,
        errors=[{"loc": [*loc], "message": message}],
    )


class ProblemLocation(BaseModel):
    """One offending input of a problem."""

    model_config = ConfigDict(extra="forbid")

    loc: list[str | int] = Field(description="Path to the input: where it is (`body`, `query`), then keys and indices.")
    message: str = Field(description="What is wrong with it.")


class Problem(BaseModel):
    """RFC 9457 problem details, the body of every error response (documentation model)."""

    # The example is convert's documented 422 validation error (service.examples); a test keeps them equal.
    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {
                    "type": VALIDATION_ERROR,
                    "title": "Invalid request",
                    "status": 422,
                    "detail": "Expected one of 'rad', 'deg' at `body.to.unit`, got 'grad'",
                    "instance": "/v1/convert",
                    "request_id": "4bf92f3577b34da6a3ce929d0e0e4736",
                    "errors": [{"loc": ["body", "to", "unit"], "message": "Expected one of 'rad', 'deg', got 'grad'"}],
                }
            ]
        },
    )

    type: str = Field(description="Stable URI of the problem type; branch on this.")
    title: str = Field(description="Fixed summary of the type.")
    status: int = Field(description="The HTTP status code.")
    detail: str = Field(description='This occurrence, as "Expected <what>, got <actual>".')
    instance: str = Field(description="The request path.")
    # Absent rather than null when unknown: optional, not nullable.
    request_id: str = Field(
        default=None, description="The request's X-Request-ID: the client's, or one the server generated."
    )  # type: ignore[assignment]
    errors: list[ProblemLocation] = Field(
        default=None,  # type: ignore[arg-type]
        description="Each offending input, when known; absent otherwise.",
    )


def add_problem_schema(document: dict[str, Any]) -> None:
    """Give every ``application/problem+json`` response without a schema the ``Problem`` schema.

    Routes declare their error responses as ``{"content": {"application/problem+json": {}}}``;
    this fills in the shape once, for the docs and for schema-driven tests. Idempotent.
    """
    schemas = document.setdefault("components", {}).setdefault("schemas", {})
    schema = Problem.model_json_schema(ref_template="#/components/schemas/{model}")
    schemas.update(schema.pop("$defs", {}))
    schemas["Problem"] = schema
    for path_item in document.get("paths", {}).values():
        for operation in path_item.values():
            for response in operation.get("responses", {}).values():
                media = response.get("content", {}).get(PROBLEM_MEDIA_TYPE)
                if media is not None and "schema" not in media:
                    media["schema"] = {"$ref": "#/components/schemas/Problem"}


class ProblemResponse(Response):
    """A response whose body is a problem details object."""

    media_type = PROBLEM_MEDIA_TYPE

    def render(self, content: Any) -> bytes:
        return orjson.dumps(content)


def problem_body(instance: str, request_id: str | None, problem: ProblemError) -> dict[str, Any]:
    """The problem details object of ``problem``, for ``instance`` (the request path)."""
    body: dict[str, Any] = {
        "type": problem.type,
        "title": problem.title,
        "status": problem.status,
        "detail": problem.detail,
        "instance": instance,
    }
    if request_id is not None:
        body["request_id"] = request_id
    if problem.errors:
        body["errors"] = [{"loc": list(e["loc"]), "message": e["message"]} for e in problem.errors]
    return body


def problem_response(scope: Mapping[str, Any], problem: ProblemError) -> ProblemResponse:
    """Build the problem+json response of ``problem`` for the request described by ``scope``."""
    body = problem_body(scope.get("path", ""), scope.get("state", {}).get("request_id"), problem)
    return ProblemResponse(body, status_code=problem.status, headers=problem.headers)


def _format_loc(loc: Sequence[Any]) -> str:
    """Render ``("body", "rotations", 0, "w")`` as ``body.rotations[0].w``."""
    text = ""
    for part in loc:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text


#: Inputs up to this many characters are quoted in a message; longer ones are described.
_MAX_INPUT_CHARS = 40
#: The message of a request without a body.
NO_BODY_MESSAGE = "Expected a JSON request body, got none"


def _plural(count: int, noun: str) -> str:
    return f"{count} {noun}" if count == 1 else f"{count} {noun}s"


def _quotable(value: Any, nodes: int = _MAX_INPUT_CHARS) -> bool:
    """Whether ``value`` holds at most ``nodes`` values, lists and objects in all, found by looking at no more than
    that many: in JSON each takes a character at least, so one that holds more is too long to quote, and it is
    described without being written out (writing a list of a million objects, to measure it, took 250 MB)."""
    pending = [value]
    while pending:
        item = pending.pop()
        nodes -= 1
        if isinstance(item, Mapping | list | tuple):
            if len(item) > nodes:
                return False
            pending.extend(item.values() if isinstance(item, Mapping) else item)
        elif isinstance(getattr(item, "shape", None), tuple) and item.size > nodes:  # an .npy part's array
            return False
        elif nodes < 0:
            return False
    return nodes >= 0


def _got(value: Any) -> str:
    """The input as a client wrote it in JSON, or its JSON type and size when that is too long to quote."""
    if isinstance(getattr(value, "shape", None), tuple):  # a numpy array, from a binary body's .npy part
        return f"an array of shape {value.shape}"
    if isinstance(value, str):
        text = repr(value)
    elif isinstance(value, float) and not math.isfinite(value):
        text = "NaN" if math.isnan(value) else "Infinity" if value > 0 else "-Infinity"  # orjson would write null
    elif not _quotable(value):
        text = ""
    else:
        try:
            text = orjson.dumps(value, option=orjson.OPT_SERIALIZE_NUMPY).decode()
        except TypeError:  # an integer beyond 64 bits
            text = str(value) if isinstance(value, int) else ""
    if text and len(text) <= _MAX_INPUT_CHARS:
        return text
    if isinstance(value, str):
        return f"a string of {_plural(len(value), 'character')}"
    if isinstance(value, Mapping):
        return f"an object with {_plural(len(value), 'field')}"
    if isinstance(value, Sequence) or hasattr(value, "__len__"):
        return f"a list of {_plural(len(value), 'item')}"
    return "a value"


def _name(field: Any) -> str:
    """A field name for a message, cut short: a client may send any key."""
    text = str(field)
    return f"`{text}`" if len(text) <= _MAX_INPUT_CHARS else f"`{text[:_MAX_INPUT_CHARS]}...`"


#: What a value of each pydantic type error should have been.
_EXPECTED_TYPES = {
    "float_type": "a number",
    "float_parsing": "a number",
    "int_type": "an integer",
    "int_parsing": "an integer",
    "int_from_float": "an integer",
    "bool_type": "a boolean",
    "bool_parsing": "a boolean",
    "string_type": "a string",
    "list_type": "a list",
    "tuple_type": "a list",
    "set_type": "a list",
    "dict_type": "an object",
    "model_type": "an object",
    "model_attributes_type": "an object",
    "dataclass_type": "an object",
    "finite_number": "a finite number",
    "none_required": "null",
}
#: Pydantic's number bounds, as comparisons.
_BOUNDS = {
    "greater_than": ("gt", ">"),
    "greater_than_equal": ("ge", ">="),
    "less_than": ("lt", "<"),
    "less_than_equal": ("le", "<="),
}
#: Pydantic's prefixes of a validator's own message.
_RAISED = ("Value error, ", "Assertion failed, ")


def _schema_at(schema: Mapping[str, Any], loc: Sequence[Any]) -> Mapping[str, Any] | None:
    """The pydantic-core schema that validated ``loc`` (a raw error location, union tags included)."""
    definitions: dict[str, Any] = {}

    def unwrap(node: Mapping[str, Any]) -> Mapping[str, Any]:
        while True:
            kind = node.get("type")
            if kind == "definitions":
                definitions.update({d["ref"]: d for d in node["definitions"]})
                node = node["schema"]
            elif kind == "definition-ref":
                node = definitions[node["schema_ref"]]
            elif kind not in ("model-fields", "tagged-union", "list") and "schema" in node:
                node = node["schema"]  # models, fields, defaults, nullables, validator functions
            else:
                return node

    try:
        node = unwrap(schema)
        for part in loc:
            kind = node.get("type")
            if kind == "model-fields":
                node = node["fields"][part]
            elif kind == "tagged-union":
                node = node["choices"][part]
            elif kind == "list" and isinstance(part, int):
                node = node["items_schema"]
            else:
                return None
            node = unwrap(node)
    except (KeyError, TypeError):
        return None
    return node


def _length_message(error: Mapping[str, Any], model: type[BaseModel] | None) -> str:
    """ "Expected exactly 4 items, got 3": a list of one fixed length (``Len(n, n)``) says so."""
    ctx = error.get("ctx") or {}
    noun = "character" if isinstance(error.get("input"), str) else "item"
    low, high = ctx.get("min_length"), ctx.get("max_length")
    schema = _schema_at(model.__pydantic_core_schema__, error.get("loc", ())) if model is not None else None
    if schema is not None:
        low, high = schema.get("min_length", low), schema.get("max_length", high)
    actual = ctx.get("actual_length")
    got = str(actual) if actual is not None else "more"
    if low is not None and low == high:
        return f"Expected exactly {_plural(low, noun)}, got {got}"
    # pydantic's too_short carries its min_length, and too_long its max_length
    if error.get("type") == "too_short":
        return f"Expected at least {_plural(cast(int, low), noun)}, got {got}"
    return f"Expected at most {_plural(cast(int, high), noun)}, got {got}"


def _one_of(expected: str) -> str:
    """Pydantic's ``'a', 'b' or 'c'`` (its ctx, not its message) as ``one of 'a', 'b', 'c'``."""
    head, sep, last = expected.rpartition(" or ")
    return f"one of {head}, {last}" if sep else expected


def _error_message(error: Mapping[str, Any], loc: Sequence[Any], model: type[BaseModel] | None = None) -> str:
    """An "Expected <what>, got <actual>" message for one of pydantic's errors, from its type, ctx and input.

    ``loc`` is the error's public location (``body`` first), ``model`` the
    request model, whose schema says when a list has one fixed length.
    """
    kind = str(error.get("type", ""))
    message = str(error.get("msg", ""))
    ctx = error.get("ctx") or {}
    has_input = "input" in error
    value = error.get("input")
    got = _got(value) if has_input else "an invalid value"
    for prefix in _RAISED:
        message = message.removeprefix(prefix)
    if message.startswith("Expected ") and ", got " in message:
        return message  # the service's own validators, and their custom errors, already read so
    if kind == "missing":
        names = [part for part in loc[1:] if isinstance(part, str)]
        return f"Expected the field {_name(names[-1])}, got none" if names else NO_BODY_MESSAGE
    if kind == "extra_forbidden":
        return f"Expected no field {_name(loc[-1])}, got {got}" if len(loc) > 1 else f"Expected no field, got {got}"
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        field = str(ctx.get("discriminator", "'format'")).strip("'")
        if kind == "union_tag_not_found":
            return f"Expected the field {_name(field)}, got none"
        tag = _got(value[field]) if isinstance(value, Mapping) and field in value else repr(ctx.get("tag"))
        return f"Expected {_name(field)} to be one of {ctx.get('expected_tags', '...')}, got {tag}"
    if kind in ("literal_error", "enum"):
        return f"Expected {_one_of(str(ctx.get('expected', '')))}, got {got}"
    if kind in ("too_short", "too_long"):
        return _length_message(error, model)
    if kind in _BOUNDS:
        key, sign = _BOUNDS[kind]
        return f"Expected a number {sign} {ctx.get(key)}, got {got}"
    if kind == "multiple_of":
        return f"Expected a multiple of {ctx.get('multiple_of')}, got {got}"
    if kind in _EXPECTED_TYPES:
        return f"Expected {_EXPECTED_TYPES[kind]}, got {got}"
    # A type this API does not produce today: pydantic's words, in the same form.
    if message.startswith("Input should be "):
        return f"Expected {message.removeprefix('Input should be ')}, got {got}"
    if not message:
        return f"Expected a valid value, got {got}"
    return f"Expected a valid value ({message[:1].lower()}{message[1:]}), got {got}"


def _detail(message: str, loc: Sequence[Any]) -> str:
    """A message with its place: "Expected X at `body.a.b`, got Y"."""
    where = _format_loc(loc)
    expected, sep, got = message.partition(", got ")
    if where in ("", "body") or not sep:
        return message
    return f"{expected} at `{where}`, got {got}"


def malformed_json_message(position: int | None, reason: str, body: Any) -> str:
    """ "Expected valid JSON, got a syntax error at position ..." with a hint for NaN, Infinity and 1e400."""
    where = f" at position {position}" if position is not None else ""
    message = f"Expected valid JSON, got a syntax error{where} ({reason})"
    if isinstance(body, (str, bytes)) and position is not None:
        near = body[position : position + 9]
        near = near.decode("utf-8", "replace") if isinstance(near, bytes) else near
        if "infinity" in str(reason).lower() or near.lstrip("-").startswith(("NaN", "Infinity")):
            message += "; JSON has no NaN or Infinity, and numbers must fit a 64-bit float"
    return message


async def _handle_problem_error(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, ProblemError)
    return problem_response(request.scope, exc)


#: Pydantic's errors for a missing or unknown discriminator: they concern the `format` field.
_TAG_ERRORS = frozenset({"union_tag_invalid", "union_tag_not_found"})


def validation_problem(
    raw: Sequence[Mapping[str, Any]],
    total: int | None = None,
    prefix: Sequence[str | int] = (),
    model: type[BaseModel] | None = None,
    *,
    tagged: bool = True,
) -> ProblemError:
    """The 422 problem of a validation failure: a detail and the located errors (at most ``MAX_ERRORS``).

    ``raw`` are pydantic's error dicts, ``total`` how many there were in all
    (``len(raw)`` by default), ``prefix`` the location they are relative to,
    ``model`` the model that raised them (for the lengths of its lists).
    ``tagged`` locations hold pydantic's union tags, which are dropped; others are the request's own.
    """
    total = len(raw) if total is None else total
    if not raw:
        raw, total = [{"type": "missing", "loc": ()}], 1
    errors: list[dict[str, Any]] = []
    for error in raw[:MAX_ERRORS]:
        loc = [*prefix, *(public_loc(error.get("loc", ())) if tagged else error.get("loc", ()))]
        if error.get("type") in _TAG_ERRORS:
            loc.append(str((error.get("ctx") or {}).get("discriminator", "'format'")).strip("'"))
        errors.append({"loc": loc, "message": _error_message(error, loc, model)})
    detail = _detail(errors[0]["message"], errors[0]["loc"])
    if total > 1:
        detail += f" (and {total - 1} more {'error' if total == 2 else 'errors'}"
        detail += f"; the first {len(errors)} are listed)" if total > len(errors) else ")"
    return ProblemError.of(VALIDATION_ERROR, detail, errors=errors)


async def _handle_validation_error(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, RequestValidationError)
    raw = list(exc.errors())
    if raw and raw[0].get("type") == "json_invalid":
        loc = list(raw[0].get("loc", ("body",)))
        position = loc[-1] if loc and isinstance(loc[-1], int) else None
        message = malformed_json_message(position, (raw[0].get("ctx") or {}).get("error", "a decode error"), exc.body)
        return problem_response(
            request.scope, ProblemError.of(MALFORMED_JSON, message, errors=[{"loc": loc, "message": message}])
        )
    return problem_response(request.scope, validation_problem(raw))


async def _handle_rotation_error(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, RotationError)
    return problem_response(request.scope, rotation_problem(exc))


async def _handle_http_exception(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, StarletteHTTPException)
    status = exc.status_code
    if status in (204, 304) or status < 400:
        return Response(status_code=status, headers=dict(exc.headers) if exc.headers else None)
    problem = problem_of(exc)
    if problem is not exc and problem.detail == _status_phrase(status):
        # Starlette's default detail only repeats the title; say what was wrong.
        path = request.scope.get("path", "")
        if status == 404:
            problem.detail = f"Expected a path of this API (see /docs), got {path!r}"
        elif status == 405 and problem.headers and "Allow" in problem.headers:
            problem.detail = f"Expected one of {problem.headers['Allow']} for {path!r}, got {request.method}"
    return problem_response(request.scope, problem)


async def _handle_unexpected(request: Request, exc: Exception) -> Response:
    # ServerErrorMiddleware re-raises after sending this, so the server logs the traceback.
    # It sends outside the user middleware, so the request id header is set here.
    request_id = request.scope.get("state", {}).get("request_id")
    return problem_response(
        request.scope,
        ProblemError.of(
            INTERNAL_ERROR,
            "The server failed to handle this request; the error has been logged.",
            headers={"X-Request-ID": request_id} if request_id is not None else None,
        ),
    )


def add_problem_handlers(app: FastAPI) -> None:
    """Register the handlers that turn every error into problem+json."""
    app.add_exception_handler(ProblemError, _handle_problem_error)
    app.add_exception_handler(RequestValidationError, _handle_validation_error)
    app.add_exception_handler(RotationError, _handle_rotation_error)
    app.add_exception_handler(StarletteHTTPException, _handle_http_exception)
    app.add_exception_handler(Exception, _handle_unexpected)
