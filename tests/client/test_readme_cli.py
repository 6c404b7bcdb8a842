"""The README's "Command line" section runs as shown: each ``rotations`` command against a real server, and each
``cat FILE`` followed by ``# ...`` lines promises the file's content exactly."""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from infra_support import ServerProcess

ROOT = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.server


def commands() -> list[tuple[str, list[str]]]:
    """Each command of the section's shell blocks, continuations joined, with the ``# `` lines after it."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = re.split(r"^#{2,3} ", readme.split("### Command line\n", 1)[1], flags=re.MULTILINE)[0]
    found: list[tuple[str, list[str]]] = []
    for block in re.findall(r"^```sh\n(.*?)^```$", section, flags=re.MULTILINE | re.DOTALL):
        for line in block.replace("\\\n", " ").splitlines():
            if line.startswith("# "):
                found[-1][1].append(line[2:])
            elif line.strip():
                found.append((line, []))
    return found


def test_the_section_converts_interpolates_and_shows_the_results() -> None:
    found = commands()
    kinds = [shlex.split(command)[:2] for command, _ in found]
    assert ["rotations", "convert"] in kinds and ["rotations", "interpolate"] in kinds
    assert sum(1 for command, shown in found if command.startswith("cat ") and shown) >= 2


def test_every_command_runs_as_shown(server: ServerProcess, tmp_path: Path) -> None:
    shutil.copytree(ROOT / "docs" / "examples", tmp_path / "docs" / "examples")
    script = Path(sys.executable).with_name("rotations")
    for command, shown in commands():
        argv = shlex.split(command)
        if argv[0] == "cat":
            (name,) = argv[1:]
            assert (tmp_path / name).read_text(encoding="utf-8").splitlines() == shown, command
            continue
        assert argv[0] == "rotations", f"Expected only rotations and cat commands, got {command!r}"
        done = subprocess.run(
            [str(script), *argv[1:], "--server", server.base_url],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=60,
            check=False,
        )
        assert done.returncode == 0, (command, done.stderr)
        assert not shown or done.stdout.splitlines() == shown, command
