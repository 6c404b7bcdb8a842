"""change-frame against convert: 1,000,000 quaternions, side by side in one run, in process.

Each line is best of ``--repeat``, the same batch for every line:

* **core**: ``core.decode`` then ``core.encode`` (what /v1/convert computes), and the same with
  ``core.change_frame`` between them (what /v1/change-frame adds: one signed permutation of columns);
* **request**: the whole v1 request in process (``service.pipeline``: orjson parse, validation, the MAX_BATCH
  check, the work, the JSON reply), for /v1/convert without frames, /v1/convert from the unity preset to the
  ros one, and /v1/change-frame between the same presets with the points of the batch as well.

No HTTP: the request path is measured by ``bench_request_path.py``; this one isolates what frames cost.

Then the round trips of ``tests/core/test_frames.py``, measured rather than bounded: ``--round-trips`` random
rotations (10,000) stored in each preset A's quaternion and Euler conventions, changed to each preset B, stored
in B's, and back, over every pair; it prints the worst angle between start and end, overall and through
quaternions alone.

Run: ``python benchmarks/bench_frames.py [--n 1000000] [--repeat 3] [--round-trips 10000]``.
"""

from __future__ import annotations

import argparse
import itertools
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


def _angle_between(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The rotation angle (rad) between unit quaternions, q and -q alike, accurate near zero."""
    near = np.minimum(np.linalg.norm(p - q, axis=1), np.linalg.norm(p + q, axis=1))
    far = np.maximum(np.linalg.norm(p - q, axis=1), np.linalg.norm(p + q, axis=1))
    return 2 * np.arctan2(near, far)


def round_trips(count: int) -> None:
    q = np.random.default_rng(11).normal(size=(count, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)

    def stored(hub: np.ndarray, preset: str, fmt: str) -> np.ndarray:
        encoded = core.encode(hub, 3, fmt, {"preset": preset})
        return core.decode(fmt, encoded.values, encoded.conventions).hub

    def formats(preset: str) -> list[str]:
        return ["quaternion", "euler"] if "sequence" in core.PRESETS[preset].conventions else ["quaternion"]

    worst: dict[bool, tuple[float, str]] = {True: (0.0, ""), False: (0.0, "")}
    combinations = 0
    for a, b in itertools.product(core.PRESETS, core.PRESETS):
        axes_a, axes_b = core.PRESETS[a].axes, core.PRESETS[b].axes
        for fmt_a in formats(a):
            start = stored(q, a, fmt_a)
            there = core.change_frame(start, 3, axes_a, axes_b)
            for fmt_b in formats(b):
                back = core.change_frame(stored(there, b, fmt_b), 3, axes_b, axes_a)
                error = float(_angle_between(back, start).max())
                combinations += 1
                for quaternions_only in (False, True):
                    if quaternions_only and (fmt_a, fmt_b) != ("quaternion", "quaternion"):
                        continue
                    if error > worst[quaternions_only][0]:
                        worst[quaternions_only] = (error, f"{a} {fmt_a} -> {b} {fmt_b}")
    pairs = len(core.PRESETS) ** 2
    print(f"round trips: {count:,} rotations, {pairs} pairs of presets, {combinations} combinations of formats")
    print(f"  worst, any formats       {worst[False][0]:.2e} rad  ({worst[False][1]})")
    print(f"  worst, quaternions only  {worst[True][0]:.2e} rad  ({worst[True][1]})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--round-trips", type=int, default=10_000)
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
        ("request: /v1/change-frame + as many points", best(args.repeat, request("/v1/change-frame", with_points))),
    ]
    base_core, base_request = rows[0][1], rows[2][1]
    print(f"{args.n:,} quaternions, best of {args.repeat}")
    for name, seconds in rows:
        base = base_core if name.startswith("core") else base_request
        print(f"{name:<44} {seconds * 1000:9.1f} ms  {seconds / base:5.2f}x")
    round_trips(args.round_trips)


if __name__ == "__main__":
    main()
