"""The playground's skinning view in headless Chromium: the twisted cylinder, linear blending against DLB.

The page sums its volumes and the middle ring's area from the points POST /v1/transforms/blend returned, and shows
the linear blend's determinants as the API gave them. They must show the candy-wrapper: at the middle ring both
weights are 1/2, so the linear blend there is (I + R) / 2, whose determinant, the ring's area factor, is
cos^2(twist / 2); DLB only turns the ring.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import pytest
from playwright.sync_api import Browser, Page, Playwright, expect, sync_playwright

from browser_support import PageWatch, artifacts_dir, launched, watched_page
from infra_support import ServerProcess, running_server

pytestmark = pytest.mark.browser

WEBGL_ARGS = ("--use-angle=swiftshader", "--enable-unsafe-swiftshader")
TIMEOUT_MS = 20_000
#: The page's figures are shown to 4 decimals.
SHOWN = 1e-4

# In the page: the slider moved to each value in turn, an input event each, as a drag makes them.
MOVE_JS = """(slider, values) => {
  for (const v of values) { slider.value = v; slider.dispatchEvent(new Event("input")); }
}"""

# In the page: the skinning canvas copied to a 2D canvas; for each cell (two columns, or two rows on a narrow
# canvas), how many pixels differ from the clear colour #f4f6f9.
CELL_PIXELS_JS = """(columns) => {
  const source = document.querySelector("#skin-3d");
  const copy = document.createElement("canvas");
  copy.width = source.width;
  copy.height = source.height;
  const context = copy.getContext("2d");
  context.drawImage(source, 0, 0);
  const { width, height } = copy;
  const cells = [[0, 0, columns === 2 ? width / 2 : width, columns === 2 ? height : height / 2],
                 columns === 2 ? [width / 2, 0, width / 2, height] : [0, height / 2, width, height / 2]];
  return cells.map(([x, y, w, h]) => {
    const pixels = context.getImageData(Math.floor(x), Math.floor(y), Math.floor(w), Math.floor(h)).data;
    let drawn = 0;
    for (let i = 0; i < pixels.length; i += 4) {
      if (Math.abs(pixels[i] - 0xf4) + Math.abs(pixels[i + 1] - 0xf6) + Math.abs(pixels[i + 2] - 0xf9) > 24) drawn++;
    }
    return drawn / (pixels.length / 4);
  });
}"""


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    with running_server(
        tmp_path_factory.mktemp("skinning-server"), {"ROTATION_SERVICE_LOG_LEVEL": "warning"}
    ) as process:
        yield process


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    driver: Playwright
    with sync_playwright() as driver, launched(driver, TIMEOUT_MS, WEBGL_ARGS) as chromium:
        yield chromium


@pytest.fixture
def page(browser: Browser, server: ServerProcess) -> Iterator[tuple[Page, PageWatch]]:
    expect.set_options(timeout=TIMEOUT_MS)
    with watched_page(browser, TIMEOUT_MS) as (tab, watch):
        response = tab.goto(f"{server.base_url}/playground#skinning")
        assert response is not None and response.status == 200
        tab.wait_for_selector("body[data-ready=true]")
        tab.wait_for_selector("#skinning[data-state=ok]")
        yield tab, watch


def set_twist(tab: Page, twist: int) -> None:
    tab.eval_on_selector("#skin-twist", MOVE_JS, [str(twist)])
    expect(tab.locator("#skin-twist-value")).to_have_text(f"{twist}°")
    tab.wait_for_selector(f"#skinning[data-state=ok] #skin-table[data-twist='{twist}']")


def figures(tab: Page) -> dict[str, dict[str, float]]:
    """Per method: the volume kept, the middle ring's area kept, and the smallest determinant, as shown."""
    rows = tab.eval_on_selector_all(
        "#skin-results tr",
        """rows => rows.map((r) => [r.dataset.method, r.querySelector('[data-volume]').dataset.volume,
                                    r.querySelector('[data-middle]').dataset.middle,
                                    r.querySelector('[data-det]').dataset.det])""",
    )
    assert [row[0] for row in rows] == ["linear", "dlb"]
    return {row[0]: {"volume": float(row[1]), "middle": float(row[2]), "det": float(row[3])} for row in rows}


