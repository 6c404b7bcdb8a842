"""Gate 4: faults on a real server (``python -m service`` on 127.0.0.1, stopped by PID).

* A client that disconnects mid-body, or mid-response on a large batch, does not disturb other requests
  and leaves no error in the server log.
* A slow client (one byte a second, in the headers or in the body) and an idle connection are cut off by a
  timeout (``SLOW_CLIENT_LIMIT`` seconds) rather than held forever; meanwhile other requests are served.
* SIGTERM while requests are in flight: each of them finishes with a complete 200, and the process exits
  gracefully (uvicorn re-raises the SIGTERM after its shutdown, so -15 is a graceful exit too).
* Several concurrent maximal requests (MAX_BATCH rotations, or MAX_BATCH interpolation samples) are served
  or refused with 413 or 503, and the process's peak resident memory stays under 90% of the container's
  memory limit from deploy/kubernetes/deployment.yaml, so it would not be OOM-killed there. The memory of one
  maximal request is measured and written to ``$ROTATION_SERVICE_ARTIFACTS/memory.json``.

Every loop is bounded in count and time, and all traffic goes to 127.0.0.1.
"""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import struct
import threading
import time
from collections import Counter
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import httpx
import pytest

from reliability_support import GRACEFUL_EXIT_CODES, LOOPBACK, ServerProcess, TreePeakSampler, tree_rss_kib

from .conftest import ROOT

pytestmark = [pytest.mark.reliability, pytest.mark.server, pytest.mark.serial]

#: The longest a client may take to send its request before the server must drop it.
SLOW_CLIENT_LIMIT = 30.0
#: How long the slow-client test waits in all (beyond the limit, to see what the server does).
SLOW_CLIENT_WAIT = SLOW_CLIENT_LIMIT + 10.0
#: The longest /healthz may take while a maximal batch is processed. The event loop only moves bytes (a
#: maximal body is parsed, validated and computed in a pool process), so /healthz answers in milliseconds
#: when a core is free (benchmarks/bench_request_path.py measures the 250 ms and 50 ms targets); this
#: limit leaves room for a machine whose cores are both busy, and is far inside the liveness probe's 5 s.
STALL_LIMIT = 1.0
#: Share of the container's memory limit the process may reach: the rest is for allocator retention
#: (about 65 MiB after one maximal request), page cache charged to the pod, and timing luck.
MEMORY_HEADROOM = 0.9

CONVERT = {
    "rotation": {"format": "quaternion", "quaternion": [0.7071067811865476, 0, 0, 0.7071067811865476]},
    "to": {"format": "euler", "sequence": "ZYX", "frame": "intrinsic", "unit": "deg"},
}
LOG_ERRORS = re.compile(r"Traceback|Exception in ASGI application|\"level\":\s*\"(ERROR|CRITICAL)\"", re.I)


def batch_convert_body(n: int, to: str = "matrix") -> bytes:
    body = {"rotation": {"format": "quaternion", "quaternion": [[1, 0, 0, 0]] * n}, "to": {"format": to}}
    return json.dumps(body, separators=(",", ":")).encode()


def interpolate_body(samples: int) -> bytes:
    body = {
        "keyframes": [
            {"time": 0, "rotation": {"format": "quaternion", "quaternion": [1, 0, 0, 0]}},
            {"time": 1, "rotation": {"format": "axis_angle", "axis": [0, 0, 1], "angle": 90, "unit": "deg"}},
        ],
        "samples": samples,
        "to": {"format": "euler", "sequence": "ZYX", "frame": "intrinsic", "unit": "deg"},
    }
    return json.dumps(body).encode()


def request_head(path: str, length: int, extra: str = "") -> bytes:
    return (
        f"POST {path} HTTP/1.1\r\nHost: {LOOPBACK}\r\nContent-Type: application/json\r\n"
        f"Content-Length: {length}\r\n{extra}\r\n"
    ).encode()


