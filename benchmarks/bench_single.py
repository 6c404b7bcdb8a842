"""One rotation through the service's single-request path, in process: parse, validate, compute, serialize.

Each row is one ``/v1/convert`` body with one rotation, run through ``service.pipeline.parse`` and
``service.pipeline.run`` (what the gateway does for a small body, minus the socket), beside the core's own
``core.convert`` of the same rotation and scipy's ``from_*`` + ``as_*``. Best of ``--repeat`` rounds of
``--number`` calls each, interleaved so that load hits all alike.

Run: ``.venv/bin/python benchmarks/bench_single.py [--number 2000] [--repeat 7]``. To see what a change gives,
run it with ``PYTHONPATH`` set to a clone at the commit before, then at the new one.
"""

from __future__ import annotations

import argparse
import gc
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import orjson
from scipy.spatial.transform import Rotation

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.append(str(ROOT))

import core
from service import pipeline
from service.routes import v1  # noqa: F401  (registers the operations)
from service.settings import Settings

Q = [0.9, 0.1, 0.3, 0.3]
R = Rotation.from_quat(Q, scalar_first=True)
ZYX = {"sequence": "ZYX", "frame": "intrinsic", "unit": "deg"}
#: (name, request body, core.convert arguments, scipy's conversion)
CASES: list[tuple[str, dict[str, Any], tuple[Any, ...], Callable[[], object]]] = [
    (
        "quaternion -> euler ZYX deg",
        {"rotation": {"format": "quaternion", "quaternion": Q}, "to": {"format": "euler", **ZYX}},
        ("quaternion", {"quaternion": Q}, "euler", {}, ZYX),
        lambda: Rotation.from_quat(Q, scalar_first=True).as_euler("ZYX", degrees=True),
    ),
    (
        "euler ZYX deg -> quaternion",
        {"rotation": {"format": "euler", "angles": [30.0, 20.0, 10.0], **ZYX}, "to": {"format": "quaternion"}},
        ("euler", {"angles": [30.0, 20.0, 10.0]}, "quaternion", ZYX, {}),
        lambda: Rotation.from_euler("ZYX", [30.0, 20.0, 10.0], degrees=True).as_quat(scalar_first=True),
    ),
    (
        "matrix -> quaternion",
        {"rotation": {"format": "matrix", "matrix": R.as_matrix().tolist()}, "to": {"format": "quaternion"}},
        ("matrix", {"matrix": R.as_matrix().tolist()}, "quaternion", {}, {}),
        lambda: Rotation.from_matrix(R.as_matrix().tolist()).as_quat(scalar_first=True),
    ),
    (
        "quaternion -> matrix",
        {"rotation": {"format": "quaternion", "quaternion": Q}, "to": {"format": "matrix"}},
        ("quaternion", {"quaternion": Q}, "matrix", {}, {}),
        lambda: Rotation.from_quat(Q, scalar_first=True).as_matrix(),
    ),
    (
        "rotation_vector -> quaternion",
        {"rotation": {"format": "rotation_vector", "rotation_vector": [0.1, 0.2, 0.3]}, "to": {"format": "quaternion"}},
        ("rotation_vector", {"rotation_vector": [0.1, 0.2, 0.3]}, "quaternion", {}, {}),
        lambda: Rotation.from_rotvec([0.1, 0.2, 0.3]).as_quat(scalar_first=True),
    ),
    (
        "quaternion -> axis_angle",
        {"rotation": {"format": "quaternion", "quaternion": Q}, "to": {"format": "axis_angle"}},
        ("quaternion", {"quaternion": Q}, "axis_angle", {}, {}),
        lambda: Rotation.from_quat(Q, scalar_first=True).as_rotvec(),
    ),
    (
        "mrp -> quaternion",
        {"rotation": {"format": "mrp", "mrp": [0.1, 0.2, 0.3]}, "to": {"format": "quaternion"}},
        ("mrp", {"mrp": [0.1, 0.2, 0.3]}, "quaternion", {}, {}),
        lambda: Rotation.from_mrp([0.1, 0.2, 0.3]).as_quat(scalar_first=True),
    ),
]


def per_call(fn: Callable[[], object], number: int) -> float:
    start = time.perf_counter()
    for _ in range(number):
        fn()
    return (time.perf_counter() - start) / number


def best(fns: list[Callable[[], object]], number: int, repeat: int) -> list[float]:
    for fn in fns:
        fn()
    times = [float("inf")] * len(fns)
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            gc.disable()
            try:
                times[k] = min(times[k], per_call(fn, number))
            finally:
                gc.enable()
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--number", type=int, default=2000)
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    settings = Settings()
    op = pipeline.OPERATIONS["/v1/convert"]
    print(f"core kernels: {core.KERNELS}; numpy {np.__version__}; best of {args.repeat} x {args.number} calls")
    print(f"{'conversion':32s} {'request path':>13s} {'core.convert':>13s} {'scipy':>9s}")
    for name, body, (fmt, values, to, conventions, to_conventions), scipy_call in CASES:
        raw = orjson.dumps(body)

        def request(raw: bytes = raw) -> object:
            parsed = pipeline.parse(op, raw, settings)
            assert isinstance(parsed, pipeline.Parsed)
            reply = pipeline.run(op, parsed, settings)
            assert reply.status == 200, reply.body
            return reply

        def convert(fmt: str = fmt, values: Any = values, to: str = to, c: Any = conventions, t: Any = to_conventions):
            return core.convert(fmt, values, to, conventions=c, to_conventions=t)

        path, ours, theirs = best([request, convert, scipy_call], args.number, args.repeat)
        print(f"{name:32s} {path * 1e6:10.1f} us {ours * 1e6:10.1f} us {theirs * 1e6:6.1f} us")


if __name__ == "__main__":
    main()
