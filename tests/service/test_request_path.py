"""The request path: costs bounded before they are paid, big work in pool processes, HTTP edges.

These run the app in process (``httpx.ASGITransport``); its pool processes are real. The event loop's
freedom under load and the memory of a real server are gated in ``tests/reliability/test_faults.py``.
"""

from __future__ import annotations

import json
import os
import signal
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as ScipyRotation

from infra_support import BodyCounter, PortalClient, asgi_client
from service import pipeline
from service import pool as pool_module
from service.app import create_app
from service.models import FAST_ARRAY_MIN, FAST_ARRAYS, MAX_UNKNOWN_FIELDS, ConvertRequest
from service.pipeline import INLINE_ITEMS, OPERATIONS
from service.settings import Settings
from v1_helpers import BATCH_TOO_LARGE, VALIDATION_ERROR, assert_problem

pytestmark = pytest.mark.serial  # memory ceilings and pool processes: measured with the machine to itself

Q = {"format": "quaternion", "quaternion": [1, 0, 0, 0]}


@pytest.fixture(scope="module")
def served() -> Iterator[tuple[BodyCounter, PortalClient]]:
    app = BodyCounter(create_app(Settings(max_batch=1_000_000)))
    try:
        with asgi_client(app, raise_app_exceptions=False) as client:
            yield app, client
    finally:
        app.state.pool.close()


@pytest.fixture
def app(served: tuple[BodyCounter, PortalClient]) -> BodyCounter:
    served[0].bytes_received = 0
    return served[0]


@pytest.fixture
def client(served: tuple[BodyCounter, PortalClient]) -> PortalClient:
    return served[1]


def convert_body(count: int, values: Any = (1, 0, 0, 0), **rotation: Any) -> bytes:
    doc = {
        "rotation": {"format": "quaternion", "quaternion": [list(values)] * count, **rotation},
        "to": {"format": "matrix"},
    }
    return json.dumps(doc, separators=(",", ":")).encode()


def post(client: PortalClient, path: str, body: bytes, **headers: str) -> Any:
    return client.post(path, content=body, headers={"content-type": "application/json", **headers})


# Admission before reading


def test_a_big_body_beyond_the_budget_is_503_before_it_is_read(app: BodyCounter, client: PortalClient) -> None:
    body = convert_body(20_000)  # 200 KB: above the inline size, so it needs the pool's budget
    pool = app.state.pool
    assert pool.reserve(pool.budget) is None  # another request holds the whole budget
    try:
        response = post(client, "/v1/convert", body)
    finally:
        pool.release(pool.budget)
    problem = assert_problem(response, 503, problem_type="urn:rotation-service:problem:busy")
    assert response.headers["retry-after"] == "1"
    # Open: closing while the body still arrives would reset the connection, and lose the 503 (the server drops
    # the unread body instead; tests/reliability has the concurrent case over TCP).
    assert "connection" not in response.headers
    assert "POOL_BUDGET_MIB" in problem["detail"]
    assert app.bytes_received == 0
    again = post(client, "/v1/convert", body)
    assert again.status_code == 200, again.text
    assert len(again.json()["rotation"]["matrix"]) == 20_000


def test_small_requests_are_served_inline_while_the_budget_is_spent(app: BodyCounter, client: PortalClient) -> None:
    pool = app.state.pool
    assert pool.reserve(pool.budget) is None
    try:
        single = post(client, "/v1/convert", convert_body(1))
        batch = post(client, "/v1/convert", convert_body(INLINE_ITEMS))
        big_work = client.post("/v1/interpolate", json={"start": Q, "end": Q, "samples": INLINE_ITEMS + 1})
    finally:
        pool.release(pool.budget)
    assert single.status_code == 200 and batch.status_code == 200
    # A small body whose work is big goes to the pool too: refused while the budget is spent.
    assert_problem(big_work, 503, problem_type="urn:rotation-service:problem:busy")


