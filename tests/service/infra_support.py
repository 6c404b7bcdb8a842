"""Helpers for the service infrastructure tests: an in-process client, a real server, PNG checks."""

from __future__ import annotations

import os
import signal
import socket
import struct
import subprocess
import sys
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import anyio.from_thread
import httpx

REPO_ROOT = Path(__file__).resolve().parents[2]


class PortalClient:
    """A synchronous facade over ``httpx.AsyncClient`` on an ``ASGITransport``.

    Starlette's TestClient warns (an error under this suite's filters) when
    used with httpx, so this runs the async client on an anyio portal thread.
    """

    def __init__(self, portal: anyio.from_thread.BlockingPortal, client: httpx.AsyncClient) -> None:
        self._portal = portal
        self._client = client

    def request(self, method: str, url: str, **kwargs: Any) -> httpx.Response:
        return self._portal.call(partial(self._client.request, method, url, **kwargs))

    def get(self, url: str, **kwargs: Any) -> httpx.Response:
        return self.request("GET", url, **kwargs)

    def post(self, url: str, **kwargs: Any) -> httpx.Response:
        return self.request("POST", url, **kwargs)


@contextmanager
def asgi_client(app: Any, *, raise_app_exceptions: bool = True, root_path: str = "") -> Iterator[PortalClient]:
    """Serve ``app`` in process, without a socket, for the duration of the block."""
    transport = httpx.ASGITransport(app=app, raise_app_exceptions=raise_app_exceptions, root_path=root_path)
    with anyio.from_thread.start_blocking_portal() as portal:
        client = httpx.AsyncClient(transport=transport, base_url="http://testserver")
        try:
            yield PortalClient(portal, client)
        finally:
            portal.call(client.aclose)


class BodyCounter:
    """ASGI wrapper that counts the request-body bytes the app pulled through ``receive``."""

    def __init__(self, app: Any) -> None:
        self.app = app
        self.state = getattr(app, "state", None)
        self.bytes_received = 0

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        async def counting_receive() -> Any:
            message = await receive()
            if message["type"] == "http.request":
                self.bytes_received += len(message.get("body", b""))
            return message

        await self.app(scope, counting_receive, send)


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@dataclass
class ServerProcess:
    process: subprocess.Popen[bytes]
    base_url: str
    port: int
    log_path: Path

    def log(self) -> str:
        return self.log_path.read_text(encoding="utf-8", errors="replace")


def stop_server(process: subprocess.Popen[bytes], timeout: float = 30.0) -> int:
    """SIGTERM the server by its PID and wait; SIGKILL if it does not stop. Returns the exit code."""
    if process.poll() is None:
        os.kill(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.kill(process.pid, signal.SIGKILL)
            process.wait(timeout=timeout)
    return process.returncode


@contextmanager
def running_server(
    log_dir: Path, env: Mapping[str, str] | None = None, startup_timeout: float = 30.0
) -> Iterator[ServerProcess]:
    """Run ``python -m service`` on a free port until the block ends; always stopped by PID."""
    port = free_port()
    log_path = log_dir / f"server-{port}.log"
    child_env = {
        **os.environ,
        "ROTATION_SERVICE_HOST": "127.0.0.1",
        "ROTATION_SERVICE_PORT": str(port),
        "ROTATION_SERVICE_WORKERS": "1",
        **(env or {}),
    }
    with open(log_path, "wb") as log_file:
        process = subprocess.Popen(
            [sys.executable, "-m", "service"],
            cwd=REPO_ROOT,
            env=child_env,
            stdin=subprocess.DEVNULL,
            stdout=log_file,
            stderr=subprocess.STDOUT,
        )
    server = ServerProcess(process, f"http://127.0.0.1:{port}", port, log_path)
    try:
        wait_until_healthy(server, startup_timeout)
        yield server
    finally:
        stop_server(process)


def wait_until_healthy(server: ServerProcess, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if server.process.poll() is not None:
            raise RuntimeError(f"server exited with {server.process.returncode}:\n{server.log()}")
        try:
            if httpx.get(f"{server.base_url}/healthz", timeout=1.0).status_code == 200:
                return
        except httpx.TransportError:
            pass
        time.sleep(0.1)
    raise RuntimeError(f"server did not become healthy within {timeout} s:\n{server.log()}")


def png_size(png: bytes) -> tuple[int, int]:
    """Width and height from a PNG's IHDR chunk."""
    if png[:8] != b"\x89PNG\r\n\x1a\n" or png[12:16] != b"IHDR":
        raise ValueError("Expected a PNG file")
    width, height = struct.unpack(">II", png[16:24])
    return int(width), int(height)
