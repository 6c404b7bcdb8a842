"""Headless Chromium plumbing shared by the browser tests: launch flags, artifacts, and a page watcher.

Debian's Chromium is driven through Playwright. A host-resolver rule makes every host but 127.0.0.1 and
localhost fail to resolve, so a page that reached for a CDN would break visibly, and the watcher records
every URL requested so that tests can also assert none went elsewhere.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import urlsplit

from playwright.sync_api import Browser, ConsoleMessage, Page, Playwright

from infra_support import REPO_ROOT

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
VIEWPORT = {"width": 1280, "height": 900}


def artifacts_dir() -> Path:
    """``$ROTATION_SERVICE_ARTIFACTS`` or ``artifacts/`` (gitignored), made if missing."""
    directory = Path(os.environ.get("ROTATION_SERVICE_ARTIFACTS", REPO_ROOT / "artifacts"))
    directory.mkdir(parents=True, exist_ok=True)
    return directory


@contextmanager
def launched(playwright: Playwright, timeout_ms: int, extra_args: tuple[str, ...] = ()) -> Iterator[Browser]:
    """Debian's Chromium, headless, closed on exit."""
    chromium = playwright.chromium.launch(
        executable_path=CHROMIUM, args=[*CHROMIUM_ARGS, *extra_args], timeout=timeout_ms
    )
    try:
        yield chromium
    finally:
        chromium.close()


@dataclass
class PageWatch:
    """Every URL a page requested and every console error it logged (``ignored`` errors aside)."""

    urls: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)
    ignored: frozenset[str] = frozenset()

    def foreign_urls(self) -> list[str]:
        return [
            url
            for url in self.urls
            if urlsplit(url).scheme not in ("data", "blob") and urlsplit(url).hostname not in LOCAL_HOSTS
        ]

    def unexpected_errors(self) -> list[str]:
        return [error for error in self.errors if error not in self.ignored]


@contextmanager
def watched_page(
    browser: Browser, timeout_ms: int, ignored: frozenset[str] = frozenset()
) -> Iterator[tuple[Page, PageWatch]]:
    """A tab in a fresh context at :data:`VIEWPORT`, with a :class:`PageWatch` on it; the context closes on exit."""
    context = browser.new_context(viewport=VIEWPORT)
    context.set_default_timeout(timeout_ms)
    watch = PageWatch(ignored=ignored)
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