def test_a_reply_from_the_pool_is_the_inline_reply_byte_for_byte(client: PortalClient) -> None:
    rng = np.random.default_rng(0)
    quaternions = rng.normal(size=(40_000, 4))
    quaternions /= np.linalg.norm(quaternions, axis=1, keepdims=True)
    doc = {
        "rotation": {"format": "quaternion", "quaternion": quaternions.tolist()},
        "to": {"format": "euler", "sequence": "ZYX", "frame": "intrinsic", "unit": "deg"},
    }
    body = json.dumps(doc).encode()
    response = post(client, "/v1/convert", body)
    assert response.status_code == 200
    settings = Settings(max_batch=1_000_000)
    inline = pipeline.run(
        OPERATIONS["/v1/convert"], pipeline.parse(OPERATIONS["/v1/convert"], body, settings), settings
    )
    assert response.content == inline.body
    angles = np.array(response.json()["rotation"]["angles"])
    expected = ScipyRotation.from_quat(quaternions, scalar_first=True).as_euler("ZYX", degrees=True)
    assert np.allclose(angles, expected, atol=1e-9)


# Sizes against MAX_BATCH before any work


@pytest.fixture(scope="module")
def small() -> Iterator[PortalClient]:
    app = create_app(Settings(max_batch=100))
    try:
        with asgi_client(app, raise_app_exceptions=False) as client:
            yield client
    finally:
        app.state.pool.close()


MANY = [[1, 0, 0, 0]] * 101
KEYFRAMES = [{"time": i, "rotation": Q} for i in range(101)]


@pytest.mark.parametrize(
    ("path", "body", "loc"),
    [
        (
            "/v1/convert",
            {"rotation": {"format": "quaternion", "quaternion": MANY}, "to": Q | {"quaternion": None}},
            None,
        ),
        ("/v1/mean", {"rotation": Q, "weights": [1.0] * 101}, ["body", "weights"]),
        ("/v1/apply", {"rotation": Q, "vectors": [[1, 0, 0]] * 101}, ["body", "vectors"]),
        ("/v1/interpolate", {"start": Q, "end": Q, "times": [0.5] * 101}, ["body", "times"]),
        ("/v1/interpolate", {"start": Q, "end": Q, "samples": 101}, ["body", "samples"]),
        ("/v1/interpolate", {"keyframes": KEYFRAMES, "samples": 2}, ["body", "keyframes"]),
        ("/v1/compose", {"rotations": [Q, {"format": "quaternion", "quaternion": MANY}]}, ["body", "rotations", 1]),
        ("/v1/from-vectors", {"source": [[1, 0, 0]] * 101, "target": [0, 1, 0]}, ["body", "source"]),
        ("/v1/random", {"count": 101}, ["body", "count"]),
    ],
)
def test_every_batch_dimension_is_checked_against_max_batch(
    small: PortalClient, path: str, body: dict[str, Any], loc: list[Any] | None
) -> None:
    if loc is None:
        body = {"rotation": body["rotation"], "to": {"format": "matrix"}}
        loc = ["body", "rotation"]
    problem = assert_problem(small.post(path, json=body), 413, loc, problem_type=BATCH_TOO_LARGE)
    assert problem["detail"] == "Expected at most 100 items (MAX_BATCH), got 101"


# Bounded validation


def test_a_list_of_bad_values_stops_at_the_first(client: PortalClient) -> None:
    body = (
        b'{"rotation": {"format": "angle_2d", "angle": [' + b",".join([b'""'] * 400_000) + b']}, "to": '
        b'{"format": "angle_2d"}}'
    )
    started = time.monotonic()
    response = post(client, "/v1/convert", body)
    seconds = time.monotonic() - started
    problem = assert_problem(
        response,
        422,
        ["body", "rotation", "angle", 0],
        problem_type=VALIDATION_ERROR,
        message_start="Expected a number, got ''",
    )
    assert len(problem["errors"]) == 1
    assert len(response.content) < 1000
    print({"400,000 bad values": {"seconds": round(seconds, 3), "reply_bytes": len(response.content)}})


def test_a_list_of_empty_objects_stops_at_the_first(client: PortalClient) -> None:
    body = b'{"rotations": [' + b",".join([b"{}"] * 200_000) + b"]}"
    problem = assert_problem(
        post(client, "/v1/compose", body),
        422,
        ["body", "rotations", 0, "format"],
        problem_type=VALIDATION_ERROR,
        message_start=None,
    )
    assert len(problem["errors"]) == 1


def test_many_unknown_fields_are_one_error(client: PortalClient) -> None:
    rotation = {"format": "angle_2d", "angle": 1, **{f"k{i}": 1 for i in range(300_000)}}
    problem = assert_problem(
        client.post("/v1/convert", json={"rotation": rotation, "to": {"format": "angle_2d"}}),
        422,
        ["body", "rotation"],
        problem_type=VALIDATION_ERROR,
        message_start=None,
    )
    assert len(problem["errors"]) == 1
    assert problem["errors"][0]["message"].startswith(
        "Expected only the fields normalize, format, unit, preset, angle, got 300000 unknown fields ('k0', 'k1',"
    )


