"""``tweenlab compare-upscale``'s report.html: groups by image and scale read from results.json, a before/after
divider between any two pictures, zoom, the tables; opened from the file system in headless Chromium."""
from __future__ import annotations

import io
import json
from html.parser import HTMLParser

import numpy as np
import pytest

from imaging import save_image
from tweenlab.cli import main
from tweenlab.html import HtmlReportError, write_compare_page
from tweenlab.html.browser import (SCREENSHOT_WIDTHS, broken_images, browser_missing, browser_required, launch,
                                   open_page, overflow)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("compare") / "out"
    assert main(["compare-upscale", "--out", str(out), "--repeats", "1", "--quiet"]) == 0
    return out, json.loads((out / "results.json").read_text())


@pytest.fixture(scope="module")
def generic(tmp_path_factory):
    """A results.json in the shape of a rows table over two images and two scales, crops beside it."""
    out = tmp_path_factory.mktemp("generic")
    rng = np.random.default_rng(1)
    rows = []
    for image in ("card", "photo"):
        for scale in (2, 4):
            original = f"crops/{image}-{scale}-original.png"
            save_image(rng.integers(0, 256, (24, 32, 3), dtype=np.uint8), out / original)
            for number, method in enumerate(("linear", "catmull-rom", "lanczos3")):
                crop = f"crops/{image}-{scale}-{method}.png"
                save_image(np.full((24, 32, 3), 40 * (number + 1), dtype=np.uint8), out / crop)
                rows.append({"image": image, "method": method, "scale": scale, "psnr": 30.0 + number + scale,
                             "ssim": 0.9 + 0.01 * number, "seconds": 0.001 * (3 - number), "crop": crop,
                             "original_crop": original})
    document = {"rows": rows, "reading": ["**Bold** words from the numbers."]}
    (out / "results.json").write_text(json.dumps(document))
    return out, document


@pytest.fixture(scope="module")
def browser():
    reason = browser_missing()
    if reason:
        if browser_required():
            pytest.fail(f"CI must run the browser tests: {reason}")
        pytest.skip(reason)
    with launch() as chromium:
        yield chromium


class Tags(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))


def tags(path, name: str) -> list[dict]:
    parser = Tags()
    parser.feed(path.read_text())
    return [attributes for tag, attributes in parser.tags if tag == name]


def test_command_writes_rows_with_crops_and_the_page(run):
    out, results = run
    rows = results["rows"]
    assert len(rows) >= 7  # our seven kernels at least
    psnr = [row["psnr"] for row in rows]
    assert psnr == sorted(psnr, reverse=True)  # best first, as the table
    for row in rows:
        assert (out / row["crop"]).is_file() and (out / row["original_crop"]).is_file()
    page = (out / "report.html").read_text()
    for row in rows:
        assert f"{row['psnr']:.2f}" in page
    for attributes in tags(out / "report.html", "img"):
        assert (out / attributes["src"]).is_file() and len(attributes["alt"]) > 10


def test_rows_are_grouped_by_image_and_scale(generic):
    out, document = generic
    page = write_compare_page(out)
    sections = [attributes["id"] for attributes in tags(page, "section") if attributes.get("id", "").startswith("group")]
    assert len(sections) == 4
    text = page.read_text()
    for image in ("card", "photo"):
        for scale in (2, 4):
            assert f"{image}, scale {scale}" in text
    assert "<strong>Bold</strong> words" in text
    options = tags(page, "option")
    # per group: original + 3 methods in each of the two selects, and the zoom factors
    assert sum(1 for option in options if option["value"] in ("0", "1", "2", "3")) >= 4 * 8


def test_bad_documents_name_the_problem(tmp_path):
    with pytest.raises(HtmlReportError, match="results.json: not found"):
        write_compare_page(tmp_path)
    (tmp_path / "results.json").write_text(json.dumps({"rows": [{"psnr": 3}]}))
    with pytest.raises(HtmlReportError, match=r"rows\[0\].*'method'"):
        write_compare_page(tmp_path)
    (tmp_path / "results.json").write_text(json.dumps([{"method": "a", "crop": "missing.png"}]))
    with pytest.raises(HtmlReportError, match="missing.png: not found"):
        write_compare_page(tmp_path)
    (tmp_path / "results.json").write_text(json.dumps([{"method": "a", "crop": "../outside.png"}]))
    with pytest.raises(HtmlReportError, match="inside"):
        write_compare_page(tmp_path)


def test_divider_swaps_pictures_and_moves(generic, browser):
    from PIL import Image

    out, _ = generic
    page_path = write_compare_page(out)
    opened = open_page(browser, page_path)
    page = opened.page
    assert opened.errors == [] and broken_images(page) == []
    pair = page.locator(".pair").first
    assert pair.locator("img.before").get_attribute("src") == "crops/card-2-original.png"
    assert pair.locator("img.after").get_attribute("src") == "crops/card-2-linear.png"
    pair.locator("select.left").select_option("3")
    assert pair.locator("img.before").get_attribute("src") == "crops/card-2-lanczos3.png"
    assert pair.locator(".side.left").inner_text() == "lanczos3"
    assert "lanczos3" in pair.locator("img.before").get_attribute("alt")
    # left = lanczos3 (grey 120), right = linear (grey 40): the divider at 25 % shows 120 left of it, 40 right of it
    pair.locator("input.split").fill("25")
    shot = np.asarray(Image.open(io.BytesIO(pair.locator(".divider").screenshot())).convert("L")).astype(int)
    middle = shot[shot.shape[0] // 2]
    width = len(middle)
    assert abs(middle[int(width * 0.1)] - 120) <= 2 and abs(middle[int(width * 0.6)] - 40) <= 2
    # dragging moves it too
    box = pair.locator(".divider").bounding_box()
    page.mouse.move(box["x"] + box["width"] * 0.8, box["y"] + box["height"] / 2)
    page.mouse.down()
    page.mouse.up()
    assert 75 <= int(pair.locator("input.split").input_value()) <= 85
    # zoom: the crop is 32 pixels wide
    pair.locator("select.zoom").select_option("2")
    assert pair.locator(".divider").bounding_box()["width"] == pytest.approx(64, abs=1)
    assert opened.errors == []
    page.close()


def test_sorting_a_group_table(generic, browser):
    out, document = generic
    opened = open_page(browser, write_compare_page(out))
    page = opened.page
    table = page.locator("#group-0-table")
    table.locator("thead th", has_text="seconds").locator("button").click()
    methods = table.locator("tbody th").all_inner_texts()
    rows = [row for row in document["rows"] if row["image"] == "card" and row["scale"] == 2]
    assert methods == [row["method"] for row in sorted(rows, key=lambda row: row["seconds"])]
    page.close()


@pytest.mark.parametrize("width", SCREENSHOT_WIDTHS)
def test_command_page_fits_the_viewport(run, browser, width, tmp_path_factory):
    out, _ = run
    opened = open_page(browser, out / "report.html", width=width)
    assert opened.errors == [] and broken_images(opened.page) == []
    shot = tmp_path_factory.mktemp("screenshots") / f"compare-{width}.png"
    opened.page.screenshot(path=str(shot), full_page=True)
    print(f"screenshot: {shot}")
    found = overflow(opened.page)
    assert found["document"] <= found["viewport"] and found["outside"] == [], found
    opened.page.close()
