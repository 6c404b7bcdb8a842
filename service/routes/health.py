"""Liveness and readiness probes, cheap enough to poll every second."""

from __future__ import annotations

from typing import Literal

from fastapi import APIRouter, Response
from pydantic import BaseModel, ConfigDict

router = APIRouter(tags=["operations"])

# Pre-rendered: a probe needs no model validation or serialization per call.
_OK_BODY = b'{"status":"ok"}'


class HealthStatus(BaseModel):
    """The body of a successful probe."""

    model_config = ConfigDict(json_schema_extra={"examples": [{"status": "ok"}]})

    status: Literal["ok"]


@router.get(
    "/healthz",
    name="healthz",
    summary="Liveness probe",
    description="Answers 200 while the process is serving requests.",
    response_model=HealthStatus,
)
async def healthz() -> Response:
    return Response(_OK_BODY, media_type="application/json")


@router.get(
    "/readyz",
    name="readyz",
    summary="Readiness probe",
    description="Answers 200 when the service can take traffic. It keeps no state to warm up, so this matches "
    "/healthz.",
    response_model=HealthStatus,
)
async def readyz() -> Response:
    return Response(_OK_BODY, media_type="application/json")
