"""A client generated from the committed openapi/openapi.json is typed well and reads what the app sends.

openapi-python-client generates the package ``generated_rotation_client`` (no network: the document is a file).
generated_client_usage.py is client code written against it: ``mypy --strict`` must pass on both, and its
``main`` runs against the app in process, so the generated models must parse every reply.
Each step is its own test, so that one schema problem does not hide the others.
"""

from __future__ import annotations

import ast
import importlib
import json
import re
import shutil
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import anyio.from_thread
import httpx
import pytest

from infra_support import REPO_ROOT
from service.app import create_app
from service.settings import Settings

OPENAPI_FILE = REPO_ROOT / "openapi" / "openapi.json"
DOCUMENT = json.loads(OPENAPI_FILE.read_text(encoding="utf-8"))
USAGE = Path(__file__).with_name("generated_client_usage.py")
PACKAGE = "generated_rotation_client"
USAGE_MODULE = "generated_rotation_client_usage"
# The value sets of the document, one enum each; a generator that makes more has inlined or split one.
NAMED_ENUMS = {
    "AngleUnit",
    "MatrixConvention",
    "QuaternionOrder",
    "EulerSequence",
    "EulerFrame",
    "InterpolationMethod",
    "InterpolationPath",
    "WarningCode",
    "EulerSigns",
    "Preset",
    "Handedness",
    "TransformWarningCode",
    "TransformInterpolationMethod",
    "BlendMethod",
}
MAX_ENUMS = len(NAMED_ENUMS)  # one class per value set, no duplicates
# Both tools are slow to start on a busy machine, but never this slow.
TOOL_TIMEOUT = 120


@dataclass
class Generated:
    root: Path  # holds the package and the usage module
    output: str  # what the generator printed
    returncode: int

    @property
    def package(self) -> Path:
        return self.root / PACKAGE


def json_forms_only(document: dict[str, Any]) -> dict[str, Any]:
    """The document without the multipart (binary) forms, as the README tells generator users to make it.

    openapi-python-client 0.29 writes a request with two body types as code that fails mypy (``Unset`` is not
    imported) and sends a fixed boundary (``boundary=+++``); generated clients speak JSON, rotation_client both.
    """
    for item in document["paths"].values():
        for operation in item.values():
            for media in (operation.get("requestBody", {}), *operation.get("responses", {}).values()):
                media.get("content", {}).pop("multipart/form-data", None)
    return document


@pytest.fixture(scope="module")
def generated(tmp_path_factory: pytest.TempPathFactory) -> Generated:
    root = tmp_path_factory.mktemp("generated_client")
    config = root / "config.yaml"
    # No post hooks: they would run ruff from PATH, which the package does not need to type-check or run.
    config.write_text(f"package_name_override: {PACKAGE}\npost_hooks: []\n", encoding="utf-8")
    document = root / "openapi.json"
    document.write_text(json.dumps(json_forms_only(json.loads(OPENAPI_FILE.read_text(encoding="utf-8")))))
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "openapi_python_client",
            "generate",
            "--path",
            str(document),
            "--meta",
            "none",
            "--config",
            str(config),
            "--output-path",
            str(root / PACKAGE),
            "--fail-on-warning",
        ],
        cwd=root,
        capture_output=True,
        text=True,
        timeout=TOOL_TIMEOUT,
        check=False,
    )
    output = result.stdout + result.stderr
    # With warnings it still writes the package: the later tests show what the warnings cost.
    assert (root / PACKAGE / "__init__.py").is_file(), output
    shutil.copy(USAGE, root / f"{USAGE_MODULE}.py")
    return Generated(root, output, result.returncode)


def generated_classes(package: Path) -> dict[str, list[str]]:
    """Each class of the package, by name, with the names of its bases."""
    classes: dict[str, list[str]] = {}
    for path in sorted(package.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ClassDef):
                classes[node.name] = [ast.unparse(base) for base in node.bases]
    return classes


def test_the_generator_reads_the_document_without_warnings(generated: Generated) -> None:
    assert generated.returncode == 0, generated.output


def test_one_enum_class_per_value_set(generated: Generated) -> None:
    classes = generated_classes(generated.package / "models")
    enums = sorted(name for name, bases in classes.items() if any(base.endswith("Enum") for base in bases))
    assert len(enums) <= MAX_ENUMS, enums
    assert NAMED_ENUMS <= set(enums), sorted(NAMED_ENUMS - set(enums))


def test_class_names_are_the_documents_names(generated: Generated) -> None:
    # `Vectors1`, `Warning_`, `RotationType0`: names a generator makes up when it cannot name a schema or a branch.
    made_up = sorted(name for name in generated_classes(generated.package) if re.search(r"[0-9_]$", name))
    assert not made_up, made_up


def test_client_code_type_checks_strictly(generated: Generated) -> None:
    # An empty config of its own, so that the project's or the user's settings change nothing here.
    config = generated.root / "mypy.ini"
    config.write_text("[mypy]\n", encoding="utf-8")
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "mypy",
            "--strict",
            "--config-file",
            str(config),
            "--cache-dir",
            str(generated.root / ".mypy_cache"),
            f"{USAGE_MODULE}.py",
            PACKAGE,
        ],
        cwd=generated.root,
        capture_output=True,
        text=True,
        timeout=TOOL_TIMEOUT,
        check=False,
    )
    assert result.returncode == 0, f"mypy --strict:\n{result.stdout}{result.stderr}"


