"""Shared pieces of the reliability gates: a real server process, memory sampling, and request bodies.

Used by ``scripts/load_test.py`` and by the tests under ``tests/reliability/``. Nothing here reaches any
address but 127.0.0.1, every wait is bounded, and a server is stopped by its own PID only.

* ``ServerProcess`` runs ``python -m service`` on 127.0.0.1 and a free port, with ``ROTATION_SERVICE_*``
  settings, waits for ``/healthz``, and stops it (SIGTERM, then SIGKILL after a grace period) by PID.
* ``rss_kib`` / ``hwm_kib`` read ``VmRSS`` / ``VmHWM`` from ``/proc/PID/status``; ``RssSampler`` samples
  one PID in a background thread.
* ``operations`` lists every operation of the committed OpenAPI document, and ``example_body`` gives the
  request body Swagger UI would prefill (the schema's first example), so a new route is picked up with no
  change here. ``batch_body`` turns such an example into a batch of ``n`` rotations where it knows how.
"""

from __future__ import annotations

import copy
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from core import FORMATS
from core.rigid import TRANSFORM_FORMATS

ROOT = Path(__file__).resolve().parents[1]
#: The committed document; ``RELIABILITY_OPENAPI`` points elsewhere (e.g. a freshly generated copy).
OPENAPI_PATH = Path(os.environ.get("RELIABILITY_OPENAPI") or ROOT / "openapi" / "openapi.json")
LOOPBACK = "127.0.0.1"
#: Exit codes of a graceful stop: uvicorn finishes its requests, then re-raises the SIGTERM it caught.
GRACEFUL_EXIT_CODES = (0, -signal.SIGTERM)

#: Value fields of each rotation and transform format, from the two format tables (their names differ).
VALUE_FIELDS = {name: fmt.field_names for table in (FORMATS, TRANSFORM_FORMATS) for name, fmt in table.items()}
#: Nesting depth of one object's value, per format and value field (0: a number, 1: a vector, 2: a matrix).
VALUE_RANK = {
    (name, f.name): f.rank for table in (FORMATS, TRANSFORM_FORMATS) for name, fmt in table.items() for f in fmt.fields
}


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket() as sock:
        sock.bind((LOOPBACK, 0))
        return sock.getsockname()[1]


def _proc_status(pid: int, key: str) -> int | None:
    try:
        with open(f"/proc/{pid}/status", encoding="ascii") as status:
            for line in status:
                if line.startswith(key + ":"):
                    return int(line.split()[1])
    except (FileNotFoundError, ProcessLookupError):
        return None
    return None


def rss_kib(pid: int) -> int | None:
    """Resident memory of ``pid`` in KiB (VmRSS), or None when it has gone."""
    return _proc_status(pid, "VmRSS")


def hwm_kib(pid: int) -> int | None:
    """Peak resident memory of ``pid`` in KiB (VmHWM), or None when it has gone."""
    return _proc_status(pid, "VmHWM")


def descendants(pid: int) -> list[int]:
    """The PIDs of every process below ``pid`` (its pool processes), from /proc."""
    found: list[int] = []
    pending = [pid]
    while pending:
        parent = pending.pop()
        try:
            tasks = os.listdir(f"/proc/{parent}/task")
        except (FileNotFoundError, ProcessLookupError):
            continue
        for task in tasks:
            try:
                with open(f"/proc/{parent}/task/{task}/children", encoding="ascii") as children:
                    kids = [int(child) for child in children.read().split()]
            except (FileNotFoundError, ProcessLookupError):
                continue
            found += kids
            pending += kids
    return found


def tree_rss_kib(pid: int) -> int:
    """Resident memory of ``pid`` and its descendants, in KiB (0 for those gone)."""
    return sum(rss_kib(p) or 0 for p in [pid, *descendants(pid)])


