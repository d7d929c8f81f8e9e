"""``report.html`` of ``tweenlab experiment``: settings, sortable tables, a frame scrubber, per-frame charts,
the wheel close-ups and the reading, all from the run's ``results.json`` (embedded in the page).

The scrubber shows the reference and every method at the same frame
(``reference/frame_NNNN.png``, ``frames/<method>/frame_NNNN.png``, the files
the experiment writes); its difference view stacks each method on the
reference with CSS ``mix-blend-mode: difference`` (|method - reference| per
channel) and brightens the stack ``DIFFERENCE_GAIN`` times, the gain of the
experiment's sheet, so no extra images are written.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

from .page import (PAGE_NAME, HtmlReportError, ImageSources, as_number, document, esc, fmt, inline_markdown,
                   read_results, sort_key, table, write_page)
from .svg import Series, line_chart

#: Settings that must equal the defaults (the seed's set-up) for the seed's per-frame figures to be drawn beside ours.
SEED_SETTING_FIELDS = ("keys", "inbetweens", "angle", "step", "width", "height", "ends")
#: On-screen side of a wheel close-up (CSS pixels): the zoom is the whole factor that fits, at least 2.
CLOSEUP_SIDE = 256
#: The summary table: (results.json field in ``mean``, header, decimals).
MEAN_COLUMNS = (("psnr", "PSNR dB (mean)", 2), ("ssim", "SSIM", 4), ("mse", "MSE", 3),
                ("max_vertex_error", "max vertex error", 4), ("rms_vertex_error", "RMS vertex error", 4),
                ("wheel_radius_change_pct", "wheel radius %", 3))


def load_results(out_dir: Path) -> dict:
    """``out_dir/results.json``, with a one-line error naming the file when it is missing or not the experiment's."""
    path = Path(out_dir) / "results.json"
    results = read_results(path)
    for name in ("settings", "methods"):
        if not isinstance(results, dict) or name not in results:
            raise HtmlReportError(f"{path}: no {name!r} field; is it an experiment's results.json?")
    for name in ("frame_times", "is_key", "width", "height"):
        if name not in results["settings"]:
            raise HtmlReportError(f"{path}: settings has no {name!r} field")
    return results


def seed_settings(settings: dict) -> bool:
    """True when the run is the seed's set-up (``ExperimentSettings``' defaults on ``SEED_SETTING_FIELDS``)."""
    from ..experiment import ExperimentSettings

    defaults = {item.name: item.default for item in dataclasses.fields(ExperimentSettings)}
    return all(settings.get(name) == defaults[name] for name in SEED_SETTING_FIELDS)


def frame_images(out_dir: Path, results: dict, sources: ImageSources) -> dict[str, list[str]]:
    """The ``src`` of every frame: the reference's, then each method's (the names the experiment writes)."""
    from ..animation_files import FRAME_PATTERN

    count = len(results["settings"]["frame_times"])
    folders = {"reference": Path("reference")}
    folders.update({name: Path("frames") / name for name in results["methods"]})
    return {name: [sources.src(folder / FRAME_PATTERN.format(index)) for index in range(count)]
            for name, folder in folders.items()}


def settings_section(results: dict) -> str:
    settings = results["settings"]
    rows = []
    for name, value in settings.items():
        if name in ("frame_times", "is_key"):
            continue
        text = ", ".join(map(str, value)) if isinstance(value, list) else str(value)
        rows.append(f"<dt>{esc(name)}</dt><dd>{esc(text)}</dd>")
    times = settings["frame_times"]
    keys = [f"{t:g}" for t, key in zip(times, settings["is_key"]) if key]
    rows.append(f"<dt>frames</dt><dd>{len(times)}: keys at t = {esc(', '.join(keys))}, in-betweens between</dd>")
    return f'<section id="settings"><h2>Settings</h2><dl class="settings">{"".join(rows)}</dl></section>'


