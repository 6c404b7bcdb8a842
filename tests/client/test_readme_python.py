"""Every ```python block of the README's "Use it from Python" runs against a real server and passes mypy --strict.

A ``print(...)  # text`` line promises ``text`` as a line of the output, unless the text starts with "(", which
describes the value (its shape) rather than quoting it.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from infra_support import ServerProcess

ROOT = Path(__file__).resolve().parents[2]
README_URL = "http://127.0.0.1:8000"

pytestmark = pytest.mark.server


def python_blocks() -> list[str]:
    readme = (ROOT / "README.md").read_text()
    section = re.split(r"^#{2,3} ", readme.split("### Use it from Python\n", 1)[1], flags=re.MULTILINE)[0]
    return re.findall(r"^```python\n(.*?)^```$", section, flags=re.MULTILINE | re.DOTALL)


def promised_lines(block: str) -> list[str]:
    return [
        comment
        for comment in re.findall(r"^\s*print\(.*\)  # (.*)$", block, flags=re.MULTILINE)
        if not comment.startswith("(")
    ]


def test_the_section_has_a_complete_example() -> None:
    (block,) = python_blocks()
    assert README_URL in block and "with RotationClient(" in block and "except RotationServiceError" in block
    assert len(promised_lines(block)) >= 3


@pytest.mark.parametrize("index", range(len(python_blocks())))
def test_each_block_runs_against_a_server_as_shown(server: ServerProcess, tmp_path: Path, index: int) -> None:
    block = python_blocks()[index]
    script = tmp_path / "example.py"
    script.write_text(block.replace(README_URL, server.base_url))
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    result = subprocess.run(
        [sys.executable, str(script)], env=env, capture_output=True, text=True, timeout=60, check=False
    )
    assert result.returncode == 0, result.stderr
    output = result.stdout.splitlines()
    assert [line for line in promised_lines(block) if line not in output] == []


@pytest.mark.parametrize("index", range(len(python_blocks())))
def test_each_block_passes_mypy_strict(tmp_path: Path, index: int) -> None:
    script = tmp_path / "example.py"
    script.write_text(python_blocks()[index])
    result = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--cache-dir", str(ROOT / ".mypy_cache"), str(script)],
        cwd=tmp_path,
        env={**os.environ, "MYPYPATH": str(ROOT)},
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stdout + result.stderr
