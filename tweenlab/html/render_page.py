"""``report.html`` of ``tweenlab render --html``: the sequence as a player (play/pause, frame step, fps) and the
keyframe file that made it.

The page embeds the schedule (every frame's file, time, key flag and display
duration) as ``#sequence``; the player reads it, nothing is typed into the page.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .page import PAGE_NAME, HtmlReportError, ImageSources, document, esc, write_page

#: Frames narrower than this (CSS pixels) are shown enlarged by the whole factor that fits.
PLAYER_WIDTH = 640


def sequence_data(out_dir: Path, frame_paths, times, is_key, durations_ms, sources: ImageSources) -> list[dict]:
    """One entry per frame: its ``src``, time, key flag, display duration (ms)."""
    frames = []
    if not (len(frame_paths) == len(times) == len(is_key) == len(durations_ms)):
        raise HtmlReportError(f"{len(frame_paths)} frame files for {len(times)} frame times: they must match")
    for index, path in enumerate(frame_paths):
        path = Path(path)
        try:
            relative = path.resolve().relative_to(out_dir.resolve())
        except ValueError:
            raise HtmlReportError(f"frame {index} ({path}): not inside the output folder {out_dir}") from None
        frames.append({"index": index, "src": sources.src(relative), "file": relative.as_posix(),
                       "time": float(times[index]), "is_key": bool(is_key[index]),
                       "duration_ms": float(durations_ms[index])})
    if not frames:
        raise HtmlReportError(f"{out_dir}: no frames to play")
    return frames


def write_render_page(out_dir: str | Path, result, spec, settings: dict | None = None, inline: bool = False) -> Path:
    """Write ``out_dir/report.html`` for a rendered sequence.

    ``result``: the ``tweenlab.sequence.SequenceResult``; ``spec``: the
    ``SequenceSpec`` (its source file is shown as written); ``settings``: the
    options the command used (method, interpolation, ends), shown beside it.
    """
    out_dir = Path(out_dir)
    sources = ImageSources(out_dir, inline)
    frames = sequence_data(out_dir, result.frame_paths, result.schedule.times, result.schedule.is_key,
                           result.schedule.durations_ms, sources)
    median_ms = float(np.median([frame["duration_ms"] for frame in frames]))
    fps = round(1000.0 / median_ms, 3) if median_ms > 0 else 12.0
    source = Path(spec.source)
    try:
        spec_text = source.read_text(encoding="utf-8")
    except OSError as error:
        raise HtmlReportError(f"{source}: cannot read the spec to show it ({error})") from None
    shown = {"spec": source.name, "title": spec.title or "", "frames": len(frames),
             "size": f"{spec.width}x{spec.height}", "keys": len(spec.keys), **(settings or {})}
    shown["animation"] = Path(result.animation_path).name
    first = frames[0]
    # Small frames are shown enlarged by a whole factor (pixels kept square) up to PLAYER_WIDTH.
    zoom = max(1, PLAYER_WIDTH // max(int(spec.width), 1))
    enlarged = f" Shown enlarged {zoom} times (nearest neighbour)." if zoom > 1 else ""
    title = spec.title or source.stem
    rows = "".join(f"<dt>{esc(name)}</dt><dd>{esc(value)}</dd>" for name, value in shown.items())
    body = f"""<header><h1>tweenlab render: {esc(title)}</h1>
<p>{len(frames)} frames rendered from <code>{esc(source.name)}</code> ({esc(spec.width)}x{esc(spec.height)} pixels).</p></header>
<section id="player" class="player"><h2>Player</h2>
<img id="screen" src="{esc(first["src"])}" width="{esc(spec.width)}" height="{esc(spec.height)}"
 style="width:{int(spec.width) * zoom}px"{' class="enlarged"' if zoom > 1 else ""}
 alt="frame 0 of the sequence {esc(title)}, t = {first["time"]:g}">
<div class="controls">
<button type="button" id="play" aria-pressed="false">play</button>
<button type="button" id="previous" aria-label="previous frame">&#9664;</button>
<input type="range" id="frame" min="0" max="{len(frames) - 1}" step="1" value="0" aria-label="frame">
<button type="button" id="next" aria-label="next frame">&#9654;</button>
<label>fps <input type="number" id="fps" min="0.5" max="120" step="0.5" value="{fps:g}"></label>
<output id="frame-label" for="frame">frame 0, t = {first["time"]:g}</output>
</div>
<p class="note">Space plays and pauses, the arrow keys step a frame; the default rate is the schedule's
(one frame per {median_ms:g} ms).{enlarged}</p></section>
<section id="settings"><h2>Settings</h2><dl class="settings">{rows}</dl></section>
<section id="spec"><h2>The spec: {esc(source.name)}</h2><pre>{esc(spec_text)}</pre></section>"""
    data = {"sequence": {"frames": frames, "fps": fps, "title": title}}
    return write_page(out_dir / PAGE_NAME, document(f"tweenlab render: {title}", body, data, ("player.js",)))
