"""Every JSON example and curl command of README.md and docs/*.md, run against one real server.

What is covered:

* fenced ```json blocks: each block, or each non-empty line of it, is a JSON value; every one must be a
  rotation object, and converts to a quaternion with 200 and no warning (a ``normalized`` one is allowed
  when the object says ``"normalize": true``);
* inline code spans outside fenced blocks that are a rotation object (``{"format": ..., ...}``), or a
  ``"quaternion": [...]`` style fragment whose key is both a format and its value field: checked the same way;
* links to the served pages outside fenced blocks (``<http://127.0.0.1:8000/docs>``): each must answer 200;
* every ``curl`` command of a fenced shell block, run by the real ``curl`` with ``localhost:8000`` pointed at
  the test server. A shown output (a trailing ``# {...}`` comment, or the comment lines right after the
  command that start with ``# {`` or ``#  ``) is compared with the reply: JSON exactly, as parsed values of
  the same types, except ``request_id``, which must be there (the sent ``X-Request-ID``, else 32 hex
  digits); other text as a prefix. A command with no shown output must answer 2xx.

Not covered:

* inline rotations in docs/reliability.md's table of bugs: regression inputs with their own expected outcome,
  asserted by tests/reliability;
* spans that are not JSON (``{"rotation": Q, ...}``, ``errors: [{"loc": [...], ...}]``) and fragments that are
  no rotation (``"samples": 1000000``, ``"normalize": true``);
* messages and figures quoted in prose (``"... got length 0 at t = 0.5"``, the Euler lerp midpoint), which the
  API tests assert;
* shell commands other than curl (make, docker, kubectl, benchmark and vendoring scripts): they need more than a
  server. A non-curl command that names the server's address fails the test, so none is skipped unnoticed.
"""

from __future__ import annotations

import json
import re
import shlex
import shutil
import subprocess
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx
import pytest

from core import FORMATS
from infra_support import REPO_ROOT, ServerProcess, running_server

pytestmark = pytest.mark.server

DOC_FILES = [REPO_ROOT / "README.md", *sorted((REPO_ROOT / "docs").glob("*.md"))]
SHELL_INFOS = {"sh", "bash", "shell", "console"}
#: The address the docs give; every curl command must name it, so none reaches anywhere but the test server.
DOC_ADDRESSES = ("localhost:8000", "127.0.0.1:8000")
#: Sections whose inline JSON is not an example to run, with the reason.
EXCLUDED_SECTIONS = {
    ("docs/reliability.md", "Bugs the gates found"): "regression inputs, asserted by tests/reliability",
}
#: At least this many examples per file and kind: a parser that stops finding them fails here.
MIN_EXAMPLES = {
    "README.md": {"json": 10, "inline": 2, "link": 3, "curl": 19},
}
REQUEST_ID = re.compile(r"[0-9a-f]{32}")
CURL_TIMEOUT = 10


@dataclass
class Example:
    file: str
    line: int
    kind: str  # "json", "inline", "link" or "curl"
    text: str
    shown: list[str] = field(default_factory=list)

    @property
    def id(self) -> str:
        return f"{self.file}:{self.line}"


def _rotation(value: Any) -> bool:
    return (
        isinstance(value, dict)
        and isinstance(value.get("format"), str)
        and value["format"] in FORMATS
        and any(name in value for name in FORMATS[value["format"]].field_names)
    )


def _inline_rotation(span: str) -> dict[str, Any] | None:
    """The rotation an inline code span shows: an object, or a ``"quaternion": [...]`` fragment."""
    for text in (span, "{" + span + "}"):
        try:
            value = json.loads(text)
        except ValueError:
            continue
        if _rotation(value):
            return value
        if isinstance(value, dict) and len(value) == 1:
            (name,) = value
            if name in FORMATS and name in FORMATS[name].field_names:
                return {"format": name, name: value[name]}
    return None


def _split_comment(text: str) -> tuple[str, str | None]:
    """A shell command and its trailing comment (a ``#`` after blank space, outside quotes)."""
    quote = None
    for i, char in enumerate(text):
        if quote:
            quote = None if char == quote else quote
        elif char in "'\"":
            quote = char
        elif char == "#" and (i == 0 or text[i - 1].isspace()):
            return text[:i].rstrip(), text[i + 1 :].strip()
    return text.rstrip(), None


def _complete(text: str) -> bool:
    try:
        shlex.split(text)
    except ValueError:  # an open quote: the -d body goes on
        return False
    return not text.rstrip().endswith("\\")


