"""Fixtures of the reliability gates (issue 6).

Short forms run in the normal suite; ``RELIABILITY_LONG=1`` switches every gate to its long form
(see docs/reliability.md). Real servers run on 127.0.0.1 only and are stopped by their PID.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))

from reliability_support import ServerProcess  # noqa: E402

LONG = os.environ.get("RELIABILITY_LONG", "") not in ("", "0")


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers",
        "reliability: a reliability gate of issue 6 (fuzzing, bad input, load, faults, every endpoint in the browser)",
    )


@pytest.fixture(scope="session")
def artifacts_dir() -> Path:
    """``$ROTATION_SERVICE_ARTIFACTS`` or ``artifacts/`` (gitignored), made if missing."""
    path = Path(os.environ.get("ROTATION_SERVICE_ARTIFACTS") or ROOT / "artifacts")
    path.mkdir(parents=True, exist_ok=True)
    return path


@pytest.fixture
def start_server(tmp_path: Path) -> Iterator[Callable[..., ServerProcess]]:
    """Start ``python -m service`` with extra ``ROTATION_SERVICE_*`` settings; every one is stopped by PID."""
    started: list[ServerProcess] = []

    def start(**settings: str) -> ServerProcess:
        server = ServerProcess(
            {k.upper(): str(v) for k, v in settings.items()}, log_path=tmp_path / f"server-{len(started)}.log"
        )
        started.append(server)
        return server.start()

    yield start
    for server in started:
        server.stop(grace=30)
