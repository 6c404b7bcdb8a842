"""Benchmark: 1,000,000 samples between two keys, ours against scipy, in the same run.

Times one call of each interpolator (sample-time validation and evaluation;
both are built beforehand), best of several repeats, and prints a Markdown
table with the ratio to scipy's ``Slerp`` and the largest angle between our
samples and scipy's slerp samples. ``spline`` against ``RotationSpline`` (two
keys) is an extra row.

Run once, with OpenBLAS left to pick its own kernel (see the environment notes):

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE python benchmarks/bench_interpolate.py
"""

from __future__ import annotations

import os
import platform
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np
import scipy
from scipy.spatial.transform import Rotation, RotationSpline, Slerp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from core._quaternion import quaternion_distance, random_quaternions
from core.interpolate import make_interpolator

SAMPLES = 1_000_000
REPEATS = 7


def best_of(function) -> float:
    best = np.inf
    for _ in range(REPEATS):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    keys = random_quaternions(2, 7)
    keys[1] *= np.sign(keys[0] @ keys[1])  # the same rotations whatever the path
    times = np.array([0.0, 1.0])
    t = np.linspace(0.0, 1.0, SAMPLES)
    rotations = Rotation.from_quat(keys, scalar_first=True)
    scipy_slerp = Slerp(times, rotations)
    scipy_spline = RotationSpline(times, rotations)
    reference = scipy_slerp(t).as_quat(scalar_first=True)

    rows = [("scipy Slerp", best_of(lambda: scipy_slerp(t)), 0.0)]
    for method in ("slerp", "nlerp", "nlerp_blow", "spline"):
        interpolator = make_interpolator(method, times, keys, dimension=3)
        deviation = float(quaternion_distance(interpolator(t), reference).max())
        rows.append((f"ours {method}", best_of(partial(interpolator, t)), deviation))
    rows.append(
        (
            "scipy RotationSpline",
            best_of(lambda: scipy_spline(t)),
            float(quaternion_distance(scipy_spline(t).as_quat(scalar_first=True), reference).max()),
        )
    )

    try:
        from threadpoolctl import threadpool_info

        blas = ", ".join(
            f"{p.get('internal_api')} {p.get('version')} {p.get('architecture')}"
            for p in threadpool_info()
            if p.get("user_api") == "blas"
        )
    except ImportError:
        blas = "threadpoolctl not installed"
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
        f"{os.cpu_count()} cores, BLAS: {blas}, OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', 'unset')}"
    )
    print(
        f"{SAMPLES:,} samples between two keys {np.rad2deg(quaternion_distance(keys[:1], keys[1:])[0]):.1f} deg "
        f"apart, best of {REPEATS}"
    )
    print()
    print("| interpolator | time (s) | scipy Slerp / this | max angle to scipy slerp (rad) |")
    print("|---|---:|---:|---:|")
    base = rows[0][1]
    for name, seconds, deviation in rows:
        print(f"| {name} | {seconds:.3f} | {base / seconds:.1f}x | {deviation:.1e} |")


if __name__ == "__main__":
    main()
