"""Gate 3, short form: 20 s of mixed load at 64 connections on a real server (scripts/load_test.py).

``RELIABILITY_LONG=1`` runs the 10-minute soak instead. The figures go to
``$ROTATION_SERVICE_ARTIFACTS/load-short.json`` (or ``load-long.json``).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from .conftest import LONG, ROOT

pytestmark = [
    pytest.mark.reliability,
    pytest.mark.server,
    pytest.mark.load,
    pytest.mark.serial,
]

DURATION = 600 if LONG else 20
CONNECTIONS = 64


def test_mixed_load_has_no_errors_and_no_memory_growth(artifacts_dir: Path) -> None:
    # A missing tool fails the gate: `make test` installs wrk; `make check` leaves the load tests out.
    assert shutil.which("wrk") is not None, "wrk is missing: scripts/install_system_deps.sh installs it"
    out = artifacts_dir / ("load-long.json" if LONG else "load-short.json")
    command = [
        sys.executable,
        str(ROOT / "scripts" / "load_test.py"),
        "--duration",
        str(DURATION),
        "--connections",
        str(CONNECTIONS),
        "--json",
        str(out),
    ]
    completed = subprocess.run(
        command, cwd=ROOT, capture_output=True, text=True, timeout=DURATION + 180, check=False, env={**os.environ}
    )
    assert out.exists(), f"load_test.py wrote no figures:\n{completed.stdout[-3000:]}\n{completed.stderr[-3000:]}"
    figures = json.loads(out.read_text(encoding="utf-8"))
    print(json.dumps({k: figures[k] for k in ("requests", "requests_per_s", "latency_ms", "rss_growth_percent")}))

    assert figures["socket_errors"] == {"connect": 0, "read": 0, "write": 0, "status": 0, "timeout": 0}
    assert figures["non_2xx"] == 0, figures["non_2xx_by_path"]
    assert figures["requests"] > 0
    assert figures["rss_growth_percent"] < 10.0, figures["rss_kib"]
    assert figures["server_alive_at_end"]
    assert completed.returncode == 0, completed.stderr[-3000:]
