"""GET / is a small offline HTML page naming the service and linking its docs and playground."""

from __future__ import annotations

import re

import pytest

from infra_support import asgi_client
from service.app import DESCRIPTION, create_app
from service.settings import Settings


def _links(html: str) -> list[str]:
    return re.findall(r'href="([^"]*)"', html)


@pytest.mark.parametrize("root_path", ["", "/rotation"])
def test_home_page_names_the_service_and_links_docs_redoc_and_playground(root_path: str) -> None:
    app = create_app(Settings())
    with asgi_client(app, root_path=root_path) as client:
        response = client.get(root_path + "/")
        assert response.status_code == 200
        assert response.headers["content-type"] == "text/html; charset=utf-8"
        page = response.text
        links = _links(page)
        for path in ("/docs", "/redoc", "/playground"):
            assert f"{root_path}{path}" in links
        # Every link, the icon included, leads somewhere on this server.
        assert all(link.startswith(f"{root_path}/") for link in links)
        for link in links:
            assert client.get(link).status_code == 200, link
    assert f"<title>{app.title}</title>" in page and f"<h1>{app.title}</h1>" in page
    assert f"version {app.version}" in page
    assert "<script" not in page and "https://" not in page and "http://" not in page
    policy = response.headers["content-security-policy"]
    assert "default-src 'none'" in policy and "script-src" not in policy


def test_home_page_answers_head_without_a_body() -> None:
    with asgi_client(create_app(Settings())) as client:
        get = client.get("/")
        head = client.request("HEAD", "/")
    assert head.status_code == 200 and head.content == b""
    assert head.headers["content-type"] == get.headers["content-type"]
    assert head.headers["content-length"] == get.headers["content-length"]


def test_home_page_escapes_the_root_path() -> None:
    with asgi_client(create_app(Settings()), root_path='/a"b') as client:
        page = client.get('/a"b/').text
    assert 'href="/a&quot;b/docs"' in page and '/a"b' not in page


def test_home_page_is_not_in_the_openapi_document() -> None:
    assert "/" not in create_app(Settings()).openapi()["paths"]


def test_the_docs_description_links_the_playground_and_both_docs_pages() -> None:
    """Swagger UI and ReDoc render the description as Markdown: relative links resolve beside /docs and /redoc."""
    links = re.findall(r"\]\(([^)]*)\)", DESCRIPTION)
    assert {"playground", "docs", "redoc"} <= set(links)
    with asgi_client(create_app(Settings())) as client:
        assert create_app(Settings()).openapi()["info"]["description"] == DESCRIPTION
        for link in ("playground", "docs", "redoc"):
            assert client.get(f"/{link}").status_code == 200
