"""``report.html`` of ``tweenlab compare-upscale``, read from the command's ``results.json``
(schema ``tweenlab.compare-upscale/1``, docs/imaging.md), the one source of every number on the page.

- per image and scale: the per-image table (``rows``, one per method, sortable);
  at the sheet scale, per crop (``crops``), a before/after divider between any
  two of the original (the crop's ``reference``), the low-res input (``low_res``,
  nearest-enlarged by the command) and each method's crop, each side switchable
  to the method's difference map or SSIM map, a zoom, and the crop's own PSNR
  and SSIM per method; then the image's sheet (``sheets``);
- the dataset means (``means``, one sortable table per dataset and scale);
- the settings and the reading (``reading``, markdown sentences).

The document is embedded unchanged (``#results``); the divider's choices
(``#page-data``) are derived from it when the page is written.
"""
from __future__ import annotations

import math
from pathlib import Path

from imaging.compare_report import json_safe

from .page import (PAGE_NAME, HtmlReportError, ImageSources, as_number, document, esc, fmt, inline_markdown, read_results,
                   sort_key, table, write_page)

#: A method's pictures in ``crops[].methods[]`` the divider can show: (results.json field, name, what it shows).
VIEWS = (("crop", "picture", "the method's upscale"),
         ("difference", "difference map", "|method - original|, channel mean, brightened as on the sheet; black = equal"),
         ("ssim_map", "SSIM map", "1 - SSIM per pixel; black = agrees"))
#: Default on-screen width of a crop in the divider (CSS pixels); the default zoom is the whole factor that reaches it.
DIVIDER_WIDTH = 384
#: Zoom factors always offered besides the default.
ZOOMS = (1, 2, 4, 8, 16)
#: Columns of a per-image table, from ``rows[]``: (field, header, how the cell is written).
ROW_COLUMNS = (("library", "library", "text"), ("psnr", "PSNR (dB)", 3), ("ssim", "SSIM", 4),
               ("seconds", "seconds", "g"), ("seconds_per_megapixel", "s / MP", "e"),
               ("overshoot", "overshoot (Y levels)", 1), ("high_band", "high band kept", "%"))
#: Columns of a dataset-mean table, from ``means[]``.
MEAN_COLUMNS = (("library", "library", "text"), ("images", "images", "int"), ("psnr", "PSNR (dB, mean)", 3),
                ("ssim", "SSIM (mean)", 4), ("seconds_per_megapixel", "s / MP (median)", "e"),
                ("overshoot", "overshoot (mean)", 1), ("high_band", "high band kept (mean)", "%"))
#: Fields every entry of each list must have (the page reads them).
REQUIRED = {"rows": ("dataset", "image", "method", "scale", "psnr", "ssim"),
            "means": ("dataset", "scale", "method", "psnr", "ssim"),
            "sheets": ("dataset", "image", "scale", "path"),
            "crops": ("dataset", "image", "scale", "index", "kind", "x", "y", "width", "height", "reference",
                      "low_res", "methods"),
            "crops[].methods": ("method", "psnr", "ssim", *(field for field, *_ in VIEWS))}


def _check_entries(path: Path, where: str, entries, fields: tuple[str, ...]) -> None:
    if not isinstance(entries, list):
        raise HtmlReportError(f"{path}: {where} is not a list")
    for index, entry in enumerate(entries):
        if not isinstance(entry, dict):
            raise HtmlReportError(f"{path}: {where}[{index}] is not an object")
        missing = [name for name in fields if name not in entry]
        if missing:
            raise HtmlReportError(f"{path}: {where}[{index}] has no {', '.join(map(repr, missing))}")