def reset_on_close(sock: socket.socket) -> None:
    """Make close() send a TCP RST, as a client that crashes does."""
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))


class BackgroundLoad:
    """Valid requests from a few threads until stopped; at most ``max_requests`` each, ``max_seconds`` in all."""

    def __init__(self, base_url: str, threads: int = 4, max_requests: int = 2000, max_seconds: float = 120.0):
        self.base_url = base_url
        self.statuses: Counter[int] = Counter()
        self.errors: list[str] = []
        self._stop = threading.Event()
        self._deadline = time.monotonic() + max_seconds
        self._max = max_requests
        self._lock = threading.Lock()
        self._threads = [threading.Thread(target=self._run, daemon=True) for _ in range(threads)]

    def _run(self) -> None:
        with httpx.Client(base_url=self.base_url, timeout=30) as client:
            for _ in range(self._max):
                if self._stop.is_set() or time.monotonic() > self._deadline:
                    return
                try:
                    response = client.post("/v1/convert", json=CONVERT)
                    ok = response.status_code == 200 and response.json()["rotation"]["format"] == "euler"
                    with self._lock:
                        self.statuses[response.status_code if ok else -response.status_code] += 1
                except httpx.HTTPError as error:
                    with self._lock:
                        self.errors.append(repr(error))

    def __enter__(self) -> BackgroundLoad:
        for thread in self._threads:
            thread.start()
        time.sleep(0.3)
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        for thread in self._threads:
            thread.join(timeout=60)

    def assert_all_served(self) -> None:
        assert not self.errors, self.errors[:5]
        assert self.statuses and set(self.statuses) == {200}, dict(self.statuses)


def assert_healthy(server: ServerProcess) -> None:
    assert server.process is not None and server.process.poll() is None, "the server process died"
    assert httpx.get(server.base_url + "/healthz", timeout=10).status_code == 200
    errors = [line for line in server.log_text().splitlines() if LOG_ERRORS.search(line)]
    assert not errors, "\n".join(errors[:10])


# Disconnects


def test_disconnect_mid_body_does_not_disturb_other_requests(start_server: Callable[..., ServerProcess]) -> None:
    server = start_server()
    partial = b'{"rotation": {"format": "quaternion", "quaternion": [' + b"[1, 0, 0, 0], " * 5000
    with BackgroundLoad(server.base_url) as load:
        for i in range(30):
            with socket.create_connection((LOOPBACK, server.port), timeout=10) as sock:
                sock.sendall(request_head("/v1/convert", 1_000_000))
                sock.sendall(partial)
                if i % 2:
                    reset_on_close(sock)
            time.sleep(0.05)
        time.sleep(0.5)
    load.assert_all_served()
    assert_healthy(server)


def test_disconnect_mid_response_on_a_large_batch_does_not_disturb_others(
    start_server: Callable[..., ServerProcess],
) -> None:
    server = start_server()
    body = batch_convert_body(200_000)  # answers ~20 MB of matrices
    rss_after: list[int] = []
    with BackgroundLoad(server.base_url) as load:
        for _ in range(6):
            with socket.create_connection((LOOPBACK, server.port), timeout=60) as sock:
                sock.sendall(request_head("/v1/convert", len(body)) + body)
                received = sock.recv(65536)
                assert received.startswith(b"HTTP/1.1 200"), received[:200]
                reset_on_close(sock)
            time.sleep(0.5)
            rss_after.append(tree_rss_kib(server.pid))
        time.sleep(1.0)
    load.assert_all_served()
    assert_healthy(server)
    # Abandoned responses are freed: resident memory does not climb with each of them.
    assert rss_after[-1] < 1.5 * rss_after[1], rss_after


# Slow clients