def summary_table(results: dict) -> str:
    seed_mean = results.get("seed", {}).get("mean_psnr", {})
    cost = results.get("cost", {})
    # A column no method has a value for (the wheel radius of a model without wheels) is left out.
    columns = [column for column in MEAN_COLUMNS
               if any(method["mean"].get(column[0]) is not None for method in results["methods"].values())]
    headers = [("method", "text"), *((label, "num") for _, label, _ in columns[:1]),
               *((("seed PSNR dB", "num"),) if "seed" in results else ()),
               *((label, "num") for _, label, _ in columns[1:]), ("interp ms / in-between", "num"),
               ("velocity jump", "num"), ("acceleration jump", "num")]
    rows = []
    for name, method in results["methods"].items():
        mean = method["mean"]
        cells = [(name, name)]
        for column, (field_name, _, digits) in enumerate(columns):
            cells.append((fmt(mean.get(field_name), digits), sort_key(mean.get(field_name))))
            if column == 0 and "seed" in results:
                seed = seed_mean.get(name)
                cells.append((fmt(seed, 2), sort_key(seed)))
        interp_ms = cost.get(name, {}).get("interp_ms_per_inbetween")
        cells.append((fmt(interp_ms, 3), sort_key(interp_ms)))
        jumps = method.get("jumps_at_keys", {})
        for field_name in ("velocity_jump", "acceleration_jump"):
            cells.append((fmt(jumps.get(field_name), 4), sort_key(jumps.get(field_name))))
        rows.append(cells)
    caption = ("Means over the interpolated frames"
               + ("; seed PSNR is the seed's Table 1 (its Psionic jeep on OpenGL). " if "seed" in results else ". ")
               + "Jumps: the largest change of vertex velocity and acceleration across an interior key. "
               "Click a header to sort.")
    return table(headers, rows, caption, table_id="summary")


def frame_table(results: dict) -> str:
    names = list(results["methods"])
    seed = results.get("seed", {}).get("psnr", {}) if seed_settings(results["settings"]) else {}
    headers = [("frame", "num"), ("t", "num")]
    for name in names:
        headers.append((f"{name} PSNR", "num"))
        if name in seed:
            headers.append((f"{name} seed", "num"))
    rows = []
    first = results["methods"][names[0]]["frames"]
    for row, frame in enumerate(first):
        cells = [(str(frame["index"]), str(frame["index"])), (f"{frame['t']:g}", repr(float(frame["t"])))]
        for name in names:
            value = results["methods"][name]["frames"][row]["psnr"]
            cells.append((fmt(value, 2), sort_key(value)))
            if name in seed:
                cells.append((fmt(seed[name][row], 2), sort_key(seed[name][row])))
        rows.append(cells)
    caption = "PSNR (dB) per interpolated frame" + (", beside the seed's Table 1" if seed else "") + "."
    return table(headers, rows, caption, table_id="frames-table")


def charts(results: dict) -> str:
    """Per-frame PSNR and SSIM, one series per method, plus the seed's PSNR when the settings are the seed's."""
    names = list(results["methods"])
    seed = results.get("seed", {}).get("psnr", {}) if seed_settings(results["settings"]) else {}
    frames = results["methods"][names[0]]["frames"]
    x_ticks = [(float(frame["t"]), f"{frame['t']:g}") for frame in frames]
    figures = []
    for field_name, label, unit in (("psnr", "PSNR", " dB"), ("ssim", "SSIM", "")):
        series = []
        for colour, name in enumerate(names):
            points = []
            for frame in results["methods"][name]["frames"]:
                value = as_number(frame[field_name])
                tip = f"{name}, frame {frame['index']} (t = {frame['t']:g}): {label} {fmt(frame[field_name], 4)}{unit}"
                points.append((float(frame["t"]), value, tip))
            series.append(Series(name, points, colour, key=name))
            if field_name == "psnr" and name in seed and len(seed[name]) == len(frames):
                seed_points = [(float(frame["t"]), float(value),
                                f"seed {name}, frame {frame['index']} (t = {frame['t']:g}): PSNR {value:.4f} dB")
                               for frame, value in zip(frames, seed[name])]
                series.append(Series(f"{name}, seed's Table 1", seed_points, colour, dashed=True, key=f"seed:{name}"))
        title = f"{label} of each interpolated frame against the reference" + (
            " (dashed: the seed's Table 1)" if field_name == "psnr" and seed else "")
        figures.append(line_chart(series, f"chart-{field_name}", title, "t (key intervals)", label + unit,
                                  x_ticks))
    return "".join(figures)


