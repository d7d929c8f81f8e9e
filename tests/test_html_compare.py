"""``tweenlab compare-upscale``'s report.html, built from the command's own results.json (schema
``tweenlab.compare-upscale/1``): the tables hold the document's numbers, the divider offers the original, the
low-res input and each method (picture, difference map, SSIM map) of every crop; opened from the file system in
headless Chromium, the divider shows the chosen pictures (pixels), zooms, the tables sort, nothing overflows."""
from __future__ import annotations

import base64
import io
import json
import shutil
from html.parser import HTMLParser

import numpy as np
import pytest

from imaging import load_image, save_image
from tweenlab.cli import main
from tweenlab.html import HtmlReportError, write_compare_page
from tweenlab.html.browser import SCREENSHOT_WIDTHS, broken_images, open_page, overflow, wait_for_images
from tweenlab.html.page import inline_markdown

METHODS = ("linear", "bicubic (matlab)", "lanczos3")
SCALES = (2, 3)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """The real command on two small photographs (scikit-image's, 120 x 96) at x2 and x3, three of our methods."""
    from skimage import data

    base = tmp_path_factory.mktemp("compare")
    photos = base / "photos"
    photos.mkdir()
    save_image(data.astronaut()[100:196, 150:270], photos / "astronaut.png")
    save_image(data.chelsea()[50:146, 100:220], photos / "chelsea.png")
    out = base / "out"
    assert main(["compare-upscale", str(photos), "--scale", *map(str, SCALES), "--methods", *METHODS,
                 "--peers", "none", "--repeats", "1", "--out", str(out), "--quiet"]) == 0
    return out, json.loads((out / "results.json").read_text())


class Page(HTMLParser):
    """Every start tag (with its attributes), every table's rows of cell texts (by id), the JSON data elements."""

    def __init__(self, text: str):
        super().__init__()
        self.tags, self.tables, self.data = [], {}, {}
        self._table = self._row = self._cell = self._script = None
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        attributes = dict(attrs)
        self.tags.append((tag, attributes))
        if tag == "table":
            self._table = self.tables.setdefault(attributes.get("id"), [])
        elif tag == "tr" and self._table is not None:
            self._row = []
            self._table.append(self._row)
        elif tag in ("td", "th") and self._row is not None:
            self._cell = []
        elif tag == "script" and attributes.get("type") == "application/json":
            self._script = (attributes["id"], [])

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self._row.append("".join(self._cell).strip())
            self._cell = None
        elif tag == "table":
            self._table = self._row = None
        elif tag == "script" and self._script is not None:
            self.data[self._script[0]] = json.loads("".join(self._script[1]))
            self._script = None

    def handle_data(self, text):
        if self._cell is not None:
            self._cell.append(text)
        if self._script is not None:
            self._script[1].append(text)

    def all(self, name: str) -> list[dict]:
        return [attributes for tag, attributes in self.tags if tag == name]


def parse(path) -> Page:
    return Page(path.read_text(encoding="utf-8"))


def images_in_row_order(results) -> list[tuple[str, str]]:
    return list(dict.fromkeys((row["dataset"], row["image"]) for row in results["rows"]))


