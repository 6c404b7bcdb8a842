"""The client package: mypy --strict clean, and it talks HTTP only (httpx, numpy and the standard library)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import rotation_client

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "rotation_client"


def test_mypy_strict_passes_on_the_package() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "rotation_client"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stdout + result.stderr


def _imported_roots(path: Path) -> set[str]:
    roots = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            roots |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            roots.add(node.module.split(".")[0])
    return roots - sys.stdlib_module_names


#: The command line's modules, which may use orjson (exact shortest floats for CSV) and tqdm (its progress bar).
COMMAND_LINE = {"cli.py", "__main__.py"}


def test_the_package_imports_only_httpx_numpy_and_the_standard_library() -> None:
    library = [path for path in PACKAGE.rglob("*.py") if path.name not in COMMAND_LINE]
    assert set().union(*map(_imported_roots, library)) == {"httpx", "numpy", "rotation_client"}
    command_line = set().union(*(_imported_roots(PACKAGE / name) for name in COMMAND_LINE))
    assert command_line <= {"httpx", "numpy", "orjson", "tqdm", "rotation_client"}


def test_the_public_names() -> None:
    assert set(rotation_client.__all__) == {
        "AsyncRotationClient",
        "Catalogue",
        "ConventionInfo",
        "DistanceResult",
        "FormatInfo",
        "InterpolationResult",
        "Limits",
        "RandomResult",
        "ReplyWarning",
        "RotationClient",
        "RotationResult",
        "RotationServiceError",
        "Rotations",
        "Target",
        "VectorsResult",
    }
