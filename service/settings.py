"""Service settings, read once from ``ROTATION_SERVICE_*`` environment variables.

The app is configured when it is built, from the ``Settings`` given to
``create_app`` (or ``get_settings()`` when none is given): the middleware and
the pool take them then, and the operations read ``app.state.settings``.

==========================================  ===============  ==========================================
Environment variable                        Default          Meaning
==========================================  ===============  ==========================================
``ROTATION_SERVICE_HOST``                   ``127.0.0.1``    Interface uvicorn binds to.
``ROTATION_SERVICE_PORT``                   ``8000``         TCP port (0 lets the OS choose).
``ROTATION_SERVICE_WORKERS``                ``1``            uvicorn worker processes.
``ROTATION_SERVICE_MAX_BODY_BYTES``         32 MiB           Largest accepted request body (else 413).
``ROTATION_SERVICE_MAX_BATCH``              ``1000000``      Largest length of any batch dimension.
``ROTATION_SERVICE_MAX_BINARY_BODY_BYTES``  MAX_BATCH x 160  Largest multipart (binary) request body.
``ROTATION_SERVICE_TOLERANCE``              ``1e-6``         Tolerance for unit norm and orthogonality.
``ROTATION_SERVICE_POOL_WORKERS``           ``1``            Processes per worker for big requests.
``ROTATION_SERVICE_POOL_BUDGET_MIB``        ``64``           Big requests' bytes at once (else 503).
``ROTATION_SERVICE_MEMORY_LIMIT_MIB``       ``1280``         A worker's memory ceiling (else 413).
``ROTATION_SERVICE_LOG_LEVEL``              ``info``         Threshold for app and server logs.
``ROTATION_SERVICE_CORS_ORIGINS``           empty            Allowed CORS origins: ``a,b`` or JSON list.
==========================================  ===============  ==========================================
"""

from __future__ import annotations

import json
from functools import lru_cache
from typing import Annotated, Literal

from pydantic import Field, field_validator, model_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict

#: Bytes per MAX_BATCH item in a multipart body: two full batches of 3x3 float64 matrices (2 x 72 bytes), as
#: ``/v1/distance`` and ``/v1/apply`` may carry, with room for the .npy headers and the JSON envelope.
BINARY_BYTES_PER_ITEM = 160

LogLevel = Literal["critical", "error", "warning", "info", "debug", "trace"]


class Settings(BaseSettings):
    """Runtime configuration of the Rotation Service."""

    model_config = SettingsConfigDict(env_prefix="ROTATION_SERVICE_", extra="forbid", frozen=True)

    host: str = "127.0.0.1"
    port: int = Field(default=8000, ge=0, le=65535)
    workers: int = Field(default=1, ge=1)
    max_body_bytes: int = Field(default=32 * 1024 * 1024, ge=1)
    max_batch: int = Field(default=1_000_000, ge=1)
    # None: BINARY_BYTES_PER_ITEM per MAX_BATCH item (``binary_body_bytes``).
    max_binary_body_bytes: int | None = Field(default=None, ge=1)
    tolerance: float = Field(default=1e-6, gt=0.0, lt=1.0)
    # Big requests run in pool processes, this many at once; those running or waiting may hold
    # this many MiB of bodies in all (see service.pool). One request alone is always admitted.
    pool_workers: int = Field(default=1, ge=1)
    pool_budget_mib: int = Field(default=64, ge=1)
    # The worker's memory ceiling: its event-loop process keeps service.pool.LOOP_RESERVE_MIB,
    # and each pool process may use the rest. The default fits the deployment's 1536 MiB limit
    # with room to spare; 0 sets no ceiling.
    memory_limit_mib: int = Field(default=1280, ge=0)
    log_level: LogLevel = "info"
    # NoDecode: pydantic-settings would otherwise insist on a JSON list.
    cors_origins: Annotated[list[str], NoDecode] = Field(default_factory=list)

    @model_validator(mode="after")
    def _memory_for_the_pool(self) -> Settings:
        from service.pool import LOOP_RESERVE_MIB, MIN_POOL_PROCESS_MIB

        needed = LOOP_RESERVE_MIB + MIN_POOL_PROCESS_MIB * self.pool_workers
        if self.memory_limit_mib and self.memory_limit_mib < needed:
            raise ValueError(
                f"Expected MEMORY_LIMIT_MIB of at least {needed} for {self.pool_workers} pool workers "
                f"({LOOP_RESERVE_MIB} for the event loop and {MIN_POOL_PROCESS_MIB} per pool process), "
                f"got {self.memory_limit_mib}; or 0 for no ceiling"
            )
        return self

    @property
    def binary_body_bytes(self) -> int:
        """The limit on a multipart request body: ``MAX_BINARY_BODY_BYTES``, by default sized by MAX_BATCH."""
        if self.max_binary_body_bytes is not None:
            return self.max_binary_body_bytes
        return self.max_batch * BINARY_BYTES_PER_ITEM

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
