"""Settings come from ROTATION_SERVICE_* variables, or are given to create_app, and reach the operations."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from infra_support import asgi_client
from service.app import create_app
from service.settings import Settings


@pytest.fixture
def clean_env(monkeypatch: pytest.MonkeyPatch) -> pytest.MonkeyPatch:
    for name in (
        "HOST",
        "PORT",
        "WORKERS",
        "MAX_BODY_BYTES",
        "MAX_BATCH",
        "MAX_BINARY_BODY_BYTES",
        "TOLERANCE",
        "LOG_LEVEL",
        "CORS_ORIGINS",
    ):
        monkeypatch.delenv(f"ROTATION_SERVICE_{name}", raising=False)
    return monkeypatch


def test_defaults(clean_env: pytest.MonkeyPatch) -> None:
    settings = Settings()
    assert settings.model_dump() == {
        "host": "127.0.0.1",
        "port": 8000,
        "workers": 1,
        "max_body_bytes": 32 * 1024 * 1024,
        "max_batch": 1_000_000,
        "max_binary_body_bytes": None,
        "tolerance": 1e-6,
        "pool_workers": 1,
        "pool_budget_mib": 64,
        "memory_limit_mib": 1280,
        "log_level": "info",
        "cors_origins": [],
    }


def test_the_binary_body_limit_is_sized_by_max_batch_unless_set(clean_env: pytest.MonkeyPatch) -> None:
    assert Settings().binary_body_bytes == 1_000_000 * 160
    clean_env.setenv("ROTATION_SERVICE_MAX_BATCH", "10")
    assert Settings().binary_body_bytes == 1600
    clean_env.setenv("ROTATION_SERVICE_MAX_BINARY_BODY_BYTES", "4096")
    assert Settings().binary_body_bytes == 4096


def test_environment_overrides(clean_env: pytest.MonkeyPatch) -> None:
    clean_env.setenv("ROTATION_SERVICE_PORT", "9001")
    clean_env.setenv("ROTATION_SERVICE_MAX_BATCH", "10")
    clean_env.setenv("ROTATION_SERVICE_TOLERANCE", "1e-9")
    clean_env.setenv("ROTATION_SERVICE_LOG_LEVEL", "WARNING")
    settings = Settings()
    assert (settings.port, settings.max_batch, settings.tolerance, settings.log_level) == (9001, 10, 1e-9, "warning")


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        ("https://a.example, https://b.example", ["https://a.example", "https://b.example"]),
        ('["https://a.example"]', ["https://a.example"]),
        ("", []),
    ],
)
def test_cors_origins_accept_commas_or_json(clean_env: pytest.MonkeyPatch, value: str, expected: list[str]) -> None:
    clean_env.setenv("ROTATION_SERVICE_CORS_ORIGINS", value)
    assert Settings().cors_origins == expected


@pytest.mark.parametrize(
    ("name", "value"),
    [("PORT", "70000"), ("WORKERS", "0"), ("MAX_BODY_BYTES", "0"), ("TOLERANCE", "0"), ("LOG_LEVEL", "loud")],
)
def test_invalid_values_are_refused(clean_env: pytest.MonkeyPatch, name: str, value: str) -> None:
    clean_env.setenv(f"ROTATION_SERVICE_{name}", value)
    with pytest.raises(ValidationError):
        Settings()


def test_unknown_keyword_is_refused() -> None:
    with pytest.raises(ValidationError):
        Settings(max_batches=3)  # type: ignore[call-arg]


def test_settings_given_to_the_factory_reach_the_operations() -> None:
    batch = {"rotation": {"format": "quaternion", "quaternion": [[1, 0, 0, 0]] * 12}, "to": {"format": "matrix"}}
    with asgi_client(create_app(Settings(max_batch=11))) as client:
        response = client.post("/v1/convert", json=batch)
        assert response.status_code == 413
        assert "at most 11 items" in response.json()["detail"]
    with asgi_client(create_app(Settings(max_batch=12))) as client:
        assert client.post("/v1/convert", json=batch).status_code == 200


def test_cors_is_off_by_default() -> None:
    with asgi_client(create_app(Settings())) as client:
        response = client.get("/healthz", headers={"origin": "https://a.example"})
    assert response.status_code == 200
    assert "access-control-allow-origin" not in response.headers


def test_cors_allows_configured_origins() -> None:
    with asgi_client(create_app(Settings(cors_origins=["https://a.example"]))) as client:
        allowed = client.request(
            "OPTIONS",
            "/v1/convert",
            headers={
                "origin": "https://a.example",
                "access-control-request-method": "POST",
                "access-control-request-headers": "content-type",
            },
        )
        other = client.get("/healthz", headers={"origin": "https://b.example"})
    assert allowed.status_code == 200
    assert allowed.headers["access-control-allow-origin"] == "https://a.example"
    assert "access-control-allow-origin" not in other.headers
