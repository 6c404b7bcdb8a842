"""Benchmark: the kernels' vectorised arctangent, sine and cosine beside SLEEF's and glibc's, in one run.

The trigonometric kernels (slerp, angle <-> complex, Euler angles, rotation vectors) are bound by these functions,
not by memory (``bench_core.py``'s "Bound by arithmetic"). This measures how fast such a function can be at a
given accuracy, on this CPU:

* ``core``: the kernels' own (``rs_atan2``, ``rs_sincos``; AVX2, no fused multiply-add, within 1 ulp of glibc's);
* ``SLEEF u10`` and ``SLEEF u35``: SLEEF's AVX2 builds, with fused multiply-adds, bounded by 1.0 and 3.5 ulps
  (``Sleef_atan2d4_u10avx2``, ``Sleef_sincosd4_u35avx2``, ...);
* ``libmvec``: glibc's own AVX2 vector functions (``_ZGVdN4vv_atan2``, ``_ZGVdN4v_sin``, ``_ZGVdN4v_cos``;
  4 ulps), which numpy does not call;
* ``glibc``: numpy's ``arctan2``, ``sin`` and ``cos``, glibc's scalar functions one number at a time.

Speed: nanoseconds per number (sine and cosine count as one), one thread, over 4,096 numbers that stay in the
cache, best of 7 runs of 2,000 calls; ``core / it`` is the core's time over the implementation's (above 1,
it is faster). Accuracy: over 1,000,000 other arguments, the largest distance from glibc's
result in units in the last place, and the share of results equal to glibc's. Arguments: ``atan2(y, x)`` of
standard normal ``y`` and ``x``; sine and cosine of angles uniform in [-pi, pi], the kernels' range.

SLEEF and libmvec are called through a small C shim built at run time with ``cc``. It needs x86-64 with AVX2, a C
compiler and SLEEF's headers (Debian's ``libsleef-dev``, which ``make bench`` installs).

Run: ``.venv/bin/python benchmarks/bench_trig.py``
"""

from __future__ import annotations

import ctypes
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from core import _native

IN_CACHE = 4096
CALLS = 2000
RUNS = 7
ACCURACY = 1_000_000

# Each function over n numbers, 4 at a time (n a multiple of 4): the calls the libraries document.
SHIM = r"""
#include <immintrin.h>
#include <sleef.h>
#include <stdint.h>

__m256d _ZGVdN4vv_atan2(__m256d y, __m256d x);
__m256d _ZGVdN4v_sin(__m256d x);
__m256d _ZGVdN4v_cos(__m256d x);

#define ATAN2(NAME, CALL)                                                              \
    void NAME(const double *y, const double *x, double *o, int64_t n) {                \
        for (int64_t i = 0; i < n; i += 4)                                             \
            _mm256_storeu_pd(o + i, CALL(_mm256_loadu_pd(y + i), _mm256_loadu_pd(x + i))); \
    }
ATAN2(sleef_u10_atan2, Sleef_atan2d4_u10avx2)
ATAN2(sleef_u35_atan2, Sleef_atan2d4_u35avx2)
ATAN2(libmvec_atan2, _ZGVdN4vv_atan2)

#define SINCOS(NAME, CALL)                                                             \
    void NAME(const double *x, double *s, double *c, int64_t n) {                      \
        for (int64_t i = 0; i < n; i += 4) {                                           \
            Sleef___m256d_2 r = CALL(_mm256_loadu_pd(x + i));                          \
            _mm256_storeu_pd(s + i, r.x);                                              \
            _mm256_storeu_pd(c + i, r.y);                                              \
        }                                                                              \
    }
SINCOS(sleef_u10_sincos, Sleef_sincosd4_u10avx2)
SINCOS(sleef_u35_sincos, Sleef_sincosd4_u35avx2)

void libmvec_sincos(const double *x, double *s, double *c, int64_t n) {
    for (int64_t i = 0; i < n; i += 4) {
        __m256d a = _mm256_loadu_pd(x + i);
        _mm256_storeu_pd(s + i, _ZGVdN4v_sin(a));
        _mm256_storeu_pd(c + i, _ZGVdN4v_cos(a));
    }
}
"""


def build_shim(directory: str) -> ctypes.CDLL:
    """The shim, compiled for AVX2 and fused multiply-adds (as SLEEF's and libmvec's AVX2 builds are)."""
    compiler = shutil.which(os.environ.get("CC", "cc"))
    if compiler is None:
        sys.exit("bench_trig: needs a C compiler (cc), to build its shim to SLEEF and libmvec")
    source, library = Path(directory, "shim.c"), Path(directory, "shim.so")
    source.write_text(SHIM)
    command = [compiler, "-O2", "-mavx2", "-mfma", "-fPIC", "-shared", str(source), "-o", str(library)]
    built = subprocess.run([*command, "-lsleef", "-lmvec", "-lm"], capture_output=True, text=True)
    if built.returncode != 0:
        sys.exit(f"bench_trig: the shim did not build (SLEEF's headers: apt install libsleef-dev):\n{built.stderr}")
    shim = ctypes.CDLL(str(library))
    for name in ("sleef_u10", "sleef_u35", "libmvec"):
        getattr(shim, f"{name}_atan2").argtypes = [ctypes.c_void_p] * 3 + [ctypes.c_int64]
        getattr(shim, f"{name}_sincos").argtypes = [ctypes.c_void_p] * 3 + [ctypes.c_int64]
    return shim


