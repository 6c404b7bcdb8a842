"""The one middleware every request passes: request id, access log, metrics, body guards, and the v1 API.

A ``POST`` to a v1 operation (``service.pipeline.OPERATIONS``) is served
here, by path, without FastAPI's routing, JSON parsing and dependency
machinery: the body's bytes go to ``pipeline`` and the reply's bytes come
back. The cost of a request is bounded before it is paid:

* its headers are checked first (``read_body_headers``): a Content-Length
  over ``MAX_BODY_BYTES`` is a 413, a non-JSON Content-Type, a second one or
  a Content-Encoding a 415, all before a byte of the body is read;
* a body above ``INLINE_BYTES`` (or of unknown length) must first fit the
  worker pool's budget, or it is a 503 with ``Retry-After``, which the
  app never reads (the server drops it as it arrives, and the connection
  stays open for the retry);
  then it is read, and parsed, validated, computed and serialized in a pool
  process, so the event loop only moves bytes;
* a small body is parsed and validated here (a few milliseconds at most);
  if its work (rotations, vectors, samples...) passes ``INLINE_ITEMS``, it
  too goes to the pool, else it is computed here, which for one rotation is
  cheaper than any hop.

Every other request (probes, docs, the catalogue, unknown paths) goes on to
the FastAPI app, with the same body guards on its ``receive``. ``HEAD`` is
answered as ``GET`` without the body, on every route.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Callable
from random import getrandbits
from time import perf_counter

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from service import pipeline
from service.binary import wants_multipart
from service.log import ACCESS_LOGGER_NAME
from service.middleware import BodyGuard, ClientDisconnected, HttpMetrics, read_body_headers, route_template
from service.pipeline import OPERATIONS, Reply, problem_reply
from service.pool import Body, ReplyBody, WorkerPool, busy_reply
from service.problems import ProblemError
from service.settings import Settings

#: Bodies up to this size are parsed on the event loop: a few milliseconds at worst.
INLINE_BYTES = 64 * 1024

_BODY_METHODS = frozenset({"POST", "PUT", "PATCH"})
_KNOWN_METHODS = frozenset({"GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS"})
_REQUEST_ID = re.compile(rb"[!-~]{1,128}")  # visible ASCII: safe to echo and to log
#: Logged and counted when the client left before its request arrived (nginx's convention).
CLIENT_CLOSED_REQUEST = 499


class GatewayMiddleware:
    """Request ids, one JSON access-log line and metrics for every request; the v1 API; body guards.

    The request id is the client's ``X-Request-ID`` when it is 1 to 128
    visible ASCII characters, else 128 fresh random bits as 32 hex digits,
    from Python's generator (reseeded in every process, and after a fork):
    no system call per request, and unlike a counter it does not reveal how
    many requests a worker has served. It is echoed in the response header,
    stored as ``request.state.request_id`` and put in problem bodies and the
    access log.
    """

    def __init__(
        self,
        app: ASGIApp,
        settings: Settings,
        metrics: HttpMetrics,
        pool: WorkerPool,
        logger: logging.Logger | None = None,
        guard: BodyGuard | None = None,
    ) -> None:
        self.app = app
        self.settings = settings
        self.metrics = metrics
        self.pool = pool
        self.logger = logger if logger is not None else logging.getLogger(ACCESS_LOGGER_NAME)
        self.guard = guard if guard is not None else BodyGuard(settings.max_body_bytes)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return

        start = perf_counter()
        request_id: str | None = None
        for name, value in scope["headers"]:
            if name == b"x-request-id":
                if _REQUEST_ID.fullmatch(value):
                    request_id = value.decode("ascii")
                break
        if request_id is None:
            request_id = f"{getrandbits(128):032x}"
        scope.setdefault("state", {})["request_id"] = request_id
        header = (b"x-request-id", request_id.encode("ascii"))
        method = scope["method"]
        head = method == "HEAD"
        status = 500

        async def send_with_request_id(message: Message) -> None:
            nonlocal status
            if message["type"] == "http.response.start":
                status = message["status"]
                message["headers"] = [*message.get("headers", ()), header]
            elif head and message.get("body"):
                message = {**message, "body": b""}
            await send(message)

        outer_root_path = scope.get("root_path", "")
        path = scope["path"]
        if outer_root_path and path.startswith(outer_root_path):
            path = path[len(outer_root_path) :]
        op = OPERATIONS.get(path) if method == "POST" else None
        inner = scope
        try:
            if op is not None:
                status = await self._serve(op, scope, receive, send_with_request_id, request_id)
            else:
                if head:
                    inner = {**scope, "method": "GET"}
                elif method in _BODY_METHODS:
                    headers = read_body_headers(scope["headers"], self.guard.max_body_bytes)
                    if headers.content_type is None:
                        # Read as JSON: FastAPI's strict content-type check would leave it unparsed.
                        scope["headers"] = [*scope["headers"], (b"content-type", b"application/json")]
                    receive = self.guard.receive(receive, headers.rejection)
                await self.app(inner, receive, send_with_request_id)
        finally:
            seconds = perf_counter() - start
            route = op.path if op is not None else route_template(inner, outer_root_path)
            self.metrics.observe(method if method in _KNOWN_METHODS else "OTHER", route, status, seconds)
            if self.logger.isEnabledFor(logging.INFO):
                self._log(scope, route, status, seconds, request_id)

    async def _serve(self, op: pipeline.Operation, scope: Scope, receive: Receive, send: Send, request_id: str) -> int:
        """Serve one v1 operation; returns the status sent."""
        settings = self.settings
        headers = read_body_headers(scope["headers"], self.guard.max_body_bytes, settings.binary_body_bytes)
        if headers.rejection is not None:
            return await _send(send, _refusal(headers.rejection, op.path, request_id))
        multipart = _accepts_multipart(scope["headers"])
        content_type = headers.content_type if headers.multipart else None
        if headers.chunked or (headers.content_length or 0) > INLINE_BYTES:
            # A chunked body reserves the most it may grow to.
            cost = self.pool.cost(headers.limit if headers.chunked else headers.content_length or 0)
            refused = self.pool.reserve(cost)
            if refused is not None:
                # No Connection: close. Closing with the body still arriving resets the connection, and the client
                # loses the 503; left open, the server reads the unread body and drops it, piece by piece.
                return await _send(send, busy_reply(op.path, request_id, refused))
            file = Body()
            try:
                read = await self._read(receive, op.path, request_id, headers.limit, file.write)
                if isinstance(read, Reply):
                    return await _send(send, read, close=True)
                reply, reply_body = await self.pool.execute(
                    op.path, file, settings, request_id, content_type, multipart
                )
            finally:
                file.close()
                self.pool.release(cost)
            return await _send(send, reply, reply_body)

        body = await self._read(receive, op.path, request_id, headers.limit)
        if isinstance(body, Reply):
            return await _send(send, body, close=True)
        parsed = pipeline.parse(op, body, settings, request_id=request_id, content_type=content_type)
        if isinstance(parsed, Reply):
            return await _send(send, parsed)
        if parsed.work <= pipeline.INLINE_ITEMS:
            return await _send(send, pipeline.run(op, parsed, settings, request_id=request_id, multipart=multipart))
        cost = self.pool.cost(len(body), parsed.work)
        refused = self.pool.reserve(cost)
        if refused is not None:
            return await _send(send, busy_reply(op.path, request_id, refused))
        try:
            reply, reply_body = await self.pool.execute(op.path, body, settings, request_id, content_type, multipart)
        finally:
            self.pool.release(cost)
        return await _send(send, reply, reply_body)

    async def _read(
        self,
        receive: Receive,
        path: str,
        request_id: str | None,
        limit: int,
        sink: Callable[[bytes], None] | None = None,
    ) -> bytes | Reply:
        try:
            return await self.guard.read(receive, limit, sink)
        except ProblemError as error:
            return _refusal(error, path, request_id)
        except ClientDisconnected:
            return Reply(CLIENT_CLOSED_REQUEST, b"")

    def _log(self, scope: Scope, route: str, status: int, seconds: float, request_id: str) -> None:
        fields = {
            "method": scope["method"],
            "path": scope["path"],
            "route": route,
            "status": status,
            "duration_ms": round(seconds * 1000.0, 3),
            "request_id": request_id,
        }
        self.logger.info("%s %s %d", scope["method"], scope["path"], status, extra={"fields": fields})


def _accepts_multipart(headers: list[tuple[bytes, bytes]]) -> bool:
    for name, value in headers:
        if name == b"accept":
            return wants_multipart(value)
    return False


def _refusal(error: ProblemError, path: str, request_id: str | None) -> Reply:
    return problem_reply(error, instance=path, request_id=request_id)


async def _send(send: Send, reply: Reply, body: ReplyBody | None = None, *, close: bool = False) -> int:
    """Send ``reply``, or its head with ``body`` if given.

    ``close`` when the request's body was not read, so the connection cannot
    be reused. The body goes out a piece at a time: the server waits for the
    client to drain each, so a big reply is never copied whole into its buffer.
    """
    if reply.status == CLIENT_CLOSED_REQUEST:
        return reply.status
    if body is None:
        body = ReplyBody.of(reply.body)
    headers = [
        (b"content-type", reply.media_type.encode("latin-1")),
        (b"content-length", str(body.size).encode("latin-1")),
    ]
    headers += [(name.encode("latin-1"), value.encode("latin-1")) for name, value in reply.headers]
    if close and not any(name == "connection" for name, _ in reply.headers):
        headers.append((b"connection", b"close"))
    await send({"type": "http.response.start", "status": reply.status, "headers": headers})
    piece = next(body.pieces, b"")
    while True:
        following = next(body.pieces, None)
        await send({"type": "http.response.body", "body": piece, "more_body": following is not None})
        if following is None:
            return reply.status
        piece = following
