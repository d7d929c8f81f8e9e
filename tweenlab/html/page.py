"""What every page shares: escaping, the embedded data, image sources, number formatting, the atomic write.

A page is one HTML string: ``<style>`` (``page.css``), the body, the data it
was built from as ``<script type="application/json">`` elements (``<`` written
``\\u003c`` so no value can close the element), then ``<script>`` (the page's
hand-written JavaScript files, read from this package).
"""
from __future__ import annotations

import base64
import html
import json
import math
import re
from importlib import resources
from pathlib import Path

#: MIME types of the images a page may embed as data URIs.
IMAGE_TYPES = {".png": "image/png", ".gif": "image/gif", ".jpg": "image/jpeg", ".jpeg": "image/jpeg",
               ".webp": "image/webp", ".apng": "image/apng"}
#: The file every command writes its page to.
PAGE_NAME = "report.html"


class HtmlReportError(ValueError):
    """A page that cannot be built: the message names the file or the field."""


def read_results(path: Path):
    """The JSON document a page is built from, or an ``HtmlReportError`` naming ``path`` when it is missing or not
    JSON (its schema is the caller's to check)."""
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise HtmlReportError(f"{path}: not found; the page is built from it") from None
    except json.JSONDecodeError as error:
        raise HtmlReportError(f"{path}: not JSON ({error})") from None


def esc(value) -> str:
    """Text as HTML (quotes escaped too, so it fits in attributes)."""
    return html.escape(str(value), quote=True)


def asset(name: str) -> str:
    """A CSS or JavaScript file of this package, as text."""
    return resources.files(__package__).joinpath(name).read_text(encoding="utf-8")


def embed_json(element_id: str, data) -> str:
    """``data`` as a JSON script element the page's JavaScript reads with ``JSON.parse``."""
    text = json.dumps(data, allow_nan=False, separators=(",", ":"))
    text = text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    return f'<script type="application/json" id="{esc(element_id)}">{text}</script>'


def inline_markdown(text: str) -> str:
    """The reading's markdown (``**bold**``, ```code```) as HTML, everything else escaped."""
    escaped = esc(text)
    escaped = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", escaped)
    return re.sub(r"`(.+?)`", r"<code>\1</code>", escaped)


def as_number(value) -> float | None:
    """A results.json number: floats and ints as they are, "inf"/"-inf" as infinities, null as None."""
    if isinstance(value, bool) or value is None:
        return None
    if isinstance(value, (int, float)):
        return float(value)
    if value in ("inf", "Infinity"):
        return math.inf
    if value in ("-inf", "-Infinity"):
        return -math.inf
    return None


def fmt(value, digits: int = 4) -> str:
    """A number for a table cell: fixed ``digits`` decimals, ``inf``, or ``-`` when absent."""
    number = as_number(value)
    if number is None:
        return "-" if value is None else str(value)
    if math.isinf(number):
        return "inf" if number > 0 else "-inf"
    if math.isnan(number):
        return "nan"
    if number != 0 and abs(number) < 10 ** -(digits - 1):
        return f"{number:.{digits - 1}e}"
    return f"{number:.{digits}f}"


def sort_key(value) -> str:
    """The ``data-sort`` attribute of a cell: the number itself (JavaScript reads "inf" as Infinity)."""
    number = as_number(value)
    if number is None:
        return "" if value is None else str(value)
    if math.isinf(number):
        return "inf" if number > 0 else "-inf"
    return repr(number)


class ImageSources:
    """Image ``src`` values for a page in ``out_dir``: relative paths, or data URIs when ``inline``.

    Every image is checked to exist when its source is asked for, so a page is
    never written with a missing picture.
    """

    def __init__(self, out_dir: Path, inline: bool = False):
        self.out_dir = Path(out_dir)
        self.inline = inline

    def src(self, relative: str | Path) -> str:
        relative = Path(relative)
        if relative.is_absolute() or ".." in relative.parts:
            raise HtmlReportError(f"image {relative}: must be a path inside {self.out_dir}")
        path = self.out_dir / relative
        if not path.is_file():
            raise HtmlReportError(f"image {path}: not found (the page would show a broken picture)")
        if not self.inline:
            return relative.as_posix()
        mime = IMAGE_TYPES.get(path.suffix.lower())
        if mime is None:
            raise HtmlReportError(f"image {path}: unknown type {path.suffix!r}; known: {', '.join(IMAGE_TYPES)}")
        return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def document(title: str, body: str, data: dict[str, object], scripts: tuple[str, ...]) -> str:
    """The whole page: head with the inline CSS, ``body``, the JSON data elements, the inline scripts."""
    data_elements = "\n".join(embed_json(element_id, value) for element_id, value in data.items())
    code = "\n".join(asset(name) for name in ("common.js", *scripts))
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{esc(title)}</title>\n<style>\n{asset('page.css')}</style>\n</head>\n"
        f"<body>\n<main>\n{body}\n</main>\n{data_elements}\n<script>\n{code}</script>\n</body>\n</html>\n"
    )


def write_page(path: Path, text: str) -> Path:
    """Write the page atomically (a temporary name, then renamed)."""
    from imaging import atomic_output

    path = Path(path)
    with atomic_output(path) as temporary:
        temporary.write_text(text, encoding="utf-8")
    return path


def table(headers: list[tuple[str, str]], rows: list[list[tuple[str, str]]], caption: str, sortable: bool = True,
          table_id: str = "") -> str:
    """A table in a horizontally scrolling box; ``headers`` are (label, css class), cells (text, sort key).

    With ``sortable`` each header is a button that sorts the rows by that
    column (``common.js``), numbers numerically.
    """
    head = []
    for label, css in headers:
        inner = f'<button type="button" class="sort">{esc(label)}</button>' if sortable else esc(label)
        head.append(f'<th scope="col" class="{css}">{inner}</th>')
    body = []
    for row in rows:
        cells = []
        for column, (text, key) in enumerate(row):
            tag = "th scope=\"row\"" if column == 0 else "td"
            cells.append(f'<{tag} class="{headers[column][1]}" data-sort="{esc(key)}">{esc(text)}</{tag.split()[0]}>')
        body.append("<tr>" + "".join(cells) + "</tr>")
    attributes = f' id="{esc(table_id)}"' if table_id else ""
    attributes += ' class="sortable"' if sortable else ""
    return (f'<div class="scroll"><table{attributes}><caption>{esc(caption)}</caption>'
            f'<thead><tr>{"".join(head)}</tr></thead><tbody>{"".join(body)}</tbody></table></div>')
