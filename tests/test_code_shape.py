"""The code keeps the shape its design promises: short functions, no switch on format names outside the table."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import core

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted(p for package in ("core", "service", "rotation_client") for p in (ROOT / package).rglob("*.py"))
#: A function longer than this (def line to last line, docstring included) is split.
MAX_FUNCTION_LINES = 60
#: A module longer than this is split by concern (the interpolation package: one module per method family).
MAX_INTERPOLATION_MODULE_LINES = 400


def _functions(path: Path) -> list[ast.FunctionDef | ast.AsyncFunctionDef]:
    tree = ast.parse(path.read_text(), filename=str(path))
    return [n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))]


def test_the_scan_sees_the_sources() -> None:
    assert len(SOURCES) > 30 and any(p.name == "_codec.py" for p in SOURCES)


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_function_is_longer_than_the_limit(path: Path) -> None:
    long = [
        (f.name, f.end_lineno - f.lineno + 1)
        for f in _functions(path)
        if f.end_lineno is not None and f.end_lineno - f.lineno + 1 > MAX_FUNCTION_LINES
    ]
    assert long == []


def test_interpolation_modules_stay_small() -> None:
    sizes = {p.name: len(p.read_text().splitlines()) for p in (ROOT / "core" / "interpolate").glob("*.py")}
    assert len(sizes) >= 8
    assert {name: n for name, n in sizes.items() if n > MAX_INTERPOLATION_MODULE_LINES} == {}


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_code_compares_with_a_format_name(path: Path) -> None:
    """Format knowledge lives in the rows: no ``x == "euler"`` or ``x in ("matrix", ...)`` outside the table."""
    names = set(core.FORMATS)
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Compare):
            constants = [
                c
                for c in [node.left, *node.comparators]
                for c in ([c] if not isinstance(c, (ast.Tuple, ast.List, ast.Set)) else c.elts)
            ]
            if any(isinstance(c, ast.Constant) and c.value in names for c in constants):
                found.append(node.lineno)
    assert found == []


def test_the_format_name_check_finds_a_switch(tmp_path: Path) -> None:
    switch = tmp_path / "switch.py"
    switch.write_text('def f(name):\n    return 1 if name in ("matrix", "matrix_2d") else 2\n')
    with pytest.raises(AssertionError):
        test_no_code_compares_with_a_format_name(switch)
