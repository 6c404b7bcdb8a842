"""RFC 9457 problem details (``application/problem+json``) for every error.

Each error response is one JSON object with ``type``, ``title``, ``status``,
``detail`` and ``instance`` (the request path), plus ``request_id`` when the
request has one and ``errors`` (a list of ``{"loc": [...], "message": str}``)
when particular inputs are at fault. Clients branch on ``type``, which is
stable; ``title`` is a fixed summary of the type and ``detail`` explains this
occurrence, reading "Expected <what>, got <actual>".
Each type has one status and one title, ``PROBLEM_TYPES``; raise
``ProblemError.of(TYPE, detail)`` and they follow.

==========================================================  ======  =========================================
``type``                                                    status  when
==========================================================  ======  =========================================
``urn:rotation-service:problem:malformed-json``             400     body is not JSON (also NaN, Infinity,
                                                                    numbers beyond a double such as 1e400)
``urn:rotation-service:problem:not-found``                  404     no route has this path
``urn:rotation-service:problem:method-not-allowed``         405     path exists, method does not (``Allow``)
``urn:rotation-service:problem:request-timeout``            408     body did not arrive in time
``urn:rotation-service:problem:content-too-large``          413     body over ``MAX_BODY_BYTES``
``urn:rotation-service:problem:unsupported-media-type``     415     body sent with a non-JSON Content-Type
``urn:rotation-service:problem:validation-error``           422     body, path or query fails the schema
``urn:rotation-service:problem:invalid-rotation``           422     values are no valid rotation (the core's
                                                                    ``RotationError`` family)
``urn:rotation-service:problem:invalid-interpolation``      422     keyframes or times admit no interpolation
                                                                    (the core's ``InterpolationError``)
``urn:rotation-service:problem:batch-too-large``            413     a batch dimension over ``MAX_BATCH``, or
                                                                    work beyond the worker's memory ceiling
``urn:rotation-service:problem:busy``                       503     the worker's pool is full; retry after
                                                                    ``Retry-After`` seconds
``urn:rotation-service:problem:internal-error``             500     a bug; the traceback is logged, not sent
``about:blank``                                             other   any other HTTP error; title is the
                                                                    status phrase
==========================================================  ======  =========================================
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from http import HTTPStatus
from typing import Any

import orjson
from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from pydantic import BaseModel, ConfigDict, Field
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.responses import Response

from core import InterpolationError, RotationError
from service.models import public_loc

PROBLEM_MEDIA_TYPE = "application/problem+json"
_URN = "urn:rotation-service:problem:"

MALFORMED_JSON = _URN + "malformed-json"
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

# The type of an error that has only a status: Starlette's 404 and 405, and ProblemErrors raised the old way.
_BY_STATUS: dict[int, str] = {404: NOT_FOUND, 405: METHOD_NOT_ALLOWED, 408: REQUEST_TIMEOUT, 413: CONTENT_TOO_LARGE,
                              415: UNSUPPORTED_MEDIA_TYPE, 422: VALIDATION_ERROR, 500: INTERNAL_ERROR, 503: BUSY}
# A status and title name their type, for ProblemErrors raised the old way.
_BY_TITLE: dict[tuple[int, str], str] = {(p.status, p.title): t for t, p in PROBLEM_TYPES.items()}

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
    from ``PROBLEM_TYPES``; ``ProblemError.untyped(status, detail)`` is an
    ``about:blank`` problem. ``ProblemError(status, title, detail, type=...)``
    is the older form, kept until every call site names its type: a status
    and title of the table name that type, else ``type``, else the status's.

    It is a Starlette ``HTTPException``, so that one raised while FastAPI
    reads a body (the body guards) reaches its handler as it is.

    Parameters
    ----------
    status : int
        HTTP status code, 4xx or 5xx.
    title : str
        Short, fixed summary of the problem type.
    detail : str
        This occurrence, "Expected <what>, got <actual>".
    errors : list of dict, optional
        Offending inputs, each ``{"loc": [...], "message": str}``.
    type : str, optional
        Problem type URI, when the status and title name none of the table.
    headers : mapping, optional
        Response headers, such as ``Retry-After``.
    """

    def __init__(
        self,
        status: int,
        title: str,
        detail: str,
        *,
        errors: list[dict] | None = None,
        type: str | None = None,  # noqa: A002 - the RFC 9457 member name
        headers: Mapping[str, str] | None = None,
    ) -> None:
        super().__init__(status, detail, dict(headers) if headers is not None else None)
        self.status = status
        self.title = title
        self.errors = errors
        self.type = _BY_TITLE.get((status, title)) or type or _BY_STATUS.get(status, ABOUT_BLANK)

    @classmethod
    def of(cls, type: str, detail: str, *, errors: list[dict] | None = None,  # noqa: A002
           headers: Mapping[str, str] | None = None) -> ProblemError:
        """The problem of ``type`` (a key of ``PROBLEM_TYPES``), with its status and title."""
        kind = PROBLEM_TYPES[type]
        error = cls(kind.status, kind.title, detail, errors=errors, headers=headers)
        error.type = type
        return error

    @classmethod
    def untyped(cls, status: int, detail: str, *, headers: Mapping[str, str] | None = None) -> ProblemError:
        """An ``about:blank`` problem: its title is the status phrase."""
        error = cls(status, _status_phrase(status), detail, headers=headers)
        error.type = ABOUT_BLANK
        return error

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


