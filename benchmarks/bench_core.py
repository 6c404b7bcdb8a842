"""Core benchmark: our conversions and operations against scipy 1.17 ``Rotation``, in one run.

For N = 1, 1,000 and 1,000,000 seeded random rotations it times, best of k with
ours and scipy interleaved (ours, scipy, ours, scipy, ...):

* ``from <format>``: ``core.decode(format, ...)`` (validation included) against
  ``Rotation.from_*``; ``as <format>``: ``core.encode(hub, 3, format)`` against
  ``Rotation.as_*`` (quaternions canonical on both sides);
* ``<format> -> quaternion`` and ``quaternion -> <format>``: one whole
  conversion through ``core.convert``, against scipy's ``from_*`` + ``as_*``
  (the N = 1 target);
* Euler angles for all 24 conventions (12 sequences x intrinsic/extrinsic),
  summarised as the worst and the median ratio, with the full list at the
  largest N;
* compose, inverse and apply (1 with N, N with N);
* the raw module functions (no codec), where they differ; those from quaternions
  and from matrices validate their input as the public path does.

``ratio`` is scipy's time over ours: above 1 we are faster. At the largest N it
also measures the memory-bandwidth floor (a plain ``np.copyto`` and a fresh
72 MB write, the size of 1M matrices) and the peak traced memory of each
1M conversion against the bytes of its input plus output (numpy reports its
allocations to ``tracemalloc``).

Then, at the largest N, the peers table: the core on its C kernels and on its numpy
reference (``core (numpy)``, as ROTATION_KERNELS=numpy) against scipy, numpy-quaternion
and quaternionic where they have the operation (nlerp and the 2D rotations: none), and
each operation's floor, a copy of the bytes it reads and writes into a fresh array.

Run: ``.venv/bin/python benchmarks/bench_core.py [--sizes 1,1000,1000000] [--repeat 5] [--only TEXT]
[--peers TEXT]`` (``--only`` filters the per-format rows, ``--peers`` the peers table).
It takes a few minutes, most of them in scipy's 1M ``from_euler``.
"""

from __future__ import annotations

import argparse
import gc
import os
import platform
import statistics
import sys
import time
import tracemalloc
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np
import scipy
from scipy.spatial.transform import Rotation, Slerp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import core
from core import _axis_angle, _euler, _matrix, _native, _quaternion
from core.interpolate import _base

EULER = [(seq, frame) for seq in core.SEQUENCES for frame in core.FRAMES]


def scipy_sequence(seq: str, frame: str) -> str:
    """scipy spells intrinsic with upper case and extrinsic with lower case."""
    return seq.upper() if frame == "intrinsic" else seq.lower()


@dataclass
class Row:
    name: str
    ours: Callable[[], object]
    scipy: Callable[[], object]
    raw: Callable[[], object] | None = None
    group: str = ""


def inner_count(n: int) -> int:
    return 300 if n == 1 else 30 if n <= 1000 else 1


def time_call(fn: Callable[[], object], number: int) -> float:
    """Seconds per call of ``fn`` over ``number`` calls."""
    start = time.perf_counter()
    for _ in range(number):
        fn()
    return (time.perf_counter() - start) / number


def best_of(row: Row, n: int, repeat: int) -> tuple[float, float, float | None]:
    """Best times of ours, scipy and raw, interleaved so that load hits all alike."""
    number = inner_count(n)
    fns = [row.ours, row.scipy] + ([row.raw] if row.raw else [])
    for fn in fns:  # warm up (and fault in the allocator's pages)
        fn()
    best = [float("inf")] * len(fns)
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            gc.disable()
            try:
                best[k] = min(best[k], time_call(fn, number))
            finally:
                gc.enable()
    return best[0], best[1], best[2] if row.raw else None