def _trickle(port: int, head: bytes, trickle: bytes) -> float | None:
    """Send ``head`` at once, then ``trickle`` one byte a second: seconds until the server drops the
    connection (or answers 4xx), or None if it still holds it after ``SLOW_CLIENT_WAIT``."""
    start = time.monotonic()
    with socket.create_connection((LOOPBACK, port), timeout=5) as sock:
        sock.settimeout(1.0)  # each recv() waits the second between two bytes
        try:
            if head:
                sock.sendall(head)
            for byte in trickle:
                if time.monotonic() - start > SLOW_CLIENT_WAIT:
                    return None
                sock.sendall(bytes([byte]))
                try:
                    data = sock.recv(4096)
                except TimeoutError:
                    continue
                if data == b"" or data.startswith(b"HTTP/1.1 4"):
                    return time.monotonic() - start
        except (ConnectionResetError, BrokenPipeError):
            return time.monotonic() - start
    return None


def _idle(port: int) -> float | None:
    """Connect and send nothing: seconds until the server drops the connection, or None."""
    start = time.monotonic()
    with socket.create_connection((LOOPBACK, port), timeout=SLOW_CLIENT_WAIT) as sock:
        try:
            sock.recv(1)
        except TimeoutError:
            return None
        except ConnectionResetError:
            pass
    return time.monotonic() - start


def test_slow_and_idle_clients_are_cut_off(start_server: Callable[..., ServerProcess]) -> None:
    """uvicorn has a keep-alive timeout between requests but, by default, none while a request arrives."""
    server = start_server()
    body = json.dumps(CONVERT).encode()
    head = request_head("/v1/convert", len(body))
    with ThreadPoolExecutor(max_workers=3) as pool:
        futures = {
            "headers at 1 byte/s": pool.submit(_trickle, server.port, b"", head + body),
            "body at 1 byte/s": pool.submit(_trickle, server.port, head, body),
            "idle after connecting": pool.submit(_idle, server.port),
        }
        # Meanwhile the server still serves everyone else.
        time.sleep(3)
        with httpx.Client(base_url=server.base_url, timeout=10) as client:
            assert all(client.post("/v1/convert", json=CONVERT).status_code == 200 for _ in range(20))
        dropped_after = {name: future.result(timeout=SLOW_CLIENT_WAIT + 30) for name, future in futures.items()}

    shown = {
        name: f"held for {SLOW_CLIENT_WAIT:.0f} s and more" if seconds is None else f"dropped after {seconds:.1f} s"
        for name, seconds in dropped_after.items()
    }
    print(shown)
    held = [name for name, seconds in dropped_after.items() if seconds is None or seconds > SLOW_CLIENT_LIMIT]
    assert not held, f"expected every slow or idle client dropped within {SLOW_CLIENT_LIMIT:.0f} s, got {shown}"
    assert_healthy(server)


# SIGTERM


def test_sigterm_during_load_finishes_the_requests_in_flight(start_server: Callable[..., ServerProcess]) -> None:
    """Eight clients send single and batch requests; SIGTERM arrives mid-load. A request sent well before
    the signal (``SETTLED`` seconds) must be answered 200 in full; later ones may be refused at connect,
    but no request gets an HTTP error."""
    server = start_server()
    single = json.dumps(CONVERT).encode()
    batch = batch_convert_body(20_000, to="quaternion")
    stop = threading.Event()
    records: list[tuple[float, str]] = []  # (start time, outcome)
    lock = threading.Lock()
    settled = 0.25

    def client(index: int) -> None:
        with httpx.Client(base_url=server.base_url, timeout=60, headers={"connection": "close"}) as http:
            for i in range(500):
                if stop.is_set():
                    return
                body = batch if (i + index) % 3 == 0 else single
                started = time.monotonic()
                try:
                    response = http.post("/v1/convert", content=body, headers={"content-type": "application/json"})
                    outcome = str(response.status_code) if response.status_code != 200 or response.json() else "?"
                except httpx.ConnectError:
                    outcome = "refused"
                    stop.set()
                except httpx.HTTPError as error:
                    outcome = type(error).__name__
                with lock:
                    records.append((started, outcome))

    threads = [threading.Thread(target=client, args=(i,), daemon=True) for i in range(8)]
    for thread in threads:
        thread.start()
    time.sleep(3)
    signalled = time.monotonic()
    os.kill(server.pid, signal.SIGTERM)
    for thread in threads:
        thread.join(timeout=60)
    stop.set()
    assert server.process is not None
    exit_code = server.process.wait(timeout=60)

    before = Counter(outcome for started, outcome in records if started < signalled - settled)
    around = Counter(outcome for started, outcome in records if started >= signalled - settled)
    print({"before": dict(before), "around": dict(around), "exit": exit_code})
    assert set(before) == {"200"}, dict(before)
    assert set(around) <= {"200", "refused", "ConnectError", "RemoteProtocolError", "ReadError"}, dict(around)
    assert not [o for o in around if o not in ("200", "refused", "ConnectError", "RemoteProtocolError", "ReadError")]
    assert exit_code in GRACEFUL_EXIT_CODES, exit_code
    assert not [line for line in server.log_text().splitlines() if LOG_ERRORS.search(line)]


