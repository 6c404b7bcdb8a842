"""The /playground page in headless Chromium: offline, built from the API, and drawing what it should.

One real uvicorn and one browser serve the module. Screenshots of each view go
to ``$ROTATION_SERVICE_ARTIFACTS`` (default ``artifacts/``). Pixel checks read
the canvases back in the page: the WebGL renderer keeps its drawing buffer.
"""

from __future__ import annotations

import re
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Browser, Page, Playwright, expect, sync_playwright

from browser_support import PageWatch, artifacts_dir, launched, watched_page
from infra_support import ServerProcess, asgi_client, running_server
from service.app import create_app
from service.routes.playground import PLAYGROUND_ASSETS_DIR
from service.settings import Settings

# WebGL without a GPU: ANGLE on SwiftShader, asked for rather than fallen back to.
WEBGL_ARGS = ("--use-angle=swiftshader", "--enable-unsafe-swiftshader")
TIMEOUT_MS = 20_000
CDN_HOSTS = re.compile(rb"cdn\.jsdelivr|unpkg|cdnjs|gstatic\.com|googleapis|esm\.sh|skypack")
#: Chromium logs every HTTP error response of a fetch; expected where the test asks the API for a 422.
EXPECTED_422 = "Failed to load resource: the server responded with a status of 422 (Unprocessable Entity)"

# In the page: a canvas (WebGL or 2D) drawn onto a 2D canvas; distinct colours, and
# pixels near each given colour.
CANVAS_PIXELS_JS = """([selector, colours]) => {
  const source = document.querySelector(selector);
  const copy = document.createElement("canvas");
  copy.width = source.width;
  copy.height = source.height;
  const context = copy.getContext("2d");
  context.drawImage(source, 0, 0);
  const pixels = context.getImageData(0, 0, copy.width, copy.height).data;
  const distinct = new Set();
  const near = colours.map(() => 0);
  const targets = colours.map((hex) => [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16)));
  for (let i = 0; i < pixels.length; i += 4) {
    distinct.add((pixels[i] << 16) | (pixels[i + 1] << 8) | pixels[i + 2]);
    targets.forEach(([r, g, b], k) => {
      const hit = Math.abs(pixels[i] - r) < 10 && Math.abs(pixels[i + 1] - g) < 10 && Math.abs(pixels[i + 2] - b) < 10;
      if (hit) near[k]++;
    });
  }
  return { width: copy.width, height: copy.height, distinct: distinct.size, near };
}"""

# Method colours of js/interpolation.js, to find each method's line on the plot.
METHOD_COLOURS = {
    "slerp": "#1f6fb4",
    "nlerp": "#e8800c",
    "nlerp_blow": "#2a9d3a",
    "lerp_euler": "#d62728",
    "lerp_matrix": "#8e5cc4",
    "squad": "#8c564b",
    "spline": "#d84ea8",
    "bezier": "#139fb0",
}
# The 3D box's +x, +y and +z face colours (js/view3d.js); shading changes them, so check distinct colours too.
FACE_COLOURS = ["#d94f3d", "#3f9e4d", "#2f7fd1"]


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    with running_server(
        tmp_path_factory.mktemp("playground-server"), {"ROTATION_SERVICE_LOG_LEVEL": "warning"}
    ) as process:
        yield process


@pytest.fixture(scope="module")
def playwright() -> Iterator[Playwright]:
    with sync_playwright() as driver:
        yield driver


@pytest.fixture(scope="module")
def browser(playwright: Playwright) -> Iterator[Browser]:
    with launched(playwright, TIMEOUT_MS, WEBGL_ARGS) as chromium:
        yield chromium


@pytest.fixture
def page(browser: Browser, server: ServerProcess) -> Iterator[tuple[Page, PageWatch]]:
    """A fresh tab on /playground, ready (catalogue read, first conversion shown)."""
    expect.set_options(timeout=TIMEOUT_MS)
    with watched_page(browser, TIMEOUT_MS, ignored=frozenset({EXPECTED_422})) as (tab, watch):
        response = tab.goto(f"{server.base_url}/playground")
        assert response is not None and response.status == 200
        tab.wait_for_selector("body[data-ready=true][data-converter=ok]")
        yield tab, watch


def canvas_pixels(tab: Page, selector: str, colours: list[str] | tuple[str, ...] = ()) -> dict[str, object]:
    return tab.evaluate(CANVAS_PIXELS_JS, [selector, list(colours)])