def build_rows(n: int, seed: int = 0) -> list[Row]:
    """Every row at size ``n``: conversions, then operations, then the 24 Euler conventions."""
    q = core.random(n, 3, seed=seed)
    r = Rotation.from_quat(q, scalar_first=True)
    return conversion_rows(q, r) + operation_rows(q, r, n, seed) + euler_rows(q, r)


def conversion_rows(q: np.ndarray, r: Rotation) -> list[Row]:
    """from / as each format but Euler angles, and the whole conversions through the quaternion."""
    q_xyzw = r.as_quat()
    matrix = r.as_matrix()
    rotvec = r.as_rotvec()
    mrp = r.as_mrp()
    return [
        Row(
            "from quaternion (wxyz)",
            lambda: core.decode("quaternion", {"quaternion": q}),
            lambda: Rotation.from_quat(q, scalar_first=True),
            lambda: _quaternion.quaternion_from_components(q),
            "from",
        ),
        Row(
            "from quaternion (xyzw)",
            lambda: core.decode("quaternion", {"quaternion": q_xyzw}, {"order": "xyzw"}),
            lambda: Rotation.from_quat(q_xyzw),
            None,
            "from",
        ),
        Row(
            "as quaternion (wxyz)",
            lambda: core.encode(q, 3, "quaternion"),
            lambda: r.as_quat(canonical=True, scalar_first=True),
            lambda: _quaternion.components_from_quaternion(q),
            "as",
        ),
        Row(
            "from matrix",
            lambda: core.decode("matrix", {"matrix": matrix}),
            lambda: Rotation.from_matrix(matrix),
            lambda: _matrix.quaternion_from_matrix(matrix),
            "from",
        ),
        Row(
            "as matrix",
            lambda: core.encode(q, 3, "matrix"),
            lambda: r.as_matrix(),
            lambda: _quaternion.matrix_from_quaternion(q),
            "as",
        ),
        Row(
            "from rotation_vector",
            lambda: core.decode("rotation_vector", {"rotation_vector": rotvec}),
            lambda: Rotation.from_rotvec(rotvec),
            lambda: _axis_angle.quaternion_from_rotation_vector(rotvec),
            "from",
        ),
        Row(
            "as rotation_vector",
            lambda: core.encode(q, 3, "rotation_vector"),
            lambda: r.as_rotvec(),
            lambda: _axis_angle.rotation_vector_from_quaternion(q),
            "as",
        ),
        Row(
            "from mrp",
            lambda: core.decode("mrp", {"mrp": mrp}),
            lambda: Rotation.from_mrp(mrp),
            lambda: _axis_angle.quaternion_from_mrp(mrp),
            "from",
        ),
        Row(
            "as mrp",
            lambda: core.encode(q, 3, "mrp"),
            lambda: r.as_mrp(),
            lambda: _axis_angle.mrp_from_quaternion(q),
            "as",
        ),
        Row(
            "matrix -> quaternion",
            lambda: core.convert("matrix", {"matrix": matrix}, "quaternion"),
            lambda: Rotation.from_matrix(matrix).as_quat(canonical=True, scalar_first=True),
            None,
            "convert",
        ),
        Row(
            "quaternion -> matrix",
            lambda: core.convert("quaternion", {"quaternion": q}, "matrix"),
            lambda: Rotation.from_quat(q, scalar_first=True).as_matrix(),
            None,
            "convert",
        ),
        Row(
            "rotation_vector -> quaternion",
            lambda: core.convert("rotation_vector", {"rotation_vector": rotvec}, "quaternion"),
            lambda: Rotation.from_rotvec(rotvec).as_quat(canonical=True, scalar_first=True),
            None,
            "convert",
        ),
        Row(
            "quaternion -> rotation_vector",
            lambda: core.convert("quaternion", {"quaternion": q}, "rotation_vector"),
            lambda: Rotation.from_quat(q, scalar_first=True).as_rotvec(),
            None,
            "convert",
        ),
        Row(
            "mrp -> quaternion",
            lambda: core.convert("mrp", {"mrp": mrp}, "quaternion"),
            lambda: Rotation.from_mrp(mrp).as_quat(canonical=True, scalar_first=True),
            None,
            "convert",
        ),
        Row(
            "quaternion -> mrp",
            lambda: core.convert("quaternion", {"quaternion": q}, "mrp"),
            lambda: Rotation.from_quat(q, scalar_first=True).as_mrp(),
            None,
            "convert",
        ),
    ]


