"""`make test` runs the lint gate (ruff check, ruff format --check, mypy) before pytest and fails when it fails;
its stages (scripts/run_checks.sh) run side by side only where that is safe.

A gate whose tool is missing fails; it never skips. make itself shows what `make test` would run (``make -n``), and
`make lint` and scripts/run_checks.sh run against stand-in tools that log what they were asked and when, so that
what the Makefile and the script do is checked and not only what they say.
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


def test_make_test_runs_every_stage_through_the_checks_script(tmp_path: Path) -> None:
    venv = tmp_path / "venv"
    _fake_venv(venv, tmp_path / "calls.log")
    result = _make(venv, "-n", "test")
    assert result.returncode == 0, result.stdout + result.stderr
    recipe = result.stdout.replace("\\\n", " ")
    assert "bash scripts/install_system_deps.sh" in recipe, recipe
    checks = f"VENV={venv} PYTEST_WORKERS=2 bash scripts/run_checks.sh --name 'make test' --smoke --lint --pytest"
    assert checks in recipe, recipe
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
    recipe = dry.stdout.replace("\\\n", " ")
    assert "bash scripts/run_checks.sh --name 'make check' --lint --pytest" in recipe, recipe
    assert "--narrow 'not browser and not load and not docker and not emulator and '" in recipe, recipe
    assert "install_system_deps" not in recipe and "--smoke" not in recipe
    assert recipe.count("left out the Debian packages") == 2  # it says what it did not run, before and after


def test_the_markers_make_check_leaves_out_are_registered() -> None:
    markers = {line.split(":")[0] for line in PYPROJECT["tool"]["pytest"]["ini_options"]["markers"]}
    assert {"browser", "load", "docker", "server", "serial"} <= markers


# The stand-ins for scripts/run_checks.sh: each logs when it starts and ends. The parallel pass and the schema
# fuzzing each wait (up to 30 s) until the other has started, and the smoke test until the parallel pass has: run one
# after the other, they would time out and log it. Each exits with the status in FAKE_RC_<stage>.
_FAKE_PYTHON = """#!/bin/sh
case "$*" in
*" -n "*) stage=parallel other=fuzz ;;
*--ignore=*) stage=serial other= ;;
*) stage=fuzz other=parallel ;;
esac
echo "start $stage $*" >> "$CHECKS_LOG"
waited=0
while [ -n "$other" ] && ! grep -q "^start $other" "$CHECKS_LOG"; do
    waited=$((waited + 1)); [ $waited -gt 300 ] && { echo "timeout $stage" >> "$CHECKS_LOG"; break; }; sleep 0.1
done
echo "end $stage" >> "$CHECKS_LOG"
eval "exit \\${FAKE_RC_$stage:-0}"
"""
_FAKE_SMOKE = """#!/bin/sh
echo "start smoke" >> "$CHECKS_LOG"
waited=0
while ! grep -q "^start parallel" "$CHECKS_LOG"; do
    waited=$((waited + 1)); [ $waited -gt 300 ] && { echo "timeout smoke" >> "$CHECKS_LOG"; break; }; sleep 0.1