def test_sigterm_answers_large_requests_already_sent(start_server: Callable[..., ServerProcess]) -> None:
    """Eight 100,000-rotation requests are fully sent, then SIGTERM: each must get its complete 200.

    A request whose bytes wait unread while the event loop is busy parsing another large body has no
    request cycle yet, and uvicorn's shutdown closes such a connection at once (a reset)."""
    server = start_server()
    body = batch_convert_body(100_000, to="quaternion")
    ready = threading.Barrier(9, timeout=60)
    outcomes: list[tuple[int, int] | str] = []
    lock = threading.Lock()

    def in_flight() -> None:
        try:
            with socket.create_connection((LOOPBACK, server.port), timeout=60) as sock:
                sock.sendall(request_head("/v1/convert", len(body), "Connection: close\r\n") + body)
                ready.wait()
                chunks = []
                while chunk := sock.recv(1 << 20):
                    chunks.append(chunk)
            raw = b"".join(chunks)
            head, _, payload = raw.partition(b"\r\n\r\n")
            status = int(head.split(b" ", 2)[1])
            count = len(json.loads(payload)["rotation"]["quaternion"]) if status == 200 else -1
            with lock:
                outcomes.append((status, count))
        except Exception as error:  # noqa: BLE001 - every failure is an outcome to report
            with lock:
                outcomes.append(repr(error))

    threads = [threading.Thread(target=in_flight, daemon=True) for _ in range(8)]
    for thread in threads:
        thread.start()
    ready.wait()  # every body has been sent
    time.sleep(0.2)
    signalled = time.monotonic()
    os.kill(server.pid, signal.SIGTERM)
    time.sleep(0.5)
    # No new request is served once shutting down: the connection is refused, or, when the listener
    # had not closed yet (a busy machine), accepted and closed unanswered.
    with pytest.raises((httpx.ConnectError, httpx.ReadError, httpx.RemoteProtocolError)):
        httpx.get(server.base_url + "/healthz", timeout=5)
    for thread in threads:
        thread.join(timeout=90)
    assert server.process is not None
    exit_code = server.process.wait(timeout=60)
    shutdown_seconds = time.monotonic() - signalled

    assert sorted(map(str, outcomes)) == [str((200, 100_000))] * 8, outcomes
    assert exit_code in GRACEFUL_EXIT_CODES, exit_code
    assert shutdown_seconds < 25, shutdown_seconds


# The event loop


