"""The pieces of the request path: body header checks and guards, metrics, and gzip for the docs.

``service.gateway`` puts them together in the one middleware that every
request passes. Each piece is plain ASGI (no ``BaseHTTPMiddleware``, whose
task group and streaming wrapper cost more than the work itself).
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from prometheus_client import CollectorRegistry, Counter, Histogram, gc_collector, platform_collector, process_collector
from starlette.middleware.gzip import GZipMiddleware
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from service.binary import is_multipart
from service.problems import CONTENT_TOO_LARGE, REQUEST_TIMEOUT, UNSUPPORTED_MEDIA_TYPE, ProblemError

UNMATCHED_ROUTE = "<unmatched>"

# Seconds; from a bare health check to a million-rotation batch.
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


@dataclass(frozen=True)
class BodyHeaders:
    """What a request's headers say of its body."""

    content_length: int | None
    content_type: bytes | None
    chunked: bool
    #: The body's refusal, known from the headers alone (413, 415, 400), before any byte is read.
    rejection: ProblemError | None
    #: A multipart (binary) body, and the limit that applies to this body.
    multipart: bool = False
    limit: int = 0

    @property
    def has_body(self) -> bool:
        return self.chunked or bool(self.content_length)


def read_body_headers(
    headers: list[tuple[bytes, bytes]], max_body_bytes: int, max_multipart_bytes: int | None = None
) -> BodyHeaders:
    """Check the body's headers: one JSON Content-Type, no Content-Encoding, a length within the limit.

    With ``max_multipart_bytes`` (the v1 operations), a ``multipart/form-data``
    body is accepted too, within that limit. A second Content-Type is refused
    rather than guessed at, because the guard and the framework must read the same one.
    """
    content_length: int | None = None
    content_types: list[bytes] = []
    encoding: bytes | None = None
    chunked = False
    bad_length: bytes | None = None
    for name, value in headers:
        if name == b"content-length":
            if value.isdigit() and content_length in (None, int(value)):
                content_length = int(value)
            else:
                bad_length = value
        elif name == b"content-type":
            content_types.append(value)
        elif name == b"content-encoding":
            encoding = value
        elif name == b"transfer-encoding":
            chunked = True
    content_type = content_types[0] if content_types else None
    multipart = max_multipart_bytes is not None and is_multipart(content_type)
    limit = max_multipart_bytes if multipart and max_multipart_bytes is not None else max_body_bytes
    has_body = chunked or bool(content_length)
    wrong_type = has_body and content_type is not None and not multipart and not is_json_media_type(content_type)
    rejection = _rejection(
        bad_length,
        content_types,
        encoding,
        content_type if wrong_type else None,
        content_length,
        limit,
        binary=max_multipart_bytes is not None,
    )
    return BodyHeaders(content_length, content_type, chunked, rejection, multipart, limit)


def _rejection(
    bad_length: bytes | None,
    content_types: list[bytes],
    encoding: bytes | None,
    wrong_type: bytes | None,
    content_length: int | None,
    limit: int,
    *,
    binary: bool,
) -> ProblemError | None:
    """The first refusal the headers call for: framing, two Content-Types, encoding, media type, length."""
    if bad_length is not None:
        # Broken HTTP framing, which servers refuse before the app: no type of the API's own.
        shown = bad_length.decode("latin-1")
        return ProblemError.untyped(400, f"Expected one Content-Length of digits, got {shown!r}", headers=_CLOSE)
    if len(content_types) > 1:
        shown = ", ".join(repr(t.decode("latin-1")) for t in content_types)
        message = f"Expected one Content-Type header, got {len(content_types)}: {shown}"
        return ProblemError.of(UNSUPPORTED_MEDIA_TYPE, message, headers=_CLOSE)
    if encoding is not None and encoding.strip().lower() != b"identity":
        shown = encoding.decode("latin-1")
        message = f"Expected an uncompressed request body (Content-Encoding: identity), got Content-Encoding {shown!r}"
        return ProblemError.of(UNSUPPORTED_MEDIA_TYPE, message, headers=_CLOSE)
    if wrong_type is not None:
        shown = wrong_type.decode("latin-1")
        also = " (or multipart/form-data with .npy parts)" if binary else ""
        message = f"Expected a JSON request body{also}, got Content-Type {shown!r}. Send Content-Type: application/json"
        return ProblemError.of(UNSUPPORTED_MEDIA_TYPE, message, headers=_CLOSE)
    if content_length is not None and content_length > limit:
        message = f"Expected a request body of at most {limit} bytes, got Content-Length {content_length}"
        return ProblemError.of(CONTENT_TOO_LARGE, message, headers=_CLOSE)
    return None


class BodyGuard:
    """Limits on a request body: its size (413) and its pace (408, the slow "slowloris" upload).

    ``receive(raw)`` wraps an ASGI receive. A chunked body is counted as it
    arrives and fails as soon as it passes the limit, so no one holds more
    than the limit. A body that trickles in fails with 408 once it falls
    behind ``grace_seconds`` plus one second per ``min_bytes_per_second``
    received, counted from the first read.
    """

    def __init__(
        self,
        max_body_bytes: int,
        grace_seconds: float = BODY_GRACE_SECONDS,
        min_bytes_per_second: float = BODY_MIN_BYTES_PER_SECOND,
    ) -> None:
        self.max_body_bytes = max_body_bytes
        self.grace_seconds = grace_seconds
        self.min_bytes_per_second = min_bytes_per_second

    def receive(self, receive: Receive, rejection: ProblemError | None = None, limit: int | None = None) -> Receive:
        """``receive`` with the limits (``limit`` bytes, else ``max_body_bytes``); ``rejection`` (from the
        headers) is raised on the first read."""
        limit = self.max_body_bytes if limit is None else limit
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
                raise ProblemError.of(
                    REQUEST_TIMEOUT,
                    f"Expected the request body at {self.min_bytes_per_second:g} bytes/s or faster "
                    f"after {self.grace_seconds:g} s, got {received} bytes in {allowed:.3g} s",
                    headers=_CLOSE,
                ) from None
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > limit:
                    raise ProblemError.of(
                        CONTENT_TOO_LARGE,
                        f"Expected a request body of at most {limit} bytes, got more than {limit} bytes",
                        headers=_CLOSE,
                    )
                body_complete = not message.get("more_body", False)
            return message

        return guarded_receive

    async def read(
        self, receive: Receive, limit: int | None = None, sink: Callable[[bytes], None] | None = None
    ) -> bytes:
        """The whole body through the limits; raises ProblemError (413, 408) or ``ClientDisconnected``.

        With ``sink``, each piece goes to it as it arrives, and the bytes returned are empty.
        """
        guarded = self.receive(receive, limit=limit)
        parts: list[bytes] = []
        while True:
            message = await guarded()
            if message["type"] == "http.disconnect":
                raise ClientDisconnected
            if sink is None:
                parts.append(message.get("body", b""))
            else:
                sink(message.get("body", b""))
            if not message.get("more_body", False):
                return parts[0] if len(parts) == 1 else b"".join(parts)


class ClientDisconnected(Exception):
    """The client went away before its request body arrived."""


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
        if scope["type"] == "http" and not scope["path"][len(scope.get("root_path", "")) :].startswith("/v1/"):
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
    root_path: str = scope.get("root_path", "")
    if root_path != outer_root_path and "endpoint" in scope:
        # A mount, such as the docs assets: its prefix is all that was matched.
        return root_path[len(outer_root_path) :] + "/{path}"
    return UNMATCHED_ROUTE
