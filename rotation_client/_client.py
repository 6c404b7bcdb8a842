"""The two clients: thin shells that drive the protocol's generators over httpx, sync or async."""

from __future__ import annotations

import asyncio
import time
from collections.abc import AsyncIterator, Iterator, Mapping, Sequence
from typing import Any, TypeVar, cast

import httpx
import numpy.typing as npt

from rotation_client import _operations as ops
from rotation_client._model import (
    Catalogue,
    DistanceResult,
    InterpolationResult,
    RandomResult,
    RotationResult,
    Rotations,
    Target,
    VectorsResult,
)
from rotation_client._protocol import Exchange, Plan, Request, Session, catalogue, execute, retry_delay

T = TypeVar("T")


class _Calls:
    """The calls of both clients, as exchanges; a client runs them (``_run``) and states their return types."""

    def __init__(self, binary_threshold: int, max_retries: int) -> None:
        self._session = Session(binary_threshold)
        self._max_retries = max_retries

    def _formats(self) -> Exchange[Catalogue]:
        return catalogue(self._session)

    def _plan(self, plan: Plan[T]) -> Exchange[T]:
        return execute(plan, self._session)


def _options(headers: Mapping[str, str] | None, timeout: float, base_url: str) -> dict[str, Any]:
    return {"base_url": base_url, "timeout": timeout, "headers": dict(headers or {})}


class RotationClient(_Calls):
    """A client of the Rotation Service over HTTP, and a context manager that closes its connections.

    Requests of at least ``binary_threshold`` numbers travel as multipart ``.npy`` parts and ask for a binary
    reply; smaller ones are JSON. Batches beyond the server's limits (``formats().limits``) are split into
    consecutive requests and their replies joined in order. A 503 with ``Retry-After`` is retried after that
    many seconds (at most 30), at most ``max_retries`` times. Every non-2xx reply raises RotationServiceError.
    """

    def __init__(
        self,
        base_url: str = "http://127.0.0.1:8000",
        *,
        timeout: float = 60.0,
        max_retries: int = 3,
        binary_threshold: int = 4096,
        transport: httpx.BaseTransport | None = None,
        headers: Mapping[str, str] | None = None,
    ) -> None:
        super().__init__(binary_threshold, max_retries)
        self._http = httpx.Client(transport=transport, **_options(headers, timeout, base_url))

    def __enter__(self) -> RotationClient:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def close(self) -> None:
        self._http.close()

    def _send(self, request: Request) -> httpx.Response:
        attempt = 0
        while True:
            content = None if request.pieces is None else cast(Iterator[bytes], iter(request.pieces))
            response = self._http.request(request.method, request.path, content=content, headers=request.headers)
            delay = retry_delay(response, attempt, self._max_retries)
            if delay is None:
                return response
            attempt += 1
            time.sleep(delay)

    def _run(self, exchange: Exchange[T]) -> T:
        try:
            request = next(exchange)
            while True:
                request = exchange.send(self._send(request))
        except StopIteration as done:
            result: T = done.value
            return result

    def formats(self) -> Catalogue:
        """The catalogue (``GET /v1/formats``): formats, interpolation methods, limits; fetched once."""
        return self._run(self._formats())

    def convert(self, rotation: Rotations, to: Target) -> RotationResult:
        """``rotation`` in the format and conventions of ``to``."""
        return self._run(self._plan(ops.convert(rotation, to)))

    def compose(self, rotations: Sequence[Rotations], to: Target | None = None) -> RotationResult:
        """``rotations[0]`` applied first; batches pair up, single rotations broadcast. ``to``: the first's format."""
        return self._run(self._plan(ops.compose(rotations, to)))

    def inverse(self, rotation: Rotations, to: Target | None = None) -> RotationResult:
        """Each rotation's inverse, in ``to`` (default: the rotation's own format and conventions)."""
        return self._run(self._plan(ops.inverse(rotation, to)))

    def apply(self, rotation: Rotations, vectors: npt.ArrayLike) -> VectorsResult:
        """``vectors`` (N, 3) or (3,) (2 in 2D) rotated (v' = R v): one rotation and N vectors, N and N, N and one."""
        return self._run(self._plan(ops.apply(rotation, vectors)))

    def distance(self, a: Rotations, b: Rotations, unit: str = "rad") -> DistanceResult:
        """The geodesic angle between ``a`` and ``b``, pairwise; a single rotation broadcasts."""
        return self._run(self._plan(ops.distance(a, b, unit)))

    def from_vectors(self, source: npt.ArrayLike, target: npt.ArrayLike, to: Target | None = None) -> RotationResult:
        """The smallest rotation taking ``source`` onto ``target`` (default: a wxyz quaternion, 2D: complex)."""
        return self._run(self._plan(ops.from_vectors(source, target, to)))

    def random(
        self,
        count: int | None = None,
        *,
        seed: int | None = None,
        dimension: int | None = None,
        to: Target | None = None,
    ) -> RandomResult:
        """Uniform random rotations: one, or a batch of ``count``; the same ``seed`` repeats them."""
        return self._run(self._plan(ops.random(count, seed, dimension, to)))

    def mean(
        self, rotation: Rotations, weights: npt.ArrayLike | None = None, to: Target | None = None
    ) -> RotationResult:
        """The chordal L2 mean of a batch, optionally weighted (one non-negative weight per rotation)."""
        return self._run(self._plan(ops.mean(rotation, weights, to)))

    def interpolate(
        self,
        keyframes: Rotations,
        key_times: npt.ArrayLike,
        *,
        samples: int | None = None,
        times: npt.ArrayLike | None = None,
        method: str = "slerp",
        path: str = "shortest",
        to: Target | None = None,
    ) -> InterpolationResult:
        """Sample ``method`` through the batch ``keyframes`` at strictly increasing ``key_times``: at ``samples``
        evenly spaced times, or at the given ``times`` (exactly one of them)."""
        plan = ops.interpolate(keyframes, key_times, samples=samples, times=times, method=method, path=path, to=to)
        return self._run(self._plan(plan))


