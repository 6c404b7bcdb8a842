"""Binary batches against JSON: 1,000,000 quaternions to matrices, end to end, side by side in one run.

Three ways, each best of ``--repeat``:

* **in process**: ``np.frombuffer`` of the quaternions' bytes, the core's conversion, ``tobytes`` of the
  matrices: the floor that the service adds HTTP to;
* **binary**: a multipart body with one ``.npy`` part, ``Accept: multipart/form-data``, the reply's
  matrices read with ``np.frombuffer``; client time included;
* **base64 (no HTTP)**: the other candidate wire, in process: the arrays as base64 in JSON, encoded and
  decoded both ways around the same conversion, with no HTTP at all;
* **JSON**: the same batch as JSON (``orjson`` with numpy, full precision) both ways, read back into an
  array.

The server is ``python -m service`` with one worker, its body limit raised so that the JSON batch fits
(the default 32 MiB holds about 400,000 quaternions at full precision) and no memory ceiling, so the JSON
path can be measured at all. Memory is the peak, sampled every 2 ms, of the server tree's anonymous
resident memory (the event loop and its pool process) plus the machine's shared memory (the anonymous
files that carry bodies and replies between them: each page counted once, mapped or not), above its
level before the request; the extra per rotation is that, divided by N, less the input (32 bytes) and
the output (72 bytes).

Targets: binary at least 10x faster than JSON; within 3x of in process; at most 150 bytes per rotation
above input plus output.

Run: ``python benchmarks/bench_binary.py [--n 1000000] [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import json
import secrets
import sys
import threading
import time
from base64 import b64decode, b64encode
from collections.abc import Callable
from pathlib import Path

import httpx
import numpy as np
import orjson

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

import core
from reliability_support import ServerProcess, descendants
from service.binary import npy_array, npy_header

INPUT_BYTES, OUTPUT_BYTES = 32, 72
REQUEST = {"rotation": {"format": "quaternion", "quaternion": {"npy": "q"}}, "to": {"format": "matrix"}}


def quaternions(n: int) -> np.ndarray:
    q = np.random.default_rng(7).normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def in_process(q_bytes: bytes) -> bytes:
    q = np.frombuffer(q_bytes, dtype="<f8").reshape(-1, 4)
    matrices = core.convert("quaternion", {"quaternion": q}, "matrix").values["matrix"]
    return matrices.tobytes()


def base64_in_json(q_bytes: bytes) -> bytes:
    """The other wire design the issue names, in process and with no HTTP: the arrays as base64 strings in JSON.

    Its cost beside ``in_process`` is the cost of the encoding alone, which multipart does not pay.
    """
    body = orjson.dumps(
        {"rotation": {"quaternion": {"dtype": "<f8", "shape": [-1, 4], "data": b64encode(q_bytes).decode()}}}
    )
    data = orjson.loads(body)["rotation"]["quaternion"]["data"]
    q = np.frombuffer(b64decode(data), dtype="<f8").reshape(-1, 4)
    matrices = core.convert("quaternion", {"quaternion": q}, "matrix").values["matrix"]
    return orjson.dumps({"rotation": {"matrix": {"data": b64encode(matrices.tobytes()).decode()}}})


def multipart_body(q: np.ndarray) -> tuple[str, list[bytes | memoryview]]:
    boundary = f"bench-{secrets.token_hex(16)}"
    head = (
        f'--{boundary}\r\nContent-Disposition: form-data; name="request"\r\nContent-Type: application/json\r\n\r\n'
        f"{json.dumps(REQUEST)}\r\n--{boundary}\r\n"
        f'Content-Disposition: form-data; name="q"; filename="q.npy"\r\nContent-Type: application/x-npy\r\n\r\n'
    ).encode()
    pieces: list[bytes | memoryview] = [head + npy_header(q), q.data.cast("B"), f"\r\n--{boundary}--\r\n".encode()]
    return f"multipart/form-data; boundary={boundary}", pieces


def read_matrices(response: httpx.Response) -> np.ndarray:
    """The one .npy part of a multipart reply: the JSON part is short, and the last part is the array."""
    content = response.content
    boundary = response.headers["content-type"].split("boundary=")[1].strip('"').encode()
    delimiter = b"\r\n--" + boundary
    start = content.index(delimiter) + len(delimiter)  # the end of the JSON part
    start = content.index(b"\r\n\r\n", start) + 4
    end = len(content) - len(delimiter) - 4  # before "\r\n--boundary--\r\n"
    assert content[end:] == delimiter + b"--\r\n"
    return npy_array(memoryview(content)[start:end])


def binary(client: httpx.Client, q: np.ndarray) -> np.ndarray:
    content_type, pieces = multipart_body(q)
    length = sum(len(memoryview(piece).cast("B")) for piece in pieces)
    response = client.post(
        "/v1/convert",
        content=iter(pieces),  # type: ignore[arg-type]  (httpx sends each piece as it is: no join)
        headers={"content-type": content_type, "accept": "multipart/form-data", "content-length": str(length)},
    )
    response.raise_for_status()
    return read_matrices(response)


def json_path(client: httpx.Client, q: np.ndarray) -> np.ndarray:
    body = orjson.dumps(
        {"rotation": {"format": "quaternion", "quaternion": q}, "to": {"format": "matrix"}},
        option=orjson.OPT_SERIALIZE_NUMPY,
    )
    response = client.post("/v1/convert", content=body, headers={"content-type": "application/json"})
    response.raise_for_status()
    return np.array(orjson.loads(response.content)["rotation"]["matrix"])


def best(repeat: int, run: Callable[[], object]) -> tuple[float, object]:
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - start)
    return min(times), result


def memory_kib(pid: int) -> int:
    """The tree's anonymous resident memory plus the machine's shared memory (memfd pages), in KiB."""
    anonymous = sum(_status_kib(p, "RssAnon") for p in [pid, *descendants(pid)])
    with open("/proc/meminfo") as meminfo:
        shared = next(int(line.split()[1]) for line in meminfo if line.startswith("Shmem:"))
    return anonymous + shared


def _status_kib(pid: int, key: str) -> int:
    try:
        with open(f"/proc/{pid}/status") as status:
            return next((int(line.split()[1]) for line in status if line.startswith(key + ":")), 0)
    except OSError:  # gone
        return 0


class PeakSampler(threading.Thread):
    def __init__(self, pid: int) -> None:
        super().__init__(daemon=True)
        self.pid, self.peak, self.done = pid, 0, threading.Event()

    def run(self) -> None:
        while not self.done.wait(0.002):
            self.peak = max(self.peak, memory_kib(self.pid))


def measured(server: ServerProcess, repeat: int, run: Callable[[], object]) -> tuple[float, float, object]:
    """Best time, and the peak memory above the level before each run (bytes), the most over the runs."""
    times, most, result = [], 0.0, None
    for _ in range(repeat):
        time.sleep(0.5)  # let a replaced pool process settle
        before = memory_kib(server.pid)
        sampler = PeakSampler(server.pid)
        sampler.start()
        start = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - start)
        sampler.done.set()
        sampler.join()
        most = max(most, (sampler.peak - before) * 1024.0)
    return min(times), most, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--n", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    n = args.n
    q = quaternions(n)
    q_bytes = q.tobytes()
    expected = core.convert("quaternion", {"quaternion": q}, "matrix").values["matrix"]

    local_s, local = best(args.repeat, lambda: in_process(q_bytes))
    assert local == expected.tobytes()
    base64_s, _ = best(args.repeat, lambda: base64_in_json(q_bytes))
    settings = {"MAX_BODY_BYTES": str(1 << 30), "MEMORY_LIMIT_MIB": "0"}
    with ServerProcess(settings) as server, httpx.Client(base_url=server.base_url, timeout=600) as client:
        binary(client, q[:1000])  # warm the connection and the pool process
        binary_s, binary_bytes, got = measured(server, args.repeat, lambda: binary(client, q))
        assert np.asarray(got).tobytes() == expected.tobytes(), "binary reply differs from the core's bits"
        json_s, json_bytes, got = measured(server, 1 if n > 200_000 else args.repeat, lambda: json_path(client, q))
        assert np.array_equal(got, expected), "JSON reply differs from the core's result"

    print(f"1 x {n:,} quaternions -> matrices (best of {args.repeat}; JSON once above 200,000)")
    print(f"{'path':<16} {'seconds':>9} {'vs binary':>10} {'peak MiB':>9} {'B/rotation':>11} {'extra B':>8}")
    rows = (
        ("in process", local_s, None),
        ("base64 (no HTTP)", base64_s, None),
        ("binary", binary_s, binary_bytes),
        ("JSON", json_s, json_bytes),
    )
    for name, seconds, peak in rows:
        per = "" if peak is None else f"{peak / n:11.0f} {peak / n - INPUT_BYTES - OUTPUT_BYTES:8.0f}"
        mib = "" if peak is None else f"{peak / 2**20:9.1f}"
        print(f"{name:<16} {seconds:9.3f} {seconds / binary_s:9.2f}x {mib:>9} {per}")
    print(
        f"binary vs JSON: {json_s / binary_s:.1f}x faster (target >= 10x); binary vs in process: "
        f"{binary_s / local_s:.2f}x (target <= 3x); extra memory {binary_bytes / n - INPUT_BYTES - OUTPUT_BYTES:.0f} "
        f"B/rotation above input plus output (target <= 150)"
    )


if __name__ == "__main__":
    main()
