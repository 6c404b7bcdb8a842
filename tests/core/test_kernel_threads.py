"""Large batches cut across threads: the same output bit for bit as one call, statuses from every range, and
a thread count that the environment sets and a forked child can use."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

import core
from core import _native
from core._euler import GIMBAL_LOCK_TOLERANCE, _kernel_tables, _product_table

N = 1_001  # cut into 3 ranges of 333 or 334 rows below: uneven ends


def unit_rows(n: int, seed: int, width: int = 4) -> np.ndarray:
    q = np.random.default_rng(seed).normal(size=(n, width))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def every_kernel() -> dict[str, object]:
    """Each wrapper's output on the same inputs (quaternions, one of them broadcast, matrices, vectors)."""
    p, q = unit_rows(N, 1), unit_rows(N, 2)
    vectors = np.random.default_rng(3).normal(size=(N, 3))
    matrices = _native.matrix_from_quaternion(q, False)
    angles = np.random.default_rng(4).uniform(-3, 3, size=(N, 3))
    rotvec = angles.copy()
    fraction = np.random.default_rng(5).uniform(0, 1, size=N)
    start, direction = unit_rows(4, 7), unit_rows(4, 8)
    z, points = unit_rows(N, 9, width=2), np.random.default_rng(10).normal(size=(N, 2))
    matrices_2d = _native.matrix_2d_from_complex(z, False)
    return {
        "compose": _native.compose(p, q),
        "compose, one first": _native.compose(p[:1], q),
        "matrices": _native.matrix_from_quaternion(q, True),
        "rotate": _native.rotate(q, vectors),
        "rotate, one rotation": _native.rotate(q[:1], vectors),
        "shepperd": _native.shepperd(matrices.reshape(-1, 9), False),
        "arc": _native.arc(start, direction, np.ones(4), np.array([0.0, 0.25, 0.5, 0.75, 2.0]), 2.0 * fraction),
        "arc, one segment": _native.arc(start[:1], direction[:1], np.ones(1), np.array([0.0, 1.0]), fraction),
        "rotation vectors": _native.quaternion_from_rotation_vector(rotvec),
        "mrps": _native.quaternion_from_mrp(vectors),
        "euler": _native.quaternion_from_euler(angles, _product_table("ZYX", "intrinsic")),
        "mrp encoder": _native.mrp_from_quaternion(q, 1e-9, 1e-12),
        "unit rows": _native.unit_rows(2 * q, np.array([3, 0, 1, 2]), 2.0),
        "finite": _native.all_finite(vectors),
        "atan2": _native.atan2(vectors[:, 0], vectors[:, 1]),
        "euler encoder": _native.euler_from_quaternion(
            q, *_kernel_tables("XYX", "extrinsic"), (GIMBAL_LOCK_TOLERANCE, np.pi - GIMBAL_LOCK_TOLERANCE)
        ),
        "rotation vector encoder": _native.rotation_vector_from_quaternion(q, 1e-9, 1e-12),
        "axis-angle encoder": _native.axis_angle_from_quaternion(q, 1e-9, 1e-12),
        "inverse": _native.conjugate(q),
        "2D product": _native.rotate_points(z, points),
        "2D product, one first": _native.rotate_points(z[:1], points),
        "2D inverse": _native.conjugate(z),
        "2D matrices": _native.matrix_2d_from_complex(z, True),
        "spinors": _native.spinor_from_complex(z),
        "from spinors": _native.complex_from_spinor(z),
        "2D matrices, projected": _native.complex_from_matrix_2d(matrices_2d),
        "2D matrices, checked": _native.complex_from_matrix_2d_checked(matrices_2d, False),
        "from angles": _native.complex_from_angle(angles[:, 0]),
        "angles": _native.angle_from_complex(z),
        "nlerp": _native.nlerp(start, np.full(3, 2.0), None, np.array([0.0, 0.25, 0.5, 2.0]), 2.0 * fraction),
        "nlerp_blow": _native.nlerp(
            start, np.full(3, 2.0), np.full(3, 0.1), np.array([0.0, 0.25, 0.5, 2.0]), 2.0 * fraction
        ),
        "segments": _native.locate(np.array([0.0, 0.25, 0.5, 2.0]), 2.0 * fraction),
        "one segment": _native.locate(np.array([0.0, 2.0]), 2.0 * fraction),
        "sine and cosine": _native.sin_cos(10.0 * vectors[:, 0]),
    }


