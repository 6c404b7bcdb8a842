"""The framework's floor for ``bench_service.py``: FastAPI alone, with no middleware and no rotation work.

``GET /healthz`` answers the same pre-rendered body as the service's probe. ``POST /v1/convert`` parses and
validates the body into the service's own ``ConvertRequest`` model, as the real route does, then answers a
constant. Their ratio is what FastAPI and the request model cost before any of the service's own work.

Serve: ``python -m uvicorn benchmarks.bare_app:app`` (from the project root).
"""

from __future__ import annotations

from fastapi import FastAPI, Response

from service.fastjson import OrjsonRoute
from service.models import ConvertRequest

_BODY = b'{"status":"ok"}'

app = FastAPI(openapi_url=None, docs_url=None, redoc_url=None)
app.router.route_class = OrjsonRoute


@app.get("/healthz")
async def healthz() -> Response:
    return Response(_BODY, media_type="application/json")


@app.post("/v1/convert")
async def convert(body: ConvertRequest) -> Response:
    return Response(_BODY, media_type="application/json")
