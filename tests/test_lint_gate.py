"""`make test` runs the lint gate (ruff check, ruff format --check, mypy) before pytest and fails when it fails.

A gate whose tool is missing fails; it never skips. make itself shows what `make test` would run (``make -n``),
and runs `make lint` against stand-in tools, so that what the Makefile does is checked and not only what it says.
"""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
import tomllib
from importlib.metadata import version
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def _make(venv: Path, *args: str, **status: str) -> subprocess.CompletedProcess[str]:
    """make in the repository with ``VENV=venv`` and ``status`` in its environment (none of an outer make's flags)."""
    make = shutil.which("make")
    assert make is not None, "make is missing: the lint gate cannot run"
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
    return subprocess.run(
        [make, "-C", str(ROOT), "--no-print-directory", *args, f"VENV={venv}"],
        env={**env, **status},
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )


def _fake_venv(venv: Path, log: Path) -> None:
    """A stand-in venv: a python that is never needed, and ruff and mypy that log their arguments and exit with
    the status named in their environment (RUFF_CHECK_RC, RUFF_FORMAT_RC, MYPY_RC)."""
    bin_dir = venv / "bin"
    bin_dir.mkdir(parents=True)
    scripts = {
        "python": "exit 0",
        "ruff": f'echo "ruff $*" >> {log}; if [ "$1" = format ]; then exit "${{RUFF_FORMAT_RC:-0}}"; fi; '
        'exit "${RUFF_CHECK_RC:-0}"',
        "mypy": f'echo "mypy $*" >> {log}; exit "${{MYPY_RC:-0}}"',
    }
    for name, body in scripts.items():
        path = bin_dir / name
        path.write_text(f"#!/bin/sh\n{body}\n")
        path.chmod(path.stat().st_mode | stat.S_IXUSR)
    # The install stamp newer than pyproject.toml: make installs nothing.
    stamp = venv / ".installed-test"
    stamp.touch()
    newer = (ROOT / "pyproject.toml").stat().st_mtime + 60
    os.utime(stamp, (newer, newer))


def test_make_test_runs_the_lint_gate_first_and_fails_when_it_fails(tmp_path: Path) -> None:
    venv = tmp_path / "venv"
    _fake_venv(venv, tmp_path / "calls.log")
    result = _make(venv, "-n", "test")
    assert result.returncode == 0, result.stdout + result.stderr
    recipe = result.stdout.replace("\\\n", " ")
    checks = [
        f"{venv}/bin/ruff check . || lint_rc=1;",
        f"{venv}/bin/ruff format --check . || lint_rc=1;",
        f"{venv}/bin/mypy || lint_rc=1;",
    ]
    places = [recipe.find(check) for check in checks]
    assert -1 not in places, (checks, recipe)
    assert recipe.index("lint_rc=0;") < places[0] < places[1] < places[2] < recipe.index("-m pytest"), recipe
    assert 'echo "make test: lint exit $lint_rc,' in recipe, recipe
    assert '[ "$lint_rc" -eq 0 ] && [ "$pytest_rc" -eq 0 ] && [ "$smoke_rc" -eq 0 ]' in recipe, recipe
    assert not (tmp_path / "calls.log").exists(), "make -n ran a tool"


def test_make_lint_installs_the_test_extra_first() -> None:
    rule = next(line for line in (ROOT / "Makefile").read_text().splitlines() if line.startswith("lint:"))
    assert "$(TEST_STAMP)" in rule.split("##", 1)[0].split(":", 1)[1].split()


def test_the_tools_are_pinned_and_installed() -> None:
    pins = dict(r.split("==", 1) for r in PYPROJECT["project"]["optional-dependencies"]["test"] if "==" in r)
    for tool in ("ruff", "mypy"):
        assert tool in pins, f"{tool} needs an exact pin in the test extra"
        assert version(tool) == pins[tool], f"{tool} {version(tool)} is installed, the test extra pins {pins[tool]}"


def test_mypy_is_strict_on_core_service_and_the_client_with_nothing_turned_off() -> None:
    config = PYPROJECT["tool"]["mypy"]
    assert config["strict"] is True
    assert config["files"] == ["core", "service", "rotation_client"]
    for override in config.get("overrides", []):
        assert set(override) <= {"module", "ignore_missing_imports"}, override