def operation_rows(q: np.ndarray, r: Rotation, n: int, seed: int) -> list[Row]:
    """compose, inverse and apply, with one or N rotations and vectors."""
    rng = np.random.default_rng(seed)
    other = Rotation.from_quat(core.random(n, 3, seed=seed + 1), scalar_first=True)
    q_other = other.as_quat(scalar_first=True)
    vectors = rng.standard_normal((n, 3))
    vector = rng.standard_normal((1, 3))
    r0, q0 = r[:1], q[:1]
    return [
        Row(
            "compose (N with N)",
            lambda: core.compose([q, q_other], 3),
            lambda: other * r,
            lambda: _quaternion.quaternion_multiply(q_other, q),
            "op",
        ),
        Row("compose (1 with N)", lambda: core.compose([q0, q_other], 3), lambda: other * r0, None, "op"),
        Row("inverse", lambda: core.inverse(q, 3), lambda: r.inv(), None, "op"),
        Row("apply (N with N)", lambda: core.apply(q, vectors, 3), lambda: r.apply(vectors), None, "op"),
        Row("apply (1 with N)", lambda: core.apply(q0, vectors, 3), lambda: r0.apply(vectors), None, "op"),
        Row("apply (N with 1)", lambda: core.apply(q, vector, 3), lambda: r.apply(vector[0]), None, "op"),
    ]


def euler_rows(q: np.ndarray, r: Rotation) -> list[Row]:
    """from, as and both whole conversions for each of the 24 Euler conventions."""
    rows = []
    for seq, frame in EULER:
        conv = {"sequence": seq, "frame": frame}
        s = scipy_sequence(seq, frame)
        angles = r.as_euler(s)
        rows.append(
            Row(
                f"from euler {s}",
                (lambda a=angles, c=conv: core.decode("euler", {"angles": a}, c)),
                (lambda a=angles, s=s: Rotation.from_euler(s, a)),
                (lambda a=angles, c=conv: _euler.quaternion_from_euler(a, c["sequence"], c["frame"])),
                "euler-from",
            )
        )
        rows.append(
            Row(
                f"as euler {s}",
                (lambda c=conv: core.encode(q, 3, "euler", c)),
                (lambda s=s: r.as_euler(s)),
                (lambda c=conv: _euler.euler_from_quaternion(q, c["sequence"], c["frame"])),
                "euler-as",
            )
        )
        rows.append(
            Row(
                f"euler {s} -> quaternion",
                (lambda a=angles, c=conv: core.convert("euler", {"angles": a}, "quaternion", conventions=c)),
                (lambda a=angles, s=s: Rotation.from_euler(s, a).as_quat(canonical=True, scalar_first=True)),
                None,
                "euler-convert-from",
            )
        )
        rows.append(
            Row(
                f"quaternion -> euler {s}",
                (lambda c=conv: core.convert("quaternion", {"quaternion": q}, "euler", to_conventions=c)),
                (lambda s=s: Rotation.from_quat(q, scalar_first=True).as_euler(s)),
                None,
                "euler-convert-to",
            )
        )
    return rows


def fmt_time(seconds: float) -> str:
    if seconds < 1e-3:
        return f"{seconds * 1e6:8.1f} us"
    return f"{seconds * 1e3:8.2f} ms"


def environment() -> None:
    print("# Environment")
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
        f"{platform.machine()}, {os.cpu_count()} cpus"
    )
    for var in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):
        print(f"{var}={os.environ.get(var, '(unset)')}")
    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        blas = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
        print(f"BLAS (numpy build): {blas.get('name')} {blas.get('version')} (install threadpoolctl for the kernel)")
    else:
        for info in threadpool_info():
            print(
                f"BLAS: {info.get('internal_api')} {info.get('version')} kernel={info.get('architecture')} "
                f"threads={info.get('num_threads')} ({Path(info.get('filepath', '')).name})"
            )
    print()