async def _pieces(pieces: Sequence[bytes | memoryview]) -> AsyncIterator[bytes]:
    """The body for httpx.AsyncClient, which takes no sync iterable; it writes any bytes-like piece."""
    for piece in pieces:
        yield cast(bytes, piece)


class AsyncRotationClient(_Calls):
    """``RotationClient`` over ``httpx.AsyncClient``: the same calls, awaited; an async context manager."""

    def __init__(
        self,
        base_url: str = "http://127.0.0.1:8000",
        *,
        timeout: float = 60.0,
        max_retries: int = 3,
        binary_threshold: int = 4096,
        transport: httpx.AsyncBaseTransport | None = None,
        headers: Mapping[str, str] | None = None,
    ) -> None:
        super().__init__(binary_threshold, max_retries)
        self._http = httpx.AsyncClient(transport=transport, **_options(headers, timeout, base_url))

    async def __aenter__(self) -> AsyncRotationClient:
        return self

    async def __aexit__(self, *exc_info: object) -> None:
        await self.aclose()

    async def aclose(self) -> None:
        await self._http.aclose()

    async def _send(self, request: Request) -> httpx.Response:
        attempt = 0
        while True:
            content = None if request.pieces is None else _pieces(request.pieces)
            response = await self._http.request(request.method, request.path, content=content, headers=request.headers)
            delay = retry_delay(response, attempt, self._max_retries)
            if delay is None:
                return response
            attempt += 1
            await asyncio.sleep(delay)

    async def _run(self, exchange: Exchange[T]) -> T:
        try:
            request = next(exchange)
            while True:
                request = exchange.send(await self._send(request))
        except StopIteration as done:
            result: T = done.value
            return result

    async def formats(self) -> Catalogue:
        """The catalogue (``GET /v1/formats``): formats, interpolation methods, limits; fetched once."""
        return await self._run(self._formats())

    async def convert(self, rotation: Rotations, to: Target) -> RotationResult:
        """``rotation`` in the format and conventions of ``to``."""
        return await self._run(self._plan(ops.convert(rotation, to)))

    async def compose(self, rotations: Sequence[Rotations], to: Target | None = None) -> RotationResult:
        """``rotations[0]`` applied first; batches pair up, single rotations broadcast. ``to``: the first's format."""
        return await self._run(self._plan(ops.compose(rotations, to)))

    async def inverse(self, rotation: Rotations, to: Target | None = None) -> RotationResult:
        """Each rotation's inverse, in ``to`` (default: the rotation's own format and conventions)."""
        return await self._run(self._plan(ops.inverse(rotation, to)))

    async def apply(self, rotation: Rotations, vectors: npt.ArrayLike) -> VectorsResult:
        """``vectors`` (N, 3) or (3,) (2 in 2D) rotated (v' = R v): one rotation and N vectors, N and N, N and one."""
        return await self._run(self._plan(ops.apply(rotation, vectors)))

    async def distance(self, a: Rotations, b: Rotations, unit: str = "rad") -> DistanceResult:
        """The geodesic angle between ``a`` and ``b``, pairwise; a single rotation broadcasts."""
        return await self._run(self._plan(ops.distance(a, b, unit)))

    async def from_vectors(
        self, source: npt.ArrayLike, target: npt.ArrayLike, to: Target | None = None
    ) -> RotationResult:
        """The smallest rotation taking ``source`` onto ``target`` (default: a wxyz quaternion, 2D: complex)."""
        return await self._run(self._plan(ops.from_vectors(source, target, to)))

    async def random(
        self,
        count: int | None = None,
        *,
        seed: int | None = None,
        dimension: int | None = None,
        to: Target | None = None,
    ) -> RandomResult:
        """Uniform random rotations: one, or a batch of ``count``; the same ``seed`` repeats them."""
        return await self._run(self._plan(ops.random(count, seed, dimension, to)))

    async def mean(
        self, rotation: Rotations, weights: npt.ArrayLike | None = None, to: Target | None = None
    ) -> RotationResult:
        """The chordal L2 mean of a batch, optionally weighted (one non-negative weight per rotation)."""
        return await self._run(self._plan(ops.mean(rotation, weights, to)))

    async def interpolate(
        self,
        keyframes: Rotations,
        key_times: npt.ArrayLike,
        *,
        samples: int | None = None,
        times: npt.ArrayLike | None = None,
        method: str = "slerp",
        path: str = "shortest",
        to: Target | None = None,
    ) -> InterpolationResult:
        """Sample ``method`` through the batch ``keyframes`` at strictly increasing ``key_times``: at ``samples``
        evenly spaced times, or at the given ``times`` (exactly one of them)."""
        plan = ops.interpolate(keyframes, key_times, samples=samples, times=times, method=method, path=path, to=to)
        return await self._run(self._plan(plan))