def test_a_few_unknown_fields_are_named_each(client: PortalClient) -> None:
    rotation = {"format": "angle_2d", "angle": 1, **{f"k{i}": 1 for i in range(MAX_UNKNOWN_FIELDS)}}
    problem = assert_problem(
        client.post("/v1/convert", json={"rotation": rotation, "to": {"format": "angle_2d"}}),
        422,
        ["body", "rotation", "k0"],
        problem_type=VALIDATION_ERROR,
        message_start=None,
    )
    assert len(problem["errors"]) == MAX_UNKNOWN_FIELDS
    assert [e["message"] for e in problem["errors"]] == [
        f"Expected no field `k{i}`, got 1" for i in range(MAX_UNKNOWN_FIELDS)
    ]


def test_at_most_20_errors_are_listed_and_the_rest_counted(client: PortalClient) -> None:
    extra = {f"k{i}": 1 for i in range(15)}
    body = {"rotation": {"format": "angle_2d", "angle": 1, **extra}, "to": {"format": "angle_2d", **extra}}
    problem = assert_problem(client.post("/v1/convert", json=body), 422, problem_type=VALIDATION_ERROR)
    assert len(problem["errors"]) == 20
    assert problem["detail"].endswith("(and 29 more errors; the first 20 are listed)")


# numpy reads long batches: the same answers, and the same refusals


def test_long_batches_read_by_numpy_give_the_answers_of_pydantic() -> None:
    rng = np.random.default_rng(1)
    values = rng.normal(size=(FAST_ARRAY_MIN + 5, 4)).tolist()
    values[3] = [1, 0, 0, 0]  # ints among the floats
    doc = {"rotation": {"format": "quaternion", "quaternion": values, "normalize": True}, "to": {"format": "matrix"}}
    fast = ConvertRequest.model_validate(doc, context={FAST_ARRAYS: True})
    slow = ConvertRequest.model_validate(doc)
    assert isinstance(fast.rotation.quaternion, np.ndarray) and isinstance(slow.rotation.quaternion, list)
    assert fast.rotation.quaternion.dtype == np.float64
    assert np.array_equal(fast.rotation.quaternion, np.array(slow.rotation.quaternion))
    assert fast.rotation.count() == slow.rotation.count() and fast.rotation.is_batch()


@pytest.mark.parametrize(
    ("bad", "message_start"),
    [
        (True, "Expected a number, got true"),
        ("0.5", "Expected a number, got '0.5'"),
        (None, "Expected a number, got null"),
    ],
)
def test_a_long_batch_with_one_non_number_is_refused_at_that_item(
    client: PortalClient, bad: Any, message_start: str
) -> None:
    values: list[Any] = [[1, 0, 0, 0] for _ in range(3 * FAST_ARRAY_MIN)]
    values[70] = [1, bad, 0, 0]
    body = {"rotation": {"format": "quaternion", "quaternion": values, "normalize": True}, "to": {"format": "matrix"}}
    assert_problem(
        client.post("/v1/convert", json=body),
        422,
        ["body", "rotation", "quaternion", 70, 1],
        problem_type=VALIDATION_ERROR,
        message_start=message_start,
    )


def test_a_long_ragged_batch_is_refused_at_the_short_row(client: PortalClient) -> None:
    values: list[Any] = [[1, 0, 0, 0] for _ in range(3 * FAST_ARRAY_MIN)]
    values[9] = [1, 0, 0]
    assert_problem(
        client.post(
            "/v1/convert", json={"rotation": {"format": "quaternion", "quaternion": values}, "to": {"format": "matrix"}}
        ),
        422,
        ["body", "rotation", "quaternion", 9],
        problem_type=VALIDATION_ERROR,
        message_start="Expected exactly 4 items, got 3",
    )


# Memory: capped per pool process, and given back


