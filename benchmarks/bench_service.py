"""Service benchmark: the HTTP path against the same work done in-process, side by side in one run.

1. ``/v1/convert`` of 100,000 quaternions to matrices, end to end over loopback, against
   ``orjson.loads`` + the core conversion + ``orjson.dumps`` in-process. Target: at most 2x.
2. A single-rotation ``/v1/convert`` against a bare ``GET /healthz`` on the same one-worker server,
   under ``wrk -t2 -c64``. Target: at least 0.6x the requests per second.
3. The same request against ``benchmarks/bare_app.py``, FastAPI with the service's request model and
   nothing else (no middleware, no rotation work). Target: at least 0.8x its requests per second.
   The four runs are interleaved in rounds, and each ratio is taken within a round.

Run: ``python benchmarks/bench_service.py [--seconds 10] [--rounds 3]`` (needs wrk for parts 2 and 3).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx
import orjson

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import core


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(port: int, bare: bool = False) -> subprocess.Popen:
    """The service on one worker, or with ``bare`` the framework-only app, uvicorn's defaults otherwise."""
    env = {
        **os.environ,
        "ROTATION_SERVICE_PORT": str(port),
        "ROTATION_SERVICE_LOG_LEVEL": "warning",
        "ROTATION_SERVICE_WORKERS": "1",
    }
    command = (
        [
            sys.executable,
            "-m",
            "uvicorn",
            "benchmarks.bare_app:app",
            "--port",
            str(port),
            "--log-level",
            "warning",
            "--no-access-log",
        ]
        if bare
        else [sys.executable, "-m", "service"]
    )
    proc = subprocess.Popen(command, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        try:
            if httpx.get(f"http://127.0.0.1:{port}/healthz", timeout=1).status_code == 200:
                return proc
        except httpx.HTTPError:
            time.sleep(0.1)
    proc.kill()
    raise RuntimeError("server did not start")


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def batch_convert(base: str, repeat: int) -> None:
    q = core.random_quaternions(100_000, 0)
    request = {"rotation": {"format": "quaternion", "quaternion": q}, "to": {"format": "matrix"}}
    body = orjson.dumps(request, option=orjson.OPT_SERIALIZE_NUMPY)

    def in_process() -> bytes:
        parsed = orjson.loads(body)
        decoded = core.decode("quaternion", parsed["rotation"], {})
        encoded = core.encode(decoded.hub, 3, "matrix")
        return orjson.dumps(
            {"rotation": {"format": "matrix", **encoded.values, **encoded.conventions}, "warnings": []},
            option=orjson.OPT_SERIALIZE_NUMPY,
        )

    with httpx.Client(timeout=60) as client:

        def over_http() -> bytes:
            response = client.post(f"{base}/v1/convert", content=body, headers={"content-type": "application/json"})
            response.raise_for_status()
            return response.content

        over_http()
        # interleave so that machine noise hits both alike
        ours, theirs = [], []
        for _ in range(repeat):
            ours.append(best(over_http, 1))
            theirs.append(best(in_process, 1))
    t_http, t_local = min(ours), min(theirs)
    print(f"/v1/convert 100,000 quaternions -> matrices ({len(body) / 1e6:.1f} MB in)")
    print(f"  end to end over HTTP      {t_http * 1e3:8.1f} ms")
    print(f"  in-process loads+core+dumps {t_local * 1e3:6.1f} ms")
    print(f"  ratio                     {t_http / t_local:8.2f}x   (target <= 2x)")


def wrk_rps(url: str, seconds: int, script: str | None = None) -> float:
    cmd = ["wrk", "-t2", "-c64", f"-d{seconds}s", "--latency"]
    if script:
        cmd += ["-s", script]
    out = subprocess.run(cmd + [url], capture_output=True, text=True, check=True).stdout
    match = re.search(r"Requests/sec:\s+([\d.]+)", out)
    errors = re.search(r"Non-2xx or 3xx responses: (\d+)", out)
    if errors:
        raise RuntimeError(f"wrk saw non-2xx responses: {errors.group(1)}")
    return float(match.group(1))


def single_rps(base: str, bare_base: str, seconds: int, rounds: int) -> None:
    if not shutil.which("wrk"):
        print("wrk not found: skipping the requests-per-second comparison")
        return
    body = orjson.dumps(
        {
            "rotation": {"format": "quaternion", "quaternion": [0.7071067811865476, 0, 0, 0.7071067811865476]},
            "to": {"format": "euler", "sequence": "ZYX", "frame": "intrinsic", "unit": "deg"},
        }
    )
    with tempfile.NamedTemporaryFile("w", suffix=".lua", delete=False) as lua:
        lua.write(
            f'wrk.method = "POST"\nwrk.headers["Content-Type"] = "application/json"\nwrk.body = [[{body.decode()}]]\n'
        )
    try:
        # Rounds interleave the four measurements, so that the machine's noise hits each alike.
        runs: dict[str, list[float]] = {"healthz": [], "convert": [], "bare_healthz": [], "bare_convert": []}
        for _ in range(rounds):
            runs["healthz"].append(wrk_rps(f"{base}/healthz", seconds))
            runs["convert"].append(wrk_rps(f"{base}/v1/convert", seconds, lua.name))
            runs["bare_healthz"].append(wrk_rps(f"{bare_base}/healthz", seconds))
            runs["bare_convert"].append(wrk_rps(f"{bare_base}/v1/convert", seconds, lua.name))
    finally:
        os.unlink(lua.name)
    median = {name: statistics.median(values) for name, values in runs.items()}
    per_round = {
        "against /healthz": [c / h for c, h in zip(runs["convert"], runs["healthz"], strict=True)],
        "against FastAPI alone": [c / b for c, b in zip(runs["convert"], runs["bare_convert"], strict=True)],
        "FastAPI alone against its /healthz": [
            c / h for c, h in zip(runs["bare_convert"], runs["bare_healthz"], strict=True)
        ],
    }
    print(f"wrk -t2 -c64 -d{seconds}s, one uvicorn worker, {rounds} interleaved rounds (medians; runs in brackets)")
    for name, title in (
        ("healthz", "the service, GET /healthz"),
        ("convert", "the service, POST /v1/convert (single)"),
        ("bare_healthz", "FastAPI alone, GET /healthz"),
        ("bare_convert", "FastAPI alone, POST /v1/convert (single)"),
    ):
        shown = ", ".join(f"{value:.0f}" for value in runs[name])
        print(f"  {title:42} {median[name]:7.0f} req/s  ({shown})")
    targets = {
        "against /healthz": "target >= 0.6x",
        "against FastAPI alone": "target >= 0.8x",
        "FastAPI alone against its /healthz": "the framework's floor",
    }
    for name, ratios in per_round.items():
        shown = ", ".join(f"{ratio:.2f}" for ratio in ratios)
        print(f"  single convert {name:36} {statistics.median(ratios):5.2f}x  ({shown})   ({targets[name]})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=int, default=10, help="duration of each wrk run")
    parser.add_argument("--repeat", type=int, default=7, help="repeats of the batch conversion")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds of the four wrk runs")
    args = parser.parse_args()
    port, bare_port = free_port(), free_port()
    servers: list[subprocess.Popen] = []
    try:
        servers.append(start_server(port))
        servers.append(start_server(bare_port, bare=True))
        base = f"http://127.0.0.1:{port}"
        batch_convert(base, args.repeat)
        single_rps(base, f"http://127.0.0.1:{bare_port}", args.seconds, args.rounds)
    finally:
        for proc in servers:
            proc.send_signal(signal.SIGTERM)
        for proc in servers:
            try:
                proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                proc.kill()


if __name__ == "__main__":
    main()
