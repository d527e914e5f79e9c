"""The generated reports in a real browser (headless Chromium, Debian's package)."""

import shutil
from pathlib import Path

import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
playwright = pytest.importorskip("playwright.sync_api", reason="playwright is not installed "
                                 "(pip install '.[test]')")
if CHROMIUM is None:
    pytest.skip("Debian's chromium is not installed (apt-get install chromium); .ci/run "
                "installs it", allow_module_level=True)

ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


@pytest.fixture(scope="module")
def browser():
    with playwright.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


def _open(browser, path: Path):
    page = browser.new_page(viewport={"width": 1100, "height": 900})
    errors = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    requests = []
    page.on("request", lambda r: requests.append(r.url))
    page.goto(path.resolve().as_uri(), wait_until="load")
    return page, errors, requests


def _not_blank(png: bytes) -> bool:
    import io

    from PIL import Image

    img = Image.open(io.BytesIO(png)).convert("L")
    lo, hi = img.getextrema()
    levels = sum(1 for count in img.histogram() if count)
    return hi - lo > 100 and levels > 20


@pytest.mark.parametrize("page_path", ["index.html", "002/index.html"])
def test_report_renders_without_errors(browser, fast_reports, page_path):
    page, errors, requests = _open(browser, fast_reports / page_path)
    assert _not_blank(page.screenshot(full_page=False))
    assert errors == []
    # everything is inline: no request leaves the file itself
    assert all(r.startswith("file://") or r.startswith("data:") for r in requests), requests
    images_ok = page.evaluate("Array.from(document.images).every(i => i.complete && i.naturalWidth > 0)")
    assert images_ok
    svgs = page.evaluate("Array.from(document.querySelectorAll('svg')).map(s => s.getBBox().width)")
    if page_path != "index.html":
        assert len(svgs) >= 3 and min(svgs) > 100  # every plot laid out with a size
    page.close()


def test_every_link_from_the_index_resolves(browser, fast_reports):
    page, errors, _ = _open(browser, fast_reports / "index.html")
    links = page.evaluate("Array.from(document.querySelectorAll('a')).map(a => a.href)")
    from conftest import DESIGNS

    from suspctl.studies import find_studies

    assert len(links) == len(find_studies(DESIGNS))  # one link per design script
    for href in links:
        target = browser.new_page()
        response = target.goto(href)
        assert response is not None and response.ok, href
        study = href.rstrip("/").split("/")[-2]
        assert target.title().startswith(f"{study} ·"), (href, target.title())
        back = target.evaluate("document.querySelector('a') && document.querySelector('a').href")
        assert back and back.endswith("/index.html")
        target.close()
    assert errors == []
