"""``tweenlab experiment``'s report.html, opened from the file system in headless Chromium.

The run is small (196x91, every method) and goes through ``tweenlab.cli.main``
so the command's hook is what is tested.  Structure checks read the page's
HTML; the browser checks need Playwright and Debian's chromium (skipped with
the reason on a developer's machine without them, a failure under CI=true).
Screenshots stay in the test's temporary folder (printed with ``-s``).
"""
from __future__ import annotations

import io
import json
import math
import re
import shutil
from html.parser import HTMLParser

import numpy as np
import pytest

from tweenlab.cli import main
from tweenlab.experiment import DIFFERENCE_GAIN, SEED_PSNR
from tweenlab.html import HtmlReportError, write_experiment_page
from tweenlab.html.browser import SCREENSHOT_WIDTHS, broken_images, open_page, overflow
from tweenlab.html.experiment_page import seed_settings

SMALL = ["--width", "196", "--height", "91", "--quiet"]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("experiment") / "run"
    assert main(["experiment", "--out", str(out), *SMALL]) == 0
    return out, json.loads((out / "results.json").read_text())


class Elements(HTMLParser):
    """Every start tag with its attributes, and the JSON data elements' text."""

    def __init__(self):
        super().__init__()
        self.tags: list[tuple[str, dict]] = []
        self.data: dict[str, str] = {}
        self._open = None

    def handle_starttag(self, tag, attrs):
        attributes = dict(attrs)
        self.tags.append((tag, attributes))
        if tag == "script" and attributes.get("type") == "application/json":
            self._open = attributes["id"]

    def handle_data(self, data):
        if self._open:
            self.data[self._open] = self.data.get(self._open, "") + data

    def handle_endtag(self, tag):
        if tag == "script":
            self._open = None


def parse(path) -> Elements:
    parser = Elements()
    parser.feed(path.read_text(encoding="utf-8"))
    return parser


def interpolated(results) -> list[int]:
    return [index for index, key in enumerate(results["settings"]["is_key"]) if not key]


# ------------------------------------------------------------------- the page as written


def test_the_page_embeds_results_json_unchanged(run):
    out, results = run
    page = parse(out / "report.html")
    assert json.loads(page.data["results"]) == results
    data = json.loads(page.data["page-data"])
    assert set(data["images"]) == {"reference", *results["methods"]}
    assert data["difference_gain"] == DIFFERENCE_GAIN


def test_every_image_is_a_file_beside_the_page_and_has_alt_text(run):
    out, results = run
    images = [attributes for tag, attributes in parse(out / "report.html").tags if tag == "img"]
    # the scrubber (reference + each method, and each method's reference under it), two rows of close-ups, the sheet
    methods = len(results["methods"])
    assert len(images) == (1 + 2 * methods) + (1 + methods) + 2 * methods + 1
    for attributes in images:
        assert (out / attributes["src"]).is_file(), attributes["src"]
        assert len(attributes.get("alt", "")) > 10, attributes
    data = json.loads(parse(out / "report.html").data["page-data"])
    frames = len(results["settings"]["frame_times"])
    for name, sources in data["images"].items():
        assert len(sources) == frames
        folder = "reference" if name == "reference" else f"frames/{name}"
        assert sources == [f"{folder}/frame_{index:04d}.png" for index in range(frames)]


def chart_circles(path, chart_id: str) -> list[dict]:
    """The ``<circle>`` attributes of one chart's figure."""
    figure = re.search(f'<figure class="chart" id="{chart_id}">.*?</figure>', path.read_text(), re.S).group(0)
    parser = Elements()
    parser.feed(figure)
    return [attributes for tag, attributes in parser.tags if tag == "circle"]


def test_chart_points_are_the_results_values(run):
    out, results = run
    for field_name in ("psnr", "ssim"):
        circles = chart_circles(out / "report.html", f"chart-{field_name}")
        for name, method in results["methods"].items():
            drawn = [attributes for attributes in circles if attributes["data-series"] == name]
            # infinite PSNR (pose: identical images) is left out of the chart and said so in its note
            finite = [frame for frame in method["frames"] if isinstance(frame[field_name], (int, float))]
            assert [float(c["data-x"]) for c in drawn] == [frame["t"] for frame in finite]
            assert [float(c["data-value"]) for c in drawn] == [frame[field_name] for frame in finite]
        # 196x91 is not the seed's set-up: no seed series
        assert not [c for c in circles if c["data-series"].startswith("seed:")]


def test_seed_series_only_with_the_seeds_settings(run, tmp_path):
    out, results = run
    copy = tmp_path / "seed"
    shutil.copytree(out, copy)
    patched = dict(results, settings=dict(results["settings"], width=784, height=364))
    assert seed_settings(patched["settings"]) and not seed_settings(results["settings"])
    (copy / "results.json").write_text(json.dumps(patched))
    circles = chart_circles(write_experiment_page(copy), "chart-psnr")
    for name, values in SEED_PSNR.items():
        drawn = [float(c["data-value"]) for c in circles if c["data-series"] == f"seed:{name}"]
        assert drawn == list(values)


