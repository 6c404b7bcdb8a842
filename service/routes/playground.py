"""The playground at /playground: one offline page that shows rotations with the v1 API.

The page (``service/static/playground/index.html``), its ES modules and the
vendored three.js (put in ``vendor/`` by ``scripts/vendor_playground_assets.sh``)
are served from ``PLAYGROUND_STATIC_PATH``. The HTML is sent with the ASGI
``root_path`` filled in, so the page, its assets and its API calls also work
behind a proxy, and with a Content-Security-Policy that lets the browser load
nothing from another host and run no inline script.
"""

from __future__ import annotations

import html
from functools import lru_cache
from pathlib import Path

from fastapi import APIRouter, FastAPI, Request
from fastapi.responses import HTMLResponse
from fastapi.staticfiles import StaticFiles

PLAYGROUND_PATH = "/playground"
PLAYGROUND_STATIC_PATH = "/static/playground"
PLAYGROUND_ASSETS_DIR = Path(__file__).resolve().parent.parent / "static" / "playground"
#: Replaced in index.html by the HTML-escaped root_path ("" when served at the root).
ROOT_PLACEHOLDER = "{{ROOT}}"

CONTENT_SECURITY_POLICY = (
    "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data:; connect-src 'self'; "
    "font-src 'self'; object-src 'none'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'"
)
_PAGE_HEADERS = {
    "Content-Security-Policy": CONTENT_SECURITY_POLICY,
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
}

router = APIRouter(include_in_schema=False)


@lru_cache(maxsize=1)
def _page_template() -> str:
    return (PLAYGROUND_ASSETS_DIR / "index.html").read_text(encoding="utf-8")


@router.get(PLAYGROUND_PATH, name="playground")
async def playground(request: Request) -> HTMLResponse:
    root = request.scope.get("root_path", "").rstrip("/")
    page = _page_template().replace(ROOT_PLACEHOLDER, html.escape(root, quote=True))
    return HTMLResponse(page, headers=_PAGE_HEADERS)


def install(app: FastAPI) -> None:
    """Add the /playground route and mount its static files on ``app``."""
    app.include_router(router)
    app.mount(PLAYGROUND_STATIC_PATH, StaticFiles(directory=PLAYGROUND_ASSETS_DIR), name="playground_static")