def load_results(out_dir: Path, results=None) -> dict:
    """``out_dir/results.json`` (or ``results``, the same document), checked: a one-line error names the file and
    the entry when it is missing, not JSON, of another schema or lacks a field the page reads."""
    from imaging.compare_report import RESULTS_SCHEMA

    path = Path(out_dir) / "results.json"
    if results is None:
        results = read_results(path)
    schema = results.get("schema") if isinstance(results, dict) else None
    if schema != RESULTS_SCHEMA:
        raise HtmlReportError(f"{path}: schema {schema!r}, expected {RESULTS_SCHEMA!r} (compare-upscale's results.json)")
    for name in ("rows", "means", "sheets", "crops"):
        _check_entries(path, name, results.get(name), REQUIRED[name])
    if not results["rows"]:
        raise HtmlReportError(f"{path}: rows is empty")
    for index, crop in enumerate(results["crops"]):
        _check_entries(path, f"crops[{index}].methods", crop["methods"], REQUIRED["crops[].methods"])
    return results


def _cell(value, how) -> tuple[str, str]:
    """(text, sort key) of one table cell."""
    number = as_number(value)
    if how == "text" or number is None:
        return ("-" if value is None else str(value)), ("" if value is None else str(value))
    if how == "int":
        return str(value), sort_key(value)
    if how == "g":
        return f"{number:.4g}", sort_key(value)  # seconds: four significant digits
    if how == "e":
        return fmt(value, 4), sort_key(value)  # small values in scientific notation
    if math.isinf(number) or math.isnan(number):
        return fmt(value), sort_key(value)
    if how == "%":
        return f"{number * 100:.1f} %", sort_key(value)
    return f"{number:.{how}f}", sort_key(value)


def _region_names(entries: list[dict]) -> list[str]:
    names: list[str] = []
    for entry in entries:
        for name in entry.get("regions") or {}:
            if name not in names:
                names.append(name)
    return names


def score_table(entries: list[dict], columns, caption: str, table_id: str, regions: list[str] = ()) -> str:
    """One row per method: ``columns``, then the PSNR of each of ``regions`` (the test card's) the entries have."""
    regions = [name for name in regions if any(name in (entry.get("regions") or {}) for entry in entries)]
    present = [column for column in columns if any(column[0] in entry for entry in entries)]
    headers = [("method", "text")] + [(header, "text" if how == "text" else "num") for _, header, how in present]
    headers += [(f"PSNR {name}", "num") for name in regions]
    body = []
    for entry in entries:
        cells = [(str(entry["method"]), str(entry["method"]))]
        cells += [_cell(entry.get(field), how) for field, _, how in present]
        cells += [_cell((entry.get("regions") or {}).get(name, {}).get("psnr"), 2) for name in regions]
        body.append(cells)
    return table(headers, body, caption, table_id=table_id)


def _in_order(entries: list[dict], key) -> list:
    """The distinct ``key(entry)`` in the order they first appear."""
    return list(dict.fromkeys(key(entry) for entry in entries))


