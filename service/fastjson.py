"""orjson for request parsing and for responses built from numpy arrays.

Large batches are most of the service's work, and the stdlib ``json`` module
is several times slower than orjson at both ends.

* ``OrjsonRoute`` is an ``APIRoute`` whose requests parse JSON with
  ``orjson.loads``; use it as ``APIRouter(route_class=OrjsonRoute)``.
  orjson refuses ``NaN`` and ``Infinity`` literals and numbers that overflow a
  double (``1e400``). It raises ``orjson.JSONDecodeError``, a subclass of
  ``json.JSONDecodeError``, so FastAPI reports those bodies as a
  ``json_invalid`` validation error, which ``service.problems`` turns into a
  400 problem: no infinity ever reaches a model.
* ``OrjsonResponse`` serializes numpy arrays natively (``OPT_SERIALIZE_NUMPY``).
  A route that returns ``OrjsonResponse({"quaternion": array})`` skips both
  ``tolist()`` and response-model validation, which is the fastest way to
  send a big batch. It is deliberately *not* the app's
  ``default_response_class``: FastAPI 0.168 serializes a route with a return
  type or ``response_model`` straight to bytes with pydantic, but only while
  no response class is set, and any app-wide class disables that path
  (the reply then goes through ``jsonable_encoder``, several times slower on big batches).
"""

from __future__ import annotations

from collections.abc import Callable, Coroutine
from typing import Any

import numpy as np
import orjson
from fastapi import Request, Response
from fastapi.routing import APIRoute

_DUMPS_OPTIONS = orjson.OPT_SERIALIZE_NUMPY | orjson.OPT_NON_STR_KEYS


def _default(value: Any) -> Any:
    """Serialize what orjson's numpy support leaves out: non-contiguous arrays and numpy scalars."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"Expected a JSON-serializable value, got {type(value).__name__}")


def dumps(value: Any) -> bytes:
    """Serialize to JSON bytes; numpy arrays and scalars are written as numbers.

    orjson writes NaN and infinities as ``null``; the core never returns them.
    """
    return orjson.dumps(value, default=_default, option=_DUMPS_OPTIONS)


#: Rows of a big array serialized at once: orjson's output buffer peaks at about 3.5 times the output.
CHUNK_ROWS = 32768


def dumps_chunks(value: Any) -> list[bytes]:
    """Serialize to JSON as a list of pieces whose concatenation is ``dumps(value)``.

    Arrays longer than ``CHUNK_ROWS`` are written a block of rows at a time,
    so the peak memory stays near the output's size (a million random
    rotation matrices: 173 MiB of JSON, 602 MiB peak in one ``dumps``).
    """
    pieces: list[bytes] = []

    def write(item: Any) -> None:
        if isinstance(item, dict):
            pieces.append(b"{")
            for i, (key, member) in enumerate(item.items()):
                pieces.append((b"," if i else b"") + orjson.dumps(str(key)) + b":")
                write(member)
            pieces.append(b"}")
        elif isinstance(item, list) and any(isinstance(member, (dict, list, np.ndarray)) for member in item):
            pieces.append(b"[")
            for i, member in enumerate(item):
                if i:
                    pieces.append(b",")
                write(member)
            pieces.append(b"]")
        elif isinstance(item, np.ndarray) and item.ndim and len(item) > CHUNK_ROWS:
            pieces.append(b"[")
            for start in range(0, len(item), CHUNK_ROWS):
                block = dumps(np.ascontiguousarray(item[start : start + CHUNK_ROWS]))
                pieces.append((b"," if start else b"") + block[1:-1])
            pieces.append(b"]")
        else:
            pieces.append(dumps(item))

    write(value)
    # Join the runs of small pieces (brackets, keys, short values), leaving the blocks as they are.
    joined: list[bytes] = []
    run: list[bytes] = []
    for piece in pieces:
        if len(piece) < _SMALL_PIECE:
            run.append(piece)
            continue
        if run:
            joined.append(b"".join(run))
            run = []
        joined.append(piece)
    if run:
        joined.append(b"".join(run))
    return joined


_SMALL_PIECE = 64 * 1024


class OrjsonResponse(Response):
    """A JSON response rendered by orjson, accepting numpy arrays in ``content``."""

    media_type = "application/json"

    def render(self, content: Any) -> bytes:
        return dumps(content)


class OrjsonRequest(Request):
    """A request whose ``json()`` parses with orjson instead of the stdlib.

    Parsing stays on the event loop: orjson (like pydantic's validation after
    it) holds the GIL throughout, so a worker thread would not free the loop.
    """

    async def json(self) -> Any:
        if not hasattr(self, "_json"):
            self._json = orjson.loads(await self.body())
        return self._json


class OrjsonRoute(APIRoute):
    """An ``APIRoute`` that hands its endpoint an ``OrjsonRequest``.

    This is FastAPI's documented "custom Request and APIRoute class" pattern.
    """

    def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
        handler = super().get_route_handler()

        async def orjson_route_handler(request: Request) -> Response:
            return await handler(OrjsonRequest(request.scope, request.receive))

        return orjson_route_handler
