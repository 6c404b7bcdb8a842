"""Swagger UI and ReDoc render in headless Chromium with nothing fetched from another host."""

from __future__ import annotations

import base64
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import urlsplit

import pytest
from playwright.sync_api import Browser, ConsoleMessage, Page, Playwright, sync_playwright

from infra_support import REPO_ROOT, ServerProcess, png_size, running_server
from service.app import create_app

pytestmark = pytest.mark.browser

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--host-resolver-rules=MAP * ~NOTFOUND , EXCLUDE 127.0.0.1 , EXCLUDE localhost",
]
TIMEOUT_MS = 30_000
LOCAL_HOSTS = {"127.0.0.1", "localhost"}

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


def artifacts_dir() -> Path:
    directory = Path(os.environ.get("ROTATION_SERVICE_ARTIFACTS", REPO_ROOT / "artifacts"))
    directory.mkdir(parents=True, exist_ok=True)
    return directory


@dataclass
class PageWatch:
    """Every URL a page requested and every console error it logged."""

    urls: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)

    def foreign_urls(self) -> list[str]:
        return [url for url in self.urls if urlsplit(url).scheme not in ("data", "blob") and urlsplit(url).hostname not in LOCAL_HOSTS]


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
    chromium = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, timeout=TIMEOUT_MS)
    try:
        yield chromium
    finally:
        chromium.close()


@pytest.fixture
def page(browser: Browser) -> Iterator[tuple[Page, PageWatch]]:
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    context.set_default_timeout(TIMEOUT_MS)
    watch = PageWatch()
    context.on("request", lambda request: watch.urls.append(request.url))
    tab = context.new_page()

    def on_console(message: ConsoleMessage) -> None:
        if message.type == "error":
            watch.errors.append(message.text)

    tab.on("console", on_console)
    tab.on("pageerror", lambda error: watch.errors.append(f"uncaught: {error}"))
    try:
        yield tab, watch
    finally:
        context.close()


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