def scrubber(results: dict, images: dict[str, list[str]]) -> str:
    """The frame scrubber's markup, showing the sheet frame until the script takes over."""
    from ..experiment import DIFFERENCE_GAIN

    settings = results["settings"]
    count = len(settings["frame_times"])
    start = int(settings.get("sheet_frame", 0))
    t = settings["frame_times"][start]
    tiles = []
    for name, sources in images.items():
        label = "reference (exact pose)" if name == "reference" else name
        alt = f"{label}: frame {start}, t = {t:g}"
        under = ""
        if name != "reference":
            under = (f'<img class="under" src="{esc(images["reference"][start])}" '
                     f'alt="reference (exact pose), frame {start}, under the difference">')
        tiles.append(
            f'<figure class="tile" data-method="{esc(name)}" data-showing="{esc(name)}">'
            f'<div class="stack">{under}<img class="over" src="{esc(sources[start])}" alt="{esc(alt)}"></div>'
            f'<figcaption><strong>{esc(label)}</strong> <span class="measure"></span></figcaption></figure>'
        )
    return f"""<section id="scrubber"><h2>Frames</h2>
<p>Drag the slider or use the arrow keys (Home, End too) to step through every frame; <kbd>f</kbd> flickers each
method against the reference, <kbd>d</kbd> shows the difference (|method - reference| per channel, brightened
{DIFFERENCE_GAIN} times as on the sheet: black where equal).</p>
<div class="controls">
<button type="button" id="previous" aria-label="previous frame">&#9664;</button>
<input type="range" id="frame" min="0" max="{count - 1}" step="1" value="{start}" aria-label="frame">
<button type="button" id="next" aria-label="next frame">&#9654;</button>
<output id="frame-label" for="frame">frame {start}, t = {t:g}</output>
</div>
<div class="controls">
<label><input type="checkbox" id="flicker"> flicker against the reference</label>
<label><input type="checkbox" id="difference"> difference &#215;{DIFFERENCE_GAIN}</label>
</div>
<div class="tiles">{"".join(tiles)}</div></section>"""