done
echo "the smoke test's own output"
echo "end smoke" >> "$CHECKS_LOG"
exit "${FAKE_RC_smoke:-0}"
"""


def _run_checks(tmp_path: Path, *args: str, **status: str) -> tuple[subprocess.CompletedProcess[str], list[str]]:
    """scripts/run_checks.sh with stand-in tools; its result and the stand-ins' log, a line per event."""
    log = tmp_path / "checks.log"
    venv = tmp_path / "venv"
    if not venv.exists():
        _fake_venv(venv, log)
        (venv / "bin" / "python").write_text(_FAKE_PYTHON)
        smoke = tmp_path / "smoke.sh"
        smoke.write_text(_FAKE_SMOKE)
        smoke.chmod(0o755)
    log.unlink(missing_ok=True)
    env = {**os.environ, "VENV": str(venv), "CHECKS_LOG": str(log), "SMOKE_COMMAND": f"sh {tmp_path / 'smoke.sh'}"}
    result = subprocess.run(
        ["bash", str(ROOT / "scripts" / "run_checks.sh"), *args],
        env={**env, **status},
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    return result, log.read_text().splitlines() if log.exists() else []


def _index(events: list[str], prefix: str) -> int:
    return next(i for i, event in enumerate(events) if event.startswith(prefix))


def test_the_checks_run_lint_first_then_the_passes_with_the_fuzzing_and_the_smoke_test_beside(tmp_path: Path) -> None:
    result, events = _run_checks(tmp_path, "--name", "make test", "--smoke", "--lint", "--pytest")
    assert result.returncode == 0, result.stdout + result.stderr
    assert not [event for event in events if event.startswith("timeout")], events  # they overlapped
    assert _index(events, "mypy") < _index(events, "start parallel") < _index(events, "end parallel")
    serial = _index(events, "start serial")
    # the gates start once everything else has ended
    assert max(_index(events, f"end {stage}") for stage in ("parallel", "fuzz", "smoke")) < serial, events
    parallel, fuzz, gates = (events[_index(events, f"start {stage}")] for stage in ("parallel", "fuzz", "serial"))
    fuzzing = "tests/reliability/test_fuzz_schema.py"
    assert "-m not serial -n 2 --dist loadfile" in parallel and f"--ignore={fuzzing}" in parallel, parallel
    assert f"-m pytest {fuzzing} -m not serial -p no:xdist" in fuzz, fuzz
    assert gates.endswith(f"-m pytest tests --ignore={fuzzing} -m serial"), gates
    assert "the smoke test's own output" in result.stdout  # a background stage's log is printed
    assert "make test: lint exit 0, pytest exit 0, container smoke test exit 0" in result.stdout, result.stdout
    assert result.stdout.rstrip().splitlines()[-1].endswith("s in all"), result.stdout


@pytest.mark.parametrize("stage", ["parallel", "fuzz", "serial", "smoke"])
@pytest.mark.parametrize("code", ["1", "5"])
def test_a_failing_or_empty_stage_fails_the_checks_and_the_others_still_run(
    tmp_path: Path, stage: str, code: str
) -> None:
    result, events = _run_checks(tmp_path, "--smoke", "--lint", "--pytest", **{f"FAKE_RC_{stage}": code})
    assert result.returncode != 0, result.stdout + result.stderr
    assert all(f"end {other}" in events for other in ("parallel", "fuzz", "serial", "smoke")), events
    if code == "5" and stage != "smoke":
        assert "collected no tests; that counts as a failure" in result.stderr


def test_a_lint_failure_fails_the_checks_and_pytest_still_runs(tmp_path: Path) -> None:
    result, events = _run_checks(tmp_path, "--lint", "--pytest", "--narrow", "not browser and ", MYPY_RC="1")
    assert result.returncode != 0
    assert "lint exit 1, pytest exit 0" in result.stdout, result.stdout
    assert "-m not browser and serial" in events[_index(events, "start serial")]
    assert "smoke" not in " ".join(events)


def test_the_checks_refuse_an_unknown_argument(tmp_path: Path) -> None:
    result, _ = _run_checks(tmp_path, "--pytset")
    assert result.returncode == 2 and "unknown argument '--pytset'" in result.stderr


def test_the_latency_and_memory_gates_are_in_the_serial_pass() -> None:
    gates = ["tests/reliability/test_faults.py", "tests/reliability/test_load.py", "tests/service/test_request_path.py"]
    command = [sys.executable, "-m", "pytest", *gates, "--collect-only", "-q", "-p", "no:cacheprovider"]
    left = subprocess.run([*command, "-m", "not serial"], cwd=ROOT, capture_output=True, text=True, check=False)
    assert left.returncode == 5, left.stdout  # none of their tests runs in the parallel pass
    serial = subprocess.run([*command, "-m", "serial"], cwd=ROOT, capture_output=True, text=True, check=False)
    assert serial.returncode == 0 and all(gate.removeprefix("tests/") in serial.stdout for gate in gates), serial.stdout