def _zoom(width: int) -> int:
    return max(1, DIVIDER_WIDTH // max(int(width), 1))


def _describe(crop: dict) -> str:
    return (f"crop {crop['index']} ({crop['kind']}) of {crop['image']} at x{crop['scale']}: x {crop['x']}, "
            f"y {crop['y']}, {crop['width']} x {crop['height']} pixels of the original")


def crop_options(crop: dict, sources: ImageSources) -> list[dict]:
    """What each side of the divider can show: the original, the low-res input, each method (with its maps)."""
    options = [{"label": "original", "caption": "original", "src": {"crop": sources.src(crop["reference"])}},
               {"label": "low-res input", "caption": f"low-res input (1/{crop['scale']}, nearest-enlarged)",
                "src": {"crop": sources.src(crop["low_res"])}}]
    for method in crop["methods"]:
        options.append({"label": str(method["method"]),
                        "caption": f"{method['method']}: {fmt(method['psnr'], 2)} dB / SSIM {fmt(method['ssim'], 4)}",
                        "src": {field: sources.src(method[field]) for field, *_ in VIEWS}})
    return options


def divider(crop: dict, crop_id: str, options: list[dict]) -> str:
    """The divider's markup for one crop: original on the left, the first method on the right until changed."""
    width, height = int(crop["width"]), int(crop["height"])
    zoom = _zoom(width)
    where = _describe(crop)
    left, right = options[0], options[2] if len(options) > 2 else options[1]

    def select(side: str, chosen: dict) -> str:
        items = "".join(f'<option value="{index}"{" selected" if option is chosen else ""}>{esc(option["caption"])}'
                        "</option>" for index, option in enumerate(options))
        return f'<label>{side} <select class="{side}" aria-label="{side} of the divider">{items}</select></label>'

    views = "".join(f'<option value="{field}">{esc(name)}</option>' for field, name, _ in VIEWS)
    zooms = "".join(f'<option value="{value}"{" selected" if value == zoom else ""}>{value}x</option>'
                    for value in sorted({*ZOOMS, zoom}))
    style = f"width:{width * zoom}px"
    scores = score_table(crop["methods"], (("psnr", "PSNR (dB)", 3), ("ssim", "SSIM", 4)),
                         f"{where}: each method's PSNR and SSIM on this crop alone.", f"{crop_id}-table")
    return f"""<figure class="pair" id="{crop_id}" data-crop="{crop_id}" data-width="{width}" data-height="{height}"
 data-where="{esc(where)}">
<figcaption>Crop {esc(crop["index"])}, {esc(crop["kind"])}: x {esc(crop["x"])}, y {esc(crop["y"])},
{width} x {height} pixels of the original.</figcaption>
<div class="controls">{select("left", left)}{select("right", right)}
<label>methods show <select class="view" aria-label="what a method's side shows">{views}</select></label>
<label>zoom <select class="zoom" aria-label="zoom">{zooms}</select></label></div>
<div class="viewer" style="{style}"><div class="window">
<div class="divider" style="{style}">
<img class="before" src="{esc(left["src"]["crop"])}" width="{width}" height="{height}" style="{style}"
 alt="{esc(left["caption"])}, {esc(where)}; left of the divider">
<img class="after" src="{esc(right["src"]["crop"])}" width="{width}" height="{height}"
 alt="{esc(right["caption"])}, the same crop; right of the divider">
<span class="bar"></span><span class="side left">{esc(left["label"])}</span><span class="side right">{esc(right["label"])}</span>
</div></div>
<input type="range" class="split" min="0" max="100" step="1" value="50"
 aria-label="divider position (percent from the left)"></div>{scores}</figure>"""


def image_sections(results: dict, sources: ImageSources) -> tuple[str, list[dict]]:
    """Per image (in row order) and scale: the table, the crops' dividers, the sheet; and the dividers' choices."""
    rows, crops, sheets = results["rows"], results["crops"], results["sheets"]
    sections, page_crops = [], []
    images = _in_order(rows, lambda row: (row["dataset"], row["image"]))
    for number, (dataset, image) in enumerate(images):
        mine = [row for row in rows if (row["dataset"], row["image"]) == (dataset, image)]
        title = str(image) if image == dataset else f"{dataset} / {image}"
        parts = [f'<section id="image-{number}"><h2>{esc(title)}</h2>']
        for scale in _in_order(mine, lambda row: row["scale"]):
            here = [row for row in mine if row["scale"] == scale]
            parts.append(f"<h3>x{esc(scale)}</h3>")
            parts.append(score_table(here, ROW_COLUMNS, f"{title}, x{scale}: every method on the whole image, as in "
                                     "results.json. Click a header to sort.", f"image-{number}-x{scale}-table",
                                     _region_names(rows)))
            chosen = [crop for crop in crops if (crop["dataset"], crop["image"], crop["scale"]) == (dataset, image, scale)]
            if chosen:
                views = "; ".join(f"<em>{esc(name)}</em>: {esc(meaning)}" for _, name, meaning in VIEWS)
                parts.append("<p>Drag across a crop (or use the slider under it) to move the divider; choose the "
                             "pictures on either side, the zoom, and what a method's side shows "
                             f"({views}).</p><div class=\"pairs\">")
                for crop in chosen:
                    crop_id = f"crop-{len(page_crops)}"
                    options = crop_options(crop, sources)
                    page_crops.append({"id": crop_id, "options": options})
                    parts.append(divider(crop, crop_id, options))
                parts.append("</div>")
            for sheet in sheets:
                if (sheet["dataset"], sheet["image"], sheet["scale"]) == (dataset, image, scale):
                    parts.append(f'<figure class="sheet"><img src="{esc(sources.src(sheet["path"]))}" alt="The sheet of '
                                 f'{esc(title)} at x{esc(scale)}: the original with the crop boxes '
                                 "numbered, the low-res input enlarged, and per crop each method's crop with its "
                                 f'PSNR and SSIM, its difference map and its SSIM map">'
                                 f'<figcaption>The sheet ({esc(sheet["path"])}).</figcaption></figure>')
        parts.append("</section>")
        sections.append("".join(parts))
    return "".join(sections), page_crops


def means_section(results: dict) -> str:
    means = results["means"]
    if not means:
        return ""
    tables = []
    for number, (dataset, scale) in enumerate(_in_order(means, lambda mean: (mean["dataset"], mean["scale"]))):
        here = [mean for mean in means if (mean["dataset"], mean["scale"]) == (dataset, scale)]
        count = here[0].get("images")
        tables.append(f"<h3>{esc(dataset)}, x{esc(scale)}</h3>" + score_table(
            here, MEAN_COLUMNS, f"{dataset}, x{scale}" + (f" ({count} image{'s' if count != 1 else ''})"
                                                          if count is not None else "")
            + ": dataset means, best PSNR first. Click a header to sort.", f"means-{number}-table",
            _region_names(results["rows"])))
    return '<section id="means"><h2>Dataset means</h2>' + "".join(tables) + "</section>"


def settings_section(results: dict) -> str:
    shown = [("protocol", results.get("protocol")), ("downscaler", results.get("downscaler")),
             ("scales", " ".join(f"x{scale}" for scale in results.get("scales", []))),
             ("sheets and crops at", f"x{results['sheet_scale']}" if "sheet_scale" in results else None),
             ("methods", ", ".join(f"{m.get('method')} ({m.get('library')})" for m in results.get("methods", []))),
             ("schema", results.get("schema"))]
    items = "".join(f"<dt>{esc(name)}</dt><dd>{esc(value)}</dd>" for name, value in shown if value)
    return f'<section id="settings"><h2>Settings</h2><dl class="settings">{items}</dl></section>'


def reading_section(results: dict) -> str:
    lines = results.get("reading") or []
    if isinstance(lines, str):
        lines = [lines]
    items = "".join(("<li class=\"sub\">" if str(line).startswith("  ") else "<li>")
                    + inline_markdown(str(line).strip()) + "</li>" for line in lines)
    return f'<section id="reading"><h2>Reading</h2><ul class="reading">{items}</ul></section>' if items else ""


def write_compare_page(out_dir: str | Path, results=None, inline: bool = False) -> Path:
    """Write ``out_dir/report.html`` from ``out_dir/results.json`` (or ``results``, the same document);
    ``inline``: images as data URIs. Every picture is checked to exist first."""
    out_dir = Path(out_dir)
    results = load_results(out_dir, None if results is None else json_safe(results))
    sources = ImageSources(out_dir, inline)
    images, page_crops = image_sections(results, sources)
    count = len(_in_order(results["rows"], lambda row: (row["dataset"], row["image"])))
    links = " ".join(f'<a href="{name}">{name}</a>' for name in
                     ("compare_upscale.md", "compare_upscale.csv", "compare_upscale_means.csv", "results.json")
                     if (out_dir / name).is_file())
    body = (f'<header><h1>tweenlab compare-upscale</h1><p>{len(results["rows"])} results: {count} '
            f'image{"s" if count != 1 else ""}, {len(results.get("methods", []))} methods, scales '
            f'{esc(" ".join(f"x{scale}" for scale in results.get("scales", [])))}.</p></header>'
            + settings_section(results) + reading_section(results) + means_section(results) + images
            + '<section id="files"><h2>Files</h2><p>Every number on this page comes from results.json, embedded in '
              f"the page (<code>#results</code>).</p><p>{links}</p></section>")
    page_data = {"crops": page_crops, "views": {field: name for field, name, _ in VIEWS}}
    text = document("tweenlab compare-upscale", body, {"results": results, "page-data": page_data}, ("compare.js",))
    return write_page(out_dir / PAGE_NAME, text)
