"""Batches beyond the server's limits are split into consecutive requests, and their replies joined in order."""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Iterator
from typing import Any

import httpx
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from client_support import Recorder
from infra_support import ServerProcess, running_server
from rotation_client import AsyncRotationClient, RotationClient, Rotations, RotationServiceError, Target

pytestmark = pytest.mark.server

MAX_BATCH = 100
N = 1000


@pytest.fixture(scope="module")
def small_batches(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    with running_server(tmp_path_factory.mktemp("chunking"), {"ROTATION_SERVICE_MAX_BATCH": str(MAX_BATCH)}) as s:
        yield s


@pytest.fixture(scope="module")
def small_bodies(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    env = {"ROTATION_SERVICE_MAX_BODY_BYTES": "6000", "ROTATION_SERVICE_MAX_BINARY_BODY_BYTES": "3000"}
    with running_server(tmp_path_factory.mktemp("bodies"), env) as s:
        yield s


def quaternions(n: int, seed: int) -> np.ndarray:
    return Rotation.random(n, rng=seed).as_quat(scalar_first=True)


def scipy_of(values: np.ndarray) -> Rotation:
    return Rotation.from_quat(values, scalar_first=True)


def posts(recorder: Recorder) -> list[tuple[str, int]]:
    """Each request's path and the length of its batch, read back from its JSON body."""
    out = []
    for request in recorder.requests:
        body = httpx.Response(200, content=request.content).json() if request.method == "POST" else {}
        out.append((request.url.path, len(body["rotation"]["quaternion"]) if "rotation" in body else 0))
    return out


def off_norm(q: np.ndarray, where: list[int]) -> np.ndarray:
    scaled = q.copy()
    scaled[where] *= 2.0
    return scaled


def test_a_batch_beyond_max_batch_goes_in_consecutive_chunks_and_comes_back_in_order(
    small_batches: ServerProcess, recorder: Recorder
) -> None:
    q = off_norm(quaternions(N, 1), [5, 150, 999])
    with RotationClient(small_batches.base_url, transport=recorder) as client:
        assert client.formats().limits.max_batch == MAX_BATCH
        result = client.convert(Rotations.of("quaternion", q, normalize=True), Target("matrix"))
    assert posts(recorder) == [("/v1/formats", 0)] + [("/v1/convert", MAX_BATCH)] * (N // MAX_BATCH)
    np.testing.assert_allclose(result.rotation.array, scipy_of(q).as_matrix(), rtol=0, atol=1e-12)
    assert [(w.code, w.index) for w in result.warnings] == [("normalized", 5), ("normalized", 150), ("normalized", 999)]


def test_without_the_limits_a_413_fetches_them_and_splits(small_batches: ServerProcess, recorder: Recorder) -> None:
    q = quaternions(N, 2)  # 4,000 numbers: below the binary threshold, so no catalogue beforehand
    with RotationClient(small_batches.base_url, transport=recorder) as client:
        result = client.inverse(Rotations.of("quaternion", q))
        client.inverse(Rotations.of("quaternion", q))  # the limits are known now: no 413 again
    paths = [path for path, _ in posts(recorder)]
    assert paths == ["/v1/inverse", "/v1/formats"] + ["/v1/inverse"] * 20
    np.testing.assert_allclose(scipy_of(result.rotation.array).as_matrix(), scipy_of(q).inv().as_matrix(), atol=1e-12)


def split_calls(q: np.ndarray, p: np.ndarray, v: np.ndarray) -> dict[str, tuple[Callable[..., Any], np.ndarray]]:
    """Each splitting call as (call of a client, expected array from scipy); batches of N, some single operands."""
    a, b, one = Rotations.of("quaternion", q), Rotations.of("quaternion", p), Rotations.of("quaternion", p[0])
    r, s = scipy_of(q), scipy_of(p)
    to_matrix = Target("matrix")
    return {
        "convert": (lambda c: c.convert(a, to_matrix).rotation.array, r.as_matrix()),
        "inverse": (lambda c: c.inverse(a, to_matrix).rotation.array, r.inv().as_matrix()),
        "compose": (lambda c: c.compose([a, one, b], to_matrix).rotation.array, (s * s[0] * r).as_matrix()),
        "apply N and N": (lambda c: c.apply(a, v).vectors, r.apply(v)),
        "apply one and N": (lambda c: c.apply(one, v).vectors, s[0].apply(v)),
        "apply N and one": (lambda c: c.apply(a, v[0]).vectors, r.apply(v[0])),
        "distance": (lambda c: c.distance(a, one).angle, (s[0] * r.inv()).magnitude()),
        "from_vectors": (
            lambda c: c.from_vectors(v, v[0], to_matrix).rotation.array,
            np.stack([Rotation.align_vectors(v[0], x)[0].as_matrix() for x in v]),
        ),
    }


@pytest.mark.parametrize(
    "name",
    [
        "convert",
        "inverse",
        "compose",
        "apply N and N",
        "apply one and N",
        "apply N and one",
        "distance",
        "from_vectors",
    ],  # fmt: skip
)
def test_every_splitting_call_equals_the_local_math(
    small_batches: ServerProcess, recorder: Recorder, name: str
) -> None:
    rng = np.random.default_rng(3)
    call, expected = split_calls(quaternions(N, 3), quaternions(N, 4), rng.normal(size=(N, 3)))[name]
    with RotationClient(small_batches.base_url, transport=recorder) as client:
        client.formats()
        got = call(client)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
    assert len(recorder.posts()) == N // MAX_BATCH


def test_the_async_client_splits_alike(small_batches: ServerProcess) -> None:
    q = off_norm(quaternions(N, 5), [0, 420])

    async def go() -> Any:
        async with AsyncRotationClient(small_batches.base_url, binary_threshold=1) as client:
            return await client.convert(Rotations.of("quaternion", q, normalize=True), Target("quaternion"))

    result = asyncio.run(go())
    np.testing.assert_allclose(scipy_of(result.rotation.array).as_matrix(), scipy_of(q).as_matrix(), atol=1e-12)
    assert [w.index for w in result.warnings] == [0, 420]


@pytest.mark.parametrize(
    "call",
    [
        lambda c: c.mean(Rotations.of("quaternion", quaternions(N, 6))),
        lambda c: c.random(N),
        lambda c: c.interpolate(Rotations.of("quaternion", quaternions(2, 7)), [0, 1], samples=N),
    ],
    ids=["mean", "random", "interpolate"],
)
def test_calls_that_cannot_be_split_get_the_servers_413(
    small_batches: ServerProcess, recorder: Recorder, call: Callable[..., Any]
) -> None:
    with RotationClient(small_batches.base_url, transport=recorder) as client:
        with pytest.raises(RotationServiceError) as caught:
            call(client)
    assert caught.value.status == 413 and caught.value.type.endswith("batch-too-large")
    assert len(recorder.requests) == 1


@pytest.mark.parametrize("binary", [False, True])
def test_a_batch_beyond_the_body_limit_of_its_wire_is_split_within_it(
    small_bodies: ServerProcess, recorder: Recorder, binary: bool
) -> None:
    q = quaternions(N, 8)
    with RotationClient(small_bodies.base_url, transport=recorder, binary_threshold=1 if binary else 10**9) as client:
        limit = (lambda limits: limits.max_binary_body_bytes if binary else limits.max_body_bytes)(
            client.formats().limits
        )
        result = client.convert(Rotations.of("quaternion", q), Target("rotation_vector"))
    sizes = [len(r.content) for r in recorder.posts()]
    assert len(sizes) > 10 and max(sizes) <= limit
    assert all(
        r.headers["content-type"].startswith("multipart" if binary else "application/json") for r in recorder.posts()
    )
    np.testing.assert_allclose(result.rotation.array, scipy_of(q).as_rotvec(), rtol=0, atol=1e-12)
