"""uvicorn's httptools protocol with limits for clients that never finish a request.

uvicorn's ``timeout_keep_alive`` only runs between requests: a connection
that sends nothing, or trickles its request headers, is otherwise held open
indefinitely (the "slowloris" pattern). ``h11_max_incomplete_event_size``
bounds the request head only under h11, and uvicorn picks httptools when it
is installed. This protocol therefore

* closes a connection whose first request does not start within
  ``timeout_keep_alive`` seconds,
* closes a connection whose request line and headers take longer than
  ``HEADER_TIMEOUT_SECONDS``, and
* answers 431 and closes when the request line and headers pass
  ``MAX_HEAD_BYTES``.

A slow request *body* is bounded by ``service.middleware.BodyGuard``.

On shutdown uvicorn closes every connection with no request in progress. A
request whose bytes arrived while the event loop was busy (parsing another
large body) has not started yet and would be reset, so an idle connection
gets ``SHUTDOWN_READ_GRACE_SECONDS`` to start its request first.
"""

from __future__ import annotations

import asyncio
import os
import socket

from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol

HEADER_TIMEOUT_SECONDS = 10.0
SHUTDOWN_READ_GRACE_SECONDS = 2.0
MAX_HEAD_BYTES = 64 * 1024

_HEAD_TOO_LARGE = (
    b"HTTP/1.1 431 Request Header Fields Too Large\r\n"
    b"content-type: text/plain; charset=utf-8\r\nconnection: close\r\ncontent-length: 37\r\n\r\n"
    b"Request line and headers are too long"
)


class _HeadTooLarge(Exception):
    """Raised from a parser callback to stop parsing; httptools re-raises it as a parser error."""


class GuardedHttpToolsProtocol(HttpToolsProtocol):
    """``HttpToolsProtocol`` plus an idle deadline for new connections and a deadline and size cap for headers."""

    _header_timer: asyncio.TimerHandle | None = None
    _head_bytes = 0
    _head_too_large = False

    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        # Reuse the keep-alive timer: the first byte received cancels it.
        self.timeout_keep_alive_task = self.loop.call_later(self.timeout_keep_alive, self.timeout_keep_alive_handler)

    def on_message_begin(self) -> None:
        super().on_message_begin()
        self._head_bytes = 0
        self._cancel_header_timer()
        self._header_timer = self.loop.call_later(HEADER_TIMEOUT_SECONDS, self._close)

    def on_url(self, url: bytes) -> None:
        self._count_head(len(url))
        super().on_url(url)

    def on_header(self, name: bytes, value: bytes) -> None:
        self._count_head(len(name) + len(value) + 4)
        super().on_header(name, value)

    def on_headers_complete(self) -> None:
        self._cancel_header_timer()
        super().on_headers_complete()

    def connection_lost(self, exc: Exception | None) -> None:
        self._cancel_header_timer()
        super().connection_lost(exc)

    def shutdown(self) -> None:
        if self.cycle is None or self.cycle.response_complete:
            self.loop.call_later(SHUTDOWN_READ_GRACE_SECONDS, self._close_unless_busy)
        else:
            self.cycle.keep_alive = False

    def _close_unless_busy(self) -> None:
        """After the grace: let a started request finish, wait again while unread bytes wait, else close."""
        if self.cycle is not None and not self.cycle.response_complete:
            self.cycle.keep_alive = False
        elif self._has_unread_bytes():
            self.loop.call_later(SHUTDOWN_READ_GRACE_SECONDS, self._close_unless_busy)
        else:
            self._close()

    def _has_unread_bytes(self) -> bool:
        """Whether the kernel holds bytes of this connection that the busy loop has not read yet (a peek)."""
        wrapped = self.transport.get_extra_info("socket")
        if wrapped is None or self.transport.is_closing():
            return False
        with socket.socket(fileno=os.dup(wrapped.fileno())) as sock:
            try:
                return bool(sock.recv(1, socket.MSG_PEEK | socket.MSG_DONTWAIT))
            except OSError:  # nothing to read (EAGAIN), or the peer is gone
                return False

    def send_400_response(self, msg: str) -> None:
        # uvicorn answers every parser error with 400; say 431 when the head was too large.
        if self._head_too_large:
            self.transport.write(_HEAD_TOO_LARGE)
            self.transport.close()
        else:
            super().send_400_response(msg)

    def _count_head(self, size: int) -> None:
        self._head_bytes += size
        if self._head_bytes > MAX_HEAD_BYTES:
            self._head_too_large = True
            raise _HeadTooLarge

    def _cancel_header_timer(self) -> None:
        if self._header_timer is not None:
            self._header_timer.cancel()
            self._header_timer = None

    def _close(self) -> None:
        self._header_timer = None
        if not self.transport.is_closing():
            self.transport.close()