def print_table(title: str, results: list[tuple[Row, float, float, float | None]]) -> None:
    print(f"## {title}")
    print(f"{'operation':34s} {'ours':>11s} {'raw':>11s} {'scipy':>11s} {'ratio':>7s}")
    for row, ours, theirs, raw in results:
        raw_text = fmt_time(raw) if raw is not None else " " * 11
        print(f"{row.name:34s} {fmt_time(ours)} {raw_text} {fmt_time(theirs)} {theirs / ours:7.2f}")
    print()


def euler_summary(results: list[tuple[Row, float, float, float | None]]) -> None:
    print(f"{'euler (24 conventions)':34s} {'worst':>7s} {'(which)':>22s} {'median':>7s} {'best':>7s}")
    for group in ("euler-from", "euler-as", "euler-convert-from", "euler-convert-to"):
        ratios = [(theirs / ours, row.name) for row, ours, theirs, _ in results if row.group == group]
        if not ratios:
            continue
        worst = min(ratios)
        print(
            f"{group:34s} {worst[0]:7.2f} {worst[1]:>22s} {statistics.median(r for r, _ in ratios):7.2f} "
            f"{max(ratios)[0]:7.2f}"
        )
    print()


def best_seconds(fn: Callable[[], object], repeat: int) -> float:
    fn()
    return min(time_call(fn, 1) for _ in range(repeat))


def floors(n: int, repeat: int, results) -> None:
    """Memory-bandwidth floor of quaternion -> matrix, and of every path at size n."""
    print(f"## Memory-bandwidth floor, N = {n:,}")
    src = np.ones((n, 9))
    dst = np.empty((n, 9))
    dst.fill(0.0)
    copy = best_seconds(lambda: np.copyto(dst, src), repeat)
    fresh = best_seconds(lambda: np.empty((n, 9)).fill(0.0), repeat)
    megabytes = src.nbytes / 1e6
    print(
        f"np.copyto of {megabytes:.0f} MB into a touched buffer: {fmt_time(copy)} "
        f"({2 * src.nbytes / copy / 1e9:.1f} GB/s read+write)"
    )
    print(
        f"write of {megabytes:.0f} MB into a fresh array:         {fmt_time(fresh)} "
        f"({src.nbytes / fresh / 1e9:.1f} GB/s)"
    )
    by_name = {row.name: (ours, raw) for row, ours, _, raw in results}
    for name in ("as matrix", "quaternion -> matrix"):
        if name in by_name:
            ours, raw = by_name[name]
            text = f"{name}: ours {fmt_time(ours)} = {ours / fresh:.1f}x the fresh-write floor"
            if raw is not None:
                text += f", raw {fmt_time(raw)} = {raw / fresh:.1f}x"
            print(text)
    print()