def test_missing_inputs_name_the_file(run, tmp_path):
    out, _ = run
    with pytest.raises(HtmlReportError, match="results.json: not found"):
        write_experiment_page(tmp_path)
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    (copy / "frames" / "linear" / "frame_0003.png").unlink()
    with pytest.raises(HtmlReportError, match=r"frame_0003\.png: not found"):
        write_experiment_page(copy)
    with pytest.raises(HtmlReportError, match="wheel_crop"):
        write_experiment_page(out, wheel_crop=(0, 0, 500, 10))


def test_inline_page_needs_no_other_file(tmp_path):
    copy = tmp_path / "inline"
    assert main(["experiment", "--out", str(copy), "--methods", "linear,pose", "--html-inline", *SMALL]) == 0
    page = copy / "report.html"
    moved = tmp_path / "alone.html"
    page.rename(moved)
    sources = [attributes["src"] for tag, attributes in parse(moved).tags if tag == "img"]
    assert sources and all(src.startswith("data:image/png;base64,") for src in sources)


# ------------------------------------------------------------------- in the browser


def test_no_console_errors_and_every_image_loads(run, browser):
    out, _ = run
    opened = open_page(browser, out / "report.html")
    assert opened.errors == []
    count = opened.page.evaluate("document.images.length")
    assert count > 10 and broken_images(opened.page) == []
    opened.page.close()


def tile_sources(page) -> dict[str, str]:
    return page.evaluate("""Object.fromEntries(Array.from(document.querySelectorAll('#scrubber .tile'))
        .map(tile => [tile.dataset.method, tile.querySelector('img.over').getAttribute('src')]))""")


def test_slider_and_arrow_keys_move_every_tile_to_the_frame(run, browser):
    out, results = run
    opened = open_page(browser, out / "report.html")
    page = opened.page
    start = results["settings"]["sheet_frame"]
    names = ["reference", *results["methods"]]

    def expect(index):
        wanted = {name: ("reference" if name == "reference" else f"frames/{name}") + f"/frame_{index:04d}.png"
                  for name in names}
        assert tile_sources(page) == wanted
        assert f"frame {index} of " in page.inner_text("#frame-label")

    expect(start)
    page.focus("#frame")
    page.keyboard.press("ArrowRight")
    expect(start + 1)
    page.keyboard.press("End")
    expect(len(results["settings"]["frame_times"]) - 1)
    page.fill("#frame", "5")  # a range input's value, with the input event a drag fires
    expect(5)
    page.click("#previous")
    expect(4)
    # the caption shows that frame's measurements from results.json
    row = interpolated(results).index(5)
    page.fill("#frame", "5")
    linear = results["methods"]["linear"]["frames"][row]
    caption = page.inner_text('#scrubber .tile[data-method="linear"] .measure')
    assert f"PSNR {linear['psnr']:.2f} dB" in caption and f"SSIM {linear['ssim']:.4f}" in caption
    assert page.evaluate("document.images.length") and broken_images(page) == []
    assert opened.errors == []
    page.close()


def test_keys_work_anywhere_on_the_page(run, browser):
    out, results = run
    opened = open_page(browser, out / "report.html")
    page = opened.page
    start = results["settings"]["sheet_frame"]
    page.click("h1")  # the focus on the page, not on a control
    page.keyboard.press("ArrowLeft")
    assert tile_sources(page)["linear"] == f"frames/linear/frame_{start - 1:04d}.png"
    page.keyboard.press("Home")
    assert tile_sources(page)["reference"] == "reference/frame_0000.png"
    page.keyboard.press("d")
    assert page.is_checked("#difference") and "show-difference" in page.get_attribute("#scrubber", "class")
    page.keyboard.press("f")
    assert page.is_checked("#flicker")
    assert opened.errors == []
    page.close()


def test_flicker_swaps_reference_and_method(run, browser):
    out, results = run
    opened = open_page(browser, out / "report.html")
    page = opened.page
    index = results["settings"]["sheet_frame"]
    method_src = f"frames/linear/frame_{index:04d}.png"
    reference_src = f"reference/frame_{index:04d}.png"
    over = '#scrubber .tile[data-method="linear"] img.over'
    assert page.get_attribute(over, "src") == method_src
    page.check("#flicker")
    # src, alt and the tile's state checked in one evaluation: the flicker may turn back at any moment
    # (every 0.5 s), and a loaded machine may delay the timer, hence the generous timeouts
    page.wait_for_function(
        f"(() => {{ const img = document.querySelector('{over}'); "
        f"return img.getAttribute('src') === '{reference_src}' && img.alt.includes('in place of linear') && "
        f"img.closest('.tile').dataset.showing === 'reference'; }})()", timeout=15000)
    page.wait_for_function(f"document.querySelector('{over}').getAttribute('src') === '{method_src}'", timeout=15000)
    page.uncheck("#flicker")
    page.wait_for_timeout(700)
    assert page.get_attribute(over, "src") == method_src
    assert opened.errors == []
    page.close()


