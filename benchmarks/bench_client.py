"""Client benchmark: what ``rotation_client`` adds to a call, and a big batch in JSON against binary.

1. The per-call overhead for one rotation: ``RotationClient.convert`` of one quaternion to Euler angles against a
   bare ``httpx.Client.post`` of the same JSON to the same server, interleaved call by call; medians of N calls.
2. A 1,000,000-quaternion convert to matrices through the client, as JSON and as binary (.npy multipart).

Run: ``python benchmarks/bench_client.py [--calls 500] [--rounds 3]``. It starts its own one-worker server
(``tests/service/infra_support.running_server``) and stops it by PID.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import httpx
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "service"))

from infra_support import running_server
from rotation_client import RotationClient, Rotations, Target

HALF = 0.7071067811865476
TARGET = Target("euler", sequence="ZYX", frame="intrinsic", unit="deg")
BODY = {
    "rotation": {"format": "quaternion", "quaternion": [HALF, 0.0, 0.0, HALF], "normalize": False},
    "to": {"format": "euler", "sequence": "ZYX", "frame": "intrinsic", "unit": "deg"},
}


def per_call(base_url: str, calls: int) -> tuple[float, float]:
    """Median seconds of a client convert and of a bare httpx post of the same JSON, interleaved."""
    rotation = Rotations.of("quaternion", [HALF, 0.0, 0.0, HALF])
    content = json.dumps(BODY, separators=(",", ":")).encode()
    headers = {"Content-Type": "application/json"}
    client_times, bare_times = [], []
    with RotationClient(base_url) as client, httpx.Client(base_url=base_url) as bare:
        for _ in range(50):  # warm both connections and the server
            client.convert(rotation, TARGET)
            bare.post("/v1/convert", content=content, headers=headers).json()
        for _ in range(calls):
            start = time.perf_counter()
            client.convert(rotation, TARGET)
            middle = time.perf_counter()
            reply = bare.post("/v1/convert", content=content, headers=headers)
            reply.raise_for_status()
            reply.json()
            client_times.append(middle - start)
            bare_times.append(time.perf_counter() - middle)
    return statistics.median(client_times), statistics.median(bare_times)


def big_convert(base_url: str, binary: bool) -> float:
    q = np.random.default_rng(0).normal(size=(1_000_000, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    with RotationClient(base_url, binary_threshold=1 if binary else 10**12) as client:
        client.formats()
        start = time.perf_counter()
        result = client.convert(Rotations.of("quaternion", q), Target("matrix"))
        seconds = time.perf_counter() - start
    assert result.rotation.array.shape == (1_000_000, 3, 3)
    return seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=500)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as logs, running_server(Path(logs)) as server:
        client_s, bare_s = per_call(server.base_url, args.calls)
        overhead = f"{(client_s - bare_s) * 1e6:.0f} us ({client_s / bare_s:.2f}x)"
        print(f"one quaternion, median of {args.calls}: client {client_s * 1e6:.0f} us, bare httpx post")
        print(f"  {bare_s * 1e6:.0f} us; the client adds {overhead}")
        for binary in (False, True):
            times = [round(big_convert(server.base_url, binary), 2) for _ in range(args.rounds)]
            wire = "binary" if binary else "JSON"
            print(f"1,000,000 quaternions to matrices, {wire}: median {statistics.median(times):.2f} s of {times}")


if __name__ == "__main__":
    main()
