"""The /playground page in headless Chromium: offline, built from the API, and drawing what it should.

One real uvicorn and one browser serve the module. Screenshots of each view go
to ``$ROTATION_SERVICE_ARTIFACTS`` (default ``artifacts/``). Pixel checks read
the canvases back in the page: the WebGL renderer keeps its drawing buffer.
"""

from __future__ import annotations

import json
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


def fill_components(tab: Page, labels: list[str], values: list[str]) -> None:
    """Type every component of a field at once (one input event), as a paste would: no half-typed states."""
    tab.evaluate(
        """([label, values]) => {
          const inputs = values.map(
            (_, i) => document.querySelector(`#converter-input input[aria-label="${label[i]}"]`));
          inputs.forEach((input, i) => { input.value = values[i]; });
          inputs[inputs.length - 1].dispatchEvent(new Event("input", { bubbles: true }));
        }""",
        [labels, values],
    )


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

    show(tab, "frames")
    tab.wait_for_selector("#frames[data-state=ok]")
    assert_3d_not_blank(tab, "#frames-a-3d")
    assert_3d_not_blank(tab, "#frames-b-3d")
    screenshot(tab, "playground-frames.png")
    show(tab, "skinning")
    tab.wait_for_selector("#skinning[data-state=ok]")
    assert canvas_pixels(tab, "#skin-3d")["distinct"] > 20
    screenshot(tab, "playground-skinning-view.png")

    assert any(url == f"{server.base_url}/v1/formats" for url in watch.urls)
    assert any(url.endswith("/static/playground/vendor/three.module.js") for url in watch.urls)
    assert watch.foreign_urls() == []
    assert watch.errors == []


