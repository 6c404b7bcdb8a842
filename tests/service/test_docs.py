"""The docs pages point only at vendored assets, behind any root_path, with a strict CSP."""

from __future__ import annotations

import re

import pytest

from infra_support import asgi_client
from service.app import create_app
from service.routes.docs import DOCS_ASSETS_DIR
from service.settings import Settings

CDN_HOSTS = re.compile(rb"cdn\.jsdelivr|unpkg\.com|cdn\.redoc\.ly|fonts\.googleapis")
ASSETS = ("swagger-ui-bundle.js", "swagger-ui.css", "favicon-32x32.png", "redoc.standalone.js")


@pytest.mark.parametrize("name", ASSETS)
def test_vendored_asset_is_present_and_names_no_cdn(name: str) -> None:
    content = (DOCS_ASSETS_DIR / name).read_bytes()
    assert len(content) > 500
    assert CDN_HOSTS.search(content) is None


def test_vendored_licenses_are_kept() -> None:
    for name in (
        "swagger-ui-LICENSE",
        "redoc-LICENSE",
        "swagger-ui-bundle.js.LICENSE.txt",
        "redoc.standalone.js.LICENSE.txt",
    ):
        assert (DOCS_ASSETS_DIR / name).stat().st_size > 0


@pytest.mark.parametrize(
    ("page", "assets"),
    [
        ("/docs", ["static/docs/swagger-ui-bundle.js", "static/docs/swagger-ui.css", "static/docs/favicon-32x32.png"]),
        ("/redoc", ["static/docs/redoc.standalone.js", "static/docs/favicon-32x32.png"]),
    ],
)
@pytest.mark.parametrize("root_path", ["", "/rotation"])
def test_docs_pages_load_local_assets_under_root_path(page: str, assets: list[str], root_path: str) -> None:
    with asgi_client(create_app(Settings()), root_path=root_path) as client:
        response = client.get(root_path + page)
        assert response.status_code == 200
        html = response.text
        for asset in assets:
            assert f'"{root_path}/{asset}"' in html
            assert client.get(f"{root_path}/{asset}").status_code == 200
    assert f"{root_path}/openapi.json" in html
    assert "https://" not in html.replace("https://www.rfc-editor.org", "")
    assert "fonts.googleapis" not in html
    policy = response.headers["content-security-policy"]
    assert "default-src 'self'" in policy and "connect-src 'self'" in policy


def test_swagger_ui_parameters_and_oauth2_redirect() -> None:
    with asgi_client(create_app(Settings())) as client:
        html = client.get("/docs").text
        redirect = client.get("/docs/oauth2-redirect")
    assert '"displayRequestDuration": true' in html
    assert '"tryItOutEnabled": false' in html
    assert '"validatorUrl": null' in html
    assert "window.location.origin + '/docs/oauth2-redirect'" in html
    assert redirect.status_code == 200
    assert "swaggerUIRedirectOauth2" in redirect.text