class TreePeakSampler:
    """The peak resident memory of a process tree (the server and its pool processes), sampled often.

    By default each sample adds every live process's VmHWM, its own peak so
    far: an upper bound on the tree's resident memory at that moment, which
    also counts the peaks of pool processes that are replaced (their VmHWM
    goes with them). With ``key="VmRSS"`` it adds their present memory instead,
    which tells one request's peak from an earlier one's.
    """

    def __init__(self, pid: int, interval: float = 0.05, key: str = "VmHWM") -> None:
        self.pid = pid
        self.interval = interval
        self.key = key
        self.peak_kib = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=f"tree-{pid}", daemon=True)

    def _run(self) -> None:
        while not self._stop.is_set():
            self.sample()
            self._stop.wait(self.interval)

    def sample(self) -> int:
        total = sum(_proc_status(p, self.key) or 0 for p in [self.pid, *descendants(self.pid)])
        self.peak_kib = max(self.peak_kib, total)
        return self.peak_kib

    def __enter__(self) -> TreePeakSampler:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=5)
        self.sample()


@dataclass
class RssSampler:
    """Sample the VmRSS of a PID and its descendants every ``interval`` seconds in a thread, as (seconds, KiB)."""

    pid: int
    interval: float = 0.5
    samples: list[tuple[float, int]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=f"rss-{self.pid}", daemon=True)

    def _run(self) -> None:
        start = time.monotonic()
        while not self._stop.is_set():
            if rss_kib(self.pid) is None:
                return
            value = tree_rss_kib(self.pid)
            self.samples.append((time.monotonic() - start, value))
            self._stop.wait(self.interval)

    def __enter__(self) -> RssSampler:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=5)

    def quarters(self) -> tuple[float, float]:
        """Mean RSS (KiB) over the first and over the last quarter of the samples."""
        values = [kib for _, kib in self.samples]
        if len(values) < 4:
            raise ValueError(f"Expected at least 4 RSS samples, got {len(values)}")
        quarter = len(values) // 4
        first, last = values[:quarter], values[-quarter:]
        return sum(first) / len(first), sum(last) / len(last)


class ServerProcess:
    """``python -m service`` on 127.0.0.1 and a free port, stopped by its PID.

    Parameters
    ----------
    settings : dict of str to str, optional
        ``ROTATION_SERVICE_*`` values without the prefix, e.g. ``{"MAX_BATCH": "100"}``.
    log_path : Path, optional
        Where the server's stdout and stderr go (JSON lines); a temporary file by default.
    """

    def __init__(self, settings: dict[str, str] | None = None, log_path: Path | None = None) -> None:
        self.port = free_port()
        self.base_url = f"http://{LOOPBACK}:{self.port}"
        self.settings = {
            "HOST": LOOPBACK,
            "PORT": str(self.port),
            "WORKERS": "1",
            "LOG_LEVEL": "warning",
            **(settings or {}),
        }
        if log_path is None:
            import tempfile

            handle, name = tempfile.mkstemp(prefix="rotation-service-", suffix=".log")
            os.close(handle)
            log_path = Path(name)
        self.log_path = log_path
        self.process: subprocess.Popen[bytes] | None = None

    @property
    def pid(self) -> int:
        if self.process is None:
            raise RuntimeError("Expected a started server, got none")
        return self.process.pid

    def start(self, timeout: float = 30.0) -> ServerProcess:
        env = {**os.environ, **{f"ROTATION_SERVICE_{k}": v for k, v in self.settings.items()}}
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        with open(self.log_path, "wb") as log:
            self.process = subprocess.Popen(
                [sys.executable, "-m", "service"],
                cwd=ROOT,
                env=env,
                stdout=log,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
            )
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(
                    f"Expected the server to start, got exit code {self.process.returncode}:\n"
                    + self.log_text()[-2000:]
                )
            try:
                with socket.create_connection((LOOPBACK, self.port), timeout=1) as sock:
                    sock.sendall(b"GET /healthz HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n")
                    if sock.recv(64).startswith(b"HTTP/1.1 200"):
                        return self
            except OSError:
                pass
            time.sleep(0.1)
        self.stop()
        raise RuntimeError(f"Expected /healthz to answer within {timeout} s, got nothing")

    def stop(self, grace: float = 30.0) -> int | None:
        """SIGTERM, wait up to ``grace`` seconds, then SIGKILL; returns the exit code."""
        if self.process is None:
            return None
        if self.process.poll() is None:
            os.kill(self.process.pid, signal.SIGTERM)
            try:
                self.process.wait(timeout=grace)
            except subprocess.TimeoutExpired:
                os.kill(self.process.pid, signal.SIGKILL)
                self.process.wait(timeout=10)
        return self.process.returncode

    def log_text(self) -> str:
        try:
            return self.log_path.read_text(encoding="utf-8", errors="replace")
        except FileNotFoundError:
            return ""

    def __enter__(self) -> ServerProcess:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