def assert_3d_not_blank(tab: Page, selector: str, wait_seconds: float = 10.0) -> None:
    # A view just shown is laid out and drawn on a later animation frame: poll, bounded in time.
    deadline = time.monotonic() + wait_seconds
    pixels = canvas_pixels(tab, selector, FACE_COLOURS)
    while pixels["distinct"] <= 50 and time.monotonic() < deadline:
        tab.wait_for_timeout(200)
        pixels = canvas_pixels(tab, selector, FACE_COLOURS)
    assert pixels["width"] > 100 and pixels["height"] > 100, pixels
    # The clear colour alone is 1 colour; the triad, labels and shaded box give hundreds.
    assert pixels["distinct"] > 50, f"{selector} looks blank: {pixels}"


def screenshot(tab: Page, name: str) -> Path:
    path = artifacts_dir() / name
    tab.screenshot(path=str(path), full_page=True)
    return path


def readme_screenshot(tab: Page) -> None:
    """The README's picture (copy it to docs/playground.png): the Euler preset halfway, at 1200 x 900."""
    tab.set_viewport_size({"width": 1200, "height": 900})
    tab.eval_on_selector("#interp-t", "slider => { slider.value = '500'; slider.dispatchEvent(new Event('input')); }")
    expect(tab.locator("#interp-t-value")).to_have_text("0.500")
    tab.evaluate("() => window.scrollTo(0, 0)")
    tab.screenshot(path=str(artifacts_dir() / "playground-readme.png"))
    tab.set_viewport_size({"width": 1280, "height": 900})


def show(tab: Page, view: str) -> None:
    tab.click(f"nav [data-view={view}]")
    expect(tab.locator(f"#{view}")).to_be_visible()


def choose_format(tab: Page, form: str, format_name: str) -> None:
    tab.select_option(f"{form} select[name=format]", format_name)
    tab.wait_for_selector("body[data-converter=ok]")


# No browser: the route and the vendored files.


@pytest.mark.parametrize("root_path", ["", "/rotation"])
def test_page_points_at_its_assets_under_root_path(root_path: str) -> None:
    with asgi_client(create_app(Settings()), root_path=root_path) as client:
        response = client.get(root_path + "/playground")
        assert response.status_code == 200
        html = response.text
        for asset in ("static/playground/js/main.js", "static/playground/playground.css"):
            assert f'"{root_path}/{asset}"' in html
            assert client.get(f"{root_path}/{asset}").status_code == 200
        for module in ("js/api.js", "vendor/three.module.js", "vendor/OrbitControls.js"):
            assert client.get(f"{root_path}/static/playground/{module}").status_code == 200
    assert f'data-root="{root_path}"' in html
    assert "{{ROOT}}" not in html and "https://" not in html
    policy = response.headers["content-security-policy"]
    assert "default-src 'self'" in policy and "connect-src 'self'" in policy and "script-src 'self';" in policy


def test_three_is_vendored_with_its_licence_and_no_cdn() -> None:
    vendor = PLAYGROUND_ASSETS_DIR / "vendor"
    assert "MIT License" in (vendor / "three-LICENSE").read_text(encoding="utf-8")
    assert (vendor / "VERSIONS").read_text(encoding="utf-8").startswith("three ")
    for path in [*vendor.glob("*.js"), *(PLAYGROUND_ASSETS_DIR / "js").glob("*.js")]:
        content = path.read_bytes()
        assert CDN_HOSTS.search(content) is None, path
        assert b"from 'three'" not in content and b'from "three"' not in content, path


# In the browser.


