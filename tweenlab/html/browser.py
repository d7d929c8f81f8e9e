"""Open report pages in headless Chromium (Debian's ``chromium``, driven by Playwright's Python API): checks and
screenshots.  Used by ``tests/test_html_*.py`` and by hand::

    python -m tweenlab.html.browser OUT/report.html --out shots/

writes ``shots/report-1280.png`` and ``shots/report-420.png`` (full-page, 1280
and 420 CSS pixels wide) and prints what the tests check: console errors,
images that did not load, content wider than the viewport.

No browser is downloaded: Playwright is pointed at the system's Chromium
(``TWEENLAB_CHROMIUM``, else the first of ``CHROMIUM_PATHS`` that exists).
"""
from __future__ import annotations

import argparse
import os
import shutil
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

#: Where Debian and friends put Chromium; ``TWEENLAB_CHROMIUM`` overrides.
CHROMIUM_PATHS = ("/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome")
#: Headless, offline, no sandbox (CI runs as root in a container), no GPU.
BROWSER_ARGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update", "--disable-sync")
#: The two widths every page is checked and photographed at (a laptop, a phone).
SCREENSHOT_WIDTHS = (1280, 420)


def find_chromium() -> str | None:
    """The Chromium executable to drive, or None."""
    chosen = os.environ.get("TWEENLAB_CHROMIUM")
    if chosen:
        return chosen if Path(chosen).is_file() else None
    for candidate in CHROMIUM_PATHS:
        if Path(candidate).is_file():
            return candidate
    return shutil.which("chromium")


def browser_missing() -> str | None:
    """Why the pages cannot be opened here (None when they can)."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "Playwright's Python package is not installed (pip install -e '.[browser]')"
    if find_chromium() is None:
        chosen = os.environ.get("TWEENLAB_CHROMIUM")
        if chosen:
            return f"TWEENLAB_CHROMIUM={chosen} is not a file"
        return (f"no Chromium at {', '.join(CHROMIUM_PATHS)} and TWEENLAB_CHROMIUM unset "
                "(Debian: apt-get install chromium)")
    return None


def browser_required() -> bool:
    """True under CI (``CI`` set and not "0"/"false"): there a missing browser fails the tests instead of skipping them."""
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


@contextmanager
def launch():
    """A headless Chromium (Playwright ``Browser``), closed on exit."""
    from playwright.sync_api import sync_playwright

    reason = browser_missing()
    if reason:
        raise RuntimeError(reason)
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=find_chromium(), args=list(BROWSER_ARGS))
        try:
            yield browser
        finally:
            browser.close()


#: Chromium's failure for a request the page itself gave up: an image whose ``src`` changed before it had
#: loaded (the player stepping at 30 fps).  Not an error of the page; a file that is not there fails with
#: ``net::ERR_FILE_NOT_FOUND``, and an image left without its picture is ``broken_images``'.
ABORTED_BY_THE_PAGE = "net::ERR_ABORTED"


@dataclass
class OpenedPage:
    """A page opened from the file system, with every console error and failed request it produced."""

    page: object
    errors: list[str] = field(default_factory=list)


def open_page(browser, path: Path, width: int = 1280, height: int = 900) -> OpenedPage:
    """Open ``path`` (a file) at ``width`` x ``height`` and wait for it and its images to load."""
    page = browser.new_page(viewport={"width": width, "height": height})
    opened = OpenedPage(page)
    page.on("console", lambda message: opened.errors.append(f"console {message.type}: {message.text}")
            if message.type == "error" else None)
    page.on("pageerror", lambda error: opened.errors.append(f"page error: {error}"))
    page.on("requestfailed", lambda request: None if request.failure == ABORTED_BY_THE_PAGE else
            opened.errors.append(f"request failed: {request.url} ({request.failure})"))
    page.goto(Path(path).resolve().as_uri())
    page.wait_for_load_state("load")
    wait_for_images(page)
    return opened


def wait_for_images(page, timeout_ms: float = 10000) -> None:
    """Until every ``<img>`` has finished loading (or failed)."""
    page.wait_for_function("Array.from(document.images).every(image => image.complete)", timeout=timeout_ms)


def broken_images(page) -> list[str]:
    """The ``src`` (shortened) of every image that did not load (naturalWidth 0)."""
    return page.evaluate("""Array.from(document.images).filter(image => !(image.complete && image.naturalWidth > 0))
        .map(image => (image.getAttribute('src') || '').slice(0, 80))""")


def overflow(page) -> dict:
    """The document's width against the viewport's, and every element reaching past the viewport's edges.

    An element inside a box that clips or scrolls horizontally (a wide table's
    scrolling box, a close-up's window) is judged by that box, not by itself.
    """
    return page.evaluate("""(() => {
        const width = document.documentElement.clientWidth;
        const outside = [];
        const clipped = element => {
            for (let parent = element.parentElement; parent && parent !== document.body; parent = parent.parentElement)
                if (getComputedStyle(parent).overflowX !== 'visible') return true;
            return false;
        };
        for (const element of document.body.querySelectorAll('*')) {
            if (clipped(element)) continue;
            const box = element.getBoundingClientRect();
            if (box.width > 0 && (box.right > width + 0.5 || box.left < -0.5))
                outside.push(element.tagName.toLowerCase() + (element.id ? '#' + element.id : '') +
                             (element.className && typeof element.className === 'string' ? '.' + element.className : '') +
                             ' ' + Math.round(box.left) + '..' + Math.round(box.right));
        }
        return {viewport: width, document: document.documentElement.scrollWidth, outside: outside.slice(0, 10)};
    })()""")


def screenshots(browser, path: Path, out_dir: Path, widths=SCREENSHOT_WIDTHS) -> dict[int, dict]:
    """Full-page screenshots of ``path`` at each width into ``out_dir``; per width the checks' findings."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    findings = {}
    for width in widths:
        opened = open_page(browser, path, width=width)
        shot = out_dir / f"{Path(path).stem}-{width}.png"
        opened.page.screenshot(path=str(shot), full_page=True)
        findings[width] = {"screenshot": shot, "errors": opened.errors, "broken_images": broken_images(opened.page),
                           **overflow(opened.page)}
        opened.page.close()
    return findings


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tweenlab.html.browser",
                                     description="Screenshot report pages in headless Chromium and check them.")
    parser.add_argument("pages", nargs="+", help="report.html files")
    parser.add_argument("--out", required=True, help="folder for the screenshots")
    args = parser.parse_args(argv)
    reason = browser_missing()
    if reason:
        print(f"cannot open a browser: {reason}")
        return 2
    failed = False
    with launch() as browser:
        for number, page in enumerate(args.pages):
            out = Path(args.out) / (f"{number}-{Path(page).parent.name}" if len(args.pages) > 1 else "")
            for width, found in screenshots(browser, Path(page), out).items():
                bad = found["errors"] or found["broken_images"] or found["outside"] or found["document"] > found["viewport"]
                failed |= bool(bad)
                print(f"{page} at {width}px: {found['screenshot']}; errors {found['errors'] or 'none'}; broken images "
                      f"{found['broken_images'] or 'none'}; document {found['document']}px in {found['viewport']}px"
                      + (f"; outside: {found['outside']}" if found["outside"] else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