@pytest.fixture
def three_threads(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(_native, "KERNEL_THREADS", 3)
    monkeypatch.setattr(_native, "MIN_ROWS_PER_THREAD", 100)


def same(a: object, b: object) -> bool:
    if isinstance(a, tuple):
        return isinstance(b, tuple) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
    return a == b


def test_the_c_kernels_cut_into_ranges_give_the_same_bits(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(_native, "KERNEL_THREADS", 1)
    alone = every_kernel()
    monkeypatch.setattr(_native, "KERNEL_THREADS", 3)
    monkeypatch.setattr(_native, "MIN_ROWS_PER_THREAD", 100)
    calls: list[tuple[int, int]] = []
    original = _native._in_ranges

    def counting(part, n, *outputs):  # type: ignore[no-untyped-def]
        calls.append((n, min(_native.KERNEL_THREADS, n // _native.MIN_ROWS_PER_THREAD)))
        return original(part, n, *outputs)

    monkeypatch.setattr(_native, "_in_ranges", counting)
    threaded = every_kernel()
    assert calls and all(ranges == 3 for n, ranges in calls if n == N), calls  # each was cut in three
    for name, result in alone.items():
        assert same(threaded[name], result), name


@pytest.mark.usefixtures("three_threads")
@pytest.mark.parametrize("row", [0, N // 2, N - 1], ids=["first range", "middle range", "last range"])
def test_a_status_from_any_range_is_seen(row: int) -> None:
    vectors = np.random.default_rng(3).normal(size=(N, 3))
    vectors[row, 1] = np.nan
    q = unit_rows(N, 2)
    assert _native.rotate(q, vectors)[1] is False
    assert _native.all_finite(vectors) is False
    matrices = _native.matrix_from_quaternion(q, False)
    matrices[row, 2, 2] = np.inf
    assert _native.shepperd(matrices.reshape(-1, 9), False) is None
    rows = 2 * q
    rows[row] *= 1.5
    assert _native.unit_rows(rows, None, 1.5) is None  # defects 1, but 2 in that row (its norm is 3)
    mrps = vectors.copy()
    mrps[row] = 1e200
    assert _native.quaternion_from_mrp(mrps) is None


def run(code: str, **env: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, env=env)


def test_the_environment_sets_the_thread_count() -> None:
    done = run("import core; print(core.KERNEL_THREADS)", ROTATION_KERNEL_THREADS="3")
    assert done.stdout.strip() == "3", done.stderr
    assert 1 <= core.KERNEL_THREADS <= 4  # the default: the CPUs this process may use, at most 4


@pytest.mark.parametrize("bad", ["0", "two", "-1", "65"])
def test_a_thread_count_out_of_range_stops_the_import_with_its_value(bad: str) -> None:
    done = run("import core", ROTATION_KERNEL_THREADS=bad)
    assert done.returncode != 0
    assert f"ROTATION_KERNEL_THREADS must be a whole number from 1 to 64, got {bad!r}" in done.stderr


def test_a_forked_child_cuts_batches_across_threads_of_its_own() -> None:
    # the parent's threads do not survive fork: a child that used the parent's pool would wait forever
    done = run(
        """
        import os, numpy as np
        from core import _native
        _native.KERNEL_THREADS, _native.MIN_ROWS_PER_THREAD = 3, 10
        q = np.tile([1.0, 0.0, 0.0, 0.0], (100, 1))
        _native.compose(q, q)  # the parent's pool now has threads
        pid = os.fork()
        if pid == 0:
            os._exit(0 if np.array_equal(_native.compose(q, q), q) else 1)
        print(os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]))
        """
    )
    assert done.stdout.strip() == "0", done.stderr


@pytest.mark.usefixtures("three_threads")
def test_an_output_beyond_a_fresh_mapping_takes_one_call(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(_native, "FRESH_MAPPING_BYTES", 8 * N)
    calls: list[tuple[int, int]] = []
    small, large = np.empty(N), np.empty(N + 1)
    _native._in_ranges(lambda lo, hi: calls.append((lo, hi)), N, small)
    assert sorted(calls) == [(0, 333), (333, 667), (667, N)]
    calls.clear()
    _native._in_ranges(lambda lo, hi: calls.append((lo, hi)), N, large)
    assert calls == [(0, N)]
    calls.clear()
    _native._in_ranges(lambda lo, hi: calls.append((lo, hi)), N, small, small.copy())  # each one is below
    assert len(calls) == 3
