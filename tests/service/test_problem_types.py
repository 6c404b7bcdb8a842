"""Every kind of error the API returns has a type of ``PROBLEM_TYPES``, with that type's status and title.

One request per kind goes through the real app (the gateway, the pool's
admission, the FastAPI routes and the problem handlers), and the table is
checked against the module docstring's, which documents it.
"""

from __future__ import annotations

import dataclasses
import json
import re
from collections.abc import AsyncIterator, Callable, Iterator
from functools import partial
from http import HTTPStatus
from typing import Any

import anyio
import httpx
import pytest
from fastapi import APIRouter

import service.problems as problems
from infra_support import PortalClient, asgi_client
from service import gateway
from service import pool as pool_module
from service.app import create_app
from service.middleware import BodyGuard
from service.pipeline import OPERATIONS
from service.problems import ABOUT_BLANK, PROBLEM_MEDIA_TYPE, PROBLEM_TYPES
from service.routes.v1 import BEZIER_WORK_PER_BATCH
from service.settings import Settings

MAX_BODY = 256 * 1024  # above the gateway's inline size, so a big body meets the pool's budget
MAX_BATCH = 100
Q = {"format": "quaternion", "quaternion": [1, 0, 0, 0]}
JSON = {"content-type": "application/json"}


@pytest.fixture(scope="module")
def served() -> Iterator[tuple[Any, PortalClient]]:
    # A body may stall for 0.05 s, so that a 408 is quick to reach.
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(gateway, "BodyGuard", partial(BodyGuard, grace_seconds=0.05, min_bytes_per_second=1000))
        app = create_app(Settings(max_body_bytes=MAX_BODY, max_batch=MAX_BATCH))
        router = APIRouter()

        @router.get("/test/boom")
        async def boom() -> None:
            raise RuntimeError("a bug")

        app.include_router(router)
        try:
            with asgi_client(app, raise_app_exceptions=False) as client:
                yield app, client
        finally:
            app.state.pool.close()


def _post(body: Any, path: str = "/v1/convert", **headers: str) -> Callable[[Any, PortalClient], httpx.Response]:
    content = body if isinstance(body, bytes) else json.dumps(body).encode()
    return lambda app, client: client.post(path, content=content, headers={**JSON, **headers})


def _stalled_body(app: Any, client: PortalClient) -> httpx.Response:
    async def stall() -> AsyncIterator[bytes]:
        yield b'{"rotation": '
        await anyio.sleep(0.5)
        yield b"null}"

    return client.post("/v1/convert", content=stall(), headers=JSON)


def _busy(app: Any, client: PortalClient) -> httpx.Response:
    body = {"rotation": {"format": "quaternion", "quaternion": [[1, 0, 0, 0]] * 8000}, "to": {"format": "matrix"}}
    assert len(json.dumps(body)) > gateway.INLINE_BYTES  # a big body, which must fit the pool's budget
    pool = app.state.pool
    assert pool.reserve(pool.budget) is None  # another request holds the whole budget
    try:
        return _post(body)(app, client)
    finally:
        pool.release(pool.budget)


def _failing_operation(app: Any, client: PortalClient) -> httpx.Response:
    def fail(body: Any, settings: Settings) -> dict[str, Any]:
        raise RuntimeError("a bug in an operation")

    with pytest.MonkeyPatch.context() as patch:
        patch.setitem(OPERATIONS, "/v1/inverse", dataclasses.replace(OPERATIONS["/v1/inverse"], run=fail))
        return _post({"rotation": Q}, "/v1/inverse")(app, client)


def _bezier_beyond_its_work() -> dict[str, Any]:
    keyframes = [{"time": t, "rotation": Q} for t in range(10)]  # 45 slerps a sample
    samples = BEZIER_WORK_PER_BATCH * MAX_BATCH // 45 + 1
    assert samples <= MAX_BATCH  # each size alone is within MAX_BATCH
    return {"keyframes": keyframes, "samples": samples, "method": "bezier"}


