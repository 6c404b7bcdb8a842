"""A synchronous in-process client of an ASGI app, for the bad-input corpus and the regression tests.

``httpx.ASGITransport`` runs on one event loop held by an anyio blocking portal, so tests stay synchronous.
``raise_app_exceptions=False``: a bug comes back as the 500 a client would see, not as a traceback.
(Starlette's TestClient warns about httpx on import, which ``filterwarnings = error`` turns into an error.)
"""

from __future__ import annotations

from collections.abc import AsyncIterator
from functools import partial
from typing import Any

import anyio.from_thread
import httpx


class InProcessClient:
    def __init__(self, app: Any) -> None:
        self.app = app
        self._portal_cm = anyio.from_thread.start_blocking_portal()
        self._portal = self._portal_cm.__enter__()
        transport = httpx.ASGITransport(app=app, raise_app_exceptions=False)
        self._client = self._portal.call(
            partial(httpx.AsyncClient, transport=transport, base_url="http://testserver", timeout=60)
        )

    def request(
        self,
        method: str,
        path: str,
        *,
        content: bytes | None = None,
        headers: dict[str, str] | None = None,
        chunk_size: int | None = None,
    ) -> httpx.Response:
        """Send ``content`` as it is; with ``chunk_size``, as a chunked body of that many bytes a chunk."""
        body: Any = content
        if content is not None and chunk_size is not None:

            async def chunks() -> AsyncIterator[bytes]:
                for start in range(0, len(content), chunk_size):
                    yield content[start : start + chunk_size]

            body = chunks()
        return self._portal.call(partial(self._client.request, method, path, content=body, headers=headers))

    def post_json(self, path: str, body: Any) -> httpx.Response:
        return self._portal.call(partial(self._client.post, path, json=body))

    def close(self) -> None:
        self._portal.call(self._client.aclose)
        self._portal_cm.__exit__(None, None, None)
