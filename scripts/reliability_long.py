#!/usr/bin/env python3
"""The long forms of the reliability gates (issue 6), on demand; CI runs the short forms.

* schemathesis: at least 2,000 examples per operation (``RELIABILITY_LONG=1``), with a fresh random
  seed each run instead of the short form's fixed one;
* the bad-input corpus and the regression tests (the same as the short form: they are a table);
* load and soak: ``scripts/load_test.py`` for 10 minutes at 64 connections;
* the fault tests and every operation in the browser.

Usage: ``python scripts/reliability_long.py [--only fuzz|load|faults|browser|corpus] [pytest args...]``.
The figures go to ``$ROTATION_SERVICE_ARTIFACTS`` (default ``artifacts/``): schemathesis-cases.json,
load-long.json and memory.json. Takes about 20 minutes on a 2-core machine.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TESTS = ROOT / "tests" / "reliability"
SELECTIONS = {
    "fuzz": [str(TESTS / "test_fuzz_schema.py")],
    "corpus": [str(TESTS / "test_bad_input_corpus.py"), str(TESTS / "test_regressions.py")],
    "load": [str(TESTS / "test_load.py")],
    "faults": [str(TESTS / "test_faults.py")],
    "browser": [str(TESTS / "test_docs_every_operation.py")],
}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--only",
        choices=sorted(SELECTIONS),
        action="append",
        help="run only this gate (repeatable); default: every gate",
    )
    args, pytest_args = parser.parse_known_args()
    chosen = args.only or list(SELECTIONS)
    paths = [path for name in chosen for path in SELECTIONS[name]]
    env = {**os.environ, "RELIABILITY_LONG": "1"}
    # -m '' selects the server and browser tests too, whatever addopts say; -s shows the figures.
    command = [sys.executable, "-m", "pytest", "-m", "", "-s", "-p", "no:cacheprovider", *paths, *pytest_args]
    print("+", " ".join(command), flush=True)
    return subprocess.call(command, cwd=ROOT, env=env)


if __name__ == "__main__":
    sys.exit(main())