#: One request for each kind of error, and the type it must answer.
KINDS: dict[str, tuple[Callable[[Any, PortalClient], httpx.Response], str]] = {
    "malformed-json": (_post(b'{"rotation": '), problems.MALFORMED_JSON),
    "malformed-json-nan": (_post(b'{"rotation": NaN}'), problems.MALFORMED_JSON),
    "bad-content-length": (
        lambda app, client: client.post("/v1/convert", content=b"{}", headers={**JSON, "content-length": "2, 3"}),
        ABOUT_BLANK,
    ),
    "not-found": (lambda app, client: client.get("/no/such/path"), problems.NOT_FOUND),
    "not-found-post": (_post({}, "/v1/nowhere"), problems.NOT_FOUND),
    "method-not-allowed": (lambda app, client: client.get("/v1/convert"), problems.METHOD_NOT_ALLOWED),
    "method-not-allowed-post": (_post({}, "/healthz"), problems.METHOD_NOT_ALLOWED),
    "request-timeout": (_stalled_body, problems.REQUEST_TIMEOUT),
    "content-too-large": (_post(b" " * (MAX_BODY + 1)), problems.CONTENT_TOO_LARGE),
    "unsupported-media-type": (
        _post({"rotation": Q}, **{"content-type": "text/plain"}),
        problems.UNSUPPORTED_MEDIA_TYPE,
    ),
    "malformed-multipart": (
        _post(b"no boundary here", **{"content-type": "multipart/form-data; boundary=abc"}),
        problems.MALFORMED_MULTIPART,
    ),
    "compressed-body": (_post({"rotation": Q}, **{"content-encoding": "gzip"}), problems.UNSUPPORTED_MEDIA_TYPE),
    "validation-error": (
        _post({"rotation": {**Q, "order": "abcd"}, "to": {"format": "matrix"}}),
        problems.VALIDATION_ERROR,
    ),
    "validation-error-empty-body": (_post(b""), problems.VALIDATION_ERROR),
    "invalid-rotation": (
        _post({"rotation": {**Q, "quaternion": [0, 0, 0, 0]}, "to": {"format": "matrix"}}),
        problems.INVALID_ROTATION,
    ),
    "invalid-interpolation": (
        _post({"keyframes": [{"time": 0, "rotation": Q}, {"time": 0, "rotation": Q}], "samples": 3}, "/v1/interpolate"),
        problems.INVALID_INTERPOLATION,
    ),
    "invalid-interpolation-times": (
        _post({"start": Q, "end": Q, "times": [2.0]}, "/v1/interpolate"),
        problems.INVALID_INTERPOLATION,
    ),
    "batch-too-large": (
        _post(
            {
                "rotation": {"format": "quaternion", "quaternion": [[1, 0, 0, 0]] * (MAX_BATCH + 1)},
                "to": {"format": "matrix"},
            }
        ),
        problems.BATCH_TOO_LARGE,
    ),
    "batch-too-large-bezier": (_post(_bezier_beyond_its_work(), "/v1/interpolate"), problems.BATCH_TOO_LARGE),
    "busy": (_busy, problems.BUSY),
    "internal-error-route": (lambda app, client: client.get("/test/boom"), problems.INTERNAL_ERROR),
    "internal-error-operation": (_failing_operation, problems.INTERNAL_ERROR),
}


def assert_agrees_with_the_table(response: httpx.Response) -> dict[str, Any]:
    assert response.headers["content-type"] == PROBLEM_MEDIA_TYPE, response.text
    body = response.json()
    assert body["status"] == response.status_code
    if body["type"] == ABOUT_BLANK:
        assert body["title"] == HTTPStatus(body["status"]).phrase, body
    else:
        assert body["type"] in PROBLEM_TYPES, body
        kind = PROBLEM_TYPES[body["type"]]
        assert (body["status"], body["title"]) == (kind.status, kind.title), body
    return body


@pytest.mark.parametrize("kind", KINDS)
def test_each_kind_of_error_has_the_type_status_and_title_of_the_table(
    served: tuple[Any, PortalClient], kind: str
) -> None:
    send, expected = KINDS[kind]
    body = assert_agrees_with_the_table(send(*served))
    assert body["type"] == expected, body
    assert body["detail"].startswith("Expected ") or body["type"] == problems.INTERNAL_ERROR, body


def test_every_type_of_the_table_is_reached() -> None:
    assert {expected for _, expected in KINDS.values()} == set(PROBLEM_TYPES) | {ABOUT_BLANK}


def test_the_pool_replies_agree_with_the_table() -> None:
    """Work beyond the memory ceiling and a pool process that died: costly to cause, cheap to build."""
    settings = Settings()
    for reply in (
        pool_module._memory_reply("/v1/convert", None, settings),
        pool_module.busy_reply("/v1/convert", None, "Expected the pool process to answer, got its exit"),
    ):
        body = json.loads(reply.body)
        assert reply.status == body["status"] == PROBLEM_TYPES[body["type"]].status
        assert body["title"] == PROBLEM_TYPES[body["type"]].title


def test_the_table_is_the_docstring_table() -> None:
    rows = re.findall(r"^``(\S+)``\s+(\d{3}|other)\s", problems.__doc__ or "", flags=re.MULTILINE)
    documented = dict(rows)
    assert len(documented) == len(rows), "a type is documented twice"
    assert documented.pop(ABOUT_BLANK) == "other"
    assert documented == {type_: str(kind.status) for type_, kind in PROBLEM_TYPES.items()}


def test_a_type_names_one_status_and_title() -> None:
    assert len({(kind.status, kind.title) for kind in PROBLEM_TYPES.values()}) == len(PROBLEM_TYPES)
    problem = problems.ProblemError.of(problems.BUSY, "Expected less, got more", headers={"retry-after": "1"})
    assert (problem.status, problem.title, problem.type, problem.headers) == (
        503,
        "Server busy",
        problems.BUSY,
        {"retry-after": "1"},
    )