def tile_pixels(page, name: str) -> np.ndarray:
    from PIL import Image

    shot = page.locator(f'#scrubber .tile[data-method="{name}"] .stack').screenshot()
    # the box has fractional edges: the outermost rows and columns mix in the white page around it
    return np.asarray(Image.open(io.BytesIO(shot)).convert("RGB")).astype(int)[2:-2, 2:-2]


def test_difference_view_is_black_where_a_method_equals_the_reference(run, browser):
    out, results = run
    opened = open_page(browser, out / "report.html")
    page = opened.page
    page.check("#difference")
    page.wait_for_timeout(200)
    index = results["settings"]["sheet_frame"]
    row = interpolated(results).index(index)
    assert results["methods"]["pose"]["frames"][row]["psnr"] == "inf"
    assert tile_pixels(page, "pose").max() == 0  # identical to the reference: all black
    linear = tile_pixels(page, "linear")
    assert linear.max() > 100  # the chords' error, brightened
    assert (linear.max(axis=2) > 0).mean() < 0.5  # but most of the frame agrees
    assert "|linear - reference|" in page.get_attribute('#scrubber .tile[data-method="linear"] img.over', "alt")
    assert opened.errors == []
    page.close()


def test_chart_in_the_browser_has_one_point_per_frame(run, browser):
    out, results = run
    opened = open_page(browser, out / "report.html")
    points = opened.page.evaluate("""Array.from(document.querySelectorAll('#chart-psnr circle')).map(c =>
        ({series: c.dataset.series, t: Number(c.dataset.x), value: Number(c.dataset.value),
          y: c.getBoundingClientRect().top}))""")
    for name, method in results["methods"].items():
        drawn = [point for point in points if point["series"] == name]
        finite = [frame for frame in method["frames"] if frame["psnr"] != "inf"]
        assert [(p["t"], p["value"]) for p in drawn] == [(f["t"], f["psnr"]) for f in finite]
    # higher PSNR is drawn higher up the page
    ordered = sorted(points, key=lambda point: point["value"])
    assert all(a["y"] >= b["y"] - 1e-6 for a, b in zip(ordered, ordered[1:]))
    if any(frame["psnr"] == "inf" for frame in results["methods"]["pose"]["frames"]):
        assert "pose: 6 points not finite" in opened.page.inner_text("#chart-psnr")
    opened.page.close()


def test_table_sorts_by_a_column(run, browser):
    out, results = run
    opened = open_page(browser, out / "report.html")
    page = opened.page
    page.click("#summary thead th:nth-child(2) button")
    names = page.evaluate("Array.from(document.querySelectorAll('#summary tbody th')).map(cell => cell.textContent)")
    psnr = {name: math.inf if method["mean"]["psnr"] == "inf" else method["mean"]["psnr"]
            for name, method in results["methods"].items()}
    assert names == sorted(psnr, key=psnr.get)
    page.click("#summary thead th:nth-child(2) button")
    names = page.evaluate("Array.from(document.querySelectorAll('#summary tbody th')).map(cell => cell.textContent)")
    assert names == sorted(psnr, key=psnr.get, reverse=True)
    assert page.get_attribute("#summary thead th:nth-child(2)", "aria-sort") == "descending"
    page.close()


@pytest.mark.parametrize("width", SCREENSHOT_WIDTHS)
def test_content_fits_the_viewport(run, browser, width, tmp_path_factory):
    out, _ = run
    opened = open_page(browser, out / "report.html", width=width)
    shots = tmp_path_factory.mktemp("screenshots")
    shot = shots / f"experiment-{width}.png"
    opened.page.screenshot(path=str(shot), full_page=True)
    print(f"screenshot: {shot}")
    found = overflow(opened.page)
    assert found["document"] <= found["viewport"], found
    assert found["outside"] == [], found
    assert shot.stat().st_size > 10_000
    opened.page.close()


def test_inline_page_loads_alone(run, browser, tmp_path):
    out, _ = run
    copy = tmp_path / "inline"
    shutil.copytree(out, copy)
    (copy / "alone").mkdir()
    page = write_experiment_page(copy, inline=True)
    alone = copy / "alone" / "report.html"
    page.rename(alone)
    opened = open_page(browser, alone)
    assert opened.errors == [] and broken_images(opened.page) == []
    assert re.match(r"data:image/png;base64,", opened.page.get_attribute('#scrubber img.over', "src"))
    opened.page.close()
