"""The core's kernels on an x86-64 CPU without AVX, AVX2 or FMA, emulated.

This machine picks the kernels' AVX2 builds (an ifunc, and a CPU check in the vector-type kernels), and its BLAS
picks fused multiply-adds, so the baseline builds (SSE2, two lanes) and a BLAS without FMA would otherwise run only
on other machines. qemu's user-mode emulator of a Nehalem (SSE4.2, and no AVX, AVX2 or FMA) runs the kernels' tests
and the matrix checks in a subprocess, with no xdist: its workers would start outside the emulator. Its first run
found a NaN orthogonality defect that passed every tolerance (tests/core/test_matrix.py). It lives outside
tests/core, which scripts/check_platforms.sh runs in roots that have no emulator. About a minute on a free core.
"""

from __future__ import annotations

import os
import platform
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import core

pytestmark = pytest.mark.emulator

ROOT = Path(__file__).resolve().parents[1]
QEMU = "qemu-x86_64-static"  # Debian's qemu-user-static (scripts/install_system_deps.sh)
CPU = "Nehalem"


def _emulated(*arguments: str, timeout: float) -> subprocess.CompletedProcess[str]:
    qemu = shutil.which(QEMU)
    assert qemu is not None, f"Expected {QEMU} on PATH (Debian's qemu-user-static: scripts/install_system_deps.sh)"
    environment = {**os.environ, "ROTATION_KERNEL_THREADS": "1"}  # the emulator runs one thread at a time anyway
    return subprocess.run(
        [qemu, "-cpu", CPU, sys.executable, *arguments],
        cwd=ROOT,
        env=environment,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def test_the_kernels_pass_their_tests_on_a_cpu_without_avx2_or_fma() -> None:
    machine = platform.machine()
    assert machine == "x86_64", f"Expected an x86-64 machine to emulate a Nehalem on, got {machine}"
    assert core.KERNELS == "c", "Expected the C kernels here, to test their baseline builds under emulation"
    probe = _emulated(
        "-c",
        "import core; from numpy._core._multiarray_umath import __cpu_features__ as f; "
        "print(core.KERNELS, int(f['SSE42']), int(f['AVX']), int(f['AVX2']), int(f['FMA3']))",
        timeout=120,
    )
    assert probe.returncode == 0, probe.stderr[-3000:]
    assert probe.stdout.split() == ["c", "1", "0", "0", "0"], (
        f"Expected the C kernels on a CPU with SSE4.2 and no AVX, AVX2 or FMA, got {probe.stdout!r}"
    )
    tests = ["tests/core/test_native.py", "tests/core/test_matrix.py"]
    run = _emulated("-m", "pytest", *tests, "-q", "-p", "no:xdist", "-p", "no:cacheprovider", timeout=1200)
    assert run.returncode == 0, run.stdout[-6000:] + run.stderr[-3000:]
    assert " passed" in run.stdout and " failed" not in run.stdout, run.stdout[-3000:]
