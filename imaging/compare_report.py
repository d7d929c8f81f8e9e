"""compare-upscale's files: tables (markdown, CSV, JSON), the reading, the sheets and the crops.

Every file goes through a temporary name and a rename (``imaging.atomic``), and
the folder is checked before anything is written, so a refused run leaves it as
it was.  ``results.json`` (schema in docs/imaging.md, ``schema`` = ``RESULTS_SCHEMA``)
holds one row per (image, method, scale), the dataset means, the reading, and the
paths (relative to the output folder) of the sheets and of every crop PNG.
"""
from __future__ import annotations

import csv
import io
import json
import math
import re
from pathlib import Path

import numpy as np

from .atomic import atomic_output
from .compare import BASELINE, Comparison, dataset_means
from .errors import ImageError
from .io import save_image
from .protocol import DOWNSCALERS
from .sheet import check_crop_fits, choose_crops, crop_pictures, draw_sheet

RESULTS_SCHEMA = "tweenlab.compare-upscale/1"
FIXED_FILES = ("compare_upscale.md", "compare_upscale.csv", "compare_upscale_means.csv", "results.json")
ROW_FIELDS = ("dataset", "image", "method", "library", "scale", "psnr", "ssim", "seconds", "megapixels",
              "seconds_per_megapixel", "overshoot", "high_band")
#: The published bicubic baseline (VDSR, CVPR 2016, Table 2): PSNR dB at x2, x3, x4.
PUBLISHED_BICUBIC = {"Set5": {2: 33.66, 3: 30.39, 4: 28.42}, "Set14": {2: 30.24, 3: 27.55, 4: 26.00}}


def slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9.=-]+", "_", text).strip("_") or "x"


def _number(value: float, digits: int) -> str:
    return "inf" if math.isinf(value) else f"{value:.{digits}f}"


def reading(comparison: Comparison, means, crop_scores) -> list[str]:
    """Sentences chosen from the numbers: the winner per dataset and scale and by how much, the baseline,
    where (edge vs texture crops, test-card regions), ringing and blur."""
    lines = []
    for dataset in sorted({m["dataset"] for m in means}):
        for scale in comparison.scales:
            ranked = [m for m in means if m["dataset"] == dataset and m["scale"] == scale]
            if not ranked:
                continue
            best = ranked[0]
            text = f"**{dataset}, x{scale}**: {best['method']} wins with {_number(best['psnr'], 2)} dB / SSIM {best['ssim']:.4f}"
            if len(ranked) > 1:
                second = ranked[1]
                text += f", {_number(best['psnr'] - second['psnr'], 3)} dB ahead of {second['method']}"
            baseline = next((m for m in ranked if m["method"] == BASELINE), None)
            if baseline is not None and baseline is not best and baseline is not ranked[1]:
                text += f" and {_number(best['psnr'] - baseline['psnr'], 3)} dB above the MATLAB bicubic baseline ({_number(baseline['psnr'], 2)} dB)"
            worst = ranked[-1]
            text += f"; last is {worst['method']} ({_number(worst['psnr'], 2)} dB)."
            lines.append(text)
            regions = best.get("regions")
            if regions:
                parts = []
                for name in regions:
                    winner = max(ranked, key=lambda m: m.get("regions", {}).get(name, {}).get("psnr", -np.inf))
                    parts.append(f"{name}: {winner['method']} ({_number(winner['regions'][name]['psnr'], 2)} dB)")
                lines.append(f"  By region at x{scale}, the best: " + "; ".join(parts) + ".")
    scale = comparison.sheet_scale
    by_kind = {}
    for entry in crop_scores:
        by_kind.setdefault(entry["kind"], {}).setdefault(entry["method"], []).append(entry["psnr"])
    spreads = {}
    for kind in ("edge", "texture", "disagreement"):
        if kind in by_kind:
            averages = {method: float(np.mean(values)) for method, values in by_kind[kind].items()}
            winner = max(averages, key=averages.get)
            text = (f"Where, at x{scale}: in the {kind} crops {winner} is best "
                    f"({_number(averages[winner], 2)} dB on average over the images")
            if BASELINE in averages and winner != BASELINE:
                text += f", {_number(averages[winner] - averages[BASELINE], 2)} dB above the baseline"
            lines.append(text + ").")
            spreads[kind] = max(averages.values()) - min(averages.values())
    if {"edge", "texture"} <= set(spreads):
        wider = max(("edge", "texture"), key=spreads.get)
        lines.append(f"The choice of method matters more in {wider} (best to worst {spreads[wider]:.2f} dB) than in "
                     f"{'texture' if wider == 'edge' else 'edge'} "
                     f"({spreads['texture' if wider == 'edge' else 'edge']:.2f} dB) at x{scale}.")
    at_scale = [m for m in means if m["scale"] == scale]
    if at_scale:
        per_method = {}
        for m in at_scale:
            per_method.setdefault(m["method"], []).append(m)
        ringing = {name: float(np.mean([m["overshoot"] for m in ms])) for name, ms in per_method.items()}
        keeps = {name: float(np.mean([m["high_band"] for m in ms])) for name, ms in per_method.items()}
        most, least = max(ringing, key=ringing.get), min(ringing, key=ringing.get)
        if ringing[most] == 0:
            lines.append(f"Ringing at x{scale}: no method overshoots the reference's range around the strongest edge.")
        else:
            lines.append(f"Ringing at x{scale} (overshoot beyond the reference's range around the strongest edge): "
                         f"most {most} ({ringing[most]:.1f} levels of Y), least {least} ({ringing[least]:.1f}).")
        blurriest = min(keeps, key=keeps.get)
        faithful = {name: value for name, value in keeps.items() if value <= 1.0}
        text = (f"Blur at x{scale} (share of the reference's energy above half the new Nyquist that is kept): "
                f"{blurriest} keeps least ({100 * keeps[blurriest]:.1f} %)")
        if faithful:
            sharpest = max(faithful, key=faithful.get)
            text += f", {sharpest} most ({100 * keeps[sharpest]:.1f} %)"
        excess = sorted(name for name, value in keeps.items() if value > 1.0)
        if excess:
            text += (f"; {', '.join(excess)} put more there than the reference has: aliasing (staircases) or "
                     "ringing, not detail")
        lines.append(text + ".")
    return lines


