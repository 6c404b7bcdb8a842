"""Playground benchmark: the converter's update time and requests per edit, this tree's page against another's.

Each edit types a new first Euler angle into the converter's form (a turn about z, so the 2D cards show too).
Its time runs from the input event to the page's ``data-converter="ok"`` (every card shown); its requests are
the v1 calls it made. The medians over ``--edits`` edits are printed for this tree's page and, with
``--before REV``, for the page of git revision REV (its static files served in place of this tree's, against the
same server), with their ratio.

Run: ``python benchmarks/bench_playground.py [--edits 20] [--rounds 2] [--before main]``; the pages take turns,
a round each, so that a busy machine slows both alike. It needs Debian's Chromium and
Playwright (see tests/service/browser_support.py), and starts its own one-worker server, stopped by PID.
"""

from __future__ import annotations

import argparse
import io
import mimetypes
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

from playwright.sync_api import Page, Route, sync_playwright

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "service"))

from browser_support import CHROMIUM, CHROMIUM_ARGS  # noqa: E402
from infra_support import running_server  # noqa: E402

ASSETS = "service/static/playground"
INPUT = '#converter-input input[aria-label="angles [{}] about {}"]'

# In the page: type each value, and time it until every card shows it.
EDITS_JS = """async ([selector, values]) => {
  const input = document.querySelector(selector);
  const times = [];
  for (const value of values) {
    const done = new Promise((resolve) => {
      const observer = new MutationObserver(() => {
        if (document.body.dataset.converter === "ok") { observer.disconnect(); resolve(); }
      });
      observer.observe(document.body, { attributes: true, attributeFilter: ["data-converter"] });
    });
    input.value = value;
    const start = performance.now();
    input.dispatchEvent(new Event("input", { bubbles: true }));
    await done;
    times.push(performance.now() - start);
    await new Promise((resolve) => setTimeout(resolve, 50));
  }
  return times;
}"""


def assets_of(revision: str, into: Path) -> Path:
    """The playground's static files at git ``revision``, extracted under ``into``."""
    archive = subprocess.run(["git", "archive", revision, ASSETS], cwd=ROOT, check=True, capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(into, filter="data")
    return into / ASSETS


def serve_from(page: Page, assets: Path) -> None:
    """Answer the page's own files from ``assets`` (the vendored three.js stays this tree's)."""

    def fulfil(route: Route) -> None:
        name = route.request.url.split("/static/playground/", 1)[1].split("?")[0]
        path = assets / name
        if name.startswith("vendor/") or not path.is_file():
            route.continue_()
            return
        route.fulfill(body=path.read_bytes(), content_type=mimetypes.guess_type(path.name)[0] or "text/plain")

    page.route("**/static/playground/**", fulfil)
    page.route(
        "**/playground",
        lambda route: route.fulfill(
            body=(assets / "index.html").read_text(encoding="utf-8").replace("{{ROOT}}", ""), content_type="text/html"
        ),
    )


def measure(base_url: str, assets: Path | None, edits: int) -> tuple[list[float], list[int]]:
    """Milliseconds and v1 requests of each of ``edits`` edits."""
    with sync_playwright() as driver:
        browser = driver.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            if assets is not None:
                serve_from(page, assets)
            requests: list[str] = []
            page.on("request", lambda request: requests.append(request.url))
            page.goto(f"{base_url}/playground")
            page.wait_for_selector("body[data-ready=true][data-converter=ok]")
            # A turn about z, so that every card, 2D ones too, has a form to show; then a warm-up.
            page.evaluate(EDITS_JS, [INPUT.format(1, "Y"), ["0"]])
            page.evaluate(EDITS_JS, [INPUT.format(2, "X"), ["0"]])
            page.evaluate(EDITS_JS, [INPUT.format(0, "Z"), [str(31 + k) for k in range(3)]])
            times, counts = [], []
            for k in range(edits):
                before = len(requests)
                times += page.evaluate(EDITS_JS, [INPUT.format(0, "Z"), [str(40 + k)]])
                counts.append(sum("/v1/" in url for url in requests[before:]))
        finally:
            browser.close()
    return times, counts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--edits", type=int, default=20)
    parser.add_argument("--rounds", type=int, default=2, help="rounds of each page, alternating, on a shared machine")
    parser.add_argument("--before", help="a git revision whose page to measure beside this tree's")
    args = parser.parse_args()
    with (
        tempfile.TemporaryDirectory() as scratch,
        running_server(Path(scratch), {"ROTATION_SERVICE_LOG_LEVEL": "warning"}) as server,
    ):
        pages: dict[str, Path | None] = {"this tree": None}
        if args.before:
            pages = {args.before: assets_of(args.before, Path(scratch)), **pages}
        figures: dict[str, tuple[list[float], list[int]]] = {name: ([], []) for name in pages}
        for _ in range(args.rounds):
            for name, assets in pages.items():
                times, counts = measure(server.base_url, assets, args.edits)
                figures[name][0].extend(times)
                figures[name][1].extend(counts)
        medians = {name: (statistics.median(t), statistics.median(c)) for name, (t, c) in figures.items()}
        for name, (ms, requests) in medians.items():
            print(f"{name}: median {ms:.1f} ms and {requests:g} requests per edit ({len(figures[name][0])} edits)")
        if args.before:
            (then_ms, then_requests), (now_ms, now_requests) = medians[args.before], medians["this tree"]
            ratios = f"{then_ms / now_ms:.2f}x the time, {then_requests / now_requests:.2f}x the requests"
            print(f"ratio {args.before} / this tree: {ratios}")


if __name__ == "__main__":
    main()
