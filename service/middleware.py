"""Pure ASGI middleware: request ids, access logs, metrics, and request-body guards.

These run on every request, so each is a plain ASGI callable (no
``BaseHTTPMiddleware``, whose task group and streaming wrapper cost more than
the work itself) and touches the headers only once.

``TelemetryMiddleware`` is the outermost user middleware, so that its log
line and metrics also cover 413, 415, 404 and unhandled errors.
``BodyGuardMiddleware`` is innermost: it checks the headers up front but
raises its 413, 415 or 408 only when the app reads the body. By then the
router has matched, so an unknown path still answers 404, a wrong method 405,
and the metrics carry the route template.
"""

from __future__ import annotations

import asyncio
import logging
import re
from random import getrandbits
from time import perf_counter
from typing import Any

from prometheus_client import CollectorRegistry, Counter, Histogram
from prometheus_client import gc_collector, platform_collector, process_collector
from starlette.exceptions import HTTPException
from starlette.middleware.gzip import GZipMiddleware
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from service.log import ACCESS_LOGGER_NAME

_BODY_METHODS = frozenset({"POST", "PUT", "PATCH"})
_KNOWN_METHODS = frozenset({"GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS"})
_REQUEST_ID = re.compile(rb"[!-~]{1,128}")  # visible ASCII: safe to echo and to log
UNMATCHED_ROUTE = "<unmatched>"

# Seconds; from a bare health check (~0.2 ms) to a million-rotation batch.
LATENCY_BUCKETS = (0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0)


def is_json_media_type(content_type: bytes) -> bool:
    """True for ``application/json`` and ``application/*+json``, with at most a UTF-8 charset."""
    media_type, _, params = content_type.partition(b";")
    media_type = media_type.strip().lower()
    if media_type != b"application/json" and not (
        media_type.startswith(b"application/") and media_type.endswith(b"+json")
    ):
        return False
    for param in params.split(b";"):
        name, _, value = param.partition(b"=")
        if name.strip().lower() == b"charset" and value.strip().strip(b'"').lower() not in (b"utf-8", b"utf8"):
            return False
    return True


#: A request body may take this long to start, plus 1 s per ``BODY_MIN_BYTES_PER_SECOND`` it has sent.
BODY_GRACE_SECONDS = 10.0
#: Slowest average upload accepted: a 32 MiB body may take up to 522 s, a 1 KiB one 10 s.
BODY_MIN_BYTES_PER_SECOND = 64 * 1024
# The client may still be sending: close rather than read the rest of the body.
_CLOSE = {"Connection": "close"}


class BodyGuardMiddleware:
    """Reject request bodies that are too large (413), not JSON (415) or too slow (408).

    A Content-Length over the limit fails on the first read, before any byte
    is received. A chunked body is counted as it arrives and fails as soon
    as it passes the limit, so the app never holds more than the limit. A body
    without a Content-Type is read as JSON: the header is added, because
    FastAPI's strict content-type check would otherwise leave it unparsed.

    A body that trickles in (the slow "slowloris" upload) fails with 408 once
    it falls behind ``grace_seconds`` plus one second per
    ``min_bytes_per_second`` received, counted from the app's first read.
    """

    def __init__(
        self,
        app: ASGIApp,
        max_body_bytes: int,
        grace_seconds: float = BODY_GRACE_SECONDS,
        min_bytes_per_second: float = BODY_MIN_BYTES_PER_SECOND,
    ) -> None:
        self.app = app
        self.max_body_bytes = max_body_bytes
        self.grace_seconds = grace_seconds
        self.min_bytes_per_second = min_bytes_per_second

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope["method"] not in _BODY_METHODS:
            await self.app(scope, receive, send)
            return

        content_length: int | None = None
        content_type: bytes | None = None
        chunked = False
        for name, value in scope["headers"]:
            if name == b"content-length":
                content_length = int(value) if value.isdigit() else None
            elif name == b"content-type":
                content_type = value
            elif name == b"transfer-encoding":
                chunked = True
        if content_type is None:
            scope["headers"] = [*scope["headers"], (b"content-type", b"application/json")]

        limit = self.max_body_bytes
        rejection: HTTPException | None = None
        has_body = chunked or bool(content_length)
        if has_body and content_type is not None and not is_json_media_type(content_type):
            shown = content_type.decode("latin-1")
            rejection = HTTPException(
                415, f"Expected a JSON request body, got Content-Type {shown!r}. Send Content-Type: application/json"
            )
        elif content_length is not None and content_length > limit:
            rejection = HTTPException(
                413,
                f"Expected a request body of at most {limit} bytes, got Content-Length {content_length}",
                headers=_CLOSE,
            )

        received = 0
        body_complete = False
        started: float | None = None

        async def guarded_receive() -> Message:
            nonlocal received, body_complete, started
            if rejection is not None:
                raise rejection
            if body_complete:
                return await receive()
            # asyncio's own deadline: uvicorn runs the app on asyncio, and anyio's
            # cancel scope cost a tenth of a small request's time here.
            loop = asyncio.get_running_loop()
            if started is None:
                started = loop.time()
            allowed = self.grace_seconds + received / self.min_bytes_per_second
            try:
                async with asyncio.timeout_at(started + allowed):
                    message = await receive()
            except TimeoutError:
                raise HTTPException(
                    408,
                    f"Expected the request body at {self.min_bytes_per_second:g} bytes/s or faster "
                    f"after {self.grace_seconds:g} s, got {received} bytes in {allowed:.3g} s",
                    headers=_CLOSE,
                ) from None
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > limit:
                    raise HTTPException(
                        413,
                        f"Expected a request body of at most {limit} bytes, got more than {limit} bytes",
                        headers=_CLOSE,
                    )
                body_complete = not message.get("more_body", False)
            return message

        await self.app(scope, guarded_receive, send)