def markdown_report(comparison: Comparison, means, lines) -> str:
    description = DOWNSCALERS[comparison.downscaler][0]
    out = ["# compare-upscale", "",
           f"Protocol `{comparison.protocol}`; LR made by `{comparison.downscaler}` ({description}); "
           f"scales {', '.join(f'x{s}' for s in comparison.scales)}. "
           + ("PSNR and SSIM on BT.601 Y, `scale` pixels shaved from every border." if comparison.protocol == "sr"
              else "PSNR and SSIM on RGB, the whole frame."), "", "## Reading", ""]
    out += [f"- {line}" if not line.startswith("  ") else f"  - {line.strip()}" for line in lines]
    published = [f"{name} x{s} {value:.2f} dB" for name, values in PUBLISHED_BICUBIC.items() for s, value in values.items()]
    out += ["", "(The published bicubic baseline, VDSR Table 2: " + ", ".join(published)
            + f". Those datasets are not bundled; compare the `{BASELINE}` row on your own copy of them.)", "",
            "## Dataset means", ""]
    for dataset in sorted({m["dataset"] for m in means}):
        for scale in comparison.scales:
            ranked = [m for m in means if m["dataset"] == dataset and m["scale"] == scale]
            if not ranked:
                continue
            out += [f"### {dataset}, x{scale} ({ranked[0]['images']} images), best first", "",
                    "| rank | method | library | PSNR (dB) | SSIM | s / MP | overshoot | high band kept |",
                    "|---:|---|---|---:|---:|---:|---:|---:|"]
            for rank, m in enumerate(ranked, start=1):
                out.append(f"| {rank} | {m['method']} | {m['library']} | {_number(m['psnr'], 3)} | {m['ssim']:.4f} | "
                           f"{m['seconds_per_megapixel']:.4f} | {m['overshoot']:.1f} | {100 * m['high_band']:.1f} % |")
            regions = ranked[0].get("regions")
            if regions:
                names = list(regions)
                out += ["", "PSNR (dB) by region:", "", "| method | " + " | ".join(names) + " |",
                        "|---|" + "---:|" * len(names)]
                for m in ranked:
                    out.append(f"| {m['method']} | " + " | ".join(_number(m['regions'][n]['psnr'], 2) for n in names) + " |")
            out.append("")
    out += ["## Per image", "", "| dataset | image | scale | method | PSNR (dB) | SSIM | seconds |",
            "|---|---|---:|---|---:|---:|---:|"]
    for row in comparison.rows:
        out.append(f"| {row['dataset']} | {row['image']} | {row['scale']} | {row['method']} | "
                   f"{_number(row['psnr'], 3)} | {row['ssim']:.4f} | {row['seconds']:.4f} |")
    return "\n".join(out) + "\n"


def csv_text(rows, fields) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(fields), extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


