"""``tweenlab render --html``: the sequence as a player, opened from the file system in headless Chromium."""
from __future__ import annotations

import json
import re
from html.parser import HTMLParser

import pytest

from tweenlab.cli import main
from tweenlab.html.browser import SCREENSHOT_WIDTHS, broken_images, open_page, overflow

SPEC = """
title = "a short roll <test>"
fps = 6
width = 96
height = 48
[[keys]]
time = 0.0
rotations = { frw = 0.0 }
[[keys]]
time = 1.0
translation = [0.0, 0.0, -2.0]
rotations = { frw = -30.0 }
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("render")
    spec = folder / "roll.toml"
    spec.write_text(SPEC)
    out = folder / "out"
    assert main(["render", str(spec), "--out", str(out), "--html", "--quiet", "--jobs", "1"]) == 0
    return out, spec


def embedded(path) -> dict:
    class Data(HTMLParser):
        def __init__(self):
            super().__init__()
            self.found, self.current = {}, None

        def handle_starttag(self, tag, attrs):
            attributes = dict(attrs)
            if tag == "script" and attributes.get("type") == "application/json":
                self.current = attributes["id"]

        def handle_data(self, data):
            if self.current:
                self.found[self.current] = json.loads(data)
                self.current = None

    parser = Data()
    parser.feed(path.read_text())
    return parser.found


def test_page_lists_every_frame_at_its_time(run):
    out, _ = run
    sequence = embedded(out / "report.html")["sequence"]
    frames = sequence["frames"]
    files = sorted(path.name for path in out.glob("frame_*.png"))
    assert [frame["file"] for frame in frames] == files
    assert len(files) == 7  # 0 .. 1 s at 6 fps
    assert [frame["time"] for frame in frames] == pytest.approx([index / 6 for index in range(7)])
    assert [frame["is_key"] for frame in frames] == [True] + [False] * 5 + [True]
    assert sequence["fps"] == pytest.approx(6.0)
    text = (out / "report.html").read_text()
    assert "a short roll &lt;test&gt;" in text and "<test>" not in text.split("<script")[0]  # the title escaped
    assert "rotations = { frw = -30.0 }" in text  # the spec, as written


def test_inline_player(run, tmp_path):
    _, spec = run
    out = tmp_path / "inline"
    assert main(["render", str(spec), "--out", str(out), "--html-inline", "--quiet", "--jobs", "1"]) == 0
    frames = embedded(out / "report.html")["sequence"]["frames"]
    assert all(frame["src"].startswith("data:image/png;base64,") for frame in frames)


def test_no_page_without_the_option(run, tmp_path):
    _, spec = run
    out = tmp_path / "plain"
    assert main(["render", str(spec), "--out", str(out), "--quiet", "--jobs", "1"]) == 0
    assert not (out / "report.html").exists()


def test_player_steps_plays_and_pauses(run, browser):
    out, _ = run
    opened = open_page(browser, out / "report.html")
    page = opened.page
    assert opened.errors == [] and broken_images(page) == []
    assert page.get_attribute("#screen", "src") == "frame_0000.png"
    page.click("#next")
    assert page.get_attribute("#screen", "src") == "frame_0001.png"
    assert "t = " in page.get_attribute("#screen", "alt")
    page.click("#previous")
    page.click("#previous")  # wraps to the last frame
    assert page.get_attribute("#screen", "src") == "frame_0006.png"
    page.fill("#frame", "3")
    assert page.get_attribute("#screen", "src") == "frame_0003.png"
    assert "frame 3 of 6" in page.inner_text("#frame-label")
    page.fill("#fps", "30")
    page.click("#play")
    assert page.get_attribute("#play", "aria-pressed") == "true"
    # generous: a loaded machine may hold the first timer tick back (30 fps asks for one in 33 ms)
    page.wait_for_function("document.getElementById('screen').getAttribute('src') !== 'frame_0003.png'", timeout=15000)
    page.click("#play")
    assert page.get_attribute("#play", "aria-pressed") == "false"
    paused = page.get_attribute("#screen", "src")
    page.wait_for_timeout(300)  # nine frame periods at 30 fps: a running player would have moved on
    assert page.get_attribute("#screen", "src") == paused
    assert re.fullmatch(r"frame_000[0-6]\.png", paused)
    assert broken_images(page) == [] and opened.errors == []
    page.close()


@pytest.mark.parametrize("width", SCREENSHOT_WIDTHS)
def test_player_fits_the_viewport(run, browser, width, tmp_path_factory):
    out, _ = run
    opened = open_page(browser, out / "report.html", width=width)
    shot = tmp_path_factory.mktemp("screenshots") / f"render-{width}.png"
    opened.page.screenshot(path=str(shot), full_page=True)
    print(f"screenshot: {shot}")
    found = overflow(opened.page)
    assert found["document"] <= found["viewport"] and found["outside"] == [], found
    opened.page.close()


def test_an_opened_page_names_a_missing_image_but_not_one_the_page_gave_up(browser, tmp_path):
    """``open_page``'s errors name a request that failed (a missing file), not one the page itself gave up: an
    image whose ``src`` changed before it had loaded, as the player's does at 30 fps (Chromium's
    ``net::ERR_ABORTED``; the player test failed on one once).  Stepping is repeated until Chromium gave at
    least one up."""
    import numpy as np

    from imaging import save_image
    from tweenlab.html.browser import ABORTED_BY_THE_PAGE

    for index in range(12):
        save_image(np.random.default_rng(index).integers(0, 256, (400, 600, 3), dtype=np.uint8),
                   tmp_path / f"f{index}.png")
    (tmp_path / "page.html").write_text('<!doctype html><html><body><img id="screen" src="f0.png">'
                                        '<img src="missing.png"></body></html>')
    opened = open_page(browser, tmp_path / "page.html")
    failures = []
    opened.page.on("requestfailed", lambda request: failures.append(request.failure))
    stepping = """() => new Promise(done => {  // a new src every task, faster than the player: 24 steps
        const screen = document.getElementById('screen');
        let step = 0;
        const next = () => {
            screen.src = 'f' + ((step * 5) % 12) + '.png';
            if (++step < 24) setTimeout(next, 0); else done();
        };
        next();
    })"""
    for _round in range(10):
        opened.page.evaluate(stepping)
        opened.page.wait_for_timeout(200)
        if ABORTED_BY_THE_PAGE in failures:
            break
    assert [error for error in opened.errors if "request failed" in error] == [
        f"request failed: {(tmp_path / 'missing.png').as_uri()} (net::ERR_FILE_NOT_FOUND)"]
    assert ABORTED_BY_THE_PAGE in failures  # the case was there to leave out
