"""Gate 5: every operation in Swagger UI, in Debian's Chromium, with nothing fetched from another host.

For each operation of the committed OpenAPI document: open /docs, expand the operation, Try it out, Execute
with the prefilled example, and read a 2xx in the live response. The page may request nothing from any
host but 127.0.0.1 or localhost (a host-resolver rule also makes every other name fail). Screenshots of
/docs (after executing an operation) and /redoc go to ``$ROTATION_SERVICE_ARTIFACTS`` (default
``artifacts/``) and must show a rendered page, not a blank one.

tests/service/test_docs_browser.py covers the single-operation case; this file covers them all.
"""

from __future__ import annotations

import base64
import struct
from collections.abc import Iterator
from pathlib import Path
from urllib.parse import urlsplit

import playwright.sync_api as playwright_sync
import pytest

from reliability_support import Operation, ServerProcess, load_openapi, operations

pytestmark = [pytest.mark.reliability, pytest.mark.browser]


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
LOCAL_HOSTS = {"127.0.0.1", "localhost"}
TIMEOUT_MS = 30_000
VIEWPORT = {"width": 1280, "height": 900}

OPERATIONS = operations(load_openapi())

# Distinct colours in a PNG, counted by the browser on a page of its own (every 7th pixel).
COUNT_COLOURS_JS = """async (dataUrl) => {
  const image = new Image();
  image.src = dataUrl;
  await image.decode();
  const canvas = document.createElement("canvas");
  canvas.width = image.width; canvas.height = image.height;
  const context = canvas.getContext("2d");
  context.drawImage(image, 0, 0);
  const pixels = context.getImageData(0, 0, image.width, image.height).data;
  const colours = new Set();
  for (let i = 0; i < pixels.length; i += 28) colours.add((pixels[i] << 16) | (pixels[i + 1] << 8) | pixels[i + 2]);
  return colours.size;
}"""


def swagger_id(operation: Operation) -> str:
    """Swagger UI's element id for an operation: ``operations-<first tag>-<operationId>``."""
    tag = operation.tags[0] if operation.tags else "default"
    return f"operations-{tag}-{operation.operation_id}"


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    process = ServerProcess(log_path=tmp_path_factory.mktemp("docs-every-operation") / "server.log").start()
    try:
        yield process
    finally:
        process.stop()


@pytest.fixture(scope="module")
def browser() -> Iterator[object]:
    with playwright_sync.sync_playwright() as driver:
        chromium = driver.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, timeout=TIMEOUT_MS)
        try:
            yield chromium
        finally:
            chromium.close()


class Watched:
    """A fresh page that records every URL it requests and every error it logs."""

    def __init__(self, browser: object) -> None:
        self.context = browser.new_context(viewport=VIEWPORT)
        self.context.set_default_timeout(TIMEOUT_MS)
        self.urls: list[str] = []
        self.errors: list[str] = []
        self.context.on("request", lambda request: self.urls.append(request.url))
        self.page = self.context.new_page()
        self.page.on("console", lambda message: message.type == "error" and self.errors.append(message.text))
        self.page.on("pageerror", lambda error: self.errors.append(f"uncaught: {error}"))

    def foreign(self) -> list[str]:
        return [
            url
            for url in self.urls
            if urlsplit(url).scheme not in ("data", "blob") and urlsplit(url).hostname not in LOCAL_HOSTS
        ]


@pytest.fixture
def watched(browser: object) -> Iterator[Watched]:
    tab = Watched(browser)
    try:
        yield tab
    finally:
        tab.context.close()