def _anchor_operations(n: int) -> list[tuple[str, dict[str, Callable[[], object]], int]]:
    """Each operation of the peers table: its callables by library, and the bytes it reads plus writes."""
    import quaternion as npq  # numpy-quaternion (C ufuncs); benchmark-only
    import quaternionic  # numba; benchmark-only

    rng = np.random.default_rng(11)
    p, q = core.random(n, 3, 1), core.random(n, 3, 2)
    m = core.matrix_from_quaternion(q)
    v = rng.normal(size=(n, 3))
    t = np.linspace(0.0, 1.0, n)
    keys = np.stack([p[0], q[0]])
    sp, sq = Rotation.from_quat(p[:, [1, 2, 3, 0]]), Rotation.from_quat(q[:, [1, 2, 3, 0]])
    nq_p, nq_q = npq.from_float_array(p), npq.from_float_array(q)
    qc_p, qc_q = quaternionic.array(p), quaternionic.array(q)
    nq_v = npq.from_vector_part(v)
    qc_v = quaternionic.array.from_vector_part(v)
    slerp = core.make_interpolator("slerp", np.array([0.0, 1.0]), keys, dimension=3)
    scipy_slerp = Slerp([0.0, 1.0], Rotation.from_quat(keys[:, [1, 2, 3, 0]]))
    return [
        (
            "quaternion -> matrix",
            {
                "core": lambda: core.matrix_from_quaternion(q),
                "scipy": lambda: sq.as_matrix(),
                "numpy-quaternion": lambda: npq.as_rotation_matrix(nq_q),
                "quaternionic": lambda: qc_q.to_rotation_matrix,
            },
            n * (32 + 72),
        ),
        (
            "matrix -> quaternion",
            {
                "core": lambda: core.quaternion_from_matrix(m),
                "scipy": lambda: Rotation.from_matrix(m),
                "numpy-quaternion": lambda: npq.from_rotation_matrix(m),
                # quaternionic's from_rotation_matrix runs a Python loop of eig calls: minutes at this N
            },
            n * (72 + 32),
        ),
        (
            "compose N with N",
            {
                "core": lambda: core.compose([q, p], 3),
                "scipy": lambda: sp * sq,
                "numpy-quaternion": lambda: nq_p * nq_q,
                "quaternionic": lambda: qc_p * qc_q,
            },
            n * (32 + 32 + 32),
        ),
        (
            "apply N with N",
            {
                "core": lambda: core.apply(q, v, 3),
                "scipy": lambda: sq.apply(v),
                "numpy-quaternion": lambda: npq.as_vector_part(nq_q * nq_v * nq_q.conj()),
                "quaternionic": lambda: (qc_q * qc_v * qc_q.conj()).vector,  # its rotate() is all pairs
            },
            n * (32 + 24 + 24),
        ),
        (
            "slerp at N times",
            {
                "core": lambda: slerp(t),
                "scipy": lambda: scipy_slerp(t),
                "numpy-quaternion": lambda: npq.slerp(nq_p[0], nq_q[0], 0.0, 1.0, t),
                "quaternionic": lambda: quaternionic.slerp(qc_p[0], qc_q[0], t),
            },
            n * (8 + 32),
        ),
        (
            "inverse",
            {
                "core": lambda: core.inverse(q, 3),
                "scipy": lambda: sq.inv(),
                "numpy-quaternion": lambda: nq_q.conj(),
                "quaternionic": lambda: qc_q.conj(),
            },
            n * (32 + 32),
        ),
        *_unshared_operations(n, keys, t),
    ]


