"""Probes, Prometheus metrics by route template, request ids, access logs and gzip."""

from __future__ import annotations

import json
import logging
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi import APIRouter, FastAPI
from prometheus_client.parser import text_string_to_metric_families

from infra_support import PortalClient, asgi_client
from service.app import create_app
from service.log import ACCESS_LOGGER_NAME, JsonLineFormatter, logging_config
from service.settings import Settings


@pytest.fixture
def app() -> FastAPI:
    application = create_app(Settings())
    items = APIRouter(prefix="/items")

    @items.get("/{item_id}")
    async def item(item_id: int) -> dict[str, int]:
        return {"item_id": item_id}

    # An outer prefix on include: the template must keep it.
    application.include_router(items, prefix="/test")
    return application


@pytest.fixture
def client(app: FastAPI) -> Iterator[PortalClient]:
    with asgi_client(app) as http:
        yield http


def request_counts(client: PortalClient) -> dict[tuple[str, str, str], float]:
    response = client.get("/metrics")
    assert response.status_code == 200
    assert response.headers["content-type"].startswith("text/plain")
    counts = {}
    for family in text_string_to_metric_families(response.text):
        if family.name == "rotation_service_http_requests":
            for sample in family.samples:
                if sample.name.endswith("_total"):
                    labels = sample.labels
                    counts[(labels["method"], labels["route"], labels["status"])] = sample.value
    return counts


@pytest.mark.parametrize("path", ["/healthz", "/readyz"])
def test_probes_answer_ok(client: PortalClient, path: str) -> None:
    response = client.get(path)
    assert response.status_code == 200
    assert response.headers["content-type"] == "application/json"
    assert response.json() == {"status": "ok"}


def test_metrics_count_requests_by_route_template(client: PortalClient) -> None:
    for _ in range(3):
        client.get("/healthz")
    client.get("/test/items/7")
    client.get("/test/items/8")
    client.get("/no/such/path")
    client.post("/healthz")
    client.get("/static/docs/VERSIONS")

    counts = request_counts(client)
    assert counts[("GET", "/healthz", "200")] == 3
    assert counts[("GET", "/test/items/{item_id}", "200")] == 2
    assert counts[("GET", "<unmatched>", "404")] == 1
    assert counts[("POST", "/healthz", "405")] == 1
    assert counts[("GET", "/static/docs/{path}", "200")] == 1
    routes = {route for _, route, _ in counts}
    assert not routes & {"/test/items/7", "/test/items/8", "/no/such/path", "/static/docs/VERSIONS"}


def test_metrics_record_latency_histogram(client: PortalClient) -> None:
    client.get("/healthz")
    client.get("/healthz")
    text = client.get("/metrics").text
    families = {family.name: family for family in text_string_to_metric_families(text)}
    histogram = families["rotation_service_http_request_duration_seconds"]
    assert histogram.type == "histogram"
    samples = {
        (sample.name, sample.labels.get("le")): sample.value
        for sample in histogram.samples
        if sample.labels.get("route") == "/healthz"
    }
    assert samples[("rotation_service_http_request_duration_seconds_count", None)] == 2
    assert samples[("rotation_service_http_request_duration_seconds_bucket", "+Inf")] == 2
    assert 0 < samples[("rotation_service_http_request_duration_seconds_sum", None)] < 10
    assert "process_cpu_seconds_total" in families or "process_cpu_seconds" in families


def test_each_app_has_its_own_registry(client: PortalClient) -> None:
    client.get("/healthz")
    with asgi_client(create_app(Settings())) as other:
        assert ("GET", "/healthz", "200") not in request_counts(other)
    assert request_counts(client)[("GET", "/healthz", "200")] == 1


def test_request_id_is_generated_and_echoed(client: PortalClient) -> None:
    generated = client.get("/healthz").headers["x-request-id"]
    assert len(generated) == 32 and int(generated, 16) >= 0
    assert client.get("/healthz").headers["x-request-id"] != generated
    assert client.get("/healthz", headers={"x-request-id": "abc-123"}).headers["x-request-id"] == "abc-123"