def test_linear_blending_collapses_as_the_twist_grows_and_dlb_keeps_the_volume(page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    expect(tab.locator("#skinning")).to_be_visible()
    by_twist = {}
    for twist in (0, 90, 135, 180):
        set_twist(tab, twist)
        by_twist[twist] = figures(tab)
    for twist, shown in by_twist.items():
        squash = math.cos(math.radians(twist) / 2) ** 2
        assert shown["linear"]["det"] == pytest.approx(squash, abs=SHOWN), (twist, shown)
        assert shown["linear"]["middle"] == pytest.approx(squash, abs=SHOWN), (twist, shown)
        assert shown["dlb"]["det"] == 1 and shown["dlb"]["middle"] == pytest.approx(1, abs=SHOWN), (twist, shown)
        assert shown["dlb"]["volume"] == pytest.approx(1, abs=5e-3), (twist, shown)
    assert by_twist[0]["linear"]["volume"] == pytest.approx(1, abs=SHOWN)
    assert by_twist[180]["linear"]["middle"] <= SHOWN
    linear = [by_twist[t]["linear"]["volume"] for t in (0, 90, 135, 180)]
    assert linear == sorted(linear, reverse=True) and len(set(linear)) == 4 and linear[-1] < 0.8, by_twist
    expect(tab.locator("#skin-results tr[data-method=linear]")).to_contain_text("not rigid")
    expect(tab.locator("#announcer")).to_contain_text("Twist 180°: the linear blend keeps")
    tab.screenshot(path=str(artifacts_dir() / "playground-skinning.png"), full_page=True)
    assert watch.foreign_urls() == [] and watch.errors == []


def test_moving_the_slider_blends_again_through_the_api(page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    before = figures(tab)
    with tab.expect_request(lambda r: r.url.endswith("/v1/transforms/blend") and r.method == "POST") as sent:
        tab.eval_on_selector("#skin-twist", MOVE_JS, ["40"])
    body = sent.value.post_data_json
    assert body["bones"]["rotation"]["angle"] == [0, 40] and body["method"] in ("linear", "dlb")
    assert len(body["points"]) == len(body["weights"]) > 500
    tab.wait_for_selector("#skinning[data-state=ok] #skin-table[data-twist='40']")
    after = figures(tab)
    assert after["linear"]["det"] == pytest.approx(math.cos(math.radians(20)) ** 2, abs=SHOWN)
    assert after["linear"]["volume"] > before["linear"]["volume"], (before, after)
    # A quick drag: the last position is the one shown.
    tab.eval_on_selector("#skin-twist", MOVE_JS, ["60", "65", "70", "150"])
    tab.wait_for_selector("#skinning[data-state=ok] #skin-table[data-twist='150']")
    assert figures(tab)["linear"]["det"] == pytest.approx(math.cos(math.radians(75)) ** 2, abs=SHOWN)
    assert watch.errors == []


def test_both_cylinders_are_drawn_side_by_side_and_stacked_on_a_phone(page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    # Each cell is a cylinder on the clear colour: well drawn, far from full.
    for columns in (2, 1):
        if columns == 1:
            tab.set_viewport_size({"width": 390, "height": 844})
            set_twist(tab, 180)
        cells: list[float] = []
        for _ in range(50):
            cells = tab.evaluate(CELL_PIXELS_JS, columns)
            if all(0.03 < c < 0.8 for c in cells):
                break
            tab.wait_for_timeout(200)
        assert all(0.03 < c < 0.8 for c in cells), (columns, cells)
    widths = tab.evaluate("() => [document.documentElement.scrollWidth, window.innerWidth]")
    tab.screenshot(path=str(artifacts_dir() / "playground-phone-skinning.png"), full_page=True)
    assert widths[0] <= widths[1] == 390, f"the skinning view scrolls sideways: {widths}"
    labels = tab.locator("#skin-labels .viewport-label").evaluate_all(
        "tags => tags.map((t) => t.getBoundingClientRect()).map((r) => [r.left, r.top, r.right, r.bottom])"
    )
    canvas = tab.locator("#skin-3d").bounding_box()
    assert canvas is not None and len(labels) == 2
    # Stacked: the DLB label starts the canvas's lower half, and the labels stay within the canvas.
    assert labels[1][1] == pytest.approx(canvas["y"] + canvas["height"] / 2, abs=6), (labels, canvas)
    assert all(canvas["x"] <= a[0] and a[2] <= canvas["x"] + canvas["width"] + 0.5 for a in labels), (labels, canvas)
    assert watch.errors == []