def _unshared_operations(
    n: int, keys: np.ndarray, t: np.ndarray
) -> list[tuple[str, dict[str, Callable[[], object]], int]]:
    """The operations no peer has (nlerp, the 2D rotations): the core alone, against its numpy reference and the
    floor."""
    a, b = core.random(n, 2, 3), core.random(n, 2, 4)
    points = np.random.default_rng(12).normal(size=(n, 2))
    angles = core.angle_from_complex(a)
    spinors = core.spinor_from_complex(a)
    matrices = core.matrix_2d_from_complex(a)
    times = np.array([0.0, 1.0])
    nlerp = core.make_interpolator("nlerp", times, keys, dimension=3)
    nlerp_blow = core.make_interpolator("nlerp_blow", times, keys, dimension=3)
    euler = np.random.default_rng(13).uniform(-np.pi, np.pi, size=(n, 3))
    rotvec = np.random.default_rng(14).normal(size=(n, 3))
    quaternions = core.random(n, 3, 16)
    keyframe_times = np.linspace(0.0, 1.0, 50)
    shuffled = np.random.default_rng(15).permutation(t)
    return [
        ("nlerp at N times", {"core": lambda: nlerp(t)}, n * (8 + 32)),
        ("nlerp_blow at N times", {"core": lambda: nlerp_blow(t)}, n * (8 + 32)),
        ("compose 2D N with N", {"core": lambda: core.compose([a, b], 2)}, n * (16 + 16 + 16)),
        ("inverse 2D", {"core": lambda: core.inverse(a, 2)}, n * (16 + 16)),
        ("apply 2D N with N", {"core": lambda: core.apply(a, points, 2)}, n * (16 + 16 + 16)),
        ("complex -> matrix 2D", {"core": lambda: core.matrix_2d_from_complex(a)}, n * (16 + 32)),
        ("matrix 2D -> complex", {"core": lambda: core.complex_from_matrix_2d(matrices)}, n * (32 + 16)),
        ("complex -> spinor", {"core": lambda: core.spinor_from_complex(a)}, n * (16 + 16)),
        ("spinor -> complex", {"core": lambda: core.complex_from_spinor(spinors)}, n * (16 + 16)),
        ("angle -> complex", {"core": lambda: core.complex_from_angle(angles)}, n * (8 + 16)),
        ("complex -> angle", {"core": lambda: core.angle_from_complex(a)}, n * (16 + 8)),
        # the raw decoders, with no validation around them (peers' rows above include their own)
        (
            "euler ZYX -> quaternion, raw",
            {"core": lambda: _euler.quaternion_of_spec(euler, "ZYX", "intrinsic")},
            n * (24 + 32),
        ),
        (
            "rotvec -> quaternion, raw",
            {"core": lambda: _axis_angle.quaternion_from_rotation_vector(rotvec, with_angle=True)},
            n * (24 + 32 + 8),
        ),
        # and the encoders: three arctangents a row for Euler angles (and the lock flags), one for rotation vectors
        (
            "quaternion -> euler ZYX, raw",
            {"core": lambda: _euler.euler_of_spec(quaternions, "ZYX", "intrinsic")},
            n * (32 + 24 + 1),
        ),
        (
            "quaternion -> rotvec, raw",
            {"core": lambda: _axis_angle.rotation_vector_from_quaternion(quaternions)},
            n * (32 + 24),
        ),
        # ordered samples (the usual request) mostly take the segment of the run before; shuffled, each is searched
        ("segments among 50 keyframes", {"core": lambda: _base._locate(keyframe_times, t)}, n * (8 + 8 + 8)),
        ("segments, shuffled samples", {"core": lambda: _base._locate(keyframe_times, shuffled)}, n * (8 + 8 + 8)),
    ]


def _on_the_reference(call: Callable[[], object]) -> Callable[[], object]:
    """``call`` with the core on its numpy kernels (as ROTATION_KERNELS=numpy), the reference of the C ones."""

    def run() -> object:
        backend, _native.KERNELS = _native.KERNELS, "numpy"
        try:
            return call()
        finally:
            _native.KERNELS = backend

    return run


#: The rows bound by their trigonometry: the vectorised function each kernel calls, and how many numbers a row
#: gives it. The kernels cannot be faster than that function alone, however near the memory floor.
_ARITHMETIC = {
    "slerp at N times": ("sin_cos", 1),
    "angle -> complex": ("sin_cos", 1),
    "complex -> angle": ("atan2", 1),
    "euler ZYX -> quaternion, raw": ("sin_cos", 3),
    "rotvec -> quaternion, raw": ("sin_cos", 1),
    "quaternion -> euler ZYX, raw": ("atan2", 3),
    "quaternion -> rotvec, raw": ("atan2", 1),
}


def _arithmetic(name: str, n: int) -> Callable[[], object]:
    """The vectorised sine and cosine, or arctangent, alone over as many numbers as row ``name`` gives it, from
    arguments in the kernels' range, into fresh outputs as the kernels write theirs."""
    function, per_row = _ARITHMETIC[name]
    rng = np.random.default_rng(17)
    if function == "sin_cos":
        x = rng.uniform(-np.pi, np.pi, n * per_row)
        return lambda: _native.sin_cos(x)
    y, x = rng.normal(size=n * per_row), rng.normal(size=n * per_row)
    return lambda: _native.atan2(y, x)