def test_page_holds_every_number_of_results_json(run):
    out, results = run
    page = parse(out / "report.html")
    assert page.data["results"] == results  # embedded unchanged: one source
    images = images_in_row_order(results)
    assert len(images) == 2
    for number, (dataset, image) in enumerate(images):
        for scale in SCALES:
            rows = [row for row in results["rows"] if (row["dataset"], row["image"], row["scale"]) == (dataset, image, scale)]
            body = page.tables[f"image-{number}-x{scale}-table"][1:]  # without the header
            assert [cells[0] for cells in body] == [row["method"] for row in rows]
            header = page.tables[f"image-{number}-x{scale}-table"][0]
            psnr, ssim = header.index("PSNR (dB)"), header.index("SSIM")
            assert [cells[psnr] for cells in body] == [f"{row['psnr']:.3f}" for row in rows]
            assert [cells[ssim] for cells in body] == [f"{row['ssim']:.4f}" for row in rows]
    # one dataset-mean table per dataset and scale, best first as in results.json
    means = [table for name, table in page.tables.items() if name.startswith("means-")]
    assert len(means) == len({(m["dataset"], m["scale"]) for m in results["means"]}) == len(SCALES)
    shown = [(cells[0], cells[3]) for table in means for cells in table[1:]]
    assert shown == [(m["method"], f"{m['psnr']:.3f}") for m in results["means"]]
    # one divider per crop, each with its own scores and the original, the low-res input and every method
    pairs = page.all("figure")
    pairs = [attributes for attributes in pairs if attributes.get("class") == "pair"]
    assert len(pairs) == len(results["crops"]) > 0
    assert {crop["scale"] for crop in results["crops"]} == {results["sheet_scale"]}
    by_reference = {crop["reference"]: crop for crop in results["crops"]}
    for entry in page.data["page-data"]["crops"]:
        crop = by_reference[entry["options"][0]["src"]["crop"]]
        assert {m["method"] for m in crop["methods"]} == set(METHODS)
        labels = [option["label"] for option in entry["options"]]
        assert labels == ["original", "low-res input", *(m["method"] for m in crop["methods"])]
        assert entry["options"][1]["src"] == {"crop": crop["low_res"]}
        for option, method in zip(entry["options"][2:], crop["methods"]):
            assert option["src"] == {name: method[name] for name in ("crop", "difference", "ssim_map")}
            assert f"{method['psnr']:.2f} dB" in option["caption"]
        scores = page.tables[f"{entry['id']}-table"][1:]
        assert scores == [[m["method"], f"{m['psnr']:.3f}", f"{m['ssim']:.4f}"] for m in crop["methods"]]
    # every picture is a file beside the page, with alt text; every sheet is shown
    sources = set()
    for attributes in page.all("img"):
        assert (out / attributes["src"]).is_file() and len(attributes["alt"]) > 20
        sources.add(attributes["src"])
    assert {sheet["path"] for sheet in results["sheets"]} <= sources
    text = (out / "report.html").read_text(encoding="utf-8")
    for line in results["reading"]:
        assert inline_markdown(line.strip()) in text


def test_inline_page_embeds_every_picture(run, tmp_path):
    out, results = run
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    page = parse(write_compare_page(copy, inline=True))
    for attributes in page.all("img"):
        assert attributes["src"].startswith("data:image/png;base64,")
    crop = results["crops"][0]
    first = page.data["page-data"]["crops"][0]["options"]
    sources = [source for option in first for source in option["src"].values()]
    assert all(source.startswith("data:image/png;base64,") for source in sources)
    embedded = base64.b64decode(first[2]["src"]["difference"].split(",", 1)[1])
    assert embedded == (copy / crop["methods"][0]["difference"]).read_bytes()


def test_bad_documents_name_the_problem(run, tmp_path):
    out, results = run
    with pytest.raises(HtmlReportError, match="results.json: not found"):
        write_compare_page(tmp_path)
    (tmp_path / "results.json").write_text("{")
    with pytest.raises(HtmlReportError, match="not JSON"):
        write_compare_page(tmp_path)
    (tmp_path / "results.json").write_text(json.dumps([{"method": "a", "psnr": 3}]))  # the old, schema-less shape
    with pytest.raises(HtmlReportError, match="schema None, expected 'tweenlab.compare-upscale/1'"):
        write_compare_page(tmp_path)

    def broken(change):
        document = json.loads(json.dumps(results))
        change(document)
        return document

    with pytest.raises(HtmlReportError, match=r"rows\[1\] has no 'psnr'"):
        write_compare_page(out, broken(lambda d: d["rows"][1].pop("psnr")))
    with pytest.raises(HtmlReportError, match=r"crops\[0\]\.methods\[1\] has no 'ssim_map'"):
        write_compare_page(out, broken(lambda d: d["crops"][0]["methods"][1].pop("ssim_map")))
    with pytest.raises(HtmlReportError, match="means is not a list"):
        write_compare_page(out, broken(lambda d: d.update(means=None)))
    with pytest.raises(HtmlReportError, match="inside"):
        write_compare_page(out, broken(lambda d: d["crops"][0].update(low_res="../outside.png")))
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    (copy / "report.html").unlink()
    missing = results["crops"][-1]["methods"][-1]["ssim_map"]
    (copy / missing).unlink()
    with pytest.raises(HtmlReportError, match=f"{missing}: not found"):
        write_compare_page(copy)
    assert not (copy / "report.html").exists()  # refused before anything is written


