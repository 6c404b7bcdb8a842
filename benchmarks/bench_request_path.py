"""The request path under hostile and maximal requests: /healthz latency, memory, and the answers.

Each scenario of the request-path issue runs against a real ``python -m service`` (default settings,
one worker, on 127.0.0.1), alone and then four copies at once. Meanwhile a thread probes ``/healthz``
every 10 ms; a sampler adds up the resident memory of the server and its pool processes every 20 ms. Reported per
scenario: the answers, the seconds, ``/healthz`` max and p99, the peak resident memory of the process
tree, and at the end the idle memory after everything, against the idle memory at start.

Targets: ``/healthz`` at most 250 ms and its p99 at most 50 ms; the peak within MEMORY_LIMIT_MIB
(1280 MiB by default); the idle memory back within 100 MiB of the start.

Run: ``python benchmarks/bench_request_path.py [--only NAME] [--json PATH]`` (about three minutes).
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from collections import Counter
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import httpx

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

from reliability_support import ServerProcess, TreePeakSampler, tree_rss_kib

Q = {"format": "quaternion", "quaternion": [1, 0, 0, 0]}


def _dumps(document: Any) -> bytes:
    return json.dumps(document, separators=(",", ":")).encode()


def bad_values() -> tuple[str, bytes]:
    body = (
        b'{"rotation": {"format": "angle_2d", "angle": ['
        + b",".join([b'""'] * 400_000)
        + b']}, "to": {"format": "angle_2d"}}'
    )
    return "/v1/convert", body


def unknown_keys() -> tuple[str, bytes]:
    rotation = {"format": "angle_2d", "angle": 1, **{f"k{i}": 1 for i in range(300_000)}}
    return "/v1/convert", _dumps({"rotation": rotation, "to": {"format": "angle_2d"}})


def empty_objects() -> tuple[str, bytes]:
    return "/v1/compose", b'{"rotations": [' + b",".join([b"{}"] * 200_000) + b"]}"


def keyframes() -> tuple[str, bytes]:
    frames = [{"time": i, "rotation": {"format": "quaternion", "quaternion": [1, 0, 0, 0]}} for i in range(60_000)]
    return "/v1/interpolate", _dumps({"keyframes": frames, "method": "spline", "samples": 2})


def many_angles() -> tuple[str, bytes]:
    head, tail = b'{"rotation": {"format": "angle_2d", "angle": [', b']}, "to": {"format": "angle_2d"}}'
    count = (32 * 1024 * 1024 - len(head) - len(tail) - 1024) // 2
    return "/v1/convert", head + b"0," * (count - 1) + b"0" + tail


def many_weights() -> tuple[str, bytes]:
    head, tail = b'{"rotation": {"format": "quaternion", "quaternion": [1, 0, 0, 0]}, "weights": [', b"]}"
    count = (32 * 1024 * 1024 - len(head) - len(tail) - 1024) // 2
    return "/v1/mean", head + b"1," * (count - 1) + b"1" + tail


def apply_maximal() -> tuple[str, bytes]:
    rotations = {"format": "quaternion", "quaternion": [[1, 0, 0, 0]] * 1_000_000}
    return "/v1/apply", _dumps({"rotation": rotations, "vectors": [[1, 0, 0]] * 1_000_000})


def convert_maximal() -> tuple[str, bytes]:
    return "/v1/convert", _dumps(
        {"rotation": {"format": "quaternion", "quaternion": [[1, 0, 0, 0]] * 1_000_000}, "to": {"format": "matrix"}}
    )


SCENARIOS: dict[str, Callable[[], tuple[str, bytes]]] = {
    "400,000 bad values (1.2 MB)": bad_values,
    "300,000 unknown keys": unknown_keys,
    "200,000 empty objects": empty_objects,
    "60,000 spline keyframes": keyframes,
    "16.7 million angles (32 MiB)": many_angles,
    "16.7 million weights (32 MiB)": many_weights,
    "apply 1M rotations x 1M vectors": apply_maximal,
    "convert 1M quaternions to matrices": convert_maximal,
}


class HealthProbe:
    """GET /healthz every ``interval`` seconds on one keep-alive connection; latencies in seconds."""

    def __init__(self, base_url: str, interval: float = 0.01) -> None:
        self.base_url = base_url
        self.interval = interval
        self.latencies: list[float] = []
        self.failures = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        with httpx.Client(base_url=self.base_url, timeout=10) as client:
            while not self._stop.is_set():
                started = time.perf_counter()
                try:
                    ok = client.get("/healthz").status_code == 200
                except httpx.HTTPError:
                    ok = False
                self.latencies.append(time.perf_counter() - started)
                self.failures += not ok
                self._stop.wait(self.interval)

    def __enter__(self) -> HealthProbe:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=15)

    def summary(self) -> dict[str, float]:
        ordered = sorted(self.latencies)
        return {
            "probes": len(ordered),
            "max_ms": round(ordered[-1] * 1000, 1),
            "p99_ms": round(ordered[int(0.99 * (len(ordered) - 1))] * 1000, 1),
            "failures": self.failures,
        }


def _post(base_url: str, path: str, body: bytes) -> tuple[int, float, int]:
    started = time.perf_counter()
    with httpx.Client(base_url=base_url, timeout=300) as client:
        response = client.post(path, content=body, headers={"content-type": "application/json"})
    return response.status_code, time.perf_counter() - started, len(response.content)


def run(server: ServerProcess, name: str, path: str, body: bytes, copies: int) -> dict[str, Any]:
    with (
        HealthProbe(server.base_url) as probe,
        TreePeakSampler(server.pid, interval=0.02, key="VmRSS") as peak,
        ThreadPoolExecutor(max_workers=copies) as pool,
    ):
        time.sleep(0.2)
        results = list(pool.map(lambda _: _post(server.base_url, path, body), range(copies)))
        time.sleep(0.2)
    return {
        "scenario": name,
        "copies": copies,
        "body_mib": round(len(body) / 2**20, 2),
        "statuses": dict(Counter(status for status, _, _ in results)),
        "seconds_max": round(max(seconds for _, seconds, _ in results), 2),
        "reply_bytes_max": max(size for _, _, size in results),
        "healthz": probe.summary(),
        "peak_tree_mib": round(peak.peak_kib / 1024),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", help="run the scenarios whose name contains this text")
    parser.add_argument("--json", type=Path, help="also write the figures to this file")
    args = parser.parse_args()
    server = ServerProcess().start()
    try:
        time.sleep(1.0)
        idle_start = tree_rss_kib(server.pid)
        rows = []
        for name, make in SCENARIOS.items():
            if args.only and args.only not in name:
                continue
            path, body = make()
            for copies in (1, 4):
                row = run(server, name, path, body, copies)
                rows.append(row)
                health = row["healthz"]
                print(
                    f"{name:38} x{copies}  {str(row['statuses']):22} {row['seconds_max']:6.2f} s   /healthz max "
                    f"{health['max_ms']:6.1f} ms, p99 {health['p99_ms']:5.1f} ms, failed {health['failures']}   "
                    f"peak {row['peak_tree_mib']:5d} MiB",
                    flush=True,
                )
            del body
        time.sleep(3.0)  # pool processes that grew are replaced after their request
        idle_end = tree_rss_kib(server.pid)
        print(f"idle resident memory: {idle_start / 1024:.0f} MiB at start, {idle_end / 1024:.0f} MiB after")
        worst = max(row["healthz"]["max_ms"] for row in rows)
        worst_p99 = max(row["healthz"]["p99_ms"] for row in rows)
        print(f"/healthz worst max {worst} ms (target <= 250), worst p99 {worst_p99} ms (target <= 50)")
        if args.json:
            args.json.write_text(
                json.dumps(
                    {"rows": rows, "idle_start_mib": round(idle_start / 1024), "idle_end_mib": round(idle_end / 1024)},
                    indent=2,
                )
                + "\n"
            )
    finally:
        server.stop()


if __name__ == "__main__":
    main()