def closeups(results: dict, images: dict[str, list[str]], wheel_crop) -> str:
    """The nearest wheel, enlarged (pixels kept square), in every image of the sheet frame, and its difference."""
    from ..experiment import DIFFERENCE_GAIN

    if wheel_crop is None:
        return ('<section id="closeups"><h2>Wheel close-ups</h2><p>No wheel was in view, so there are no '
                'close-ups.</p></section>')
    left, top, right, bottom = (int(value) for value in wheel_crop)
    settings = results["settings"]
    width, height = int(settings["width"]), int(settings["height"])
    if not (0 <= left < right <= width and 0 <= top < bottom <= height):
        raise HtmlReportError(f"wheel_crop {wheel_crop!r}: not inside the {width}x{height} frame")
    index = int(settings.get("sheet_frame", 0))
    t = settings["frame_times"][index]
    zoom = max(2, CLOSEUP_SIDE // max(right - left, bottom - top))
    box = f"width:{(right - left) * zoom}px;height:{(bottom - top) * zoom}px"
    place = f"width:{width * zoom}px;height:{height * zoom}px;left:{-left * zoom}px;top:{-top * zoom}px"
    figures = []
    for name, sources in images.items():
        label = "reference (exact pose)" if name == "reference" else name
        figures.append(
            f'<figure class="closeup-figure" style="width:{(right - left) * zoom}px">'
            f'<div class="closeup" style="{box}"><img style="{place}" '
            f'src="{esc(sources[index])}" alt="{esc(label)}: the nearest wheel at frame {index} (t = {t:g}), '
            f'enlarged {zoom} times"></div><figcaption>{esc(label)}</figcaption></figure>')
    differences = []
    for name, sources in images.items():
        if name == "reference":
            continue
        differences.append(
            f'<figure class="closeup-figure" style="width:{(right - left) * zoom}px">'
            f'<div class="closeup difference" style="{box}">'
            f'<img style="{place}" src="{esc(images["reference"][index])}" alt="reference wheel at frame {index}, '
            f'under the difference"><img class="blend" style="{place}" src="{esc(sources[index])}" '
            f'alt="{esc(name)}: the nearest wheel\'s difference from the reference at frame {index}, '
            f'brightened {DIFFERENCE_GAIN} times, enlarged {zoom} times"></div>'
            f'<figcaption>|{esc(name)} - reference|</figcaption></figure>')
    return (f'<section id="closeups"><h2>Wheel close-ups</h2><p>The wheel nearest the camera at frame {index} '
            f'(t = {t:g}), pixels enlarged {zoom} times (nearest neighbour: the pixels are the rendered ones). '
            f'Second row: its difference from the reference, brightened {DIFFERENCE_GAIN} times.</p>'
            f'<div class="closeups">{"".join(figures)}</div><div class="closeups">{"".join(differences)}</div>'
            "</section>")


def write_experiment_page(out_dir: str | Path, reading: list[str] | None = None, wheel_crop=None,
                          inline: bool = False) -> Path:
    """Write ``out_dir/report.html`` from ``out_dir/results.json`` and the frames beside it.

    ``reading``: the report's paragraphs (``tweenlab.report.reading``), shown
    as written; ``wheel_crop``: (left, top, right, bottom) of the wheel on the
    sheet frame (``ExperimentResult.wheel_crop``); ``inline``: images as data URIs.
    """
    from ..experiment import DIFFERENCE_GAIN

    out_dir = Path(out_dir)
    results = load_results(out_dir)
    sources = ImageSources(out_dir, inline)
    images = frame_images(out_dir, results, sources)
    settings = results["settings"]
    comparison = results.get("comparison", {})
    intro = (f"The seed's experiment on {esc(settings.get('model_name', settings.get('model')))}: "
             f"{esc(settings.get('keys'))} keys, {esc(settings.get('inbetweens'))} in-betweens per interval, "
             f"{esc(settings['width'])}x{esc(settings['height'])} pixels, methods "
             f"{esc(', '.join(results['methods']))}.")
    if comparison.get("our_ranking"):
        intro += (f" The seed's ranking ({esc(' > '.join(comparison.get('seed_ranking', [])))}) "
                  f"{'holds' if comparison.get('ranking_holds') else 'does not hold'} here "
                  f"({esc(' > '.join(comparison['our_ranking']))}).")
    reading_html = "".join(f"<p>{inline_markdown(paragraph)}</p>" for paragraph in (reading or []))
    if not reading_html:
        reading_html = "<p>(No reading was written with this page: run <code>tweenlab experiment</code> to get it.)</p>"
    sheet = ""
    if (out_dir / "sheet.png").is_file():
        sheet = (f'<figure class="sheet"><img src="{esc(sources.src("sheet.png"))}" alt="The contact sheet: the '
                 f'reference and each method at frame {esc(settings.get("sheet_frame"))}, their differences and the '
                 'nearest wheel enlarged"><figcaption>The sheet (sheet.png).</figcaption></figure>')
    body = f"""<header><h1>tweenlab experiment</h1><p>{intro}</p></header>
{settings_section(results)}
<section id="tables"><h2>Tables</h2>{summary_table(results)}{frame_table(results)}</section>
{scrubber(results, images)}
<section id="charts"><h2>Per-frame scores</h2>{charts(results)}</section>
{closeups(results, images, wheel_crop)}
<section id="reading"><h2>Reading</h2>{reading_html}</section>
<section id="files"><h2>Files</h2>{sheet}<p>Every number on this page comes from
<a href="results.json">results.json</a>, embedded in the page (<code>#results</code>); also written:
<a href="table.md">table.md</a>, <a href="table.csv">table.csv</a>, the frames in <code>reference/</code> and
<code>frames/</code>, an animated GIF per method.</p></section>"""
    page_data = {"images": images, "difference_gain": DIFFERENCE_GAIN,
                 "wheel_crop": list(wheel_crop) if wheel_crop is not None else None}
    text = document("tweenlab experiment", body, {"results": results, "page-data": page_data}, ("experiment.js",))
    return write_page(out_dir / PAGE_NAME, text)