def test_a_maximal_batch_does_not_stall_other_requests(start_server: Callable[..., ServerProcess]) -> None:
    """While one MAX_BATCH (1,000,000) conversion runs, /healthz keeps answering within ``STALL_LIMIT``,
    so the liveness probe never fails: the core's work runs off the event loop."""
    server = start_server()
    body = batch_convert_body(1_000_000)
    finished = threading.Event()
    result: list[int] = []

    def big() -> None:
        try:
            result.append(_post_raw(server.base_url, "/v1/convert", body)[0])
        finally:
            finished.set()

    thread = threading.Thread(target=big, daemon=True)
    thread.start()
    latencies = []
    with httpx.Client(base_url=server.base_url, timeout=60) as client:
        deadline = time.monotonic() + 120
        while not finished.is_set() and time.monotonic() < deadline:
            started = time.monotonic()
            assert client.get("/healthz").status_code == 200
            latencies.append(time.monotonic() - started)
            time.sleep(0.02)
    thread.join(timeout=60)
    assert result == [200]
    worst = max(latencies)
    print(
        {
            "healthz_during_max_batch": {
                "count": len(latencies),
                "max_ms": round(worst * 1000),
                "p50_ms": round(sorted(latencies)[len(latencies) // 2] * 1000, 1),
            }
        }
    )
    assert worst < STALL_LIMIT, f"/healthz took {worst:.2f} s while a 1,000,000-rotation batch was processed"


# Memory


def container_memory_limit_kib() -> int:
    """The memory limit of the service container in deploy/kubernetes/deployment.yaml."""
    import yaml

    documents = yaml.safe_load_all((ROOT / "deploy" / "kubernetes" / "deployment.yaml").read_text(encoding="utf-8"))
    for document in documents:
        if document and document.get("kind") == "Deployment":
            limit = document["spec"]["template"]["spec"]["containers"][0]["resources"]["limits"]["memory"]
            number, unit = re.fullmatch(r"(\d+)(Mi|Gi)", limit).groups()
            return int(number) * (1024 if unit == "Mi" else 1024 * 1024)
    raise AssertionError("Expected a Deployment with a memory limit")


def _max_requests(server: ServerProcess, max_batch: int) -> dict[str, tuple[str, bytes]]:
    paths = set(httpx.get(server.base_url + "/openapi.json", timeout=10).json()["paths"])
    requests = {"convert": ("/v1/convert", batch_convert_body(max_batch))}
    if "/v1/interpolate" in paths:
        requests["interpolate"] = ("/v1/interpolate", interpolate_body(max_batch))
    return requests


def _post_raw(base_url: str, path: str, body: bytes) -> tuple[int, int]:
    with httpx.Client(base_url=base_url, timeout=300) as client:
        response = client.post(path, content=body, headers={"content-type": "application/json"})
    return response.status_code, len(response.content)


@contextmanager
def _fresh_server(start_server: Callable[..., ServerProcess]) -> Iterator[ServerProcess]:
    server = start_server()
    time.sleep(0.5)
    yield server
    server.stop()


def test_memory_of_one_maximal_request_is_measured(
    start_server: Callable[..., ServerProcess], artifacts_dir: Path
) -> None:
    """Peak RSS over the idle baseline for one MAX_BATCH request of each kind (figures for the cap)."""
    max_batch = 1_000_000
    figures: dict[str, Any] = {"max_batch": max_batch, "container_limit_kib": container_memory_limit_kib()}
    probe = start_server()
    requests = _max_requests(probe, max_batch)
    probe.stop()
    for name, (path, body) in requests.items():
        with _fresh_server(start_server) as server:
            baseline = tree_rss_kib(server.pid)
            started = time.monotonic()
            with TreePeakSampler(server.pid) as peak:
                status, size = _post_raw(server.base_url, path, body)
            time.sleep(1.0)  # a grown pool process is replaced after its request
            figures[name] = {
                "status": status,
                "request_bytes": len(body),
                "response_bytes": size,
                "seconds": round(time.monotonic() - started, 2),
                "baseline_kib": baseline,
                "peak_kib": peak.peak_kib,
                "peak_over_baseline_kib": peak.peak_kib - baseline,
                "rss_after_kib": tree_rss_kib(server.pid),
            }
            assert status == 200, status
    (artifacts_dir / "memory.json").write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")
    print(json.dumps(figures, indent=2))


@pytest.mark.parametrize("kind, concurrency", [("convert", 4), ("interpolate", 8)])
def test_concurrent_maximal_requests_fit_the_container(
    start_server: Callable[..., ServerProcess], kind: str, concurrency: int
) -> None:
    """Served (200) or refused (413, 503), with the peak RSS under 90% of the container limit."""
    server = start_server()
    requests = _max_requests(server, 1_000_000)
    if kind not in requests:
        pytest.skip(f"no /v1/{kind} route yet")
    path, body = requests[kind]
    with (
        BackgroundLoad(server.base_url, threads=1, max_seconds=120) as load,
        TreePeakSampler(server.pid) as sampler,
        ThreadPoolExecutor(max_workers=concurrency) as pool,
    ):
        results = list(pool.map(lambda _: _post_raw(server.base_url, path, body), range(concurrency)))
    statuses = Counter(status for status, _ in results)
    limit = container_memory_limit_kib()
    peak = sampler.peak_kib
    print(
        {
            f"{concurrency} concurrent maximal {kind}": {
                "statuses": dict(statuses),
                "peak_mib": round(peak / 1024),
                "limit_mib": round(limit / 1024),
            }
        }
    )

    assert server.process is not None and server.process.poll() is None, "the server died"
    assert set(statuses) <= {200, 413, 503}, dict(statuses)
    load.assert_all_served()
    assert peak < MEMORY_HEADROOM * limit, (
        f"{concurrency} concurrent maximal {kind} requests ({dict(statuses)}) peaked at {peak / 1024:.0f} MiB "
        f"resident, over {MEMORY_HEADROOM:.0%} of the container limit of {limit / 1024:.0f} MiB: the pod is at risk "
        "of an OOM kill"
    )


def test_a_body_refused_by_the_budget_gets_its_503_and_keeps_its_connection(
    start_server: Callable[..., ServerProcess],
) -> None:
    """The 503 goes out before the body is read. Closing then, with the body still arriving, made the kernel
    reset the connection (unread bytes in its buffer), and the client lost the reply: now the connection stays
    open, the server drops the rest of the body as it arrives, and the next request on it is served."""
    server = start_server(pool_budget_mib="1")
    body = convert_body_bytes(200_000)
    with socket.create_connection((LOOPBACK, server.port), timeout=10) as holder:
        holder.sendall(request_head("/v1/convert", len(body)) + body[:1000])  # holds the budget while it trickles
        time.sleep(0.3)
        with socket.create_connection((LOOPBACK, server.port), timeout=10) as client:
            client.sendall(request_head("/v1/convert", len(body)) + body[: len(body) // 2])
            time.sleep(0.5)  # the 503 has been sent; the old server had closed (and reset) by now
            head = client.recv(65536)
            assert head.startswith(b"HTTP/1.1 503 "), head[:200]
            assert b"connection: close" not in head.lower()
            client.sendall(body[len(body) // 2 :])  # the rest of the refused body, then a small request
            small = json.dumps({"rotation": {"format": "quaternion", "quaternion": [1, 0, 0, 0]}}).encode()
            client.sendall(request_head("/v1/inverse", len(small)) + small)
            replies = b""
            while b'"warnings"' not in replies.split(b"\r\n\r\n", 1)[-1]:
                chunk = client.recv(65536)
                assert chunk, f"the connection closed before the second reply: {replies[:300]!r}"
                replies += chunk
            assert b"HTTP/1.1 200 " in replies
    assert_healthy(server)


def convert_body_bytes(count: int) -> bytes:
    q = [[0.0, 0.0, 0.0, 1.0]] * count
    return json.dumps({"rotation": {"format": "quaternion", "quaternion": q}, "to": {"format": "quaternion"}}).encode()
