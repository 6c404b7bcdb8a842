"""Helpers of the client tests."""

from __future__ import annotations

import httpx


class Recorder(httpx.BaseTransport):
    """A real connection that keeps each request (body read) and the Content-Type of each reply."""

    def __init__(self) -> None:
        self.inner = httpx.HTTPTransport()
        self.requests: list[httpx.Request] = []
        self.reply_types: list[str] = []

    def handle_request(self, request: httpx.Request) -> httpx.Response:
        request.read()
        self.requests.append(request)
        response = self.inner.handle_request(request)
        self.reply_types.append(response.headers.get("content-type", ""))
        return response

    def close(self) -> None:
        self.inner.close()

    def posts(self) -> list[httpx.Request]:
        return [r for r in self.requests if r.method == "POST"]