def test_work_beyond_the_memory_ceiling_is_413_and_the_pool_recovers() -> None:
    # The least ceiling the settings allow: 256 MiB of address space for the pool process, far
    # less than a million quaternions need.
    settings = Settings(memory_limit_mib=pool_module.LOOP_RESERVE_MIB + pool_module.MIN_POOL_PROCESS_MIB)
    app = create_app(settings)
    try:
        with asgi_client(app, raise_app_exceptions=False) as client:
            response = post(client, "/v1/convert", convert_body(1_000_000))
            problem = assert_problem(response, 413, ["body"], problem_type=BATCH_TOO_LARGE)
            assert "MEMORY_LIMIT_MIB" in problem["detail"]
            after = post(client, "/v1/convert", convert_body(5_000))
            assert after.status_code == 200, after.text
    finally:
        app.state.pool.close()


def test_a_body_whose_parsed_values_would_pass_the_ceiling_is_413_before_it_is_parsed() -> None:
    # A million empty objects: 3 MB of JSON, 200 MiB of Python dicts, far beyond what the least ceiling leaves the
    # pool process. orjson does not raise MemoryError when an allocation fails: it crashed the process (a 503,
    # "retry the request", and the same crash again on the retry).
    settings = Settings(memory_limit_mib=pool_module.LOOP_RESERVE_MIB + pool_module.MIN_POOL_PROCESS_MIB)
    app = create_app(settings)
    body = b'{"rotation": {"format": "quaternion", "quaternion": [1, 0, 0, 0]}, "x": [' + b",".join([b"{}"] * 10**6)
    try:
        with asgi_client(app, raise_app_exceptions=False) as client:
            problem = assert_problem(
                post(client, "/v1/convert", body + b"]}"), 413, ["body"], problem_type=BATCH_TOO_LARGE
            )
            assert problem["detail"].startswith(
                f"Expected a JSON body whose parsed values fit this worker's memory ceiling (MEMORY_LIMIT_MIB = "
                f"{settings.memory_limit_mib}), got {len(body) + 2} bytes that would take about "
            )
            assert app.state.pool.replaced == 0  # refused, not crashed
            assert post(client, "/v1/convert", convert_body(5_000)).status_code == 200
    finally:
        app.state.pool.close()


def test_parsed_weights_bound_what_orjson_makes() -> None:
    # The weights against what tracemalloc sees orjson allocate, for the costliest JSON of each kind per byte.
    import tracemalloc

    shapes = [b"{}", b"[]", b"[0]", b"1.5", b"[0.1,0.2,0.3,0.4]", b'"a"', b'{"a":1}', b"12345678901", b"true"]
    shapes.append(b'{"format":"quaternion","quaternion":[1,0,0,0]}')
    for shape in shapes:
        body = b"[" + b",".join([shape] * 50_000) + b"]"
        tracemalloc.start()
        try:
            document = pipeline.orjson.loads(body)
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        del document
        assert peak < pipeline.parsed_weight(body), (shape, peak, pipeline.parsed_weight(body))
    # And a body at MAX_BODY_BYTES (32 MiB) of quaternions written in full still fits under the default ceiling,
    # where a pool process has about 600 MiB free.
    rows = np.random.default_rng(3).normal(size=(10_000, 4))
    body = json.dumps((rows / np.linalg.norm(rows, axis=1, keepdims=True)).tolist()).encode()
    assert pipeline.parsed_weight(body) / len(body) * Settings().max_body_bytes < 500 * 2**20


def test_a_pool_process_that_grew_is_replaced(
    app: BodyCounter, client: PortalClient, monkeypatch: pytest.MonkeyPatch
) -> None:
    pool = app.state.pool
    assert post(client, "/v1/convert", convert_body(5_000)).status_code == 200
    before, replaced = set(pool.pids()), pool.replaced
    monkeypatch.setattr(pool_module, "RECYCLE_ABOVE_MIB", -1)  # any size counts as grown
    assert post(client, "/v1/convert", convert_body(5_000)).status_code == 200
    monkeypatch.undo()
    assert pool.replaced == replaced + 1
    assert post(client, "/v1/convert", convert_body(5_000)).status_code == 200
    assert set(pool.pids()).isdisjoint(before)