def test_make_lint_passes_when_every_check_passes(tmp_path: Path) -> None:
    log = tmp_path / "calls.log"
    _fake_venv(tmp_path / "venv", log)
    result = _make(tmp_path / "venv", "lint")
    assert result.returncode == 0, result.stdout + result.stderr
    assert log.read_text().splitlines() == ["ruff check .", "ruff format --check .", "mypy "]


@pytest.mark.parametrize("failing", ["RUFF_CHECK_RC", "RUFF_FORMAT_RC", "MYPY_RC"])
def test_make_lint_fails_when_one_check_fails_and_still_runs_the_others(tmp_path: Path, failing: str) -> None:
    log = tmp_path / "calls.log"
    _fake_venv(tmp_path / "venv", log)
    result = _make(tmp_path / "venv", "lint", **{failing: "1"})
    assert result.returncode != 0, result.stdout + result.stderr
    assert len(log.read_text().splitlines()) == 3


@pytest.mark.parametrize("tool", ["ruff", "mypy"])
def test_make_lint_fails_when_a_tool_is_missing(tmp_path: Path, tool: str) -> None:
    _fake_venv(tmp_path / "venv", tmp_path / "calls.log")
    (tmp_path / "venv" / "bin" / tool).unlink()
    result = _make(tmp_path / "venv", "lint")
    assert result.returncode != 0, result.stdout + result.stderr


def test_make_check_runs_the_lint_gate_and_every_test_but_those_needing_root_or_docker(tmp_path: Path) -> None:
    _fake_venv(tmp_path / "venv", tmp_path / "log")
    dry = _make(tmp_path / "venv", "-n", "check")
    assert dry.returncode == 0, dry.stderr
    recipe = dry.stdout
    for check in ("ruff check .", "ruff format --check .", "mypy"):
        assert check in recipe, check
    narrow = "not browser and not load and not docker and "
    assert f"-m pytest tests -m '{narrow}not serial' -n 2 --dist loadfile" in recipe
    assert f"-m pytest tests -m '{narrow}serial' ||" in recipe
    assert "install_system_deps" not in recipe and "docker_smoke" not in recipe
    assert "left out the Debian packages" in recipe  # it says what it did not run


def test_the_markers_make_check_leaves_out_are_registered() -> None:
    markers = {line.split(":")[0] for line in PYPROJECT["tool"]["pytest"]["ini_options"]["markers"]}
    assert {"browser", "load", "docker", "server", "serial"} <= markers


def test_make_test_runs_the_gates_alone_after_the_rest_on_two_processes(tmp_path: Path) -> None:
    _fake_venv(tmp_path / "venv", tmp_path / "log")
    recipe = _make(tmp_path / "venv", "-n", "test").stdout
    parallel = recipe.index("-m pytest tests -m 'not serial' -n 2 --dist loadfile")
    serial = recipe.index("-m pytest tests -m 'serial'")
    assert parallel < serial < recipe.index("docker_smoke.sh"), recipe
    # each pass's failure fails the target, and one that collects nothing does too
    assert "|| pytest_rc=$?;" in recipe and '[ "$pytest_rc" -eq 5 ]' in recipe, recipe


def test_the_latency_and_memory_gates_and_the_fuzzing_are_all_in_the_serial_pass() -> None:
    gates = [
        "tests/reliability/test_faults.py",
        "tests/reliability/test_load.py",
        "tests/service/test_request_path.py",
        "tests/reliability/test_fuzz_schema.py",
    ]
    command = [sys.executable, "-m", "pytest", *gates, "--collect-only", "-q", "-p", "no:cacheprovider"]
    left = subprocess.run([*command, "-m", "not serial"], cwd=ROOT, capture_output=True, text=True, check=False)
    assert left.returncode == 5, left.stdout  # none of their tests runs in the parallel pass
    serial = subprocess.run([*command, "-m", "serial"], cwd=ROOT, capture_output=True, text=True, check=False)
    assert serial.returncode == 0 and all(gate.removeprefix("tests/") in serial.stdout for gate in gates), serial.stdout
