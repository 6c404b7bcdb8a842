"""The app factory: routers, problem handlers, middleware and docs in one place.

``service.app:app`` is an app built from the environment's settings, for
uvicorn; tests build their own with ``create_app(Settings(...))``.
"""

from __future__ import annotations

import tomllib
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from importlib import metadata
from pathlib import Path
from typing import Any

from fastapi import FastAPI
from fastapi.middleware.cors import CORSMiddleware
from fastapi.routing import APIRoute
from starlette.middleware import Middleware

from service.examples import add_binary_forms, add_examples
from service.gateway import GatewayMiddleware
from service.log import drain_access_log
from service.middleware import GzipIfAcceptedMiddleware, HttpMetrics
from service.models import title_split_schemas
from service.pool import WorkerPool
from service.problems import add_problem_handlers, add_problem_schema
from service.routes import docs, health, home, metrics, playground, transforms, v1
from service.settings import Settings, get_settings

DESCRIPTION = """\
Rotation math over HTTP: convert 2D and 3D rotations between formats
(quaternion, matrix, rotation vector, axis-angle, Euler angles, complex
number, angle), compose, invert and apply them, and interpolate between
keyframes. Every convention (Euler sequence, intrinsic or extrinsic frame,
quaternion order, unit) is an explicit field, echoed in each response.

Errors are [RFC 9457](https://www.rfc-editor.org/rfc/rfc9457) problem details
(`application/problem+json`) with a stable `type`, a `detail` that reads
"Expected ..., got ...", and an `errors` list naming each offending input.
Request bodies are JSON (`Content-Type: application/json`); NaN and Infinity
are not JSON and are refused.

See rotations in 3D in the [playground](playground); read this document in
[Swagger UI](docs) (to try each operation) or [ReDoc](redoc).
"""

OPENAPI_TAGS = [
    {
        "name": "rotations",
        "description": "Convert, compose, invert, apply and draw random rotations, one or a batch at a time.",
    },
    {"name": "interpolation", "description": "Interpolate rotations between keyframes at given times."},
    {
        "name": "frames",
        "description": "Coordinate frames (ROS, Unity, Unreal, three.js, Blender, OpenCV, NED, ENU): the same physical "
        "rotations, directions and points in another frame.",
    },
    {
        "name": "transforms",
        "description": "Rigid transforms (a rotation and a translation, in 3D and 2D): convert, compose, invert, "
        "apply, measure, average, interpolate (screw motion) and blend them for skinning.",
    },
    {"name": "catalogue", "description": "The supported formats and conventions, with their parameters."},
    {"name": "operations", "description": "Liveness and readiness probes, and Prometheus metrics."},
]

# Compression of large batch responses: level 5 is several times faster than
# Starlette's default 9 and within a few per cent of its size on JSON numbers.
GZIP_LEVEL = 5
GZIP_MINIMUM_BYTES = 1024


def operation_id(route: APIRoute) -> str:
    """Use the route's name (``convert``, ``compose``) as its stable OpenAPI operationId."""
    return route.name


def _version() -> str:
    try:
        return metadata.version("rotation-service")
    except metadata.PackageNotFoundError:
        # Running from a source checkout that is not installed.
        pyproject = Path(__file__).resolve().parent.parent / "pyproject.toml"
        return str(tomllib.loads(pyproject.read_text(encoding="utf-8"))["project"]["version"])


def _middleware(settings: Settings, app_metrics: HttpMetrics, pool: WorkerPool) -> list[Middleware]:
    """The user middleware, outermost first.

    CORS, when configured, wraps the gateway, so that the v1 replies the gateway sends carry its headers.
    """
    stack = []
    if settings.cors_origins:
        stack.append(
            Middleware(
                CORSMiddleware,
                allow_origins=list(settings.cors_origins),
                allow_methods=["GET", "POST"],
                allow_headers=["Content-Type", "X-Request-ID"],
                expose_headers=["X-Request-ID"],
                max_age=600,
            )
        )
    stack.append(Middleware(GatewayMiddleware, settings=settings, metrics=app_metrics, pool=pool))
    stack.append(Middleware(GzipIfAcceptedMiddleware, minimum_size=GZIP_MINIMUM_BYTES, compresslevel=GZIP_LEVEL))
    return stack


def _document(app: FastAPI) -> None:
    """Extend ``app.openapi`` (FastAPI's documented pattern) with the problem+json schema, distinct titles and
    the examples the server sends."""
    generate = app.openapi

    def openapi() -> dict[str, Any]:
        document = generate()  # FastAPI caches it, so the patch below runs on one dict
        add_problem_schema(document)
        title_split_schemas(document)
        add_examples(document)
        add_binary_forms(document)
        return document

    app.openapi = openapi  # type: ignore[method-assign]


def create_app(settings: Settings | None = None) -> FastAPI:
    """Build the Rotation Service app.

    Parameters
    ----------
    settings : Settings, optional
        Configuration for the middleware, the pool and the operations (which
        read ``app.state.settings``). Defaults to ``get_settings()``, read
        from the ``ROTATION_SERVICE_*`` environment variables.
    """
    settings = settings if settings is not None else get_settings()
    app_metrics = HttpMetrics()
    pool = WorkerPool(settings)

    @asynccontextmanager
    async def lifespan(_: FastAPI) -> AsyncIterator[None]:
        # Start the pool processes with the server, so the first big request does not wait for them.
        await pool.start()
        try:
            yield
        finally:
            pool.close()
            drain_access_log()

    app = FastAPI(
        title="Rotation Service",
        version=_version(),
        description=DESCRIPTION,
        openapi_tags=OPENAPI_TAGS,
        docs_url=None,
        redoc_url=None,
        generate_unique_id_function=operation_id,
        middleware=_middleware(settings, app_metrics, pool),
        lifespan=lifespan,
        # A redirect to the slash-terminated path would take its host from the Host header.
        redirect_slashes=False,
        # Metrics go to Prometheus; FastAPI's native OpenTelemetry checks the global
        # providers on every request otherwise.
        telemetry={"tracing": False, "metrics": False, "logs": False},
    )
    app.state.settings = settings
    app.state.metrics = app_metrics
    app.state.pool = pool

    add_problem_handlers(app)
    _document(app)
    # Probes first: routes are matched in order, and probes are the most frequent requests.
    app.include_router(health.router)
    app.include_router(v1.router)
    app.include_router(transforms.router)
    app.include_router(metrics.router)
    app.include_router(docs.router)
    app.include_router(home.router)
    app.mount(docs.DOCS_STATIC_PATH, docs.docs_static_files(), name="docs_static")
    playground.install(app)
    return app


app = create_app()