@pytest.mark.browser
def test_every_view_loads_offline_without_console_errors(server: ServerProcess, page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    expect(tab.locator("#converter")).to_be_visible()
    # The converter's form and cards come from GET /v1/formats: one card per format.
    assert tab.locator("#converter-outputs .card").count() == 10
    assert_3d_not_blank(tab, "#converter-3d")
    screenshot(tab, "playground-converter.png")

    show(tab, "interpolation")
    tab.select_option("#interp-duration", "800")
    tab.click("#interp-play")
    tab.wait_for_selector("#interpolation[data-state=done]")
    assert_3d_not_blank(tab, "#interp-3d")
    screenshot(tab, "playground-interpolation.png")

    show(tab, "gimbal")
    tab.wait_for_selector("#gimbal[data-state=free]")
    assert_3d_not_blank(tab, "#gimbal-3d")
    screenshot(tab, "playground-gimbal.png")

    show(tab, "plane")
    tab.wait_for_selector("#plane[data-state=ok]")
    assert canvas_pixels(tab, "#plane-canvas")["distinct"] > 20
    screenshot(tab, "playground-2d.png")

    assert any(url == f"{server.base_url}/v1/formats" for url in watch.urls)
    assert any(url.endswith("/static/playground/vendor/three.module.js") for url in watch.urls)
    assert watch.foreign_urls() == []
    assert watch.errors == []


@pytest.mark.browser
def test_quaternion_shows_euler_zyx_intrinsic_degrees(page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    choose_format(tab, "#converter-input", "quaternion")
    for component, value in zip("wxyz", ["0.7071068", "0", "0", "0.7071068"], strict=True):
        tab.fill(f'#converter-input input[aria-label="quaternion {component}"]', value)
    euler = tab.locator("#converter-outputs .card[data-format=euler]")
    expect(euler.locator("[data-field=angles] output")).to_have_text("(90, 0, 0)")
    assert euler.locator("select[name=sequence]").input_value() == "ZYX"
    assert euler.locator("select[name=frame]").input_value() == "intrinsic"
    assert euler.locator("select[name=unit]").input_value() == "deg"
    # A turn about z also has 2D forms.
    expect(tab.locator(".card[data-format=angle_2d] [data-field=angle] output")).to_have_text("90")
    # Another convention on the card: the same rotation, stated in it.
    euler.locator("select[name=unit]").select_option("rad")
    expect(euler.locator("[data-field=angles] output")).to_have_text("(1.570796, 0, 0)")
    assert watch.errors == []


@pytest.mark.browser
def test_invalid_input_shows_the_api_error_next_to_the_field(page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    choose_format(tab, "#converter-input", "quaternion")
    tab.fill('#converter-input input[aria-label="quaternion x"]', "1")
    message = tab.locator('#converter-input [data-error-for="quaternion"]')
    expect(message).to_contain_text("Expected a unit quaternion (|quaternion| = 1 ± 1e-06), got |quaternion| = ")
    assert tab.locator("#converter-input input[aria-invalid=true]").count() == 4
    tab.fill('#converter-input input[aria-label="quaternion y"]', "abc")
    expect(message).to_contain_text("Expected a number")
    # The API names the component: only that input is marked.
    expect(tab.locator("#converter-input input[aria-invalid=true]")).to_have_count(1)
    assert tab.locator("#converter-input input[aria-invalid=true]").get_attribute("aria-label") == "quaternion y"
    screenshot(tab, "playground-converter-error.png")
    for component, value in zip("wxyz", ["0.7071068", "0", "0", "0.7071068"], strict=True):
        tab.fill(f'#converter-input input[aria-label="quaternion {component}"]', value)
    expect(message).to_be_hidden()
    expect(tab.locator("#converter-input input[aria-invalid=true]")).to_have_count(0)
    assert watch.unexpected_errors() == []


@pytest.mark.browser
def test_gimbal_lock_shows_the_api_warning(page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    choose_format(tab, "#converter-input", "euler")
    for i, value in enumerate(["10", "90", "20"]):
        tab.fill(f'#converter-input input[aria-label="angles [{i}] about {"ZYX"[i]}"]', value)
    warning = tab.locator(".card[data-format=euler] .warning[data-code=gimbal_lock]")
    expect(warning).to_contain_text("Gimbal lock: the middle angle is +-90 degrees")
    expect(tab.locator(".card[data-format=euler] [data-field=angles] output")).to_have_text("(-10, 90, 0)")
    assert watch.errors == []


@pytest.mark.browser
@pytest.mark.parametrize("preset", ["angle-wrap", "euler-lerp", "matrix-lerp", "blow", "four-keys"])
def test_interpolation_preset_plays_and_plots_speed(preset: str, page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    show(tab, "interpolation")
    tab.select_option("#interp-duration", "800")
    tab.click(f"[data-preset={preset}]")
    tab.wait_for_selector("#interpolation[data-state=done]")
    rows = tab.locator("#interp-results tr[data-method]")
    methods = rows.evaluate_all("rows => rows.map(r => [r.dataset.method, r.dataset.ok])")
    plotted = [method for method, ok in methods if ok == "true"]
    assert plotted, methods
    pixels = canvas_pixels(tab, "#interp-plot", [METHOD_COLOURS[m] for m in plotted])
    assert pixels["distinct"] > 20, pixels
    # Lines of equal speeds overlap, so only the last one drawn is sure to show whole.
    assert pixels["near"][-1] > 100 and sum(pixels["near"]) > 200, pixels
    assert_3d_not_blank(tab, "#interp-3d")
    assert tab.locator("#interp-t-value").inner_text() != "0.000"

    def row(method: str) -> str:
        return tab.locator(f"#interp-results tr[data-method={method}]").inner_text()

    if preset == "angle-wrap":
        assert all(ok == "true" for _, ok in methods)
        assert "0 to 0" in row("lerp_euler") and "0 to 0" in row("slerp")
    elif preset == "euler-lerp":
        assert "angles = (45, 67.5, 45)" in row("lerp_euler")
        assert "angles = (90, 67.5, 90)" in row("slerp")
        readme_screenshot(tab)
        tab.select_option("#interp-layout", "overlay")
        expect(tab.locator("#interp-labels .viewport-label")).to_have_count(len(plotted))
        assert_3d_not_blank(tab, "#interp-3d")
    elif preset == "matrix-lerp":
        assert dict(methods)["lerp_matrix"] == "false"
        error = tab.locator("#interp-results tr[data-method=lerp_matrix] .method-error")
        expect(error).to_have_text(
            "Expected a lerped matrix that Gram-Schmidt can orthonormalise, got a first column of length 0 at t = 0.5 "
            "(index 50)"
        )
        expect(tab.locator("#interp-results tr[data-method=nlerp] .method-error")).to_contain_text(
            "Expected consecutive keyframes less than 180 degrees apart for nlerp in 2D"
        )
        assert dict(methods)["slerp"] == "true" and dict(methods)["lerp_euler"] == "true"
        assert "t = 0.5: matrix = [1, 0]" in row("lerp_euler")
        assert watch.unexpected_errors() == []
        assert watch.errors.count(EXPECTED_422) == 2
    screenshot(tab, f"playground-interpolation-{preset}.png")
    if preset != "matrix-lerp":
        assert watch.errors == []


@pytest.mark.browser
def test_gimbal_sliders_turn_about_one_axis_at_middle_90(page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    show(tab, "gimbal")
    tab.wait_for_selector("#gimbal[data-state=free]")
    tab.click("#gimbal-snaps [data-snap='90']")
    tab.wait_for_selector("#gimbal[data-state=locked]")
    expect(tab.locator("#gimbal-notice")).to_contain_text(
        "sliders 1 and 3 now turn the box about the same axis (0, 0, 1)"
    )
    expect(tab.locator("#gimbal-warning")).to_contain_text("API: Gimbal lock")
    same = tab.locator("#gimbal-axes tr[data-slider]").evaluate_all("rows => rows.map(r => r.dataset.sameAxis)")
    assert same == ["true", "false", "true"]
    assert_3d_not_blank(tab, "#gimbal-3d")
    screenshot(tab, "playground-gimbal-lock.png")
    # Extrinsic: the same lock at the same middle angle.
    tab.select_option("#gimbal-frame", "extrinsic")
    tab.wait_for_selector("#gimbal[data-state=locked]")
    tab.click("#gimbal-snaps [data-snap='30']")
    tab.wait_for_selector("#gimbal[data-state=free]")
    expect(tab.locator("#gimbal-notice")).to_be_hidden()
    expect(tab.locator("#gimbal-warning")).to_be_hidden()
    assert watch.errors == []


@pytest.mark.browser
def test_2d_view_shows_both_spinors(page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    show(tab, "plane")
    tab.fill("#plane-angle", "390")
    values = tab.locator("#plane-values")
    expect(values.locator("[data-value=angle]")).to_have_text("30° (typed 390°)")
    expect(values.locator("[data-value=complex]")).to_have_text("(0.866025, 0.5)")
    expect(values.locator("[data-value=spinor]")).to_have_text("(0.965926, 0.258819)")
    expect(values.locator("[data-value=spinor-negative]")).to_have_text("(-0.965926, -0.258819)")
    # 195° is the half angle of 390°: the spinor's other sign, though the rotation is 30°.
    expect(values.locator("[data-value=half]")).to_have_text("195°, which is −s")
    assert canvas_pixels(tab, "#plane-canvas")["distinct"] > 20
    tab.fill("#plane-angle", "ninety")
    expect(tab.locator("#plane-error")).to_contain_text("Expected a number")
    assert watch.unexpected_errors() == []