def json_safe(value):
    """``value`` as JSON can hold it: infinities as "inf"/"-inf" (a perfect PSNR is +inf), NaN as None
    (``null``), numpy scalars as Python numbers and numpy arrays as lists, inside dicts, lists and tuples too (tuples become lists).

    The one cleaner of the project's results files (compare-upscale's results.json here; tweenlab's pages,
    sweeps and experiment results import it); ``json.dumps(json_safe(x), allow_nan=False)`` then succeeds
    for any nesting of those values.
    """
    if isinstance(value, dict):
        return {key: json_safe(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(item) for item in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        if math.isnan(value):
            return None
        return "inf" if value > 0 else "-inf"
    return value


def check_out_dir(out_dir, force: bool) -> Path:
    """Refuse, before any work, a path that is a file or a folder holding our files (without ``force``)."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise ImageError(f"--out {out_dir}: exists and is not a folder")
    existing = [name for name in FIXED_FILES if (out_dir / name).exists()]
    if existing and not force:
        raise ImageError(f"{out_dir}: {', '.join(existing)} already there; pass --force to overwrite")
    return out_dir


def write_report(comparison: Comparison, out_dir, force: bool = False, sheet_crops: int = 3, chosen=()) -> dict:
    """Write every file into ``out_dir``; returns the results.json document (paths relative to ``out_dir``)."""
    out_dir = check_out_dir(out_dir, force)
    for run in comparison.runs:
        for crop in chosen:
            check_crop_fits(crop, run.high_res.shape, f"{run.picture.dataset}/{run.picture.name}")
    means = dataset_means(comparison.rows)
    sheets, crops_json, crop_scores, pending = [], [], [], []
    for run in comparison.runs:
        stem = f"{slug(run.picture.dataset)}-{slug(run.picture.name)}_x{run.scale}"
        crops = choose_crops(run.high_res, list(run.results.values()), run.scale, comparison.protocol,
                             count=sheet_crops, chosen=chosen)
        pictures = [crop_pictures(run, crop, comparison.protocol) for crop in crops]
        sheet_path = f"sheets/{stem}.png"
        pending.append((draw_sheet(run, crops, pictures, comparison.protocol), sheet_path))
        sheets.append({"dataset": run.picture.dataset, "image": run.picture.name, "scale": run.scale,
                       "path": sheet_path})
        for index, (crop, parts) in enumerate(zip(crops, pictures), start=1):
            folder = f"crops/{stem}/crop{index}-{crop.kind}"
            entry = {"dataset": run.picture.dataset, "image": run.picture.name, "scale": run.scale, "index": index,
                     "kind": crop.kind, "x": crop.x, "y": crop.y, "width": crop.width, "height": crop.height,
                     "reference": f"{folder}/reference.png", "low_res": f"{folder}/low_res.png", "methods": []}
            pending += [(parts["reference"], entry["reference"]), (parts["low_res"], entry["low_res"])]
            for name, m in parts["methods"].items():
                files = {kind: f"{folder}/{slug(name)}_{kind}.png" for kind in ("crop", "difference", "ssim_map")}
                pending += [(m[kind], files[kind]) for kind in files]
                entry["methods"].append({"method": name, "psnr": m["psnr"], "ssim": m["ssim"], **files})
                crop_scores.append({"kind": crop.kind, "method": name, "psnr": m["psnr"]})
            crops_json.append(entry)
    lines = reading(comparison, means, crop_scores)
    document = {"schema": RESULTS_SCHEMA, "protocol": comparison.protocol, "downscaler": comparison.downscaler,
                "scales": list(comparison.scales), "sheet_scale": comparison.sheet_scale,
                "methods": [{"method": m.name, "library": m.library} for m in comparison.methods],
                "rows": comparison.rows, "means": means, "reading": lines, "sheets": sheets, "crops": crops_json}
    for picture, relative in pending:
        save_image(picture, out_dir / relative)
    texts = {"compare_upscale.md": markdown_report(comparison, means, lines),
             "compare_upscale.csv": csv_text(comparison.rows, ROW_FIELDS),
             "compare_upscale_means.csv": csv_text(means, ("dataset", "scale", "method", "library", "images", "psnr",
                                                           "ssim", "seconds_per_megapixel", "overshoot", "high_band")),
             "results.json": json.dumps(json_safe(document), indent=1, allow_nan=False) + "\n"}
    for name, text in texts.items():  # results.json last: its presence says the run finished
        with atomic_output(out_dir / name) as temporary:
            temporary.write_text(text, encoding="utf-8")
    return document
