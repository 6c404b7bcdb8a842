"""Service settings, read once from ``ROTATION_SERVICE_*`` environment variables.

Routes take the settings through the ``get_settings`` dependency, so a test
can swap them with ``app.dependency_overrides[get_settings]`` in a fixture.
Middleware is configured when the app is built, from the ``Settings`` given to
``create_app`` (or ``get_settings()`` when none is given).

=========================================  ==============  ==========================================
Environment variable                       Default         Meaning
=========================================  ==============  ==========================================
``ROTATION_SERVICE_HOST``                  ``127.0.0.1``   Interface uvicorn binds to.
``ROTATION_SERVICE_PORT``                  ``8000``        TCP port (0 lets the OS choose).
``ROTATION_SERVICE_WORKERS``               ``1``           uvicorn worker processes.
``ROTATION_SERVICE_MAX_BODY_BYTES``        32 MiB          Largest accepted request body (else 413).
``ROTATION_SERVICE_MAX_BATCH``             ``1000000``     Largest length of any batch dimension.
``ROTATION_SERVICE_TOLERANCE``             ``1e-6``        Tolerance for unit norm and orthogonality.
``ROTATION_SERVICE_MAX_INFLIGHT_ITEMS``    ``1000000``     Batch items in flight per worker (else 503).
``ROTATION_SERVICE_LOG_LEVEL``             ``info``        Threshold for app and server logs.
``ROTATION_SERVICE_CORS_ORIGINS``          empty           Allowed CORS origins: ``a,b`` or JSON list.
=========================================  ==============  ==========================================
"""

from __future__ import annotations

import json
from functools import lru_cache
from typing import Annotated, Literal

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict

LogLevel = Literal["critical", "error", "warning", "info", "debug", "trace"]


class Settings(BaseSettings):
    """Runtime configuration of the Rotation Service."""

    model_config = SettingsConfigDict(env_prefix="ROTATION_SERVICE_", extra="forbid", frozen=True)

    host: str = "127.0.0.1"
    port: int = Field(default=8000, ge=0, le=65535)
    workers: int = Field(default=1, ge=1)
    max_body_bytes: int = Field(default=32 * 1024 * 1024, ge=1)
    max_batch: int = Field(default=1_000_000, ge=1)
    tolerance: float = Field(default=1e-6, gt=0.0, lt=1.0)
    # Peak memory grows with the items being worked on: about 1 KB a rotation
    # for a conversion (1,000,000 peaked at 935 MB over idle) and up to 0.7 KB
    # a sample for interpolation. By default one maximal batch at a time.
    max_inflight_items: int = Field(default=1_000_000, ge=1)
    log_level: LogLevel = "info"
    # NoDecode: pydantic-settings would otherwise insist on a JSON list.
    cors_origins: Annotated[list[str], NoDecode] = Field(default_factory=list)

    @field_validator("log_level", mode="before")
    @classmethod
    def _lower_log_level(cls, value: object) -> object:
        return value.strip().lower() if isinstance(value, str) else value

    @field_validator("cors_origins", mode="before")
    @classmethod
    def _split_origins(cls, value: object) -> object:
        """Accept ``"https://a.example,https://b.example"`` as well as a JSON list."""
        if not isinstance(value, str):
            return value
        text = value.strip()
        if text.startswith("["):
            return json.loads(text)
        return [origin.strip() for origin in text.split(",") if origin.strip()]


@lru_cache(maxsize=1)
def get_settings() -> Settings:
    """Return the process-wide settings, read from the environment on first use."""
    return Settings()