def _shell_block(file: str, first: int, lines: list[str]) -> Iterator[Example]:
    i = 0
    while i < len(lines):
        start = i
        if not lines[i].lstrip().startswith("curl "):
            command, _ = _split_comment(lines[i])
            assert not any(address in command for address in DOC_ADDRESSES), (
                f"{file}:{first + i}: only curl commands are run against the server, got {command!r}"
            )
            assert not lines[i].startswith(("# {", "# [")), (
                f"{file}:{first + i}: a shown output must follow its curl command directly"
            )
            i += 1
            continue
        text = lines[i]
        while not _complete(text) and i + 1 < len(lines):
            i += 1
            text += "\n" + lines[i]
        i += 1
        command, comment = _split_comment(text)
        shown = [comment] if comment is not None and comment.startswith(("{", "[")) else []
        while i < len(lines) and lines[i].startswith(("# {", "# [", "#  ")):
            shown.append(lines[i][2:] if lines[i].startswith(("# {", "# [")) else lines[i][3:])
            i += 1
        # A backslash at the end of a line continues the command, as in the shell.
        yield Example(file, first + start, "curl", command.replace("\\\n", " "), shown)
        # An output separated from its command (by a blank line, say) would never be compared.
        assert i >= len(lines) or not lines[i].startswith(("# {", "# [")), (
            f"{file}:{first + i}: a shown output must follow its curl command directly"
        )


def _json_block(file: str, first: int, body: list[str]) -> Iterator[Example]:
    try:
        json.loads("\n".join(body))
    except ValueError:
        for offset, line in enumerate(body):
            if line.strip():
                yield Example(file, first + offset, "json", line)
    else:
        yield Example(file, first, "json", "\n".join(body))


def _examples(path: Path) -> Iterator[Example]:
    file = str(path.relative_to(REPO_ROOT))
    lines = path.read_text(encoding="utf-8").splitlines()
    heading = ""
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("```"):
            info = line[3:].strip()
            end = next(j for j in range(i + 1, len(lines)) if lines[j].startswith("```"))
            body = lines[i + 1 : end]
            if info == "json":
                yield from _json_block(file, i + 2, body)
            elif info in SHELL_INFOS:
                yield from _shell_block(file, i + 2, body)
            else:
                assert not any(re.match(r"\s*curl ", b) for b in body), (
                    f"{file}:{i + 1}: a curl command in a ```{info} block is never run; mark the block ```sh"
                )
            i = end + 1
            continue
        for address in DOC_ADDRESSES:
            for page in re.findall(rf"<http://{re.escape(address)}(/[^>\s]*)>", line):
                yield Example(file, i + 1, "link", page)
        if line.startswith("#"):
            heading = line.lstrip("#").strip()
        elif (file, heading) not in EXCLUDED_SECTIONS:
            for span in re.findall(r"`([^`]+)`", line):
                rotation = _inline_rotation(span)
                if rotation is not None:
                    yield Example(file, i + 1, "inline", json.dumps(rotation))
        i += 1


EXAMPLES = [example for path in DOC_FILES for example in _examples(path)]
ROTATION_EXAMPLES = [e for e in EXAMPLES if e.kind in ("json", "inline")]
LINK_EXAMPLES = [e for e in EXAMPLES if e.kind == "link"]
CURL_EXAMPLES = [e for e in EXAMPLES if e.kind == "curl"]


def _counts() -> dict[str, dict[str, int]]:
    counts: dict[str, dict[str, int]] = {}
    for example in EXAMPLES:
        per_file = counts.setdefault(example.file, {"json": 0, "inline": 0, "link": 0, "curl": 0})
        per_file[example.kind] += 1
    return counts


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    with running_server(tmp_path_factory.mktemp("docs-examples")) as process:
        yield process


@pytest.fixture(scope="module")
def curl() -> str:
    path = shutil.which("curl")
    if path is None:
        pytest.fail("Expected curl on PATH: the docs' curl commands are run by it")
    return path


def test_every_file_has_at_least_its_known_examples() -> None:
    counts = _counts()
    short = {
        (file, kind): (counts.get(file, {}).get(kind, 0), floor)
        for file, floors in MIN_EXAMPLES.items()
        for kind, floor in floors.items()
        if counts.get(file, {}).get(kind, 0) < floor
    }
    assert short == {}, "(file, kind): (found, expected at least)"


def test_every_excluded_section_still_exists() -> None:
    for file, heading in EXCLUDED_SECTIONS:
        headings = [line.lstrip("#").strip() for line in (REPO_ROOT / file).read_text().splitlines() if line[:1] == "#"]
        assert heading in headings, f"{file} no longer has the section {heading!r}: drop it from EXCLUDED_SECTIONS"


@pytest.mark.parametrize("example", ROTATION_EXAMPLES, ids=lambda e: e.id)
def test_rotation_example_converts_without_warnings(server: ServerProcess, example: Example) -> None:
    value = json.loads(example.text)
    assert _rotation(value), f"Expected a rotation object (no other JSON example has a check), got {value!r}"
    response = httpx.post(
        f"{server.base_url}/v1/convert",
        json={"rotation": value, "to": {"format": "quaternion"}},
        timeout=CURL_TIMEOUT,
    )
    assert response.status_code == 200, response.text
    allowed = {"normalized"} if value.get("normalize") is True else set()
    assert [w for w in response.json()["warnings"] if w["code"] not in allowed] == []


@pytest.mark.parametrize("example", LINK_EXAMPLES, ids=lambda e: e.id)
def test_linked_page_is_served(server: ServerProcess, example: Example) -> None:
    response = httpx.get(server.base_url + example.text, timeout=CURL_TIMEOUT)
    assert response.status_code == 200, response.text[:500]


