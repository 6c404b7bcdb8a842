"""``python -m service`` under real uvicorn: serving, logging, limits and a clean SIGTERM."""

from __future__ import annotations

import json
import signal
import socket
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from infra_support import ServerProcess, running_server, stop_server

pytestmark = pytest.mark.server

SMALL_BODY_LIMIT = 4096


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    log_dir = tmp_path_factory.mktemp("server")
    with running_server(log_dir, {"ROTATION_SERVICE_MAX_BODY_BYTES": str(SMALL_BODY_LIMIT)}) as process:
        yield process


def read_until_closed(sock: socket.socket, timeout: float) -> bytes:
    sock.settimeout(timeout)
    data = b""
    while chunk := sock.recv(65536):
        data += chunk
    return data


def test_serves_logs_json_and_exits_cleanly_on_sigterm(tmp_path: Path) -> None:
    with running_server(tmp_path, {"ROTATION_SERVICE_LOG_LEVEL": "info"}) as server:
        ok = httpx.get(f"{server.base_url}/healthz", headers={"x-request-id": "server-test-1"})
        missing = httpx.get(f"{server.base_url}/no/such/path")
        assert ok.status_code == 200 and ok.json() == {"status": "ok"}
        assert ok.headers["x-request-id"] == "server-test-1"
        assert "server" not in ok.headers
        assert missing.status_code == 404
        assert missing.headers["content-type"] == "application/problem+json"

        exit_code = stop_server(server.process)
        # uvicorn shuts down gracefully, then re-raises the signal it caught, so the
        # parent sees "terminated by SIGTERM" rather than a crash or a kill.
        assert exit_code == -signal.SIGTERM, server.log()

    entries = [json.loads(line) for line in server.log().splitlines() if line.strip()]
    access = [entry for entry in entries if entry["logger"] == "rotation_service.access"]
    healthz = [entry for entry in access if entry["request_id"] == "server-test-1"]
    assert len(healthz) == 1
    assert {key: healthz[0][key] for key in ("method", "path", "status")} == {
        "method": "GET",
        "path": "/healthz",
        "status": 200,
    }
    assert any(entry["path"] == "/no/such/path" and entry["status"] == 404 for entry in access)
    assert entries[-1]["message"].startswith("Finished server process")
    assert not [entry for entry in entries if entry["level"] in ("error", "critical")]


def test_chunked_body_over_limit_is_refused_before_it_ends(server: ServerProcess) -> None:
    with socket.create_connection(("127.0.0.1", server.port), timeout=10) as sock:
        sock.sendall(
            b"POST /v1/convert HTTP/1.1\r\nHost: 127.0.0.1\r\n"
            b"Content-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n"
        )
        chunk = b" " * 1024
        for _ in range(SMALL_BODY_LIMIT // len(chunk) + 1):
            sock.sendall(b"%x\r\n%s\r\n" % (len(chunk), chunk))
        # The terminating chunk is never sent: the answer must not wait for it.
        response = read_until_closed(sock, timeout=10)
    head, _, body = response.partition(b"\r\n\r\n")
    assert head.startswith(b"HTTP/1.1 413 "), response[:200]
    assert b"connection: close" in head.lower()
    assert json.loads(body)["type"] == "urn:rotation-service:problem:content-too-large"


def test_idle_connection_is_closed(server: ServerProcess) -> None:
    with socket.create_connection(("127.0.0.1", server.port), timeout=15) as sock:
        start = time.monotonic()
        assert read_until_closed(sock, timeout=15) == b""
        assert time.monotonic() - start < 10


def test_oversized_request_head_is_431(server: ServerProcess) -> None:
    with socket.create_connection(("127.0.0.1", server.port), timeout=10) as sock:
        sock.sendall(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Padding: " + b"a" * 70_000 + b"\r\n\r\n")
        response = read_until_closed(sock, timeout=10)
    assert response.startswith(b"HTTP/1.1 431 ")
    assert httpx.get(f"{server.base_url}/healthz").status_code == 200
