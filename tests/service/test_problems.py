"""Every error is an RFC 9457 problem: routing errors, body guards, JSON and validation errors."""

from __future__ import annotations

from collections.abc import AsyncIterator, Iterator
from typing import Any, Literal

import anyio
import numpy as np
import pytest
from fastapi import APIRouter, FastAPI
from pydantic import BaseModel, ConfigDict
from starlette.exceptions import HTTPException
from starlette.types import Message, Receive, Scope, Send

from core import ShapeError
from infra_support import BodyCounter, PortalClient, asgi_client
from service.app import create_app
from service.fastjson import OrjsonRoute
from service.middleware import BodyGuard, is_json_media_type
from service.problems import PROBLEM_MEDIA_TYPE, Problem, ProblemError
from service.settings import Settings

MAX_BODY = 4096


class EchoBody(BaseModel):
    """A stand-in request model with the same strictness as the real ones."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    unit: Literal["rad", "deg"]
    values: list[float]


@pytest.fixture
def app() -> FastAPI:
    application = create_app(Settings(max_body_bytes=MAX_BODY))
    router = APIRouter(prefix="/test", route_class=OrjsonRoute)

    @router.post("/echo")
    async def echo(body: EchoBody) -> EchoBody:
        return body

    @router.post("/problem")
    async def problem() -> None:
        raise ProblemError.untyped(
            409, "Expected no conflict, got one", errors=[{"loc": ["body", "x"], "message": "clash"}]
        )

    @router.post("/core-error")
    async def core_error() -> None:
        raise ShapeError("Expected shape (4,), got (3,)", field="quaternion", index=2)

    @router.get("/boom")
    async def boom() -> None:
        raise RuntimeError("secret internal state")

    application.include_router(router)
    return application


@pytest.fixture
def counter(app: FastAPI) -> BodyCounter:
    return BodyCounter(app)


@pytest.fixture
def client(counter: BodyCounter) -> Iterator[PortalClient]:
    with asgi_client(counter) as http:
        yield http


def assert_problem(response: Any, status: int, type_suffix: str) -> dict[str, Any]:
    assert response.status_code == status, response.text
    assert response.headers["content-type"] == PROBLEM_MEDIA_TYPE
    body = response.json()
    assert body["status"] == status
    assert body["type"] == f"urn:rotation-service:problem:{type_suffix}"
    assert isinstance(body["title"], str) and body["title"]
    assert isinstance(body["detail"], str) and body["detail"]
    assert body["request_id"] == response.headers["x-request-id"]
    Problem.model_validate(body)  # the documented schema, with no undocumented members
    return body


def test_unknown_path_is_404_problem(client: PortalClient) -> None:
    body = assert_problem(client.get("/no/such/path"), 404, "not-found")
    assert body["instance"] == "/no/such/path"
    assert body["detail"] == "Expected a path of this API (see /docs), got '/no/such/path'"


def test_wrong_method_is_405_problem_with_allow(client: PortalClient) -> None:
    response = client.post("/healthz", json={})
    body = assert_problem(response, 405, "method-not-allowed")
    assert response.headers["allow"] == "GET"
    assert body["detail"] == "Expected one of GET for '/healthz', got POST"


def test_non_json_content_type_is_415_problem(client: PortalClient, counter: BodyCounter) -> None:
    response = client.post("/test/echo", content=b"unit=rad", headers={"content-type": "text/plain"})
    body = assert_problem(response, 415, "unsupported-media-type")
    assert "Content-Type: application/json" in body["detail"]
    assert "'text/plain'" in body["detail"]
    assert counter.bytes_received == 0


@pytest.mark.parametrize(
    ("content_type", "expected"),
    [
        (b"application/json", True),
        (b"Application/JSON; charset=UTF-8", True),
        (b'application/json; charset="utf-8"', True),
        (b"application/merge-patch+json", True),
        (b"application/json; charset=latin-1", False),
        (b"text/json", False),
        (b"text/plain", False),
        (b"application/x-www-form-urlencoded", False),
        (b"multipart/form-data; boundary=x", False),
    ],
)
def test_json_media_types(content_type: bytes, expected: bool) -> None:
    assert is_json_media_type(content_type) is expected


def test_charset_json_is_accepted(client: PortalClient) -> None:
    response = client.post(
        "/test/echo",
        content=b'{"unit": "rad", "values": [1.5]}',
        headers={"content-type": "application/json; charset=utf-8"},
    )
    assert response.status_code == 200, response.text
    assert response.json() == {"unit": "rad", "values": [1.5]}


def test_missing_content_type_is_read_as_json(client: PortalClient) -> None:
    response = client.post("/test/echo", content=b'{"unit": "deg", "values": [90]}')
    assert "content-type" not in response.request.headers
    assert response.status_code == 200, response.text
    assert response.json() == {"unit": "deg", "values": [90.0]}


def test_content_length_over_limit_is_413_before_reading(client: PortalClient, counter: BodyCounter) -> None:
    payload = b'{"unit": "rad", "values": [' + b"0," * MAX_BODY + b"0]}"
    response = client.post("/test/echo", content=payload, headers={"content-type": "application/json"})
    body = assert_problem(response, 413, "content-too-large")
    assert body["detail"] == f"Expected a request body of at most {MAX_BODY} bytes, got Content-Length {len(payload)}"
    assert response.headers["connection"] == "close"
    assert counter.bytes_received == 0


def test_chunked_body_over_limit_is_413_while_streaming(client: PortalClient, counter: BodyCounter) -> None:
    chunk, total_chunks = b" " * 1024, 64
    sent = 0

    async def stream() -> AsyncIterator[bytes]:
        nonlocal sent
        for _ in range(total_chunks):
            sent += 1
            yield chunk

    response = client.post("/test/echo", content=stream(), headers={"content-type": "application/json"})
    assert "content-length" not in response.request.headers
    body = assert_problem(response, 413, "content-too-large")
    assert body["detail"] == f"Expected a request body of at most {MAX_BODY} bytes, got more than {MAX_BODY} bytes"
    # The guard stopped at the first chunk past the limit; the rest was never pulled.
    assert counter.bytes_received == MAX_BODY + len(chunk)
    assert sent == MAX_BODY // len(chunk) + 1 < total_chunks


def test_body_at_the_limit_is_accepted(client: PortalClient) -> None:
    prefix, suffix = b'{"unit": "rad", "values": [', b"]}"
    payload = prefix + b" " * (MAX_BODY - len(prefix) - len(suffix)) + suffix
    assert len(payload) == MAX_BODY
    assert client.post("/test/echo", content=payload).status_code == 200


def _guard_with_client(chunks: list[tuple[float, bytes]], **limits: float) -> tuple[int, list[bytes]]:
    """Run a body-reading app behind the guard; the client sends each chunk after its delay."""
    pending = list(chunks)
    read: list[bytes] = []

    async def read_everything(scope: Scope, receive: Receive, send: Send) -> None:
        while True:
            message = await receive()
            read.append(message["body"])
            if not message["more_body"]:
                return

    async def slow_client() -> Message:
        delay, body = pending.pop(0)
        await anyio.sleep(delay)
        return {"type": "http.request", "body": body, "more_body": bool(pending)}

    guard = BodyGuard(MAX_BODY, **limits)
    scope = {"type": "http", "method": "POST", "headers": [(b"transfer-encoding", b"chunked")]}

    async def run() -> None:
        await read_everything(scope, guard.receive(slow_client), lambda message: anyio.sleep(0))

    try:
        anyio.run(run)
    except HTTPException as error:
        assert error.headers == {"Connection": "close"}
        return error.status_code, read
    return 200, read


def test_body_arriving_fast_enough_is_read() -> None:
    # 0.05 s grace plus 1 s per 1000 bytes: 100 bytes may take 0.15 s in all.
    status, read = _guard_with_client(
        [(0.01, b"x" * 100), (0.05, b"y" * 100), (0.0, b"")], grace_seconds=0.05, min_bytes_per_second=1000
    )
    assert status == 200
    assert read == [b"x" * 100, b"y" * 100, b""]


def test_body_falling_behind_the_minimum_rate_is_408() -> None:
    status, read = _guard_with_client(
        [(0.01, b"x" * 10), (5.0, b"never")], grace_seconds=0.05, min_bytes_per_second=1000
    )
    assert status == 408
    assert read == [b"x" * 10]


def test_malformed_json_is_400_problem(client: PortalClient) -> None:
    response = client.post(
        "/test/echo", content=b'{"unit": "rad", "values": [1,', headers={"content-type": "application/json"}
    )
    body = assert_problem(response, 400, "malformed-json")
    assert body["detail"].startswith("Expected valid JSON, got a syntax error at position 29")
    assert body["errors"] == [{"loc": ["body", 29], "message": body["detail"]}]


@pytest.mark.parametrize(
    ("literal", "position"), [(b"NaN", 32), (b"Infinity", 32), (b"-Infinity", 33), (b"1e400", 32), (b"-1e400", 32)]
)
def test_non_finite_literals_are_400_problems(client: PortalClient, literal: bytes, position: int) -> None:
    payload = b'{"unit": "rad", "values": [1.0, ' + literal + b"]}"
    response = client.post("/test/echo", content=payload, headers={"content-type": "application/json"})
    body = assert_problem(response, 400, "malformed-json")
    assert body["detail"].startswith(f"Expected valid JSON, got a syntax error at position {position} (")
    assert body["detail"].endswith("JSON has no NaN or Infinity, and numbers must fit a 64-bit float")


def test_validation_error_names_field_and_input(client: PortalClient) -> None:
    response = client.post("/test/echo", json={"unit": "grad", "values": [1.0], "extra": 1})
    body = assert_problem(response, 422, "validation-error")
    assert body["errors"] == [
        {"loc": ["body", "unit"], "message": "Expected one of 'rad', 'deg', got 'grad'"},
        {"loc": ["body", "extra"], "message": "Expected no field `extra`, got 1"},
    ]
    assert body["detail"] == "Expected one of 'rad', 'deg' at `body.unit`, got 'grad' (and 1 more error)"


def test_validation_error_in_a_list_item(client: PortalClient) -> None:
    response = client.post("/test/echo", json={"unit": "rad", "values": [1.0, "x"]})
    body = assert_problem(response, 422, "validation-error")
    assert body["errors"] == [{"loc": ["body", "values", 1], "message": "Expected a number, got 'x'"}]
    assert body["detail"] == "Expected a number at `body.values[1]`, got 'x'"


def test_missing_field_does_not_quote_the_whole_body(client: PortalClient) -> None:
    body = assert_problem(client.post("/test/echo", json={"values": []}), 422, "validation-error")
    assert body["errors"] == [{"loc": ["body", "unit"], "message": "Expected the field `unit`, got none"}]


def test_problem_error_from_a_route(client: PortalClient) -> None:
    response = client.post("/test/problem")
    assert response.status_code == 409
    assert response.headers["content-type"] == PROBLEM_MEDIA_TYPE
    body = response.json()
    assert body == {
        "type": "about:blank",
        "title": "Conflict",
        "status": 409,
        "detail": "Expected no conflict, got one",
        "instance": "/test/problem",
        "request_id": response.headers["x-request-id"],
        "errors": [{"loc": ["body", "x"], "message": "clash"}],
    }


def test_a_problem_error_takes_status_and_title_from_its_type() -> None:
    error = ProblemError.of("urn:rotation-service:problem:not-found", "gone")
    assert (error.status, error.title) == (404, "Not Found")
    assert "status=404" in repr(error)
    blank = ProblemError.untyped(409, "Expected no clash, got one")
    assert (blank.type, blank.status, blank.title) == ("about:blank", 409, "Conflict")


def test_core_error_that_escapes_a_route_is_422(client: PortalClient) -> None:
    body = assert_problem(client.post("/test/core-error"), 422, "validation-error")  # a ShapeError: the shape
    assert body["detail"] == "Expected shape (4,), got (3,)"
    assert body["errors"] == [{"loc": ["body", "quaternion", 2], "message": "Expected shape (4,), got (3,)"}]


def test_unexpected_error_is_500_problem_without_traceback(counter: BodyCounter) -> None:
    with asgi_client(counter, raise_app_exceptions=False) as http:
        response = http.get("/test/boom")
    body = assert_problem(response, 500, "internal-error")
    assert "secret" not in response.text
    assert "Traceback" not in response.text
    assert body["detail"] == "The server failed to handle this request; the error has been logged."


def test_a_huge_input_is_described_without_being_written_out() -> None:
    # A message quotes an input of up to 40 characters. Writing a list of a million objects out to measure it
    # took 250 MB (orjson's buffer), in a pool process whose ceiling a 6 MB body then passed.
    import tracemalloc

    from service.problems import _got

    values: list[Any] = [{}] * 1_000_000
    array = np.zeros(1_000_000)
    tracemalloc.start()
    try:
        described = [_got(values), _got([values]), _got({"a": values}), _got([[1, 2], [3, 4]]), _got([0] * 19)]
        described.append(_got({"a": array}))  # an array from a binary part, inside an object
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert described == [
        "a list of 1000000 items",
        "a list of 1 item",
        "an object with 1 field",
        "[[1,2],[3,4]]",
        "[" + ",".join(["0"] * 19) + "]",
        "an object with 1 field",
    ]
    assert peak < 1_000_000