def test_generated_request_ids_differ_between_workers() -> None:
    # Each worker process builds its own app: ids must not collide across workers or replicas.
    firsts = []
    for _ in range(2):
        with asgi_client(create_app(Settings())) as http:
            firsts.append(http.get("/healthz").headers["x-request-id"])
    assert firsts[0] != firsts[1]


@pytest.mark.parametrize("unsafe", ["has space", "x" * 129, "tab\there"])
def test_unsafe_request_id_is_replaced(client: PortalClient, unsafe: str) -> None:
    echoed = client.get("/healthz", headers={"x-request-id": unsafe}).headers["x-request-id"]
    assert echoed != unsafe
    assert len(echoed) == 32


def test_access_log_is_one_json_line_per_request(client: PortalClient, caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.INFO, logger=ACCESS_LOGGER_NAME)
    client.get("/test/items/5", headers={"x-request-id": "req-1"})
    records = [record for record in caplog.records if record.name == ACCESS_LOGGER_NAME]
    assert len(records) == 1
    line = JsonLineFormatter().format(records[0])
    assert "\n" not in line
    entry = json.loads(line)
    assert entry["level"] == "info"
    assert entry["message"] == "GET /test/items/5 200"
    assert {key: entry[key] for key in ("method", "path", "route", "status", "request_id")} == {
        "method": "GET",
        "path": "/test/items/5",
        "route": "/test/items/{item_id}",
        "status": 200,
        "request_id": "req-1",
    }
    assert isinstance(entry["duration_ms"], float) and entry["duration_ms"] >= 0


def test_access_log_is_silent_above_info(client: PortalClient, caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.WARNING, logger=ACCESS_LOGGER_NAME)
    client.get("/healthz")
    assert not [record for record in caplog.records if record.name == ACCESS_LOGGER_NAME]


def test_logging_config_applies_the_level() -> None:
    config = logging_config("warning")
    assert config["loggers"]["rotation_service"]["level"] == logging.WARNING
    assert config["loggers"]["uvicorn"]["level"] == logging.WARNING
    with pytest.raises(ValueError, match="Expected a log level in"):
        logging_config("loud")


def test_gzip_only_when_accepted(client: PortalClient) -> None:
    compressed = client.get("/static/docs/swagger-ui.css", headers={"accept-encoding": "gzip"})
    plain = client.get("/static/docs/swagger-ui.css", headers={"accept-encoding": "identity"})
    assert compressed.headers["content-encoding"] == "gzip"
    assert "content-encoding" not in plain.headers
    assert compressed.content == plain.content  # httpx decodes gzip
    assert compressed.num_bytes_downloaded < len(plain.content) / 3


_LOGGING_PROBE = """
import logging, logging.config, warnings
import numpy as np
from service.log import ACCESS_LOGGER_NAME, drain_access_log, logging_config
logging.config.dictConfig(logging_config("info"))
logging.getLogger(ACCESS_LOGGER_NAME).info("GET /healthz 200", extra={"fields": {"status": 200}})
np.float64(1e308) * 10  # numpy's RuntimeWarning: overflow
drain_access_log()
"""


def test_access_log_through_its_queue_and_warnings_come_out_as_json_lines() -> None:
    import subprocess
    import sys

    result = subprocess.run(
        [sys.executable, "-W", "default", "-c", _LOGGING_PROBE],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=Path(__file__).resolve().parents[2],
    )
    assert result.returncode == 0, result.stderr
    lines = result.stderr.splitlines()
    entries = [json.loads(line) for line in lines]  # every line is JSON: nothing stray
    by_logger = {entry["logger"]: entry for entry in entries}
    assert by_logger[ACCESS_LOGGER_NAME]["message"] == "GET /healthz 200"
    assert by_logger[ACCESS_LOGGER_NAME]["status"] == 200
    assert "RuntimeWarning: overflow" in by_logger["py.warnings"]["message"]
    assert by_logger["py.warnings"]["level"] == "warning"
