"""``DIR/report.md`` for the experiment on a file's own animation (``tweenlab.animation_experiment``).

The same rule as ``tweenlab.report``: every sentence about the results is chosen by comparing
measured values (rankings, signs, thresholds stated here), so the reading claims only what the run
showed.  Nothing from the seed is quoted: its figures are about its jeep's wheels.

What it reads:

* the ranking by mean PSNR of the in-betweens, the best method's lead over the next in dB (a lead
  under ``TIE_DB`` is called a tie), and whether RMS vertex distance ranks them the same way;
* where the error peaks in time: per method the in-between with the largest max vertex error,
  its time, its key interval and its place in the interval (``u`` in 0..1), and whether the
  methods agree on the interval;
* key frames scored against the reference: a method that passes through its keys scores infinite
  there; one that does not (the approximating B-spline) is named with its worst key;
* ``pose`` beside the best vertex method, when both ran.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .experiment import ExperimentResult
from .experiment_tables import ranking, table_markdown
from .explain import key_frame_psnr
from .report import _db
from .report import key_frame_lines as report_key_frame_lines

#: Two mean PSNRs closer than this (dB) are called a tie: frame-to-frame rounding moves PSNR by about this much.
TIE_DB = 0.1


def _lead(best: float, next_: float) -> str:
    if math.isinf(best) and math.isinf(next_):
        return "tied with it (both exact)"
    if math.isinf(best):
        return f"exact where it scores {_db(next_)}"
    gap = best - next_
    return f"ahead by {gap:.2f} dB" if gap >= TIE_DB else f"level with it (within {TIE_DB} dB)"


def peak_frames(result: ExperimentResult) -> dict[str, dict]:
    """Per method: the in-between with the largest max vertex error, its time, key interval and fraction u."""
    key_times = result.times[result.is_key]
    peaks = {}
    for name, method in result.methods.items():
        frame = max(method.frames, key=lambda f: f["max_vertex_error"])
        interval = int(np.clip(np.searchsorted(key_times, frame["t"], side="right") - 1, 0, len(key_times) - 2))
        start, end = key_times[interval], key_times[interval + 1]
        peaks[name] = {"index": frame["index"], "t": frame["t"], "interval": interval,
                       "u": float((frame["t"] - start) / (end - start)), "max_vertex_error": frame["max_vertex_error"],
                       "psnr": frame["psnr"], "interval_times": (float(start), float(end))}
    return peaks


def reading(result: ExperimentResult) -> list[str]:
    """The plain-words reading of an animation run, one paragraph per list entry."""
    methods = result.methods
    means = {name: method.mean for name, method in methods.items()}
    paragraphs = []
    psnr = {name: means[name]["psnr"] for name in means}
    order = ranking(psnr)
    kept = int(result.is_key.sum())
    text = (f"**What was measured.** {kept} kept keys of {result.model_name}, {result.settings.inbetweens} in-betweens "
            "per interval, each method's frames against the file's own animation evaluated exactly at the same times.")
    if len(order) >= 2:
        best, second = order[0], order[1]
        text += (f" By mean PSNR of the in-betweens {best} scores best ({_db(psnr[best])}), "
                 f"{_lead(psnr[best], psnr[second])} of {second} ({_db(psnr[second])}); the full order is "
                 + " > ".join(f"{name} ({_db(psnr[name])})" for name in order) + ".")
        geometric = {name: means[name]["rms_vertex_error"] for name in means}
        geometric_order = ranking(geometric, higher_is_better=False)
        text += (" RMS vertex distance to the exact pose ranks them the same way." if geometric_order == order else
                 " RMS vertex distance ranks them " + " < ".join(f"{name} ({geometric[name]:.4g})" for name in geometric_order)
                 + " model units: not the same order, so the image measure and the geometry disagree here.")
    elif order:
        text += f" One method ran: {order[0]} scores {_db(psnr[order[0]])}."
    paragraphs.append(text)

    peaks = peak_frames(result)
    erring = {name: peak for name, peak in peaks.items() if peak["max_vertex_error"] > 1e-9}
    if erring:
        parts = [f"{name} at t = {peak['t']:.4g} (interval {peak['interval']}, "
                 f"{peak['interval_times'][0]:.4g}..{peak['interval_times'][1]:.4g} s, u = {peak['u']:.2f}: "
                 f"max vertex error {peak['max_vertex_error']:.4g}, {_db(peak['psnr'])})" for name, peak in erring.items()]
        text = "**Where the error peaks in time.** The worst in-between per method: " + "; ".join(parts) + "."
        intervals = {peak["interval"] for peak in erring.values()}
        if len(erring) > 1:
            if len(intervals) == 1:
                interval = intervals.pop()
                key_times = result.times[result.is_key]
                lengths = np.diff(key_times)
                text += f" Every method's worst frame lies in interval {interval}"
                text += (f", the longest kept interval ({lengths[interval]:.4g} s; the shortest is {lengths.min():.4g} s)."
                         if lengths[interval] == lengths.max() and lengths.max() > lengths.min() else ".")
            else:
                text += " The methods do not agree on the worst interval."
        paragraphs.append(text)
    exact = [name for name in methods if name not in erring]
    if exact:
        paragraphs.append(f"{', '.join(exact)} reproduce{'s' if len(exact) == 1 else ''} every in-between exactly "
                          "(no vertex error): between the kept keys the motion is one that method represents.")

    scores = key_frame_psnr(result)
    passing = [name for name, values in scores.items() if all(math.isinf(value) for value in values)]
    missing = {name: min(values) for name, values in scores.items() if not all(math.isinf(value) for value in values)}
    text = "**Key frames.** "
    if passing:
        text += f"{', '.join(passing)} pass{'es' if len(passing) == 1 else ''} through every kept key (infinite PSNR there)"
    if missing:
        text += ("; " if passing else "") + ", ".join(
            f"{name} misses its keys (worst key frame {_db(value)})" for name, value in missing.items())
        text += ": the frame at a kept key is not the key's pose"
    paragraphs.append(text + ".")

    if "pose" in methods and len(methods) > 1:
        vertex = [name for name in order if name != "pose"]
        rival = vertex[0]
        pose_db, rival_db = psnr["pose"], psnr[rival]
        if math.isinf(pose_db) and math.isinf(rival_db):
            verdict = "both are exact here."
        elif math.isinf(pose_db) or (not math.isinf(rival_db) and pose_db - rival_db >= TIE_DB):
            verdict = "the channels recover this motion better than the posed vertices do."
        elif math.isinf(rival_db) or rival_db - pose_db >= TIE_DB:
            verdict = "the posed vertices recover this motion better than the channels do."
        else:
            verdict = f"level (within {TIE_DB} dB)."
        paragraphs.append(f"Re-interpolating the channels (`pose`, then posing the scene) scores {_db(pose_db)} against "
                          f"the best vertex method's {_db(rival_db)} ({rival}): {verdict}")
    return paragraphs


def key_frame_lines(result: ExperimentResult) -> list[str]:
    """The kept key frames' PSNR table (``report.key_frame_lines`` with this report's words)."""
    return report_key_frame_lines(result, "PSNR (dB) of the kept key frames, which the table above leaves out.",
                                  "t = {t:.4g}")


def write_report(result: ExperimentResult, out_dir: str | Path) -> Path:
    """Write ``out_dir/report.md``: the table, the key frames, the sheet and the reading."""
    from imaging import atomic_output

    out_dir = Path(out_dir)
    lines = ["# tweenlab experiment report", "",
             f"The experiment on {result.model_name}. Camera: `{result.camera_text}`.", "",
             "## Table", "", table_markdown(result), *key_frame_lines(result),
             "## Sheet", "", "![sheet](sheet.png)", "",
             f"Frame {result.sheet_index} (t = {result.times[result.sheet_index]:.4g}): the reference, each method and "
             "the difference amplified.", "", "## Reading", ""]
    for paragraph in reading(result):
        lines += [paragraph, ""]
    path = out_dir / "report.md"
    with atomic_output(path) as temporary:
        temporary.write_text("\n".join(lines), encoding="utf-8")
    return path
