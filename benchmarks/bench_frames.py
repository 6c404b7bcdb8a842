"""change-frame against convert: 1,000,000 quaternions, side by side in one run, in process.

Each line is best of ``--repeat``, the same batch for every line:

* **core**: ``core.decode`` then ``core.encode`` (what /v1/convert computes), and the same with
  ``core.change_frame`` between them (what /v1/change-frame adds: one signed permutation of columns);
* **request**: the whole v1 request in process (``service.pipeline``: orjson parse, validation, the MAX_BATCH
  check, the work, the JSON reply), for /v1/convert without frames, /v1/convert from the unity preset to the
  ros one, and /v1/change-frame between the same presets with the points of the batch as well.

No HTTP: the request path is measured by ``bench_request_path.py``; this one isolates what frames cost.

Run: ``python benchmarks/bench_frames.py [--n 1000000] [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import orjson

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import core
from service import pipeline
from service.routes import v1  # noqa: F401  (fills the operation table)
from service.settings import Settings


def best(repeat: int, run: Callable[[], object]) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    q = np.random.default_rng(7).normal(size=(args.n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    settings = Settings(max_body_bytes=1 << 30, max_batch=max(args.n, 1_000_000))

    def core_convert() -> object:
        hub = core.decode("quaternion", {"quaternion": q}, {"preset": "unity"}).hub
        return core.encode(hub, 3, "quaternion", {"preset": "ros"})

    def core_change() -> object:
        hub = core.decode("quaternion", {"quaternion": q}, {"preset": "unity"}).hub
        return core.encode(core.change_frame(hub, 3, "RUF", "FLU"), 3, "quaternion", {"preset": "ros"})

    quaternions = q.tolist()
    plain = {"rotation": {"format": "quaternion", "quaternion": quaternions}, "to": {"format": "quaternion"}}
    presets = {
        "rotation": {"format": "quaternion", "quaternion": quaternions, "preset": "unity"},
        "to": {"format": "quaternion", "preset": "ros"},
    }
    with_points = {**presets, "points": q[:, 1:].tolist()}

    def request(path: str, body: dict[str, object]) -> Callable[[], object]:
        data = orjson.dumps(body)
        op = pipeline.OPERATIONS[path]

        def run() -> object:
            parsed = pipeline.parse(op, data, settings)
            assert isinstance(parsed, pipeline.Parsed), parsed
            reply = pipeline.run(op, parsed, settings)
            assert reply.status == 200, reply.body[:300]
            return reply

        return run

    rows = [
        ("core: decode + encode (convert)", best(args.repeat, core_convert)),
        ("core: decode + change_frame + encode", best(args.repeat, core_change)),
        ("request: /v1/convert, no frames", best(args.repeat, request("/v1/convert", plain))),
        ("request: /v1/convert, unity -> ros", best(args.repeat, request("/v1/convert", presets))),
        ("request: /v1/change-frame, unity -> ros", best(args.repeat, request("/v1/change-frame", presets))),
        ("request: /v1/change-frame + 1M points", best(args.repeat, request("/v1/change-frame", with_points))),
    ]
    base_core, base_request = rows[0][1], rows[2][1]
    print(f"{args.n:,} quaternions, best of {args.repeat}")
    for name, seconds in rows:
        base = base_core if name.startswith("core") else base_request
        print(f"{name:<44} {seconds * 1000:9.1f} ms  {seconds / base:5.2f}x")


if __name__ == "__main__":
    main()
