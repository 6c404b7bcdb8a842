"""Prometheus text exposition of the app's own registry."""

from __future__ import annotations

from fastapi import APIRouter, Request, Response
from prometheus_client import CONTENT_TYPE_LATEST, generate_latest

from service.middleware import HttpMetrics

router = APIRouter(tags=["operations"])


@router.get(
    "/metrics",
    name="metrics",
    summary="Prometheus metrics",
    description=(
        "Request counts and latencies by method, route template and status, plus process metrics, "
        "in the Prometheus text format. With several workers each process reports its own numbers."
    ),
    response_class=Response,
    responses={200: {"content": {"text/plain": {"schema": {"type": "string"}}}, "description": "Metrics"}},
)
async def metrics(request: Request) -> Response:
    app_metrics: HttpMetrics = request.app.state.metrics
    return Response(generate_latest(app_metrics.registry), media_type=CONTENT_TYPE_LATEST)
