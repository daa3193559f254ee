"""The gallery page in a real browser (issue 17): headless Chromium through Playwright opens the
built gallery at 1024x768, as a lecturer's projector shows it, and checks what a static read of
the HTML cannot: no sideways scroll, every image loaded (also when opened at an anchor), a click
enlarges a panel and keys step between its views, code is coloured, type is large enough.

Chromium is Debian's (ci/setup.sh installs it): a machine without it fails here rather than
skipping, since a skipped test would say nothing about the page.

    python tests/apps/gallery/test_gallery_page.py docs/images/gallery.png   # rebuild the docs screenshot
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from wgpu_lighting.apps import cli
from wgpu_lighting.backends.browser import session
from wgpu_lighting.errors import BackendUnavailable

pytestmark = [pytest.mark.xdist_group("gallery_page"), pytest.mark.browser]

VIEWPORT = {"width": 1024, "height": 768}
SIZE = 128


def chromium_path() -> str:
    """The browser backends' own choice (WGPU_LIGHTING_CHROMIUM, else chromium on the PATH); a
    missing one fails the test, since ci/setup.sh installs Debian's chromium."""
    try:
        return session.chromium_path()
    except BackendUnavailable as error:
        pytest.fail(f"the page tests need Chromium: {error}")


def build_gallery(out: Path, size: int = SIZE) -> Path:
    assert cli.main(["gallery", "--out", str(out), "--size", str(size), "--no-progress"]) == 0
    return out / "index.html"


@pytest.fixture(scope="module")
def gallery(tmp_path_factory) -> Path:
    return build_gallery(tmp_path_factory.mktemp("gallery"))


@pytest.fixture(scope="module")
def browser(chromium):
    return chromium  # the worker's one Chromium (tests/conftest.py)


@pytest.fixture
def page(browser):
    page = browser.new_page(viewport=VIEWPORT)
    yield page
    page.close()


IMAGES_LOADED = """() => Array.from(document.querySelectorAll("img[data-image]"))
    .filter(img => !(img.complete && img.naturalWidth > 0)).map(img => img.getAttribute("src"))"""


def test_chromium_is_there():
    assert Path(chromium_path()).exists()


@pytest.mark.slow
def test_no_sideways_scroll_at_1024_and_every_image_loads(page, gallery):
    page.goto(gallery.as_uri(), wait_until="load")
    widths = page.evaluate("() => [document.documentElement.scrollWidth, window.innerWidth]")
    assert widths[0] <= widths[1], f"the page is {widths[0]} px wide in a {widths[1]} px window"
    assert page.evaluate("() => document.querySelectorAll('img[data-image]').length") > 100
    assert page.evaluate(IMAGES_LOADED) == []


def test_panels_wrap_into_rows_that_fit_and_are_large(page, gallery):
    page.goto(gallery.as_uri(), wait_until="load")
    boxes = page.evaluate(
        """() => Array.from(document.querySelectorAll("#lambert_law article.panel"))
        .map(p => { const r = p.getBoundingClientRect(); return [r.left, r.right, r.top]; })"""
    )
    assert len(boxes) == 5 and all(right <= VIEWPORT["width"] for _, right, _ in boxes)
    assert len({round(top) for _, _, top in boxes}) > 1  # the fifth panel (90 degrees) wraps, not scrolls away
    image_width = page.evaluate("() => document.querySelector('a.view.main img').getBoundingClientRect().width")
    assert image_width >= 320
    sizes = page.evaluate(
        """() => ["p.caption", "table.metrics td", "table.metrics th", "a.view", "pre", ".result"]
        .map(s => parseFloat(getComputedStyle(document.querySelector(s)).fontSize))"""
    )
    assert min(sizes) >= 16, sizes


def test_opened_at_an_anchor_its_images_show(page, gallery):
    page.goto(gallery.as_uri() + "#toon", wait_until="load")
    assert page.evaluate("() => window.scrollY") > 1000  # the browser went to the figure
    shown = page.evaluate(
        """() => Array.from(document.querySelectorAll("#toon img[data-image]")).map(img => {
            const r = img.getBoundingClientRect();
            return [img.complete && img.naturalWidth > 0, r.top < window.innerHeight && r.bottom > 0];
        })"""
    )
    assert shown and all(loaded for loaded, _ in shown) and any(visible for _, visible in shown)
    assert page.evaluate(IMAGES_LOADED) == []


