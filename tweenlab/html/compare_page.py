"""``report.html`` of ``tweenlab compare-upscale``: per image and scale a before/after divider between any two
methods (or a method and the original), zoom into the crops, the tables, the reading.

It reads the comparison's ``results.json`` generically, so the page follows the
command's columns:

- the document is a list of rows, or an object whose ``rows`` field is (its
  ``reading``, a string or a list of paragraphs, and any scalar fields are shown
  too);
- a row is an object; ``image`` and ``scale`` (or ``factor``) group the rows,
  ``method`` names the row, every number becomes a sortable column;
- a string ending in an image extension is a picture beside results.json
  (relative path): the row's crop is its ``crop`` field, else its first
  picture; a field whose name starts with ``original`` (or a row whose method
  is ``original``) gives the group's original, to divide against.

``comparison_document`` turns today's ``imaging.compare.Comparison`` into such
a document (writing the crops), so the page works before the command writes one.
"""
from __future__ import annotations

import json
import re
from pathlib import Path

from .page import (IMAGE_TYPES, PAGE_NAME, HtmlReportError, ImageSources, as_number, document, esc, fmt,
                   inline_markdown, json_safe, sort_key, table, write_page)

#: Row fields that group rows (the first present of each tuple) rather than being table columns.
GROUP_FIELDS = (("image",), ("scale", "factor"))
#: Default on-screen width of a crop in the divider (CSS pixels); the zoom is the whole factor that reaches it.
DIVIDER_WIDTH = 384


def _is_picture(value) -> bool:
    return isinstance(value, str) and Path(value).suffix.lower() in IMAGE_TYPES


def _group_value(row: dict, names: tuple[str, ...]):
    for name in names:
        if name in row:
            return name, row[name]
    return None, None


def load_rows(out_dir: Path, results=None) -> tuple[dict, list[dict]]:
    """The document (read from ``out_dir/results.json`` unless given) and its rows."""
    path = Path(out_dir) / "results.json"
    if results is None:
        try:
            results = json.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise HtmlReportError(f"{path}: not found; the page is built from it") from None
        except json.JSONDecodeError as error:
            raise HtmlReportError(f"{path}: not JSON ({error})") from None
    if isinstance(results, list):
        results = {"rows": results}
    rows = results.get("rows") if isinstance(results, dict) else None
    if not isinstance(rows, list) or not rows:
        raise HtmlReportError(f"{path}: no 'rows' list of results")
    for index, row in enumerate(rows):
        if not isinstance(row, dict) or "method" not in row:
            raise HtmlReportError(f"{path}: rows[{index}] is not an object with a 'method' field")
    return results, rows


def crop_field(row: dict) -> str | None:
    """The row's picture to divide: ``crop`` if it is one, else its first picture not named ``original...``."""
    if _is_picture(row.get("crop")):
        return "crop"
    return next((name for name, value in row.items() if _is_picture(value) and not name.startswith("original")), None)