def png_size(png: bytes) -> tuple[int, int]:
    assert png[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    return struct.unpack(">II", png[16:24])


def save_screenshot(browser: object, tab: Watched, path: Path) -> int:
    """Save the viewport as a PNG and return its number of distinct colours (a blank page has 1 or 2)."""
    png = tab.page.screenshot(path=str(path))
    assert png_size(png) == (VIEWPORT["width"], VIEWPORT["height"])
    counter = browser.new_page()
    try:
        return counter.evaluate(COUNT_COLOURS_JS, "data:image/png;base64," + base64.b64encode(png).decode())
    finally:
        counter.close()


def test_every_operation_is_in_swagger_ui(server: ServerProcess, watched: Watched) -> None:
    watched.page.goto(f"{server.base_url}/docs")
    watched.page.wait_for_selector(".opblock .opblock-summary")
    shown = watched.page.locator(".opblock").count()
    assert shown == len(OPERATIONS), f"Swagger UI shows {shown} operations, the document has {len(OPERATIONS)}"
    for operation in OPERATIONS:
        assert watched.page.locator(f"#{swagger_id(operation)}").count() == 1, operation.label
    assert watched.foreign() == []


@pytest.fixture(scope="module")
def docs_tab(server: ServerProcess, browser: object) -> Iterator[Watched]:
    """One /docs page for every operation's "Try it out": the page and its document load once (a few seconds
    each time), and each operation's block is opened, run and closed in turn, as a reader would."""
    tab = Watched(browser)
    tab.page.goto(f"{server.base_url}/docs")
    tab.page.wait_for_selector(".opblock .opblock-summary")
    try:
        yield tab
    finally:
        tab.context.close()


@pytest.mark.parametrize("operation", OPERATIONS, ids=[op.label for op in OPERATIONS])
def test_try_it_out_with_the_prefilled_example_answers_2xx(
    server: ServerProcess, browser: object, docs_tab: Watched, operation: Operation, artifacts_dir: Path
) -> None:
    page = docs_tab.page
    errors_before = len(docs_tab.errors)
    block = page.locator(f"#{swagger_id(operation)}")
    block.locator(".opblock-summary").first.click()
    block.locator("button.try-out__btn").click()
    block.locator("button.execute").click()
    status = block.locator(".live-responses-table tbody td.response-col_status").first
    status.wait_for(state="visible")
    code = status.inner_text().strip()
    assert code[:1] == "2", f"{operation.label} from Swagger UI: {block.locator('.live-responses-table').inner_text()}"
    assert any(urlsplit(url).path == operation.path and url.startswith(server.base_url) for url in docs_tab.urls), (
        f"no request to {operation.path} seen: {docs_tab.urls[-5:]}"
    )
    assert docs_tab.foreign() == [], docs_tab.foreign()
    assert docs_tab.errors[errors_before:] == [], docs_tab.errors[errors_before:]
    if operation is OPERATIONS[-1]:
        block.locator(".live-responses-table").scroll_into_view_if_needed()
        colours = save_screenshot(browser, docs_tab, artifacts_dir / "reliability-docs-every-operation.png")
        assert colours > 20, f"the /docs screenshot looks blank ({colours} colours)"
    block.locator(".opblock-summary").first.click()  # closed again: the next block starts from the same page


@pytest.mark.parametrize(
    "page_path, file_name, ready",
    [
        ("/docs", "reliability-docs.png", ".opblock .opblock-summary"),
        ("/redoc", "reliability-redoc.png", "h1"),
    ],
)
def test_docs_pages_render(
    server: ServerProcess,
    browser: object,
    watched: Watched,
    page_path: str,
    file_name: str,
    ready: str,
    artifacts_dir: Path,
) -> None:
    response = watched.page.goto(f"{server.base_url}{page_path}")
    assert response is not None and response.status == 200
    watched.page.wait_for_selector(ready)
    if page_path == "/redoc":
        # ReDoc lists every operation by its summary once the document is loaded.
        document = load_openapi()
        first = next(iter(document["paths"].values()))
        summary = next(iter(first.values()))["summary"]
        watched.page.locator("h2", has_text=summary).first.wait_for(state="visible")
    path = artifacts_dir / file_name
    colours = save_screenshot(browser, watched, path)
    assert path.stat().st_size > 10_000, f"{file_name} is only {path.stat().st_size} bytes"
    assert colours > 20, f"{file_name} looks blank ({colours} colours)"
    assert watched.foreign() == [], watched.foreign()
    assert watched.errors == [], watched.errors
