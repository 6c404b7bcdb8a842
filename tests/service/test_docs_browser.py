"""Swagger UI and ReDoc render in headless Chromium with nothing fetched from another host."""

from __future__ import annotations

import base64
import json
import re
from collections.abc import Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Browser, Page, Playwright, sync_playwright

import core
from browser_support import PageWatch, artifacts_dir, launched, watched_page
from infra_support import REPO_ROOT, ServerProcess, png_size, running_server
from service.app import create_app

pytestmark = pytest.mark.browser

TIMEOUT_MS = 30_000

# Counted by the browser that decodes the PNG, on a blank page of its own.
COUNT_COLOURS_JS = """async (dataUrl) => {
  const image = new Image();
  image.src = dataUrl;
  await image.decode();
  const canvas = document.createElement("canvas");
  canvas.width = image.width;
  canvas.height = image.height;
  const context = canvas.getContext("2d");
  context.drawImage(image, 0, 0);
  const pixels = context.getImageData(0, 0, image.width, image.height).data;
  const colours = new Set();
  for (let i = 0; i < pixels.length; i += 4 * 7) {
    colours.add((pixels[i] << 16) | (pixels[i + 1] << 8) | pixels[i + 2]);
  }
  return colours.size;
}"""


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    with running_server(tmp_path_factory.mktemp("docs-server"), {"ROTATION_SERVICE_LOG_LEVEL": "warning"}) as process:
        yield process


@pytest.fixture(scope="module")
def playwright() -> Iterator[Playwright]:
    with sync_playwright() as driver:
        yield driver


@pytest.fixture(scope="module")
def browser(playwright: Playwright) -> Iterator[Browser]:
    with launched(playwright, TIMEOUT_MS) as chromium:
        yield chromium


@pytest.fixture
def page(browser: Browser) -> Iterator[tuple[Page, PageWatch]]:
    with watched_page(browser, TIMEOUT_MS) as (tab, watch):
        yield tab, watch


def screenshot(browser: Browser, tab: Page, name: str) -> Path:
    """Save what a person would see, and check it is not a blank page."""
    path = artifacts_dir() / name
    png = tab.screenshot(path=str(path), full_page=False)
    assert png_size(png) == (1280, 900)
    counter = browser.new_page()
    try:
        colours = counter.evaluate(COUNT_COLOURS_JS, "data:image/png;base64," + base64.b64encode(png).decode())
    finally:
        counter.close()
    assert colours > 20, f"{name} looks blank: {colours} distinct colours"
    return path


def assert_offline_and_clean(watch: PageWatch, server: ServerProcess) -> None:
    assert watch.urls, "the page made no requests at all"
    assert any(url.startswith(server.base_url) for url in watch.urls)
    assert watch.foreign_urls() == []
    assert watch.errors == []


