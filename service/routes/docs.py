"""Swagger UI at /docs and ReDoc at /redoc, served from vendored assets.

FastAPI's built-in pages load their JavaScript from public CDNs and show a
blank page offline. These serve the files that ``scripts/vendor_docs_assets.sh``
put in ``service/static/docs`` (mounted at ``DOCS_STATIC_PATH``), prefix every
URL with the ASGI ``root_path`` so the pages also work behind a proxy, and send
a Content-Security-Policy that lets the browser load nothing from another host.
"""

from __future__ import annotations

from pathlib import Path

from fastapi import APIRouter, Request
from fastapi.openapi.docs import get_redoc_html, get_swagger_ui_html, get_swagger_ui_oauth2_redirect_html
from fastapi.responses import HTMLResponse
from fastapi.staticfiles import StaticFiles

DOCS_STATIC_PATH = "/static/docs"
DOCS_ASSETS_DIR = Path(__file__).resolve().parent.parent / "static" / "docs"
OAUTH2_REDIRECT_PATH = "/docs/oauth2-redirect"

CONTENT_SECURITY_POLICY = (
    "default-src 'self'; script-src 'self' 'unsafe-inline'; style-src 'self' 'unsafe-inline'; "
    "img-src 'self' data:; worker-src 'self' blob:; connect-src 'self'; font-src 'self' data:"
)
_DOCS_HEADERS = {
    "Content-Security-Policy": CONTENT_SECURITY_POLICY,
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
}

SWAGGER_UI_PARAMETERS = {
    "displayRequestDuration": True,
    "tryItOutEnabled": False,
    "docExpansion": "list",
    "filter": True,
    "defaultModelsExpandDepth": 1,
    # Swagger UI would otherwise send the spec URL to a public validator for non-local hosts.
    "validatorUrl": None,
}

router = APIRouter(include_in_schema=False)


def docs_static_files() -> StaticFiles:
    """The ASGI app that serves the vendored docs assets."""
    return StaticFiles(directory=DOCS_ASSETS_DIR)


def _with_docs_headers(response: HTMLResponse) -> HTMLResponse:
    response.headers.update(_DOCS_HEADERS)
    return response


@router.get("/docs", name="swagger_ui")
async def swagger_ui(request: Request) -> HTMLResponse:
    root = request.scope.get("root_path", "").rstrip("/")
    assets = root + DOCS_STATIC_PATH
    return _with_docs_headers(
        get_swagger_ui_html(
            openapi_url=root + request.app.openapi_url,
            title=f"{request.app.title} - Swagger UI",
            swagger_js_url=f"{assets}/swagger-ui-bundle.js",
            swagger_css_url=f"{assets}/swagger-ui.css",
            swagger_favicon_url=f"{assets}/favicon-32x32.png",
            oauth2_redirect_url=root + OAUTH2_REDIRECT_PATH,
            swagger_ui_parameters=SWAGGER_UI_PARAMETERS,
        )
    )


@router.get(OAUTH2_REDIRECT_PATH, name="swagger_ui_oauth2_redirect")
async def swagger_ui_oauth2_redirect() -> HTMLResponse:
    return _with_docs_headers(get_swagger_ui_oauth2_redirect_html())


@router.get("/redoc", name="redoc")
async def redoc(request: Request) -> HTMLResponse:
    root = request.scope.get("root_path", "").rstrip("/")
    assets = root + DOCS_STATIC_PATH
    return _with_docs_headers(
        get_redoc_html(
            openapi_url=root + request.app.openapi_url,
            title=f"{request.app.title} - ReDoc",
            redoc_js_url=f"{assets}/redoc.standalone.js",
            redoc_favicon_url=f"{assets}/favicon-32x32.png",
            with_google_fonts=False,
        )
    )