def test_a_pool_process_killed_from_outside_is_replaced(app: BodyCounter, client: PortalClient) -> None:
    pool = app.state.pool
    assert post(client, "/v1/convert", convert_body(5_000)).status_code == 200
    (pid,) = pool.pids()
    os.kill(pid, signal.SIGKILL)
    deadline = time.monotonic() + 10
    while _running(pid) and time.monotonic() < deadline:  # gone, or a zombie: the kill has landed
        time.sleep(0.01)
    # The next request is served by a new pool process; or, if it met the dead one, is a 503 to retry.
    statuses = []
    while 200 not in statuses and len(statuses) < 3:
        response = post(client, "/v1/convert", convert_body(5_000))
        statuses.append(response.status_code)
        if response.status_code == 503:
            assert response.headers["retry-after"] == "1"
    assert statuses in ([200], [503, 200]), statuses
    assert pid not in pool.pids()


def test_a_pool_process_that_crashes_during_a_request_is_413_not_a_retry(
    app: BodyCounter, client: PortalClient
) -> None:
    # orjson's answer to an allocation that fails under the ceiling is a segmentation fault: the same request
    # would crash the next process too, so it is no 503 to retry. The crash is sent once the process is busy
    # with the request (its CPU time has moved), a compose of 100,000 members that takes seconds.
    import threading

    pool = app.state.pool
    assert post(client, "/v1/convert", convert_body(5_000)).status_code == 200
    (pid,) = pool.pids()
    body = json.dumps({"rotations": [Q] * 100_000}).encode()
    replies: list[Any] = []
    sender = threading.Thread(target=lambda: replies.append(post(client, "/v1/compose", body)))
    before = _cpu_ticks(pid)
    sender.start()
    deadline = time.monotonic() + 30
    while _cpu_ticks(pid) < before + 20 and time.monotonic() < deadline:  # 0.2 s of work at 100 ticks a second
        time.sleep(0.01)
    os.kill(pid, signal.SIGSEGV)
    sender.join(60)
    problem = assert_problem(replies[0], 413, ["body"], problem_type=BATCH_TOO_LARGE)
    assert "segmentation fault" in problem["detail"]
    assert post(client, "/v1/convert", convert_body(5_000)).status_code == 200
    assert pid not in pool.pids()


def _cpu_ticks(pid: int) -> int:
    """User and system CPU time of a process, in clock ticks (/proc/PID/stat)."""
    with open(f"/proc/{pid}/stat", encoding="ascii") as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return int(fields[11]) + int(fields[12])