def _pixels(locator) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(locator.screenshot())).convert("RGB")).astype(int)


def _rgb(path) -> np.ndarray:
    picture = load_image(path)
    return np.repeat(picture[..., None], 3, axis=2) if picture.ndim == 2 else picture[..., :3]


def _check_sides(shot: np.ndarray, left: np.ndarray, right: np.ndarray, zoom: int, split: float) -> None:
    """At the centre of every enlarged pixel clear of the divider and of the corner labels, the screenshot has the
    left picture's colour left of ``split`` (fraction of the width) and the right one's right of it."""
    height, width = left.shape[:2]
    # the box may sit at a fractional position: the screenshot is then a pixel taller or wider (block centres are
    # sampled, so a one-pixel shift does not matter)
    assert abs(shot.shape[0] - height * zoom) <= 1 and abs(shot.shape[1] - width * zoom) <= 1, shot.shape
    errors = {"left": [], "right": [], "left vs right picture": []}
    for row in range(height):
        y = row * zoom + zoom // 2
        if y < 32:  # the side labels
            continue
        for column in range(width):
            x = column * zoom + zoom // 2
            if abs(x - split * width * zoom) < 2 * zoom:
                continue
            side, picture = ("left", left) if x < split * width * zoom else ("right", right)
            errors[side].append(np.abs(shot[y, x] - picture[row, column]).max())
            if side == "left":
                errors["left vs right picture"].append(np.abs(shot[y, x] - right[row, column]).max())
    assert len(errors["left"]) > 10 and len(errors["right"]) > 10
    assert max(errors["left"]) <= 3 and max(errors["right"]) <= 3  # PNG colours, untagged sRGB: drawn as stored
    assert np.mean(errors["left vs right picture"]) > 3  # the two pictures differ there, so the check can fail


def test_divider_shows_the_chosen_pictures(run, browser):
    out, results = run
    opened = open_page(browser, out / "report.html")
    page = opened.page
    assert opened.errors == [] and broken_images(page) == []
    pair = page.locator(".pair").first
    before, after = pair.locator("img.before"), pair.locator("img.after")
    crop = next(crop for crop in results["crops"] if crop["reference"] == before.get_attribute("src"))
    methods = [m["method"] for m in crop["methods"]]
    assert after.get_attribute("src") == crop["methods"][0]["crop"]  # original | first method to begin with
    lanczos = crop["methods"][methods.index("lanczos3")]
    linear = crop["methods"][methods.index("linear")]

    pair.locator("select.zoom").select_option("8")
    pair.locator("select.left").select_option("1")  # the low-res input
    pair.locator("select.right").select_option(str(2 + methods.index("lanczos3")))
    pair.locator("input.split").fill("25")
    wait_for_images(page)
    assert before.get_attribute("src") == crop["low_res"] and after.get_attribute("src") == lanczos["crop"]
    assert pair.locator(".side.left").inner_text() == "low-res input"
    assert pair.locator(".side.right").inner_text() == "lanczos3"
    assert "lanczos3" in after.get_attribute("alt") and "low-res input" in before.get_attribute("alt")
    _check_sides(_pixels(pair.locator(".divider")), _rgb(out / crop["low_res"]), _rgb(out / lanczos["crop"]), 8, 0.25)

    # the difference view changes the method's side only (the low-res input has no map)
    pair.locator("select.view").select_option("difference")
    wait_for_images(page)
    assert after.get_attribute("src") == lanczos["difference"] and before.get_attribute("src") == crop["low_res"]
    assert pair.locator(".side.right").inner_text() == "lanczos3, difference map"
    _check_sides(_pixels(pair.locator(".divider")), _rgb(out / crop["low_res"]), _rgb(out / lanczos["difference"]),
                 8, 0.25)

    # SSIM maps on both sides: linear | lanczos3
    pair.locator("select.view").select_option("ssim_map")
    pair.locator("select.left").select_option(str(2 + methods.index("linear")))
    pair.locator("input.split").fill("60")
    wait_for_images(page)
    assert before.get_attribute("src") == linear["ssim_map"] and after.get_attribute("src") == lanczos["ssim_map"]
    _check_sides(_pixels(pair.locator(".divider")), _rgb(out / linear["ssim_map"]), _rgb(out / lanczos["ssim_map"]),
                 8, 0.60)
    assert "SSIM map" in before.get_attribute("alt")

    # dragging moves the divider; the zoom sets the crop's on-screen size
    box = pair.locator(".divider").bounding_box()
    page.mouse.move(box["x"] + box["width"] * 0.8, box["y"] + box["height"] / 2)
    page.mouse.down()
    page.mouse.up()
    assert 78 <= int(pair.locator("input.split").input_value()) <= 82
    for zoom in (2, 4):
        pair.locator("select.zoom").select_option(str(zoom))
        assert pair.locator(".divider").bounding_box()["width"] == pytest.approx(zoom * crop["width"], abs=1)
        assert pair.locator(".divider").bounding_box()["height"] == pytest.approx(zoom * crop["height"], abs=1)
    assert broken_images(page) == [] and opened.errors == []
    page.close()