class GzipIfAcceptedMiddleware:
    """Starlette's ``GZipMiddleware``, entered only when the client accepts gzip, and never for ``/v1``.

    API responses are batches of numbers: gzip at any level costs far more CPU
    than the bytes it saves on a network (about 1 s for the 20 MB of a
    100,000-matrix response, on the event loop), so only the docs, their
    assets and the OpenAPI document are compressed.

    ``GZipMiddleware`` wraps every response to add ``Vary: Accept-Encoding``,
    which costs about as much as a health check itself. An uncompressed
    response needs no ``Vary`` (a cache may serve it to anyone), so clients
    that do not ask for gzip skip the wrapper.
    """

    def __init__(self, app: ASGIApp, minimum_size: int, compresslevel: int) -> None:
        self.app = app
        self.gzip = GZipMiddleware(app, minimum_size=minimum_size, compresslevel=compresslevel)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http" and not scope["path"][len(scope.get("root_path", "")):].startswith("/v1/"):
            for name, value in scope["headers"]:
                if name == b"accept-encoding":
                    if b"gzip" in value:
                        await self.gzip(scope, receive, send)
                        return
                    break
        await self.app(scope, receive, send)


class HttpMetrics:
    """Prometheus request counter and latency histogram in their own registry.

    One registry per app keeps several apps in one process (as in the tests)
    from registering the same metric twice. Labels are the route template,
    never the raw path, so a scan of random URLs cannot grow the series.
    """

    def __init__(self, registry: CollectorRegistry | None = None) -> None:
        self.registry = registry if registry is not None else CollectorRegistry()
        labels = ("method", "route", "status")
        self.requests = Counter(
            "rotation_service_http_requests",
            "HTTP requests answered, by method, route template and status.",
            labels,
            registry=self.registry,
        )
        self.duration = Histogram(
            "rotation_service_http_request_duration_seconds",
            "Time from receiving a request to sending the last byte of its response.",
            labels,
            buckets=LATENCY_BUCKETS,
            registry=self.registry,
        )
        process_collector.ProcessCollector(registry=self.registry)
        platform_collector.PlatformCollector(registry=self.registry)
        gc_collector.GCCollector(registry=self.registry)
        # labels() takes a lock and builds a tuple; cache the children per label set.
        self._children: dict[tuple[str, str, int], tuple[Any, Any]] = {}

    def observe(self, method: str, route: str, status: int, seconds: float) -> None:
        key = (method, route, status)
        children = self._children.get(key)
        if children is None:
            values = (method, route, str(status))
            children = self._children[key] = (self.requests.labels(*values), self.duration.labels(*values))
        children[0].inc()
        children[1].observe(seconds)


def route_template(scope: Scope, outer_root_path: str) -> str:
    """The matched route's path template, such as ``/v1/convert``, for metrics."""
    route = scope.get("route")
    if route is not None:
        # For a route of an included router, FastAPI 0.168 keeps the full template
        # (with the include prefixes) in its effective route context.
        fastapi_scope = scope.get("fastapi")
        context = fastapi_scope.get("effective_route_context") if isinstance(fastapi_scope, dict) else None
        return getattr(context, "path_format", None) or getattr(route, "path_format", None) or UNMATCHED_ROUTE
    root_path = scope.get("root_path", "")
    if root_path != outer_root_path and "endpoint" in scope:
        # A mount, such as the docs assets: its prefix is all that was matched.
        return root_path[len(outer_root_path) :] + "/{path}"
    return UNMATCHED_ROUTE


class TelemetryMiddleware:
    """Request id, one JSON access-log line, and metrics for every HTTP request.

    The request id is the client's ``X-Request-ID`` when it is 1 to 128
    visible ASCII characters, else 128 fresh random bits as 32 hex digits,
    from Python's generator (reseeded in every process, and after a fork):
    no system call per request, and unlike a counter it does not reveal how
    many requests a worker has served. It is echoed in the
    response header, stored as ``request.state.request_id`` and put in
    problem bodies and the access log.
    """

    def __init__(self, app: ASGIApp, metrics: HttpMetrics, logger: logging.Logger | None = None) -> None:
        self.app = app
        self.metrics = metrics
        self.logger = logger if logger is not None else logging.getLogger(ACCESS_LOGGER_NAME)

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
        outer_root_path = scope.get("root_path", "")
        status = 500

        async def send_with_request_id(message: Message) -> None:
            nonlocal status
            if message["type"] == "http.response.start":
                status = message["status"]
                message["headers"] = [*message.get("headers", ()), header]
            await send(message)

        try:
            await self.app(scope, receive, send_with_request_id)
        finally:
            seconds = perf_counter() - start
            method = scope["method"] if scope["method"] in _KNOWN_METHODS else "OTHER"
            route = route_template(scope, outer_root_path)
            self.metrics.observe(method, route, status, seconds)
            if self.logger.isEnabledFor(logging.INFO):
                self._log(scope, route, status, seconds, request_id)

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