def anchors(n: int, repeat: int, only: str = "") -> None:
    """The core against scipy, numpy-quaternion and quaternionic, and each operation's memory floor.

    The floor is a copy that moves the operation's bytes (what it reads plus what it writes) into a fresh array,
    as each kernel writes a fresh output. ``core (numpy)`` is the core on its numpy reference kernels (the
    fallback); ``only`` keeps the operations whose name contains it.
    """
    threads = _native.KERNEL_THREADS
    print(f"## Against the C-backed peers, N = {n:,} (best of {repeat}; ms)")
    print(f"kernels: {core.KERNELS}, {threads} threads (ROTATION_KERNEL_THREADS); 'core, 1' is the same on one")
    libraries = ("core", "core, 1", "core (numpy)", "scipy", "numpy-quaternion", "quaternionic")
    print(
        f"{'operation':<22}" + "".join(f"{name:>17}" for name in libraries) + f"{'floor':>8}"
        f"{'core vs fastest other':>23}{'core, 1 vs it':>15}{'core / floor':>14}{'core, 1 / floor':>17}"
    )
    bound: dict[str, tuple[float, ...]] = {}
    for name, calls, moved in _anchor_operations(n):
        if only not in name:
            continue
        if core.KERNELS == "c":
            calls = {**calls, "core (numpy)": _on_the_reference(calls["core"])}
        times = {library: best_seconds(call, repeat) for library, call in calls.items()}
        _native.KERNEL_THREADS = 1  # the same kernels on one thread, as the peers run
        try:
            times["core, 1"] = best_seconds(calls["core"], repeat)
        finally:
            _native.KERNEL_THREADS = threads
        source = np.ones(moved // 16)
        floor = best_seconds(lambda: np.copyto(np.empty_like(source), source), repeat)  # noqa: B023
        others = [seconds for library, seconds in times.items() if not library.startswith("core")]
        versus = (
            f"{min(others) / times['core']:22.2f}x{min(others) / times['core, 1']:14.2f}x" if others else f"{'-':>38}"
        )
        cells = "".join(f"{times[lib] * 1e3:17.1f}" if lib in times else f"{'-':>17}" for lib in libraries)
        floors = f"{times['core'] / floor:13.1f}x{times['core, 1'] / floor:16.1f}x"
        print(f"{name:<22}{cells}{floor * 1e3:8.1f}{versus}{floors}", flush=True)
        if name in _ARITHMETIC and core.KERNELS == "c":
            bound[name] = (times["core"], times["core, 1"], floor, *_time_arithmetic(name, n, repeat, threads))
    print()
    if bound:
        print("## Bound by arithmetic: each trigonometric kernel against its sines and cosines, or arctangents,")
        print("alone over as many numbers (the vectorised ones it calls, into fresh outputs); ms")
        print(
            f"{'operation':<30}{'function':>14}{'core':>8}{'alone':>8}{'core, 1':>9}{'alone, 1':>10}"
            f"{'core / alone':>14}{'core, 1 / alone, 1':>20}{'alone / floor':>15}"
        )
        for name, (ours, ours_1, floor, alone, alone_1) in bound.items():
            function, per_row = _ARITHMETIC[name]
            label = f"{function} x{per_row}"
            print(
                f"{name:<30}{label:>14}{ours * 1e3:8.1f}{alone * 1e3:8.1f}{ours_1 * 1e3:9.1f}{alone_1 * 1e3:10.1f}"
                f"{ours / alone:13.2f}x{ours_1 / alone_1:19.2f}x{alone / floor:14.1f}x"
            )
        print()


def _time_arithmetic(name: str, n: int, repeat: int, threads: int) -> tuple[float, float]:
    """Best times of row ``name``'s trigonometry alone, on the kernels' threads and on one."""
    call = _arithmetic(name, n)
    alone = best_seconds(call, repeat)
    _native.KERNEL_THREADS = 1
    try:
        return alone, best_seconds(call, repeat)
    finally:
        _native.KERNEL_THREADS = threads


def memory(n: int) -> None:
    """Peak traced allocation of each 1M conversion, against input + output bytes."""
    print(f"## Peak extra memory, N = {n:,} (tracemalloc peak during the call / (input + output bytes))")
    q = core.random(n, 3, seed=0)
    r = Rotation.from_quat(q, scalar_first=True)
    inputs = {
        "quaternion": ({"quaternion": q}, {}),
        "matrix": ({"matrix": r.as_matrix()}, {}),
        "rotation_vector": ({"rotation_vector": r.as_rotvec()}, {}),
        "mrp": ({"mrp": r.as_mrp()}, {}),
        "axis_angle": (
            {
                "axis": r.as_rotvec() / np.linalg.norm(r.as_rotvec(), axis=1)[:, None],
                "angle": np.linalg.norm(r.as_rotvec(), axis=1),
            },
            {},
        ),
        "euler": ({"angles": r.as_euler("ZYX")}, {"sequence": "ZYX", "frame": "intrinsic"}),
    }
    worst = 0.0
    print(f"{'conversion':34s} {'in+out MB':>10s} {'peak MB':>9s} {'ratio':>6s}")
    for name, (values, conv) in inputs.items():
        for direction in ("from", "to"):
            if direction == "from":
                call = partial(core.convert, name, values, "quaternion", conventions=conv)
                label = f"{name} -> quaternion"
            else:
                call = partial(core.convert, "quaternion", {"quaternion": q}, name, to_conventions=conv)
                label = f"quaternion -> {name}"
            result = call()
            in_bytes = sum(np.asarray(v).nbytes for v in (values.values() if direction == "from" else [q]))
            out_bytes = sum(v.nbytes for v in result.values.values())
            del result
            gc.collect()
            tracemalloc.start()
            try:
                base = tracemalloc.get_traced_memory()[0]
                result = call()
                peak = tracemalloc.get_traced_memory()[1] - base
            finally:
                tracemalloc.stop()
            del result
            ratio = peak / (in_bytes + out_bytes)
            worst = max(worst, ratio)
            print(f"{label:34s} {(in_bytes + out_bytes) / 1e6:10.1f} {peak / 1e6:9.1f} {ratio:6.2f}")
    print(f"worst ratio {worst:.2f} (target <= 4)")
    print()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", default="1,1000,1000000")
    parser.add_argument("--repeat", type=int, default=0, help="best of k (default 7 for small N, 3 for 1M)")
    parser.add_argument("--only", default="", help="run only the rows whose name contains this text")
    parser.add_argument("--peers", default="", help="run only the peers-table operations whose name contains this text")
    parser.add_argument("--no-memory", action="store_true")
    args = parser.parse_args()
    environment()
    sizes = [int(s) for s in args.sizes.split(",")]
    for n in sizes:
        repeat = args.repeat or (3 if n >= 100_000 else 7)
        rows = [row for row in build_rows(n) if args.only in row.name]
        results = [(row, *best_of(row, n, repeat)) for row in rows]
        plain = [res for res in results if not res[0].group.startswith("euler")]
        print_table(f"N = {n:,} (best of {repeat}; ratio = scipy / ours, above 1 we are faster)", plain)
        euler = [res for res in results if res[0].group.startswith("euler")]
        if euler:
            euler_summary(euler)
            if n == max(sizes):
                print_table(f"Euler, every convention, N = {n:,}", euler)
        if n == max(sizes) and n >= 100_000:
            floors(n, repeat, results)
    if max(sizes) >= 100_000:
        anchors(max(sizes), args.repeat or 3, args.peers)
    if not args.no_memory and max(sizes) >= 100_000:
        memory(max(sizes))


if __name__ == "__main__":
    main()