def test_tables_sort(run, browser):
    out, results = run
    opened = open_page(browser, out / "report.html")
    page = opened.page
    dataset, image = images_in_row_order(results)[0]
    rows = [row for row in results["rows"] if (row["dataset"], row["image"], row["scale"]) == (dataset, image, 2)]
    table = page.locator("#image-0-x2-table")
    button = table.locator("thead th", has_text="PSNR (dB)").locator("button")
    button.click()
    assert table.locator("tbody th").all_inner_texts() == [row["method"] for row in sorted(rows, key=lambda r: r["psnr"])]
    button.click()
    assert table.locator("tbody th").all_inner_texts() == [row["method"] for row in
                                                           sorted(rows, key=lambda r: -r["psnr"])]
    means = [m for m in results["means"] if (m["dataset"], m["scale"]) == (results["means"][0]["dataset"],
                                                                          results["means"][0]["scale"])]
    table = page.locator("#means-0-table")
    table.locator("thead th", has_text="SSIM (mean)").locator("button").click()
    assert table.locator("tbody th").all_inner_texts() == [m["method"] for m in sorted(means, key=lambda m: m["ssim"])]
    assert opened.errors == []
    page.close()


@pytest.mark.parametrize("width", SCREENSHOT_WIDTHS)
def test_page_fits_the_viewport(run, browser, width, tmp_path_factory):
    out, _ = run
    opened = open_page(browser, out / "report.html", width=width)
    assert opened.errors == [] and broken_images(opened.page) == []
    shot = tmp_path_factory.mktemp("screenshots") / f"compare-{width}.png"
    opened.page.screenshot(path=str(shot), full_page=True)
    print(f"screenshot: {shot}")
    found = overflow(opened.page)
    assert found["document"] <= found["viewport"] and found["outside"] == [], found
    # the largest zoom is real (not shrunk to the screen): a crop wider than the page scrolls inside its window
    pair = opened.page.locator(".pair").first
    largest = max(int(value) for value in pair.locator("select.zoom option").evaluate_all(
        "options => options.map(option => option.value)"))
    pair.locator("select.zoom").select_option(str(largest))
    crop_width = int(pair.get_attribute("data-width"))
    assert pair.locator(".divider").bounding_box()["width"] == pytest.approx(largest * crop_width, abs=1)
    found = overflow(opened.page)
    assert found["document"] <= found["viewport"] and found["outside"] == [], found
    if largest * crop_width > width:
        assert pair.locator(".window").evaluate("window => window.scrollWidth > window.clientWidth")
    assert opened.errors == []
    opened.page.close()