def test_swagger_ui_renders_offline(server: ServerProcess, browser: Browser, page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    response = tab.goto(f"{server.base_url}/docs")
    assert response is not None and response.status == 200
    assert "default-src 'self'" in response.headers["content-security-policy"]
    tab.wait_for_selector(".opblock .opblock-summary")
    assert tab.locator("#operations-operations-healthz").is_visible()
    assert tab.locator(".opblock").count() >= 3
    assert any(url.endswith("/static/docs/swagger-ui-bundle.js") for url in watch.urls)
    assert any(url.endswith("/openapi.json") for url in watch.urls)
    screenshot(browser, tab, "swagger-ui.png")
    assert_offline_and_clean(watch, server)


def test_redoc_renders_offline(server: ServerProcess, browser: Browser, page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    response = tab.goto(f"{server.base_url}/redoc")
    assert response is not None and response.status == 200
    heading = tab.locator("h1", has_text=re.compile(r"Rotation Service"))
    heading.first.wait_for(state="visible")
    tab.locator("h2", has_text="Liveness probe").first.wait_for(state="visible")
    assert any(url.endswith("/static/docs/redoc.standalone.js") for url in watch.urls)
    screenshot(browser, tab, "redoc.png")
    assert_offline_and_clean(watch, server)


@pytest.mark.skipif(
    "/v1/convert" not in create_app().openapi()["paths"], reason="POST /v1/convert is not in the app yet"
)
def test_try_it_out_convert_returns_200(server: ServerProcess, browser: Browser, page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    tab.goto(f"{server.base_url}/docs")
    operation = tab.locator("#operations-rotations-convert")
    operation.locator(".opblock-summary").click()
    operation.locator("button.try-out__btn").click()
    operation.locator("button.execute").click()
    status = operation.locator(".live-responses-table tbody td.response-col_status").first
    status.wait_for(state="visible")
    assert status.inner_text().strip().startswith("200"), operation.locator(".live-responses-table").inner_text()
    operation.locator(".live-responses-table").scroll_into_view_if_needed()
    screenshot(browser, tab, "swagger-ui-convert.png")
    assert any(url == f"{server.base_url}/v1/convert" for url in watch.urls)
    assert_offline_and_clean(watch, server)


def test_convert_examples_menu_lists_every_format_and_its_example_runs(
    server: ServerProcess, browser: Browser, page: tuple[Page, PageWatch]
) -> None:
    document = json.loads((REPO_ROOT / "openapi" / "openapi.json").read_text(encoding="utf-8"))
    convert = document["paths"]["/v1/convert"]["post"]
    tab, watch = page
    tab.goto(f"{server.base_url}/docs")
    operation = tab.locator("#operations-rotations-convert")
    operation.locator(".opblock-summary").click()
    menu = operation.locator(".opblock-section-request-body select.examples-select-element")
    assert menu.locator("option").evaluate_all("options => options.map(o => o.value)") == ["example", *core.FORMATS]
    problems = operation.locator("tr.response[data-code='422'] select.examples-select-element option")
    assert problems.evaluate_all("options => options.map(o => o.value)") == ["validation_error", "invalid_rotation"]

    name = list(core.FORMATS)[-1]
    menu.select_option(name)
    operation.locator("button.try-out__btn").click()
    sent = operation.locator("textarea.body-param__text").input_value()
    assert json.loads(sent) == convert["requestBody"]["content"]["application/json"]["examples"][name]["value"]
    operation.locator("button.execute").click()
    status = operation.locator(".live-responses-table tbody td.response-col_status").first
    status.wait_for(state="visible")
    assert status.inner_text().strip() == "200"
    reply = operation.locator(".live-responses-table .response-col_description pre").first.inner_text()
    assert json.loads(reply) == convert["responses"]["200"]["content"]["application/json"]["examples"][name]["value"]
    assert_offline_and_clean(watch, server)


def test_swagger_ui_offers_the_binary_form_with_a_file_per_array(
    server: ServerProcess, page: tuple[Page, PageWatch]
) -> None:
    tab, watch = page
    tab.goto(f"{server.base_url}/docs")
    operation = tab.locator("#operations-rotations-convert")
    operation.locator(".opblock-summary").click()
    operation.locator("button.try-out__btn").click()
    kinds = operation.locator(".opblock-section-request-body select.content-type")
    assert kinds.locator("option").evaluate_all("o => o.map(x => x.value)") == [
        "application/json",
        "multipart/form-data",
    ]
    kinds.select_option("multipart/form-data")
    form = operation.locator(".opblock-section-request-body")
    form.locator("input[type=file]").first.wait_for(state="visible")
    assert form.locator("input[type=file]").count() == 1  # rotation.quaternion, the example's one array
    assert "rotation.quaternion" in form.inner_text() and "request" in form.inner_text()
    replies = operation.locator("tr.response[data-code='200'] select.content-type option")
    assert "multipart/form-data" in replies.evaluate_all("o => o.map(x => x.value)")
    assert_offline_and_clean(watch, server)


def test_docs_description_links_the_playground(server: ServerProcess, page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    tab.goto(f"{server.base_url}/docs")
    link = tab.locator(".info .renderedMarkdown a", has_text="playground")
    assert link.evaluate("a => a.href") == f"{server.base_url}/playground"
    assert_offline_and_clean(watch, server)


def test_home_page_leads_to_the_docs_and_the_playground(server: ServerProcess, page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    response = tab.goto(f"{server.base_url}/")
    assert response is not None and response.status == 200
    assert tab.title() == "Rotation Service"
    tab.get_by_role("link", name="API docs (Swagger UI)").click()
    tab.wait_for_selector(".opblock .opblock-summary")
    assert tab.url == f"{server.base_url}/docs"
    tab.go_back()
    tab.get_by_role("link", name="Playground").click()
    tab.wait_for_load_state()
    assert tab.url == f"{server.base_url}/playground"
    assert_offline_and_clean(watch, server)
