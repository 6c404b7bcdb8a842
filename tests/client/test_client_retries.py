"""A 503 with Retry-After is retried after that many seconds, at most max_retries times; nothing else is."""

from __future__ import annotations

import asyncio
import time

import httpx
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from infra_support import ServerProcess
from rotation_client import AsyncRotationClient, RotationClient, Rotations, RotationServiceError, Target
from rotation_client._protocol import retry_delay

pytestmark = pytest.mark.server

BUSY = {
    "type": "urn:rotation-service:problem:busy",
    "title": "Service busy",
    "status": 503,
    "detail": "Expected a free budget, got none",
    "request_id": "injected",
}


class Busy(httpx.BaseTransport):
    """A real connection whose first ``failures`` requests get an injected 503 (the body read, as a server would)."""

    def __init__(self, failures: int, retry_after: str | None = "0") -> None:
        self.inner = httpx.HTTPTransport()
        self.failures, self.retry_after = failures, retry_after
        self.attempts: list[bytes] = []

    def handle_request(self, request: httpx.Request) -> httpx.Response:
        self.attempts.append(request.read())
        if len(self.attempts) <= self.failures:
            headers = {} if self.retry_after is None else {"Retry-After": self.retry_after}
            return httpx.Response(503, headers={**headers, "content-type": "application/problem+json"}, json=BUSY)
        return self.inner.handle_request(request)

    def close(self) -> None:
        self.inner.close()


QUATERNION = Rotations.of("quaternion", [1, 0, 0, 0])


@pytest.mark.parametrize("binary", [False, True])
def test_a_503_is_retried_with_the_same_body_until_it_passes(server: ServerProcess, binary: bool) -> None:
    transport = Busy(failures=2)
    q = Rotation.random(2000, rng=1).as_quat(scalar_first=True)
    with RotationClient(server.base_url, transport=transport, binary_threshold=1 if binary else 4096) as client:
        client.formats()
        transport.attempts.clear()
        result = client.convert(Rotations.of("quaternion", q), Target("quaternion"))
    assert len(transport.attempts) == 3 and len(set(transport.attempts)) == 1  # the whole body, each time
    np.testing.assert_array_equal(result.rotation.array.shape, (2000, 4))


def test_retries_are_bounded_then_the_503_is_raised(server: ServerProcess) -> None:
    transport = Busy(failures=10)
    with RotationClient(server.base_url, transport=transport, max_retries=3) as client:
        with pytest.raises(RotationServiceError) as caught:
            client.convert(QUATERNION, Target("matrix"))
    assert len(transport.attempts) == 4
    assert caught.value.status == 503 and caught.value.request_id == "injected"


@pytest.mark.parametrize("retry_after", [None, "soon"])
def test_a_503_without_retry_after_in_seconds_is_not_retried(server: ServerProcess, retry_after: str | None) -> None:
    transport = Busy(failures=1, retry_after=retry_after)
    with RotationClient(server.base_url, transport=transport) as client:
        with pytest.raises(RotationServiceError):
            client.convert(QUATERNION, Target("matrix"))
    assert len(transport.attempts) == 1


def test_other_statuses_are_never_retried(server: ServerProcess) -> None:
    transport = Busy(failures=0)
    with RotationClient(server.base_url, transport=transport) as client:
        with pytest.raises(RotationServiceError) as caught:
            client.convert(Rotations.of("quaternion", [0, 0, 0, 0]), Target("matrix"))
    assert caught.value.status == 422 and len(transport.attempts) == 1


def test_the_client_waits_retry_after_seconds(server: ServerProcess) -> None:
    transport = Busy(failures=1, retry_after="0.3")
    with RotationClient(server.base_url, transport=transport) as client:
        start = time.monotonic()
        client.convert(QUATERNION, Target("matrix"))
    assert time.monotonic() - start >= 0.3 and len(transport.attempts) == 2


def test_retry_delay_caps_the_wait_and_counts_attempts() -> None:
    def busy(after: str) -> httpx.Response:
        return httpx.Response(503, headers={"Retry-After": after})

    assert retry_delay(busy("2"), 0, 3) == 2.0
    assert retry_delay(busy("3600"), 0, 3) == 30.0
    assert retry_delay(busy("-1"), 0, 3) == 0.0
    assert retry_delay(busy("1"), 3, 3) is None
    assert retry_delay(httpx.Response(500, headers={"Retry-After": "1"}), 0, 3) is None


class AsyncBusy(httpx.AsyncBaseTransport):
    """``Busy`` for AsyncRotationClient."""

    def __init__(self, failures: int) -> None:
        self.inner = httpx.AsyncHTTPTransport()
        self.failures = failures
        self.attempts: list[bytes] = []

    async def handle_async_request(self, request: httpx.Request) -> httpx.Response:
        self.attempts.append(await request.aread())
        if len(self.attempts) <= self.failures:
            headers = {"Retry-After": "0", "content-type": "application/problem+json"}
            return httpx.Response(503, headers=headers, json=BUSY)
        return await self.inner.handle_async_request(request)

    async def aclose(self) -> None:
        await self.inner.aclose()


@pytest.mark.parametrize("failures", [2, 5])
def test_the_async_client_retries_alike(server: ServerProcess, failures: int) -> None:
    transport = AsyncBusy(0)  # the catalogue passes; the convert meets `failures` 503s
    q = Rotation.random(2000, rng=3).as_quat(scalar_first=True)

    async def go() -> object:
        async with AsyncRotationClient(server.base_url, transport=transport, max_retries=3) as client:
            await client.formats()
            transport.attempts.clear()
            transport.failures = failures
            return await client.convert(Rotations.of("quaternion", q), Target("quaternion"))

    if failures > 3:
        with pytest.raises(RotationServiceError) as caught:
            asyncio.run(go())
        assert caught.value.status == 503 and len(transport.attempts) == 4
    else:
        asyncio.run(go())
        assert len(transport.attempts) == 3 and len(set(transport.attempts)) == 1
