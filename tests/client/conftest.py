"""Fixtures of the client tests: a real uvicorn server (``running_server``) and a transport that records requests."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "service"))

from client_support import Recorder  # noqa: E402
from infra_support import ServerProcess, running_server  # noqa: E402


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    """A server with the default settings."""
    with running_server(tmp_path_factory.mktemp("client-server")) as process:
        yield process


@pytest.fixture
def recorder() -> Iterator[Recorder]:
    transport = Recorder()
    yield transport
    transport.close()