def _zoom(out_dir: Path, relative: str) -> tuple[int, int, int]:
    from PIL import Image

    with Image.open(out_dir / relative) as picture:
        width, height = picture.size
    return width, height, max(1, DIVIDER_WIDTH // max(width, 1))


def groups(out_dir: Path, rows: list[dict], sources: ImageSources) -> list[dict]:
    """Rows by (image, scale), in their order, with every picture the divider can show."""
    found: dict[tuple, dict] = {}
    for row in rows:
        image_field, image = _group_value(row, GROUP_FIELDS[0])
        scale_field, scale = _group_value(row, GROUP_FIELDS[1])
        key = (json.dumps(image), json.dumps(scale))
        group = found.setdefault(key, {"image": image, "scale": scale, "scale_field": scale_field, "rows": [],
                                       "options": [], "original": None})
        group["rows"].append(row)
        originals = [row[name] for name in row if name.startswith("original") and _is_picture(row[name])]
        if str(row["method"]) == "original" and crop_field(row):
            originals.append(row[crop_field(row)])
        if originals and group["original"] is None:
            group["original"] = originals[0]
        name = crop_field(row)
        if name and str(row["method"]) != "original":
            score = as_number(row.get("psnr", row.get("psnr_db")))
            caption = f"{row['method']}" + (f": PSNR {fmt(score, 2)} dB" if score is not None else "")
            group["options"].append({"label": str(row["method"]), "caption": caption, "file": row[name],
                                     "src": sources.src(row[name])})
    result = []
    for number, group in enumerate(found.values()):
        options = group["options"]
        if group["original"] is not None:
            options.insert(0, {"label": "original", "caption": "original", "file": group["original"],
                               "src": sources.src(group["original"])})
        if options:
            group["width"], group["height"], group["zoom"] = _zoom(out_dir, options[0]["file"])
        group["id"] = f"group-{number}"
        result.append(group)
    return result


def group_title(group: dict) -> str:
    parts = []
    if group["image"] is not None:
        parts.append(str(group["image"]))
    if group["scale"] is not None:
        parts.append(f"{group['scale_field']} {group['scale']}")
    return ", ".join(parts) or "all rows"


def group_table(group: dict) -> str:
    rows = group["rows"]
    grouped = {name for names in GROUP_FIELDS for name in names}
    columns = []
    for row in rows:
        for name, value in row.items():
            if name in grouped or name == "method" or _is_picture(value) or name in columns:
                continue
            if isinstance(value, (int, float, str)) and not isinstance(value, bool) or value is None:
                columns.append(name)
    headers = [("method", "text")] + [(name, "num" if any(as_number(row.get(name)) is not None for row in rows)
                                        else "text") for name in columns]
    body = []
    for row in rows:
        cells = [(str(row["method"]), str(row["method"]))]
        for name in columns:
            value = row.get(name)
            number = as_number(value)
            if number is not None and isinstance(value, int) and not isinstance(value, bool):
                cells.append((str(value), sort_key(value)))
            elif number is not None and ("psnr" in name or "ssim" in name):
                cells.append((fmt(value, 2 if "psnr" in name else 4), sort_key(value)))
            elif number is not None:
                cells.append((f"{number:.4g}", sort_key(value)))  # seconds and the like: four significant digits
            else:
                cells.append(("-" if value is None else str(value), "" if value is None else str(value)))
        body.append(cells)
    return table(headers, body, f"{group_title(group)}: every method, as in results.json. Click a header to sort.",
                 table_id=f"{group['id']}-table")


def divider(group: dict) -> str:
    options = group["options"]
    if len(options) < 2:
        return "<p>Fewer than two pictures for this group: nothing to divide.</p>"
    left, right = options[0], options[1]
    width, height, zoom = group["width"], group["height"], group["zoom"]

    def select(side: str, chosen: int) -> str:
        items = "".join(f'<option value="{index}"{" selected" if index == chosen else ""}>{esc(option["caption"])}'
                        "</option>" for index, option in enumerate(options))
        return f'<label>{side} <select class="{side}" aria-label="{side} picture">{items}</select></label>'

    zooms = sorted({1, 2, 4, 8, zoom})
    zoom_items = "".join(f'<option value="{value}"{" selected" if value == zoom else ""}>{value}x</option>'
                         for value in zooms)
    style = f"width:{width * zoom}px"
    return f"""<div class="pair" data-group="{esc(group["id"])}" data-width="{width}" data-height="{height}">
<div class="controls">{select("left", 0)}{select("right", 1)}
<label>zoom <select class="zoom" aria-label="zoom">{zoom_items}</select></label></div>
<div class="viewer" style="{style}">
<div class="divider" style="{style}">
<img class="before" src="{esc(left["src"])}" width="{width}" height="{height}" style="{style}"
 alt="{esc(left["caption"])}: the crop of {esc(group_title(group))}, left of the divider">
<img class="after" src="{esc(right["src"])}" width="{width}" height="{height}"
 alt="{esc(right["caption"])}: the same crop, right of the divider">
<span class="bar"></span><span class="side left">{esc(left["label"])}</span><span class="side right">{esc(right["label"])}</span>
</div>
<input type="range" class="split" min="0" max="100" step="1" value="50"
 aria-label="divider position (percent from the left)"></div></div>"""


def write_compare_page(out_dir: str | Path, results=None, inline: bool = False) -> Path:
    """Write ``out_dir/report.html`` from ``out_dir/results.json`` (or ``results``, the same document)."""
    out_dir = Path(out_dir)
    results, rows = load_rows(out_dir, results)
    sources = ImageSources(out_dir, inline)
    found = groups(out_dir, rows, sources)
    sections = []
    for group in found:
        sections.append(f'<section id="{esc(group["id"])}"><h2>{esc(group_title(group))}</h2>'
                        f"<p>Drag across the picture (or use the slider under it) to move the divider; choose "
                        f"the pictures on either side and the zoom above it.</p>{divider(group)}{group_table(group)}"
                        "</section>")
    reading = results.get("reading", [])
    if isinstance(reading, str):
        reading = [reading]
    reading_html = "".join(f"<p>{inline_markdown(str(paragraph))}</p>" for paragraph in reading)
    shown = {name: value for name, value in results.items() if name not in ("rows", "reading")
             and isinstance(value, (str, int, float)) and not isinstance(value, bool)}
    settings = "".join(f"<dt>{esc(name)}</dt><dd>{esc(value)}</dd>" for name, value in shown.items())
    body = (f'<header><h1>tweenlab compare-upscale</h1><p>{len(rows)} results in {len(found)} '
            f'group{"s" if len(found) != 1 else ""} (image and scale).</p></header>'
            + (f'<section id="settings"><h2>Settings</h2><dl class="settings">{settings}</dl></section>' if settings else "")
            + "".join(sections)
            + (f'<section id="reading"><h2>Reading</h2>{reading_html}</section>' if reading_html else "")
            + '<section id="files"><h2>Files</h2><p>Every number on this page comes from results.json, embedded in '
              "the page (<code>#results</code>).</p></section>")
    page_data = {"groups": [{"id": group["id"], "options": group["options"]} for group in found]}
    text = document("tweenlab compare-upscale", body, {"results": results, "page-data": page_data}, ("compare.js",))
    return write_page(out_dir / PAGE_NAME, text)


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "method"


def comparison_document(comparison, out_dir: str | Path, image_name: str, crop: int = 96) -> dict:
    """Rows (image, method, library, scale, psnr, ssim, seconds, crop, original_crop) for today's
    ``imaging.compare.Comparison``; the crops (``imaging.compare.telling_crop``) are written to ``out_dir/crops/``."""
    from imaging import save_image
    from imaging.compare import telling_crop

    out_dir = Path(out_dir)
    side = min(crop, comparison.original.shape[0], comparison.original.shape[1])
    row, col = telling_crop(comparison.original, [score.image for score in comparison.scores], side)
    window = (slice(row, row + side), slice(col, col + side))
    original = Path("crops") / "original.png"
    save_image(comparison.original[window], out_dir / original)
    rows = []
    for score in comparison.scores:
        relative = Path("crops") / f"{_slug(score.method)}.png"
        save_image(score.image[window], out_dir / relative)
        rows.append({"image": image_name, "method": score.method, "library": score.library,
                     "scale": comparison.factor, "psnr": score.psnr_db, "ssim": score.ssim,
                     "seconds": score.seconds, "crop": relative.as_posix(), "original_crop": original.as_posix()})
    return json_safe({"source": image_name, "crop_box": f"rows {row}..{row + side}, columns {col}..{col + side}",
                      "rows": rows, "reading": comparison_reading(comparison)})


def comparison_reading(comparison) -> list[str]:
    """A few sentences chosen from the scores: the best, ours against the peers', the fastest."""
    scores = comparison.scores  # best first
    if not scores:
        return []
    best = scores[0]
    text = (f"Upscaling by {comparison.factor}, {best.method} ({best.library}) scores best by PSNR "
            f"({fmt(best.psnr_db, 2)} dB, SSIM {fmt(best.ssim, 4)}).")
    ours = [score for score in scores if score.library == "tweenlab"]
    peers = [score for score in scores if score.library != "tweenlab"]
    if ours and peers:
        gap = ours[0].psnr_db - peers[0].psnr_db
        text += (f" Our best, {ours[0].method}, is {fmt(abs(gap), 2)} dB {'above' if gap >= 0 else 'below'} the best "
                 f"peer, {peers[0].method}.")
    fastest = min(scores, key=lambda score: score.seconds)
    text += f" The fastest is {fastest.method} ({fmt(fastest.seconds * 1e3, 2)} ms, median)."
    return [text]