def rotation_problem(error: RotationError) -> ProblemError:
    """A core error that no route located more precisely: a 422 at its field and index, never a 500."""
    loc: list[str | int] = ["body"] + ([error.field] if error.field else []) + (
        [error.index] if error.index is not None else [])
    type_ = INVALID_INTERPOLATION if isinstance(error, InterpolationError) else INVALID_ROTATION
    return ProblemError.of(type_, error.message, errors=[{"loc": loc, "message": error.message}])


class ProblemLocation(BaseModel):
    """One offending input of a problem."""

    model_config = ConfigDict(extra="forbid")

    loc: list[str | int] = Field(description="Path to the input: where it is (`body`, `query`), then keys and indices.")
    message: str = Field(description="What is wrong with it.")


class Problem(BaseModel):
    """RFC 9457 problem details, the body of every error response (documentation model)."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {
                    "type": VALIDATION_ERROR,
                    "title": "Invalid request",
                    "status": 422,
                    "detail": "Invalid body.rotation.unit: Input should be 'rad' or 'deg', got 'grad'",
                    "instance": "/v1/convert",
                    "request_id": "4bf92f3577b34da6a3ce929d0e0e4736",
                    "errors": [
                        {"loc": ["body", "rotation", "unit"], "message": "Input should be 'rad' or 'deg', got 'grad'"}
                    ],
                }
            ]
        }
    )

    type: str = Field(description="Stable URI of the problem type; branch on this.")
    title: str = Field(description="Fixed summary of the type.")
    status: int = Field(description="The HTTP status code.")
    detail: str = Field(description='This occurrence, as "Expected <what>, got <actual>".')
    instance: str = Field(description="The request path.")
    request_id: str | None = Field(default=None, description="The request's X-Request-ID.")
    errors: list[ProblemLocation] | None = Field(default=None, description="Each offending input, when known.")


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


# Pydantic error types whose ``input`` is not the offending value itself.
_NO_INPUT_SUFFIX = frozenset({"missing", "extra_forbidden", "json_invalid", "missing_argument"})
_MAX_INPUT_CHARS = 40


def _short_input(value: Any) -> str | None:
    """The input as a client wrote it, or None when it is too long to quote."""
    if isinstance(value, str):
        text = repr(value)
    else:
        try:
            text = orjson.dumps(value).decode()
        except TypeError:
            return None
    return text if len(text) <= _MAX_INPUT_CHARS else None


def _error_message(error: Mapping[str, Any]) -> str:
    """Pydantic's message, naming the offending input when that is short."""
    message = str(error.get("msg", "Invalid value"))
    kind = error.get("type", "")
    if kind == "value_error":
        message = message.removeprefix("Value error, ")
    if kind in _NO_INPUT_SUFFIX or "input" not in error or ", got " in message:
        return message
    shown = _short_input(error["input"])
    return f"{message}, got {shown}" if shown is not None else message


def malformed_json_message(position: int | None, reason: str, body: Any) -> str:
    """"Expected valid JSON, got a syntax error at position ..." with a hint for NaN, Infinity and 1e400."""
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


def validation_problem(raw: Sequence[Mapping[str, Any]], total: int | None = None,
                       prefix: Sequence[str | int] = ()) -> ProblemError:
    """The 422 problem of a validation failure: a detail and the located errors (at most ``MAX_ERRORS``).

    ``raw`` are pydantic's error dicts, ``total`` how many there were in all
    (``len(raw)`` by default), ``prefix`` the location they are relative to.
    """
    total = len(raw) if total is None else total
    if not raw:
        raw, total = [{"type": "missing", "loc": (), "msg": "Field required"}], 1
    errors = [{"loc": [*prefix, *public_loc(e.get("loc", ()))] + (["format"] if e.get("type") in _TAG_ERRORS else []),
               "message": _error_message(e)} for e in raw[:MAX_ERRORS]]
    first = errors[0]
    detail = f"Invalid {_format_loc(first['loc']) or 'request'}: {first['message']}"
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
        return problem_response(request.scope, ProblemError.of(MALFORMED_JSON, message,
                                                               errors=[{"loc": loc, "message": message}]))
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
    return problem_response(request.scope, ProblemError.of(
        INTERNAL_ERROR, "The server failed to handle this request; the error has been logged.",
        headers={"X-Request-ID": request_id} if request_id is not None else None))


def add_problem_handlers(app: FastAPI) -> None:
    """Register the handlers that turn every error into problem+json."""
    app.add_exception_handler(ProblemError, _handle_problem_error)
    app.add_exception_handler(RequestValidationError, _handle_validation_error)
    app.add_exception_handler(RotationError, _handle_rotation_error)
    app.add_exception_handler(StarletteHTTPException, _handle_http_exception)
    app.add_exception_handler(Exception, _handle_unexpected)