# The OpenAPI document: every operation, and the examples Swagger UI prefills.


@dataclass(frozen=True)
class Operation:
    method: str
    path: str
    operation_id: str
    tags: tuple[str, ...]
    body_schema: dict[str, Any] | None

    @property
    def label(self) -> str:
        return f"{self.method} {self.path}"


def load_openapi(path: Path = OPENAPI_PATH) -> dict[str, Any]:
    return json.loads(path.read_text(encoding="utf-8"))


def operations(document: dict[str, Any] | None = None) -> list[Operation]:
    """Every operation of the document, in document order."""
    document = document if document is not None else load_openapi()
    found = []
    for path, item in document["paths"].items():
        for method, operation in item.items():
            if method not in {"get", "post", "put", "patch", "delete"}:
                continue
            content = (operation.get("requestBody") or {}).get("content", {})
            schema = (content.get("application/json") or {}).get("schema")
            found.append(
                Operation(method.upper(), path, operation["operationId"], tuple(operation.get("tags", ())), schema)
            )
    return found


def _resolve(document: dict[str, Any], schema: dict[str, Any]) -> dict[str, Any]:
    while "$ref" in schema:
        name = schema["$ref"].rsplit("/", 1)[-1]
        schema = document["components"]["schemas"][name]
    return schema


def example_body(document: dict[str, Any], operation: Operation) -> Any:
    """The request body Swagger UI prefills: the body schema's first example (None for no body)."""
    if operation.body_schema is None:
        return None
    schema = _resolve(document, operation.body_schema)
    if schema.get("examples"):
        return copy.deepcopy(schema["examples"][0])
    if "example" in schema:
        return copy.deepcopy(schema["example"])
    raise ValueError(f"Expected an example for the body of {operation.label}, got none")


def _depth(value: Any) -> int:
    depth = 0
    while isinstance(value, list) and value:
        depth += 1
        value = value[0]
    return depth


def _tile(value: Any, rank: int, n: int) -> Any:
    """``n`` copies of one value (nesting ``rank``), or a batch tiled up to ``n`` items."""
    if _depth(value) > rank:
        return [value[i % len(value)] for i in range(n)]
    return [copy.deepcopy(value) for _ in range(n)]


def _rotations(node: Any) -> Iterator[dict[str, Any]]:
    if isinstance(node, dict):
        if node.get("format") in VALUE_FIELDS and any(f in node for f in VALUE_FIELDS[node["format"]]):
            yield node
        for value in node.values():
            yield from _rotations(value)
    elif isinstance(node, list):
        for value in node:
            yield from _rotations(value)


def batch_body(body: Any, n: int) -> Any | None:
    """The example as a batch of ``n``: every rotation and transform object, and the top-level ``vectors``,
    ``points``, ``source``, ``target`` and ``weights``, tiled to ``n`` items; a blend gets ``n`` rows of weights
    (and points); an interpolation (``keyframes`` or ``start``) gets ``samples: n`` and keeps its single
    keyframes. None when the body holds nothing it knows to batch.
    """
    if not isinstance(body, dict):
        return None
    body = copy.deepcopy(body)
    if "keyframes" in body or "start" in body:
        if isinstance(body.get("samples"), int):
            body["samples"] = n
            return body
        return None
    if "bones" in body:  # a blend: the batch is the M rows of weights (and points); the K bones stay
        body["weights"] = _tile(body["weights"], 1, n)
        if isinstance(body.get("points"), list):
            body["points"] = _tile(body["points"], 1, n)
        return body
    changed = False
    for rotation in _rotations(body):  # rotation and transform objects (a pose and its rotation alike)
        for name in VALUE_FIELDS[rotation["format"]]:
            if name in rotation:
                rotation[name] = _tile(rotation[name], VALUE_RANK[rotation["format"], name], n)
                changed = True
    for name, rank in (("vectors", 1), ("points", 1), ("source", 1), ("target", 1), ("weights", 0)):
        if name in body and isinstance(body[name], list):
            body[name] = _tile(body[name], rank, n)
            changed = True
    return body if changed else None