def _differences(shown: Any, actual: Any, sent_id: str | None, where: str = "$") -> list[str]:
    """Where ``actual`` differs from ``shown``: values and their JSON types, so 90 is not 90.0 nor 0.0 -0.0."""
    if isinstance(shown, dict):
        if not isinstance(actual, dict):
            return [f"{where}: shown an object, got {actual!r}"]
        found = [f"{where}.{k}: shown, missing" for k in shown.keys() - actual.keys()]
        found += [f"{where}.{k}: not shown, got {actual[k]!r}" for k in actual.keys() - shown.keys()]
        for key in shown.keys() & actual.keys():
            if key == "request_id":
                expected = actual[key] == sent_id if sent_id else REQUEST_ID.fullmatch(str(actual[key]))
                found += [] if expected else [f"{where}.request_id: expected {sent_id or '32 hex digits'}"]
            else:
                found += _differences(shown[key], actual[key], sent_id, f"{where}.{key}")
        return found
    if isinstance(shown, list):
        if not isinstance(actual, list) or len(actual) != len(shown):
            return [f"{where}: shown {shown!r}, got {actual!r}"]
        return [
            d
            for i, (s, a) in enumerate(zip(shown, actual, strict=True))
            for d in _differences(s, a, sent_id, f"{where}[{i}]")
        ]
    if type(shown) is not type(actual) or repr(shown) != repr(actual):
        return [f"{where}: shown {shown!r}, got {actual!r}"]
    return []


def _run_curl(curl: str, example: Example, server: ServerProcess, tmp_path: Path) -> tuple[int, dict[str, str], str]:
    argv = shlex.split(example.text)
    assert argv[0] == "curl", f"Expected a plain curl command (no pipes or shell syntax), got {example.text!r}"
    address = f"127.0.0.1:{server.port}"
    pointed = [arg for arg in argv if any(a in arg for a in DOC_ADDRESSES)]
    assert pointed, f"Expected the command to name {DOC_ADDRESSES[0]}, got {example.text!r}"
    for old in DOC_ADDRESSES:
        argv = [arg.replace(old, address) for arg in argv]
    head, body = tmp_path / "head", tmp_path / "body"
    argv = [curl, *argv[1:], "--max-time", str(CURL_TIMEOUT), "--dump-header", str(head), "--output", str(body)]
    # From the repository root, where the docs' files (docs/examples/quaternions.npy) are.
    done = subprocess.run(argv, capture_output=True, timeout=CURL_TIMEOUT + 5, check=False, cwd=REPO_ROOT)
    assert done.returncode == 0, f"curl exited {done.returncode}: {done.stderr.decode(errors='replace')}"
    # The last block of headers is the reply's (curl prints a 100 Continue block before it).
    block = head.read_text(encoding="latin-1").replace("\r\n", "\n").strip().split("\n\n")[-1].split("\n")
    status = int(block[0].split()[1])
    headers = {name.strip().lower(): value.strip() for name, _, value in (h.partition(":") for h in block[1:])}
    # A multipart reply holds raw .npy bytes; only its text is compared.
    return status, headers, body.read_bytes().decode("utf-8", errors="replace")


def _sent_request_id(example: Example) -> str | None:
    argv = shlex.split(example.text)
    for flag, value in zip(argv, argv[1:], strict=False):
        name, _, sent = value.partition(":")
        if flag in ("-H", "--header") and name.strip().lower() == "x-request-id":
            return sent.strip()
    return None


@pytest.mark.parametrize("example", CURL_EXAMPLES, ids=lambda e: e.id)
def test_curl_command_answers_as_shown(curl: str, server: ServerProcess, example: Example, tmp_path: Path) -> None:
    status, headers, text = _run_curl(curl, example, server, tmp_path)
    sent_id = _sent_request_id(example)
    echoed = headers.get("x-request-id")
    assert echoed and (sent_id is None or echoed == sent_id), f"X-Request-ID: sent {sent_id!r}, got {echoed!r}"
    if not example.shown:
        assert 200 <= status < 300, f"Expected success (no output is shown), got {status}: {text[:500]}"
        return
    if not example.shown[0].startswith(("{", "[")):
        assert 200 <= status < 300, f"Expected success, got {status}: {text[:500]}"
        shown = "\n".join(example.shown)
        assert text.startswith(shown), f"Expected the reply to begin with the shown text:\n{shown}\ngot:\n{text[:1000]}"
        return
    shown = json.loads("".join(example.shown))
    actual = json.loads(text)
    differences = _differences(shown, actual, sent_id)
    assert differences == [], "\n".join([*differences, f"the reply: {text}"])
    if isinstance(actual, dict) and "request_id" in actual:
        assert headers["x-request-id"] == actual["request_id"]
    problem = headers.get("content-type", "").startswith("application/problem+json")
    expected_status = actual["status"] if problem else status
    assert status == expected_status and (problem or 200 <= status < 300), f"status {status}: {text[:500]}"