@pytest.mark.browser
def test_quaternion_shows_euler_zyx_intrinsic_degrees(page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    choose_format(tab, "#converter-input", "quaternion")
    fill_components(tab, [f"quaternion {c}" for c in "wxyz"], ["0.7071068", "0", "0", "0.7071068"])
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


# Bad input, phones and accessibility.

#: In the page: the boxes of a canvas's text labels (data-labels) that overlap another.
OVERLAPPING_LABELS_JS = """(selector) => {
  const boxes = JSON.parse(document.querySelector(selector).dataset.labels || "[]");
  const hits = [];
  boxes.forEach((a, i) => boxes.slice(i + 1).forEach((b) => {
    if (a.left < b.right && b.left < a.right && a.top < b.bottom && b.top < a.bottom) hits.push([a.text, b.text]);
  }));
  return { count: boxes.length, texts: boxes.map((box) => box.text), hits };
}"""

#: In the page: every visible element with its own text whose contrast with its background is below `minimum`.
LOW_CONTRAST_JS = """(minimum) => {
  const rgba = (text) => (text.match(/[\\d.]+/g) || []).map(Number);
  const luminance = ([r, g, b]) => {
    const linear = [r, g, b].map((c) => { c /= 255; return c <= 0.03928 ? c / 12.92 : ((c + 0.055) / 1.055) ** 2.4; });
    return 0.2126 * linear[0] + 0.7152 * linear[1] + 0.0722 * linear[2];
  };
  const background = (node) => {
    for (let at = node; at; at = at.parentElement) {
      const [r, g, b, a = 1] = rgba(getComputedStyle(at).backgroundColor);
      if (a > 0.5) return [r, g, b];
    }
    return [255, 255, 255];
  };
  const failures = [];
  for (const node of document.querySelectorAll("body *")) {
    const own = [...node.childNodes].some((c) => c.nodeType === Node.TEXT_NODE && c.textContent.trim());
    if (!own || !node.getClientRects().length || node.closest("[hidden], .visually-hidden")) continue;
    const style = getComputedStyle(node);
    if (style.visibility === "hidden") continue;
    const [r, g, b, a = 1] = rgba(style.color);
    const under = background(node);
    const ink = [r, g, b].map((c, i) => c * a + under[i] * (1 - a));
    const [hi, lo] = [luminance(ink), luminance(under)].sort((x, y) => y - x);
    const ratio = (hi + 0.05) / (lo + 0.05);
    const text = node.textContent.trim().slice(0, 20);
    const what = `${node.tagName}.${node.className} "${text}" ${style.color}`;
    if (ratio < minimum) failures.push(`${what} ${ratio.toFixed(2)}:1`);
  }
  return failures;
}"""


def v1_requests(watch: PageWatch) -> list[str]:
    return [url for url in watch.urls if "/v1/" in url and not url.endswith("/v1/formats")]


@pytest.mark.browser
def test_2d_view_draws_a_huge_angle_wrapped_with_its_turns(page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    show(tab, "plane")
    values = tab.locator("#plane-values")
    # The drawing's cost does not grow with the angle: 1e8 degrees shows at once (it once froze the tab for 60 s).
    tab.fill("#plane-angle", "1e8")
    expect(values.locator("[data-value=angle]")).to_have_text("-80° (typed 100000000°)", timeout=5_000)
    expect(values.locator("[data-value=turns]")).to_have_text("277778")
    tab.wait_for_selector("#plane[data-state=ok]")
    labels = tab.evaluate(OVERLAPPING_LABELS_JS, "#plane-canvas")
    assert "θ + 277778 turns" in labels["texts"], labels
    assert labels["hits"] == [], labels
    # At 0 and 720 the complex number, +s and the matrix's first column all point along +x: no label on another.
    for angle, turns in (("0", "0"), ("720", "2"), ("-360", "-1"), ("390", "1")):
        tab.fill("#plane-angle", angle)
        expect(values.locator("[data-value=turns]")).to_have_text(turns)
        tab.wait_for_selector("#plane[data-state=ok]")
        labels = tab.evaluate(OVERLAPPING_LABELS_JS, "#plane-canvas")
        assert labels["count"] >= 8 and labels["hits"] == [], (angle, labels)
    screenshot(tab, "playground-2d-720.png")
    assert watch.errors == []


@pytest.mark.browser
@pytest.mark.parametrize("typed", ["0", "abc", "100000", "", "2.5"])
def test_samples_outside_the_limits_are_refused_at_the_field(typed: str, page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    show(tab, "interpolation")
    tab.fill("#interp-samples", typed)
    tab.wait_for_selector("#interpolation[data-state=error]")
    message = tab.locator("#interp-samples-error")
    got = json.dumps(typed) if typed else "nothing"
    expect(message).to_have_text(f"Expected an integer from 2 to 1001 (this page's limit), got {got}")
    assert tab.locator("#interp-samples").get_attribute("aria-invalid") == "true"
    # Nothing ran with a made-up count: no method was asked for samples.
    assert not any(url.endswith("/v1/distance") for url in watch.urls)
    expect(tab.locator("#interp-results tr[data-method]")).to_have_count(0)
    tab.fill("#interp-samples", "5")
    tab.wait_for_selector("#interpolation[data-state=done]")
    expect(message).to_be_hidden()
    expect(tab.locator("#interp-results tr[data-method=slerp]")).to_contain_text("5 samples")
    assert watch.errors == []


@pytest.mark.browser
def test_keyframe_errors_show_once_at_the_field_in_plain_words(page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    show(tab, "interpolation")
    second = tab.locator("#interp-keyframes .keyframe").nth(1)
    second.locator('input[aria-label="time"]').fill("0")
    tab.wait_for_selector("#interpolation[data-state=error]")
    expect(second.locator(".field-error").first).to_have_text(
        "Expected strictly increasing keyframe times, got 0 after 0 at index 1"
    )
    assert tab.locator("#interpolation").get_by_text("Expected strictly increasing").count() == 1
    expect(tab.locator("#interp-results .method-error")).to_have_count(0)
    second.locator('input[aria-label="time"]').fill("soon")
    expect(second.locator(".field-error").first).to_have_text("Expected a number, got 'soon'")
    second.locator('input[aria-label="time"]').fill("1")
    second.locator('input[aria-label="angles [1] about Y"]').fill("ninety")
    expect(second.locator('[data-error-for="angles"]')).to_have_text("Expected a number, got 'ninety'")
    assert tab.locator("#interpolation").get_by_text("Expected a number").count() == 1
    assert "`" not in tab.locator("#interpolation").inner_text()
    assert watch.unexpected_errors() == []


@pytest.mark.browser
def test_interpolation_recomputes_as_you_edit_and_marks_old_results_stale(page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    show(tab, "interpolation")
    tab.select_option("#interp-duration", "800")
    tab.click("[data-preset=euler-lerp]")
    tab.wait_for_selector("#interpolation[data-state=done]")
    slerp = tab.locator("#interp-results tr[data-method=slerp]")
    expect(slerp).to_contain_text("angles = (90, 67.5, 90)")
    # A keyframe edit: the old results are marked stale at once, then replaced, with no Play.
    first = tab.locator("#interp-keyframes .keyframe").first
    first.locator('input[aria-label="angles [1] about Y"]').fill("45")
    assert tab.locator("#interp-results.stale").count() == 1
    expect(tab.locator("#interp-status")).to_contain_text("out of date")
    tab.wait_for_selector("#interpolation[data-state=done]")
    expect(slerp).not_to_contain_text("angles = (90, 67.5, 90)")
    expect(slerp).to_contain_text("angles = (45, 57.3501, 45)")
    expect(tab.locator("#interp-results.stale")).to_have_count(0)
    # A method unticked: its row goes; one ticked: it comes.
    tab.uncheck("[data-method=nlerp]")
    tab.check("[data-method=squad]")
    tab.wait_for_selector("#interpolation[data-state=done]")
    expect(tab.locator("#interp-results tr[data-method=nlerp]")).to_have_count(0)
    expect(tab.locator("#interp-results tr[data-method=squad]")).to_have_count(1)
    assert watch.errors == []


@pytest.mark.browser
def test_play_is_in_sight_at_1280_by_800(page: tuple[Page, PageWatch]) -> None:
    tab, _ = page
    tab.set_viewport_size({"width": 1280, "height": 800})
    show(tab, "interpolation")
    box = tab.locator("#interp-play").bounding_box()
    assert box is not None and box["y"] + box["height"] <= 800, box


@pytest.mark.browser
def test_one_degrees_warning_with_a_switch_to_degrees(page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    tab.select_option("#converter-input select[name=unit]", "rad")
    warning = tab.locator("#converter .warning[data-code=angle_looks_like_degrees]")
    expect(warning).to_have_count(1)
    expect(warning).to_contain_text(
        "The rotation has an angle above 2 pi in unit: rad; if it is in degrees, send unit: deg"
    )
    assert "`" not in tab.locator("#converter").inner_text()
    warning.locator("[data-action=switch-to-degrees]").click()
    tab.wait_for_selector("body[data-converter=ok]")
    expect(warning).to_have_count(0)
    assert tab.locator("#converter-input select[name=unit]").input_value() == "deg"
    expect(tab.locator(".card[data-format=euler] [data-field=angles] output")).to_have_text("(30, 40, 20)")
    # In a keyframe too: one warning at that keyframe's form, none on the methods' rows.
    show(tab, "interpolation")
    first = tab.locator("#interp-keyframes .keyframe").first
    first.locator("select[name=unit]").select_option("rad")
    tab.wait_for_selector("#interpolation[data-state=done]")
    expect(tab.locator("#interpolation .warning[data-code=angle_looks_like_degrees]")).to_have_count(1)
    assert "2 pi" not in tab.locator("#interp-results").inner_text()
    first.locator("[data-action=switch-to-degrees]").click()
    tab.wait_for_selector("#interpolation[data-state=done]")
    expect(tab.locator("#interpolation .warning")).to_have_count(0)
    assert watch.errors == []


@pytest.mark.browser
def test_a_converter_edit_is_one_request(page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    for k in range(5):
        before = len(v1_requests(watch))
        tab.fill('#converter-input input[aria-label="angles [0] about Z"]', str(50 + k))
        expect(tab.locator(".card[data-format=euler] [data-field=angles] output")).to_have_text(f"({50 + k}, 40, 20)")
        tab.wait_for_selector("body[data-converter=ok]")
        sent = v1_requests(watch)[before:]
        assert 1 <= len(sent) <= 2 and all(url.endswith("/v1/convert-many") for url in sent), sent
    # A turn about z: the 2D cards fill in, from the same single request.
    fill_components(tab, [f"angles [{i}] about {a}" for i, a in enumerate("ZYX")], ["30", "0", "0"])
    expect(tab.locator(".card[data-format=angle_2d] [data-field=angle] output")).to_have_text("30")
    assert watch.errors == []


@pytest.mark.browser
def test_phone_layout_has_no_sideways_scroll_and_nothing_collides(page: tuple[Page, PageWatch]) -> None:
    tab, watch = page
    tab.set_viewport_size({"width": 390, "height": 844})
    tops = tab.locator("nav [role=tab]").evaluate_all("tabs => tabs.map((t) => t.getBoundingClientRect().top)")
    assert len(set(tops)) == 1, f"the tab bar wraps: {tops}"
    for view in ("converter", "interpolation", "gimbal", "plane", "frames", "skinning"):
        show(tab, view)
        if view in ("frames", "skinning"):
            tab.wait_for_selector(f"#{view}[data-state=ok]")
        if view == "interpolation":
            tab.select_option("#interp-duration", "800")
            tab.click("[data-preset=euler-lerp]")
            tab.wait_for_selector("#interpolation[data-state=done]")
            plot = tab.evaluate(OVERLAPPING_LABELS_JS, "#interp-plot")
            assert plot["count"] >= 10 and plot["hits"] == [], plot
            boxes = tab.locator("#interp-labels .viewport-label").evaluate_all(
                "tags => tags.map((t) => t.getBoundingClientRect()).map((r) => [r.left, r.top, r.right, r.bottom])"
            )
            assert len(boxes) == 5
            for i, a in enumerate(boxes):
                for b in boxes[i + 1 :]:
                    assert not (a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]), (a, b)
        widths = tab.evaluate("() => [document.documentElement.scrollWidth, window.innerWidth]")
        path = screenshot(tab, f"playground-phone-{view}.png")
        assert widths[0] <= widths[1] == 390, f"{view} scrolls sideways: {widths}, see {path}"
    # The gimbal's box stays in sight while each slider is dragged.
    show(tab, "gimbal")
    for i in range(3):
        slider = tab.locator(f"#gimbal-sliders [data-slider='{i}']")
        slider.scroll_into_view_if_needed()
        handle = slider.bounding_box()
        canvas = tab.locator("#gimbal-3d").bounding_box()
        assert handle is not None and canvas is not None
        assert 0 <= handle["y"] and handle["y"] + handle["height"] <= 844
        assert 0 <= canvas["y"] and canvas["y"] + canvas["height"] <= handle["y"], (i, canvas, handle)
    assert watch.errors == []


@pytest.mark.browser
def test_all_text_has_4_5_to_1_contrast(page: tuple[Page, PageWatch]) -> None:
    tab, _ = page
    failures = []
    for view in ("converter", "interpolation", "gimbal", "plane", "frames", "skinning"):
        show(tab, view)
        if view == "frames":
            tab.select_option("#frames-b", "unreal")  # Euler signs: the longest cell
            tab.wait_for_selector("#frames[data-state=ok]")
        if view == "skinning":
            tab.wait_for_selector("#skinning[data-state=ok]")
        if view == "interpolation":
            tab.select_option("#interp-duration", "800")
            tab.click("[data-preset=matrix-lerp]")
            tab.wait_for_selector("#interpolation[data-state=done]")
        if view == "gimbal":
            tab.click("#gimbal-snaps [data-snap='90']")
            tab.wait_for_selector("#gimbal[data-state=locked]")
        failures += [f"{view}: {failure}" for failure in tab.evaluate(LOW_CONTRAST_JS, 4.5)]
    assert failures == []
    # The slider labels that failed before (#e67e22 at 2.85:1, #16a085 at 3.28:1) are among those checked.
    colours = tab.locator("#gimbal-sliders .slider-name").evaluate_all(
        "names => names.map((n) => getComputedStyle(n).color)"
    )
    assert "rgb(230, 126, 34)" not in colours and "rgb(22, 160, 133)" not in colours and len(colours) == 3


@pytest.mark.browser
def test_results_are_announced_in_a_live_region(page: tuple[Page, PageWatch]) -> None:
    tab, _ = page
    region = tab.locator("#announcer")
    assert region.get_attribute("aria-live") == "polite" and region.get_attribute("role") == "status"
    tab.fill('#converter-input input[aria-label="angles [0] about Z"]', "90")
    expect(region).to_contain_text("Converted to 6 of 10 formats")
    tab.fill('#converter-input input[aria-label="angles [0] about Z"]', "x")
    expect(region).to_contain_text("Not converted: Expected a number, got 'x'")
    show(tab, "plane")
    tab.fill("#plane-angle", "390")
    expect(region).to_have_text("390° is 30° plus 1 whole turns")
    show(tab, "interpolation")
    tab.click("#interp-play")
    expect(region).to_contain_text("Interpolated with 5 methods")


@pytest.mark.browser
def test_tabs_follow_the_aria_tabs_pattern(page: tuple[Page, PageWatch]) -> None:
    tab, _ = page
    tabs = tab.locator("[role=tablist] [role=tab]")
    expect(tabs).to_have_count(6)
    for i in range(6):
        panel_id = tabs.nth(i).get_attribute("aria-controls")
        panel = tab.locator(f"#{panel_id}")
        assert panel.get_attribute("role") == "tabpanel"
        assert panel.get_attribute("aria-labelledby") == tabs.nth(i).get_attribute("id")
    selected = lambda: tabs.evaluate_all("ts => ts.map((t) => t.getAttribute('aria-selected'))")  # noqa: E731
    focused = lambda: tab.evaluate("() => document.activeElement.dataset.view")  # noqa: E731
    assert selected() == ["true", "false", "false", "false", "false", "false"]
    assert tabs.evaluate_all("ts => ts.map((t) => t.tabIndex)") == [0, -1, -1, -1, -1, -1]
    tabs.first.focus()
    for key, view, index in (
        ("ArrowRight", "interpolation", 1),
        ("ArrowRight", "gimbal", 2),
        ("ArrowRight", "plane", 3),
        ("ArrowRight", "frames", 4),
        ("ArrowRight", "skinning", 5),
        ("ArrowRight", "converter", 0),
        ("End", "skinning", 5),
        ("ArrowLeft", "frames", 4),
        ("ArrowLeft", "plane", 3),
        ("Home", "converter", 0),
    ):
        tab.keyboard.press(key)
        assert focused() == view
        assert selected() == ["true" if k == index else "false" for k in range(6)]
        expect(tab.locator(f"#{view}")).to_be_visible()
        assert tab.evaluate("() => location.hash") == f"#{view}"


def frame_cell(tab: Page, side: str, row: str) -> str:
    return tab.locator(f"#frames-numbers [data-side={side}][data-row={row}]").inner_text()


@pytest.mark.browser
def test_frame_view_shows_unity_in_ros_and_follows_each_preset(page: tuple[Page, PageWatch]) -> None:
    # ROS-TCP-Connector (CoordinateSpaces.cs): a Unity point (x, y, z) is (z, -x, y) in ROS FLU and a quaternion
    # (x, y, z, w) is (z, -x, y, -w), the same rotation up to sign.
    tab, watch = page
    before = len(v1_requests(watch))
    show(tab, "frames")
    tab.wait_for_selector("#frames[data-state=ok]")
    assert tab.locator("#frames-a").input_value() == "unity" and tab.locator("#frames-b").input_value() == "ros"
    expect(tab.locator("#frames-numbers [data-side=b][data-row=point]")).to_have_text("(3, -1, 2)")
    assert frame_cell(tab, "a", "quaternion") == "xyzw = (0, 0.707107, 0, 0.707107)"
    assert frame_cell(tab, "b", "quaternion") == "xyzw = (0, 0, -0.707107, 0.707107)"
    assert frame_cell(tab, "a", "euler") == "ZXY extrinsic, deg = (0, 0, 90)"
    assert frame_cell(tab, "b", "euler") == "XYZ extrinsic, rad = (0, 0, -1.570796)"
    assert frame_cell(tab, "a", "frame") == "RUF (left-handed)"
    assert frame_cell(tab, "b", "frame") == "FLU (right-handed)"
    expect(tab.locator("#frames-basis")).to_have_text("[0, 0, 1]\n[-1, 0, 0]\n[0, 1, 0]")
    # Each picture draws its frame's axes in the drawing's FLU: Unity's +x is right (-left), +y up, +z forward.
    axes = {side: json.loads(tab.locator(f"#frames-{side}-3d").get_attribute("data-axes") or "") for side in "ab"}
    assert axes == {"a": [[0, -1, 0], [0, 0, 1], [1, 0, 0]], "b": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}
    expect(tab.locator("#announcer")).to_have_text(
        "unity to ros: quaternion (0, 0, -0.707107, 0.707107), point (3, -1, 2)"
    )

    # Another B: the numbers follow. Unreal (FRU, left-handed like Unity) turns the same way about up: yaw +90.
    tab.select_option("#frames-b", "unreal")
    expect(tab.locator("#frames-numbers [data-side=b][data-row=point]")).to_have_text("(3, 1, 2)")
    assert frame_cell(tab, "b", "quaternion") == "xyzw = (0, 0, 0.707107, 0.707107)"
    assert frame_cell(tab, "b", "euler") == "XYZ extrinsic signs --+, deg = (0, 0, 90)"
    assert json.loads(tab.locator("#frames-b-3d").get_attribute("data-axes") or "") == [
        [1, 0, 0],
        [0, -1, 0],
        [0, 0, 1],
    ]

    # Another A keeps the physical rotation and point, restated in A: OpenCV (RDF, wxyz, no Euler sequence).
    tab.select_option("#frames-a", "opencv")
    expect(tab.locator("#frames-numbers [data-side=a][data-row=point]")).to_have_text("(1, -2, 3)")
    expect(tab.locator("#frames-quaternion input").first).to_have_attribute("aria-label", "quaternion w")
    assert frame_cell(tab, "a", "euler") == "none: opencv has no default Euler sequence"
    expect(tab.locator("#frames-numbers [data-side=b][data-row=point]")).to_have_text("(3, 1, 2)")
    assert frame_cell(tab, "b", "quaternion") == "xyzw = (0, 0, 0.707107, 0.707107)"

    # A bad number: the API's error at the field, the old numbers marked stale.
    tab.fill("#frames-quaternion input[aria-label='quaternion w']", "abc")
    tab.wait_for_selector("#frames[data-state=error]")
    expect(tab.locator("#frames-error")).to_contain_text("Expected a number, got 'abc'")
    expect(tab.locator("#frames-quaternion input[aria-invalid=true]")).to_have_count(1)
    assert tab.locator("#frames-quaternion input[aria-invalid=true]").get_attribute("aria-label") == "quaternion w"
    assert "stale" in (tab.locator("#frames-numbers").get_attribute("class") or "")
    expect(tab.locator("#announcer")).to_contain_text("Frames not converted: Expected a number, got 'abc'")
    tab.fill("#frames-quaternion input[aria-label='quaternion w']", "0.7071068")
    tab.wait_for_selector("#frames[data-state=ok]")
    expect(tab.locator("#frames-error")).to_be_hidden()
    tab.fill("#frames-point input[aria-label='point y']", "y")
    tab.wait_for_selector("#frames[data-state=error]")
    assert tab.locator("#frames-point input[aria-invalid=true]").get_attribute("aria-label") == "point y"
    # every number came from the API: convert-many and change-frame (the axes of each new preset once)
    sent = v1_requests(watch)[before:]
    assert sent and all(url.endswith(("/v1/convert-many", "/v1/change-frame")) for url in sent), sent
    assert watch.unexpected_errors() == []