def implementations(shim: ctypes.CDLL) -> dict[str, tuple[Callable[..., object], Callable[..., object]]]:
    """By name: (atan2(y, x, out), sincos(x, sine, cosine)), each over float64 arrays of one length."""

    def address(a: np.ndarray) -> int:
        return a.ctypes.data

    library = _native._LIBRARY
    assert library is not None

    def native(kernel: Callable[..., object]) -> Callable[..., object]:
        return lambda *arrays: kernel(*map(address, arrays), arrays[0].shape[0])

    def sincos_core(x: np.ndarray, s: np.ndarray, c: np.ndarray) -> None:
        library.rs_sincos(address(x), address(s), address(c), x.shape[0], 0)

    def sincos_glibc(x: np.ndarray, s: np.ndarray, c: np.ndarray) -> None:
        np.sin(x, out=s)
        np.cos(x, out=c)

    return {
        "core": (native(library.rs_atan2), sincos_core),
        "SLEEF u10": (native(shim.sleef_u10_atan2), native(shim.sleef_u10_sincos)),
        "SLEEF u35": (native(shim.sleef_u35_atan2), native(shim.sleef_u35_sincos)),
        "libmvec": (native(shim.libmvec_atan2), native(shim.libmvec_sincos)),
        "glibc": (lambda y, x, o: np.arctan2(y, x, out=o), sincos_glibc),
    }


def nanoseconds_per_number(call: Callable[[], object], n: int) -> float:
    best = np.inf
    for _ in range(RUNS):
        start = time.perf_counter()
        for _ in range(CALLS):
            call()
        best = min(best, time.perf_counter() - start)
    return best / CALLS / n * 1e9


def ulps(ours: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """The largest distance from ``reference`` in its ulps, and the share of equal results."""
    distance = np.abs(ours - reference) / np.spacing(np.abs(reference))
    return float(distance.max()), float(np.mean(ours == reference))


def has_avx2() -> bool:
    try:
        return " avx2 " in Path("/proc/cpuinfo").read_text().replace("\n", " ")
    except OSError:
        return False


def main() -> None:
    if platform.machine() != "x86_64" or not has_avx2():
        sys.exit("bench_trig: needs x86-64 with AVX2 (SLEEF's and libmvec's AVX2 builds)")
    if _native.KERNELS != "c":
        sys.exit(f"bench_trig: the core's kernels are {_native.KERNELS!r}, not 'c'")
    rng = np.random.default_rng(21)
    y, x = rng.normal(size=IN_CACHE), rng.normal(size=IN_CACHE)
    angles = rng.uniform(-np.pi, np.pi, IN_CACHE)
    big_y, big_x = rng.normal(size=ACCURACY), rng.normal(size=ACCURACY)
    big_angles = rng.uniform(-np.pi, np.pi, ACCURACY)
    reference_atan2, reference_sin, reference_cos = np.arctan2(big_y, big_x), np.sin(big_angles), np.cos(big_angles)
    with tempfile.TemporaryDirectory() as directory:
        functions = implementations(build_shim(directory))
        print(f"# Vectorised trigonometry, {platform.processor() or platform.machine()}, numpy {np.__version__}")
        print(f"one thread; speed over {IN_CACHE:,} numbers in cache (best of {RUNS} x {CALLS:,} calls), accuracy")
        print(f"against glibc over {ACCURACY:,} arguments\n")
        print("| function | implementation | ns per number | core / it | max ulps from glibc | equal to glibc |")
        print("|---|---|---:|---:|---:|---:|")
        out, sine, cosine = np.empty(IN_CACHE), np.empty(IN_CACHE), np.empty(IN_CACHE)
        big_out, big_sine, big_cosine = np.empty(ACCURACY), np.empty(ACCURACY), np.empty(ACCURACY)
        speeds: dict[tuple[str, str], float] = {}
        for name, (atan2, sincos) in functions.items():  # interleaved: each function's implementations in turn
            speeds["atan2", name] = nanoseconds_per_number(lambda a=atan2: a(y, x, out), IN_CACHE)
            speeds["sincos", name] = nanoseconds_per_number(lambda s=sincos: s(angles, sine, cosine), IN_CACHE)
        for function in ("atan2", "sincos"):
            for name, (atan2, sincos) in functions.items():
                if function == "atan2":
                    atan2(big_y, big_x, big_out)
                    worst, equal = ulps(big_out, reference_atan2)
                else:
                    sincos(big_angles, big_sine, big_cosine)
                    worst_sin, equal_sin = ulps(big_sine, reference_sin)
                    worst_cos, equal_cos = ulps(big_cosine, reference_cos)
                    worst, equal = max(worst_sin, worst_cos), (equal_sin + equal_cos) / 2
                speed = speeds[function, name]
                label = "sin and cos" if function == "sincos" else "atan2"
                print(
                    f"| {label} | {name} | {speed:.2f} | {speeds[function, 'core'] / speed:.2f}x | {worst:.2f} "
                    f"| {equal:.1%} |"
                )


if __name__ == "__main__":
    main()