class PortalTransport(httpx.BaseTransport):
    """The synchronous side of ``httpx.ASGITransport``: each request runs on an anyio portal.

    The generated ``Client`` takes a synchronous ``httpx.Client``. Starlette's TestClient would do, but it
    warns about httpx on import (an error under this suite's filters).
    """

    def __init__(self, portal: anyio.from_thread.BlockingPortal, app: Any) -> None:
        self._portal = portal
        # A bug must come back as the 500 a client would see, not as a traceback.
        self._transport = httpx.ASGITransport(app=app, raise_app_exceptions=False)

    def handle_request(self, request: httpx.Request) -> httpx.Response:
        return self._portal.call(self._send, request)

    async def _send(self, request: httpx.Request) -> httpx.Response:
        response = await self._transport.handle_async_request(request)
        # The raw bytes, still encoded as the headers say (the app compresses large replies).
        raw = b"".join([chunk async for chunk in response.aiter_raw()])
        return httpx.Response(
            response.status_code, headers=response.headers, stream=httpx.ByteStream(raw), request=request
        )


@pytest.fixture(scope="module")
def package(generated: Generated) -> Iterator[ModuleType]:
    """The generated package, importable (with the usage module) until the module's tests end."""
    sys.path.insert(0, str(generated.root))
    try:
        yield importlib.import_module(PACKAGE)
    finally:
        sys.path.remove(str(generated.root))
        for name in [name for name in sys.modules if name == USAGE_MODULE or name.split(".")[0] == PACKAGE]:
            del sys.modules[name]


@pytest.fixture(scope="module")
def client(package: ModuleType) -> Iterator[Any]:
    """The generated ``Client`` on the app in process."""
    app = create_app(Settings())
    try:
        with anyio.from_thread.start_blocking_portal() as portal:
            base_url = "http://testserver"
            with httpx.Client(transport=PortalTransport(portal, app), base_url=base_url) as http:
                yield package.Client(base_url=base_url).set_httpx_client(http)
    finally:
        app.state.pool.close()


def test_client_code_runs_against_the_app(client: Any) -> None:
    importlib.import_module(USAGE_MODULE).main(client)


def json_operations() -> list[Any]:
    """Each operation that replies JSON: its API module, request schema (or None) and reply schema."""
    params = []
    for item in DOCUMENT["paths"].values():
        for operation in item.values():
            reply = operation["responses"]["200"]["content"].get("application/json")
            if reply is None:
                continue
            body = operation.get("requestBody", {}).get("content", {}).get("application/json")
            params.append(
                pytest.param(
                    f"{PACKAGE}.api.{operation['tags'][0]}.{operation['operationId']}",
                    body and body["schema"]["$ref"].rsplit("/", 1)[1],
                    reply["schema"]["$ref"].rsplit("/", 1)[1],
                    id=operation["operationId"],
                )
            )
    return params


@pytest.mark.parametrize(("module", "request_schema", "reply_schema"), json_operations())
def test_every_operation_reads_its_reply(
    client: Any, module: str, request_schema: str | None, reply_schema: str
) -> None:
    """The document's example request, sent through the generated function; the reply parses whole."""
    models = importlib.import_module(f"{PACKAGE}.models")
    api = importlib.import_module(module)
    if request_schema is None:
        detailed = api.sync_detailed(client=client)
    else:
        example = DOCUMENT["components"]["schemas"][request_schema]["examples"][0]
        request = getattr(models, request_schema).from_dict(example)
        assert request.to_dict() == example
        detailed = api.sync_detailed(client=client, body=request)
    assert detailed.status_code == 200, detailed.content
    assert type(detailed.parsed).__name__ == reply_schema, detailed.content
    assert detailed.parsed.to_dict() == json.loads(detailed.content)


# One rotation and a batch of two, of each dimension; every format of the dimension is asked for.
ROTATIONS: dict[int, list[dict[str, Any]]] = {
    3: [
        {"format": "quaternion", "quaternion": [0.5, 0.5, 0.5, 0.5]},
        {"format": "quaternion", "quaternion": [[0.5, 0.5, 0.5, 0.5], [1, 0, 0, 0]]},
    ],
    2: [{"format": "angle_2d", "angle": 30, "unit": "deg"}, {"format": "angle_2d", "angle": [30, -120], "unit": "deg"}],
}
REQUIRED_CONVENTIONS = {"euler": {"sequence": "ZYX", "frame": "intrinsic"}}


def test_every_reply_rotation_parses(client: Any) -> None:
    """Each format's reply schema holds what the server sends, single or batch, no field lost or added."""
    convert = importlib.import_module(f"{PACKAGE}.api.rotations.convert")
    models = importlib.import_module(f"{PACKAGE}.models")
    formats = json.loads(client.get_httpx_client().get("/v1/formats").content)["formats"]
    assert formats
    for info in formats:
        target = {"format": info["name"], **REQUIRED_CONVENTIONS.get(info["name"], {})}
        for rotation in ROTATIONS[info["dimension"]]:
            body = {"rotation": rotation, "to": target}
            request = models.ConvertRequest.from_dict(body)
            assert request.to_dict() == body
            detailed = convert.sync_detailed(client=client, body=request)
            assert isinstance(detailed.parsed, models.RotationResponse), (body, detailed.content)
            assert detailed.parsed.to_dict() == json.loads(detailed.content), body
            assert detailed.parsed.rotation.format_ == info["name"], body