def test_a_click_enlarges_a_panel_and_keys_step_between_its_views(page, gallery):
    page.goto(gallery.as_uri() + "#lambert_law", wait_until="load")
    panel = page.locator("#lambert_law article.panel").first
    small = panel.locator("a.view.main img").bounding_box()
    panel.locator("a.view.main img").click()
    zoom = page.locator("#zoom")
    assert zoom.is_visible()
    big = page.locator("#zoom-image")
    page.wait_for_function("() => document.getElementById('zoom-image').naturalWidth > 0")
    box = big.bounding_box()
    assert box["height"] >= 2 * small["height"] and box["height"] >= 0.8 * VIEWPORT["height"] - 80
    assert big.get_attribute("src").endswith("-wgpu.png")
    for key, ending in (
        ("2", "-moderngl.png"),
        ("3", "-diff.png"),
        ("1", "-wgpu.png"),
        ("ArrowRight", "-moderngl.png"),
    ):
        page.keyboard.press(key)
        assert big.get_attribute("src").endswith(ending), key
    assert page.locator('#zoom button[data-view="moderngl"]').get_attribute("aria-pressed") == "true"
    page.keyboard.press("Escape")
    assert not zoom.is_visible()


def test_code_blocks_are_highlighted(page, gallery):
    page.goto(gallery.as_uri(), wait_until="load")
    colours = page.evaluate(
        """() => {
            const pre = document.querySelector('pre.hl'), keyword = pre.querySelector('span.k');
            return [getComputedStyle(pre).color, keyword && getComputedStyle(keyword).color,
                    document.querySelectorAll('pre.hl').length, document.querySelectorAll('pre.hl span').length];
        }"""
    )
    plain, keyword, blocks, spans = colours
    assert keyword is not None and keyword != plain
    assert blocks >= 28 and spans > 50 * blocks


FIRST_SCREEN = """() => {
    const image = document.querySelector("section.figure article.panel a.view.main img").getBoundingClientRect();
    const guide = document.querySelector("details.guide");
    return [image.top, image.bottom, image.width, window.innerHeight, guide.open,
            guide.querySelector("p.legend") !== null, document.querySelector("details.contents nav a") !== null];
}"""


@pytest.mark.parametrize("viewport", [{"width": 1024, "height": 768}, {"width": 1920, "height": 1080}])
def test_the_first_screen_shows_the_first_figure_and_the_guide_is_a_click_away(browser, gallery, viewport):
    page = browser.new_page(viewport=viewport)
    try:
        page.goto(gallery.as_uri(), wait_until="load")
        top, bottom, width, height, guide_open, has_legend, has_contents = page.evaluate(FIRST_SCREEN)
        assert 0 <= top and bottom <= height and width >= 320, (top, bottom, width, height)
        assert not guide_open and has_legend and has_contents  # folded, not gone
        page.locator("details.guide summary").click()
        assert page.locator("details.guide p.legend").is_visible()
    finally:
        page.close()


def first_screens(folder: Path) -> list[Path]:
    """Photograph a gallery's first screen at 1024x768 and 1920x1080 (``python
    tests/apps/gallery/test_gallery_page.py --first-screen DIR``), to look at."""
    from playwright.sync_api import sync_playwright

    index = build_gallery(folder / "gallery", size=224)
    shots = []
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium_path(), args=["--no-sandbox"])
        for width, height in ((1024, 768), (1920, 1080)):
            page = browser.new_page(viewport={"width": width, "height": height})
            page.goto(index.as_uri(), wait_until="load")
            shots.append(folder / f"first-screen-{width}x{height}.png")
            page.screenshot(path=str(shots[-1]))
            page.close()
        browser.close()
    return shots


def screenshot(out_png: Path, anchor: str = "lambert_law") -> None:
    """Build a gallery and photograph it at 1024x768 opened at ``anchor``, as a lecturer projects it."""
    import tempfile

    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as folder, sync_playwright() as playwright:
        index = build_gallery(Path(folder) / "gallery", size=224)
        browser = playwright.chromium.launch(executable_path=chromium_path(), args=["--no-sandbox"])
        page = browser.new_page(viewport=VIEWPORT)
        page.goto(f"{index.as_uri()}#{anchor}", wait_until="load")
        page.screenshot(path=str(out_png))
        browser.close()


if __name__ == "__main__":
    if sys.argv[1:2] == ["--first-screen"]:
        print("\n".join(map(str, first_screens(Path(sys.argv[2])))))
    else:
        screenshot(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("docs/images/gallery.png"))
