"""The committed openapi/openapi.json is the app's current OpenAPI document.

This fails whenever routes or models change until the document is
regenerated with ``python scripts/generate_openapi.py``; that is its job.
"""

from __future__ import annotations

import importlib.util
import json
from types import ModuleType

from fastapi.routing import APIRoute

from infra_support import REPO_ROOT
from service.app import OPENAPI_TAGS, create_app
from service.settings import Settings

OPENAPI_FILE = REPO_ROOT / "openapi" / "openapi.json"


def load_generator() -> ModuleType:
    spec = importlib.util.spec_from_file_location("generate_openapi", REPO_ROOT / "scripts" / "generate_openapi.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_committed_document_matches_the_app() -> None:
    committed = json.loads(OPENAPI_FILE.read_text(encoding="utf-8"))
    assert committed == create_app().openapi(), "run: python scripts/generate_openapi.py"


def test_committed_document_is_in_generated_form() -> None:
    # Byte for byte, so that `generate_openapi.py --check` (used in CI) agrees.
    assert OPENAPI_FILE.read_text(encoding="utf-8") == load_generator().render()


def test_operation_ids_are_route_names() -> None:
    app = create_app(Settings())
    document = app.openapi()
    names = {route.path: route.name for route in app.routes if isinstance(route, APIRoute) and route.include_in_schema}
    operation_ids = [operation["operationId"] for item in document["paths"].values() for operation in item.values()]
    assert len(operation_ids) == len(set(operation_ids))
    for path, name in names.items():
        assert name in {operation["operationId"] for operation in document["paths"][path].values()}
    assert {"healthz", "readyz", "metrics"} <= set(operation_ids)


def test_tags_are_described_and_docs_pages_are_hidden() -> None:
    document = create_app(Settings()).openapi()
    assert document["tags"] == OPENAPI_TAGS
    assert all(tag["description"] for tag in document["tags"])
    assert {"/docs", "/redoc", "/docs/oauth2-redirect", "/openapi.json"}.isdisjoint(document["paths"])
    assert document["paths"]["/healthz"]["get"]["tags"] == ["operations"]


def test_problem_responses_carry_the_problem_schema() -> None:
    document = create_app(Settings()).openapi()
    assert document["components"]["schemas"]["Problem"]["required"] == ["type", "title", "status", "detail", "instance"]
    problem_media = [
        media
        for item in document["paths"].values()
        for operation in item.values()
        for response in operation["responses"].values()
        for name, media in response.get("content", {}).items()
        if name == "application/problem+json"
    ]
    assert problem_media, "no route documents a problem+json response"
    assert all(media["schema"] == {"$ref": "#/components/schemas/Problem"} for media in problem_media)
