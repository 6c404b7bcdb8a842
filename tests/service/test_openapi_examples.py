"""Every example of the committed OpenAPI document is what the server sends to its request.

Each documented exchange (``service.examples``) is sent to the app in process, with the example's
X-Request-ID, and its reply must equal the committed example exactly, ``request_id`` included. The 413s
send a real batch of MAX_BATCH + 1, so they are served by a pool process, as they would be.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import Any

import pytest

import core
from infra_support import REPO_ROOT, PortalClient, asgi_client
from service.app import create_app
from service.examples import DEFAULT_SETTINGS, EXAMPLE_REQUEST_ID, PATHS, REQUESTS, Example, examples
from service.models import example_rotation
from service.pipeline import OPERATIONS
from service.problems import Problem
from service.settings import Settings

DOCUMENT = json.loads((REPO_ROOT / "openapi" / "openapi.json").read_text(encoding="utf-8"))
EXCHANGES = [(path, example) for path in PATHS for example in examples(path)]


def _operation(path: str, method: str = "post") -> dict[str, Any]:
    operation: dict[str, Any] = DOCUMENT["paths"][path][method]
    return operation


def documented(path: str, example: Example) -> Any:
    """The committed example of ``example``'s reply."""
    response = _operation(path, example.method.lower())["responses"][str(example.status)]
    return response["content"][example.media_type]["examples"][example.name]["value"]


@pytest.fixture(scope="module")
def served() -> Iterator[tuple[Any, PortalClient]]:
    app = create_app(DEFAULT_SETTINGS)
    try:
        with asgi_client(app) as client:
            yield app, client
    finally:
        app.state.pool.close()


@pytest.mark.parametrize("path, example", EXCHANGES, ids=[f"{p.removeprefix('/v1/')}-{e.name}" for p, e in EXCHANGES])
def test_each_documented_reply_is_what_the_server_sends(
    served: tuple[Any, PortalClient], path: str, example: Example
) -> None:
    app, client = served
    headers = {"x-request-id": EXAMPLE_REQUEST_ID}
    if example.method == "POST":
        headers["content-type"] = example.content_type
    pool = app.state.pool
    if example.busy:
        assert pool.reserve(pool.budget) is None  # another big request holds the whole budget
    try:
        response = client.request(example.method, path, content=example.body() or None, headers=headers)
    finally:
        if example.busy:
            pool.release(pool.budget)
    assert (response.status_code, response.headers["content-type"]) == (example.status, example.media_type)
    assert response.json() == documented(path, example)
    for header in _operation(path, example.method.lower())["responses"][str(example.status)].get("headers", {}):
        assert header.lower() in response.headers, header


def test_every_documented_response_of_every_v1_operation_has_an_example() -> None:
    for path in PATHS:
        for method, operation in DOCUMENT["paths"][path].items():
            for status, response in operation["responses"].items():
                for media_type, media in response["content"].items():
                    assert media.get("examples"), f"{method} {path} {status} {media_type} has no example"
    for path in OPERATIONS:
        responses = _operation(path)["responses"]
        assert set(responses) == {"200", "400", "413", "415", "422", "503"}, path
        named = set(responses["422"]["content"]["application/problem+json"]["examples"])
        # /v1/random takes no rotation, so none of its inputs can be an invalid one
        assert {"validation_error"} | ({"invalid_rotation"} if path != "/v1/random" else set()) <= named, path
    assert set(DOCUMENT["paths"]["/v1/formats"]["get"]["responses"]) == {"200"}


def test_the_examples_show_each_problem_type_once_per_status() -> None:
    for path in OPERATIONS:
        for status, response in _operation(path)["responses"].items():
            if status == "200":
                continue
            shown = response["content"]["application/problem+json"]["examples"].values()
            types = [example["value"]["type"] for example in shown]
            assert len(types) == len(set(types)), (path, status)
            assert all(example["value"]["status"] == int(status) for example in shown)


def test_the_request_examples_are_the_replies_requests() -> None:
    """The 200 examples and the request examples share their names, so each reply is found by its request's.

    The request example comes first in the served document (the committed one sorts its keys): Swagger UI
    shows the first.
    """
    served = create_app(DEFAULT_SETTINGS).openapi()
    for path in OPERATIONS:
        operation = served["paths"][path]["post"]
        requests = operation["requestBody"]["content"]["application/json"]["examples"]
        replies = operation["responses"]["200"]["content"]["application/json"]["examples"]
        assert list(requests) == list(replies), path
        assert next(iter(requests)) == "example"
        model = OPERATIONS[path].request
        assert requests["example"]["value"] == model.model_json_schema()["examples"][0]
        for example in requests.values():
            model.model_validate(example["value"])


@pytest.mark.parametrize("path", [p for p, r in REQUESTS.items() if r.in_format is not None])
def test_requests_in_a_format_have_an_example_per_format_of_the_table(path: str) -> None:
    requests = _operation(path)["requestBody"]["content"]["application/json"]["examples"]
    assert set(core.FORMATS) <= set(requests)
    for row in core.FORMATS.values():
        objects = _objects(requests[row.name]["value"])
        if path == "/v1/random":  # draws in each format: the row is the target
            assert any(o.get("format") == row.name for o in objects), (path, row.name)
        else:
            assert example_rotation(row) in objects, (path, row.name)


def _objects(value: Any) -> list[dict[str, Any]]:
    """Every JSON object in ``value``, itself included."""
    if isinstance(value, dict):
        return [value, *(o for v in value.values() for o in _objects(v))]
    if isinstance(value, list):
        return [o for v in value for o in _objects(v)]
    return []


def test_every_operation_has_its_requests_and_each_that_takes_a_rotation_one_per_format() -> None:
    assert set(REQUESTS) == set(OPERATIONS)
    takes_a_rotation = {p for p, op in OPERATIONS.items() if {"rotation", "rotations"} & set(op.request.model_fields)}
    assert {
        "/v1/convert",
        "/v1/convert-many",
        "/v1/inverse",
        "/v1/apply",
        "/v1/mean",
        "/v1/compose",
    } == takes_a_rotation
    # /v1/random takes no rotation but draws in any format: one example per target format
    assert {p for p, r in REQUESTS.items() if r.in_format is not None} == takes_a_rotation | {"/v1/random"}


def test_the_problem_schema_example_is_converts_documented_validation_error() -> None:
    [example] = Problem.model_json_schema()["examples"]
    media = _operation("/v1/convert")["responses"]["422"]["content"]["application/problem+json"]
    assert example == media["examples"]["validation_error"]["value"]


def test_the_examples_do_not_depend_on_the_apps_settings() -> None:
    """They show the default settings, so that the committed document is one whatever the environment."""
    small = create_app(Settings(max_batch=5, pool_budget_mib=1, tolerance=1e-3)).openapi()
    assert small["paths"] == create_app(DEFAULT_SETTINGS).openapi()["paths"] == DOCUMENT["paths"]