def _running(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


# HTTP edges


@pytest.mark.parametrize("path", ["/healthz", "/readyz", "/v1/formats", "/openapi.json", "/docs", "/metrics"])
def test_head_answers_every_get_route_without_a_body(client: PortalClient, path: str) -> None:
    get = client.get(path)
    head = client.request("HEAD", path)
    assert get.status_code == head.status_code == 200
    assert head.content == b""
    assert head.headers["content-type"] == get.headers["content-type"]
    if "content-length" in get.headers and path != "/metrics":  # metrics change between two calls
        assert head.headers["content-length"] == get.headers["content-length"]


def test_a_compressed_body_is_415(client: PortalClient, app: BodyCounter) -> None:
    problem = assert_problem(
        post(client, "/v1/convert", convert_body(1), **{"content-encoding": "gzip"}),
        415,
        problem_type="urn:rotation-service:problem:unsupported-media-type",
    )
    assert problem["detail"] == (
        "Expected an uncompressed request body (Content-Encoding: identity), got Content-Encoding 'gzip'"
    )
    assert app.bytes_received == 0


def test_two_content_types_are_415(client: PortalClient) -> None:
    response = client.post(
        "/v1/convert",
        content=convert_body(1),
        headers=[("content-type", "application/json"), ("content-type", "text/plain")],
    )
    problem = assert_problem(response, 415, problem_type="urn:rotation-service:problem:unsupported-media-type")
    assert problem["detail"] == "Expected one Content-Type header, got 2: 'application/json', 'text/plain'"


def test_no_redirect_takes_its_host_from_the_host_header(client: PortalClient) -> None:
    response = client.get("/static/docs", headers={"host": "evil.example"})
    assert "location" not in response.headers
    assert response.status_code == 404


# Interpolation's keyframes


def test_keyframe_warnings_are_capped_across_keyframes(client: PortalClient) -> None:
    keyframes = [
        {"time": i, "rotation": {"format": "quaternion", "quaternion": [2, 0, 0, 0], "normalize": True}}
        for i in range(500)
    ]
    body = client.post("/v1/interpolate", json={"keyframes": keyframes, "samples": 2}).json()
    codes = [w["code"] for w in body["warnings"]]
    assert codes == ["normalized"] * 20 + ["more_warnings"]
    assert body["warnings"][0] == {
        "code": "normalized",
        "index": 0,
        "message": ("The keyframe 0 was normalized: | |q| - 1 | = 1 exceeded the tolerance 1e-06"),
    }
    assert body["warnings"][-1]["message"] == "480 more `normalized` warnings are not listed"


def test_keyframe_times_whose_span_overflows_name_the_time(client: PortalClient) -> None:
    keyframes = [{"time": -1.7e308, "rotation": Q}, {"time": 0, "rotation": Q}, {"time": 1.7e308, "rotation": Q}]
    problem = assert_problem(
        client.post("/v1/interpolate", json={"keyframes": keyframes, "samples": 3}),
        422,
        ["body", "keyframes", 2, "time"],
    )
    assert problem["detail"] == (
        "Expected keyframe times whose span fits a 64-bit float, got -1.7e+308 to 1.7e+308: shift or scale the times"
    )


def test_keyframes_of_mixed_formats_decode_in_order(client: PortalClient) -> None:
    rng = np.random.default_rng(2)
    rotations = ScipyRotation.random(60, random_state=rng)
    keyframes = []
    for i, rotation in enumerate(rotations):
        if i % 3 == 0:
            value = {"format": "quaternion", "quaternion": rotation.as_quat(scalar_first=True).tolist()}
        elif i % 3 == 1:
            value = {"format": "matrix", "matrix": rotation.as_matrix().tolist()}
        else:
            value = {"format": "rotation_vector", "rotation_vector": rotation.as_rotvec().tolist()}
        keyframes.append({"time": i, "rotation": value})
    body = client.post(
        "/v1/interpolate", json={"keyframes": keyframes, "times": list(range(60)), "to": {"format": "quaternion"}}
    ).json()
    got = ScipyRotation.from_quat(body["rotations"]["quaternion"], scalar_first=True)
    assert np.all((got.inv() * rotations).magnitude() < 1e-12)


def test_a_bad_keyframe_in_a_group_is_named_by_its_position(client: PortalClient) -> None:
    keyframes = [{"time": i, "rotation": Q} for i in range(5)]
    keyframes[3] = {"time": 3, "rotation": {"format": "quaternion", "quaternion": [0, 0, 0, 0]}}
    assert_problem(
        client.post("/v1/interpolate", json={"keyframes": keyframes, "samples": 2}),
        422,
        ["body", "keyframes", 3, "rotation", "quaternion"],
    )


@pytest.mark.parametrize(
    ("fmt", "first", "second"),
    [
        ("mrp", [1.7e308, 0, 0], [-1.7e308, 0, 0]),
        ("angle_2d", 1.7e308, -1.7e308),
    ],
)
def test_a_lerp_that_overflows_names_its_keyframes(client: PortalClient, fmt: str, first: Any, second: Any) -> None:
    field = "angle" if fmt == "angle_2d" else fmt
    keyframes = [
        {"time": 0, "rotation": {"format": fmt, field: first}},
        {"time": 1, "rotation": {"format": fmt, field: first}},
        {"time": 2, "rotation": {"format": fmt, field: second}},
    ]
    problem = assert_problem(
        client.post("/v1/interpolate", json={"keyframes": keyframes, "times": [0.5, 1.5], "method": "lerp"}),
        422,
        ["body", "keyframes", 1],
    )
    assert problem["detail"] == (
        "Expected keyframe values whose lerp fits a 64-bit float, got an overflow between keyframes 1 and 2 at t = 1.5"
    )


def test_a_reply_in_pieces_is_the_whole_reply() -> None:
    from service.fastjson import CHUNK_ROWS, dumps, dumps_chunks

    rng = np.random.default_rng(3)
    document = {
        "rotation": {
            "format": "matrix",
            "matrix": rng.normal(size=(2 * CHUNK_ROWS + 7, 3, 3)),
            "convention": "column_vectors",
        },
        "times": np.arange(CHUNK_ROWS + 1.0),
        "empty": [],
        "nested": [[1, 2], {"k": np.arange(3.0)}],
        "warnings": [{"code": "normalized", "index": 4, "message": "x"}],
        "scalar": 1.5,
        "none": None,
    }
    pieces = dumps_chunks(document)
    assert b"".join(pieces) == dumps(document)
    assert 3 <= len(pieces) <= 8  # the blocks apart, the small pieces between them joined
