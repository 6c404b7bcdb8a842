"""The page at /: the service's name and version, with links to its docs and playground.

A person who opens the server's address sees where to go rather than a 404
problem. The page has no script and loads nothing but its icon; its links
carry the ASGI ``root_path``, so they also work behind a proxy.
"""

from __future__ import annotations

import html

from fastapi import APIRouter, Request
from fastapi.responses import HTMLResponse

from service.routes.docs import DOCS_STATIC_PATH
from service.routes.playground import PLAYGROUND_PATH

CONTENT_SECURITY_POLICY = (
    "default-src 'none'; style-src 'unsafe-inline'; img-src 'self'; "
    "base-uri 'none'; form-action 'none'; frame-ancestors 'none'"
)
_PAGE_HEADERS = {
    "Content-Security-Policy": CONTENT_SECURITY_POLICY,
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
}

#: Each link of the page: its path and what a person finds there.
LINKS = (
    ("/docs", "API docs (Swagger UI)", "every operation, with examples to try"),
    ("/redoc", "API reference (ReDoc)", "the same document, for reading"),
    (PLAYGROUND_PATH, "Playground", "see rotations in 3D, in each format"),
    ("/openapi.json", "OpenAPI document", "for client generators"),
    ("/v1/formats", "Formats", "the catalogue of formats and conventions, as JSON"),
)

_PAGE = """<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title}</title>
<link rel="icon" type="image/png" href="{root}{icon}">
<style>
body {{ font: 16px/1.5 system-ui, sans-serif; max-width: 40rem; margin: 3rem auto; padding: 0 1rem; color: #222; }}
h1 {{ margin-bottom: 0; }}
.version {{ color: #666; margin-top: 0; }}
li {{ margin: 0.4rem 0; }}
</style>
</head>
<body>
<h1>{title}</h1>
<p class="version">version {version}</p>
<p>Rotation math over HTTP: convert, compose, invert, apply and interpolate 2D and 3D rotations.</p>
<ul>
{links}
</ul>
</body>
</html>
"""

router = APIRouter(include_in_schema=False)


@router.get("/", name="home")
async def home(request: Request) -> HTMLResponse:
    root = html.escape(request.scope.get("root_path", "").rstrip("/"), quote=True)
    links = "\n".join(
        f'<li><a href="{root}{path}">{html.escape(name)}</a>: {html.escape(what)}</li>' for path, name, what in LINKS
    )
    page = _PAGE.format(
        title=html.escape(request.app.title),
        version=html.escape(request.app.version),
        root=root,
        icon=f"{DOCS_STATIC_PATH}/favicon-32x32.png",
        links=links,
    )
    return HTMLResponse(page, headers=_PAGE_HEADERS)
