"""The experiment's results as data and text: rankings, the seed comparison, costs, results.json, the tables.

Everything here reads a finished ``ExperimentResult`` (``tweenlab.experiment``)
and returns plain data or text: ``results_document`` (the contents of
results.json), ``table_markdown`` (table.md: means, the seed's Table 1 beside
ours, the cost table), ``table_csv`` (table.csv), ``seed_comparison`` and
``seed_sentence`` (does the seed's ranking hold, and why our figures differ).
Nothing here renders or writes a file.
"""
from __future__ import annotations

import math

from .experiment import SEED_MEAN_PSNR, SEED_METHODS, SEED_PSNR, ExperimentResult
from .experiment_measures import FRAME_FIELDS, MEAN_FIELDS
from .html.page import fmt as _fmt  # the pages and the Markdown tables format numbers alike

# --------------------------------------------------------------------------- results as data


def ranking(values: dict[str, float], higher_is_better: bool = True) -> list[str]:
    """Method names from best to worst."""
    return sorted(values, key=lambda name: -values[name] if higher_is_better else values[name])


def seed_comparison(result: ExperimentResult) -> dict:
    """The seed's mean PSNR beside ours for its three methods, both rankings, and whether they agree."""
    ours = {name: result.methods[name].mean["psnr"] for name in SEED_METHODS if name in result.methods}
    seed = {name: SEED_MEAN_PSNR[name] for name in ours}
    seed_order, our_order = ranking(seed), ranking(ours)
    return {"seed_mean_psnr": seed, "our_mean_psnr": ours, "seed_ranking": seed_order, "our_ranking": our_order,
            "ranking_holds": seed_order == our_order and len(ours) > 1}


def cost_rows(result: ExperimentResult) -> dict[str, dict]:
    """Per method: interpolation time per in-between, per vertex, against the render time; multiply-adds."""
    rows = {}
    for name, method in result.methods.items():
        seconds = method.mean["interp_seconds"]
        rows[name] = {
            "interp_ms_per_inbetween": seconds * 1e3,
            "interp_ns_per_vertex": seconds / max(result.vertex_count, 1) * 1e9,
            "render_ms_per_frame": result.render_seconds_median * 1e3,
            "interp_over_render": seconds / result.render_seconds_median if result.render_seconds_median else None,
            "multiply_adds_per_coordinate": method.multiply_adds_per_value,
            "setup_ms": method.setup_seconds * 1e3,
        }
    return rows


def results_document(result: ExperimentResult) -> dict:
    """The contents of results.json."""
    settings = result.settings.as_json()
    settings.update({
        "frame_times": result.times.tolist(),
        "is_key": result.is_key.tolist(),
        "camera": result.camera_text,
        "model_name": result.model_name,
        "vertices": result.vertex_count,
        "triangles": result.triangle_count,
        "sheet_frame": result.sheet_index,
        "motion": "per key interval every wheel turns --angle degrees about its axle rolling forward "
                  "(rotation -angle about +x) and the model moves --step units towards -z" if result.is_wheel_study
                  else f"the file's animation {result.animation!r}, evaluated exactly at every frame time",
    })
    document = {
        "settings": settings,
        "methods": {
            name: {
                "description": method.description,
                "frames": method.frames,
                "mean": method.mean,
                "multiply_adds_per_value": method.multiply_adds_per_value,
                "setup_seconds": method.setup_seconds,
                "jumps_at_keys": method.jumps,
            }
            for name, method in result.methods.items()
        },
        "cost": cost_rows(result),
        "render_seconds_median": result.render_seconds_median,
        "elapsed_seconds": result.elapsed_seconds,
    }
    if result.is_wheel_study:  # the seed's figures only beside the seed's study
        document["seed"] = {"psnr": {name: list(values) for name, values in SEED_PSNR.items()}, "mean_psnr": SEED_MEAN_PSNR}
        document["comparison"] = seed_comparison(result)
    from imaging.compare_report import json_safe  # JSON has no infinity: "inf"/"-inf"; NaN as null

    return json_safe(document)


# --------------------------------------------------------------------------- tables


def table_markdown(result: ExperimentResult) -> str:
    """The summary table, the seed's Table 1 beside ours frame by frame, and the cost table."""
    settings = result.settings
    if not result.is_wheel_study:
        return _animation_table_markdown(result)
    lines = [
        f"Model: {result.model_name} ({result.vertex_count} vertices, {result.triangle_count} triangles); "
        f"{settings.keys} keys, {settings.inbetweens} in-betweens per interval, {settings.width}x{settings.height}, "
        f"ends={settings.ends}, shading={settings.shading}, ssaa={settings.ssaa}.",
        "",
        "Means over the interpolated frames (the seed's column: its Table 1's mean).",
        "",
        "| method | mean PSNR dB | seed mean PSNR dB | mean SSIM | mean MSE | mean max vertex error | "
        "mean RMS vertex error | mean wheel radius % |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, method in result.methods.items():
        mean = method.mean
        seed = _fmt(SEED_MEAN_PSNR[name], 2) if name in SEED_MEAN_PSNR else "-"
        lines.append(
            f"| {name} | {_fmt(mean['psnr'], 2)} | {seed} | {_fmt(mean['ssim'], 4)} | {_fmt(mean['mse'], 3)} | "
            f"{_fmt(mean['max_vertex_error'], 4)} | {_fmt(mean['rms_vertex_error'], 4)} | "
            f"{_fmt(mean['wheel_radius_change_pct'], 3)} |"
        )
    lines += ["", "PSNR (dB) per interpolated frame; the seed's Table 1 in brackets:", ""]
    names = list(result.methods)
    lines.append("| frame | t | " + " | ".join(names) + " |")
    lines.append("|---|---|" + "---|" * len(names))
    for row, index in enumerate(result.interpolated_indices):
        cells = []
        for name in names:
            value = _fmt(result.methods[name].frames[row]["psnr"], 2)
            seed_values = SEED_PSNR.get(name)
            if seed_values is not None and row < len(seed_values) and len(result.interpolated_indices) == 6:
                value += f" [{seed_values[row]:.2f}]"
            cells.append(value)
        lines.append(f"| {index} | {result.times[index]:.4g} | " + " | ".join(cells) + " |")
    comparison = seed_comparison(result)
    lines += ["", seed_sentence(result, comparison), ""]
    lines += [
        "Cost: interpolation alone per in-between (its share of building the track included; for `pose` also "
        "posing the mesh from the interpolated numbers), per vertex, beside the median render time of one frame.",
        "",
        "| method | interp ms / in-between | interp ns / vertex | render ms / frame | interp / render | multiply-adds / coordinate |",
        "|---|---|---|---|---|---|",
    ]
    for name, row in cost_rows(result).items():
        lines.append(
            f"| {name} | {_fmt(row['interp_ms_per_inbetween'], 3)} | {_fmt(row['interp_ns_per_vertex'], 2)} | "
            f"{_fmt(row['render_ms_per_frame'], 2)} | {_fmt(row['interp_over_render'], 3)} | "
            f"{row['multiply_adds_per_coordinate'] if row['multiply_adds_per_coordinate'] is not None else '-'} |"
        )
    return "\n".join(lines) + "\n"


def _animation_table_markdown(result: ExperimentResult) -> str:
    """The table for a file's own animation: no seed column or sentence, no wheel column (no wheels)."""
    settings = result.settings
    lines = [
        f"Model: {result.model_name} ({result.vertex_count} vertices, {result.triangle_count} triangles); "
        f"{settings.keys} kept keys, {settings.inbetweens} in-betweens per interval, {settings.width}x{settings.height}, "
        f"shading={settings.shading}, ssaa={settings.ssaa}; the reference is the file's animation at every frame time.",
        "",
        "Means over the interpolated frames.",
        "",
        "| method | mean PSNR dB | mean SSIM | mean MSE | mean max vertex error | mean RMS vertex error |",
        "|---|---|---|---|---|---|",
    ]
    for name, method in result.methods.items():
        mean = method.mean
        lines.append(f"| {name} | {_fmt(mean['psnr'], 2)} | {_fmt(mean['ssim'], 4)} | {_fmt(mean['mse'], 3)} | "
                     f"{_fmt(mean['max_vertex_error'], 4)} | {_fmt(mean['rms_vertex_error'], 4)} |")
    lines += ["", "PSNR (dB) per interpolated frame:", ""]
    names = list(result.methods)
    lines.append("| frame | t | " + " | ".join(names) + " |")
    lines.append("|---|---|" + "---|" * len(names))
    for row, index in enumerate(result.interpolated_indices):
        cells = [_fmt(result.methods[name].frames[row]["psnr"], 2) for name in names]
        lines.append(f"| {index} | {result.times[index]:.4g} | " + " | ".join(cells) + " |")
    lines += ["", "Cost: interpolation alone per in-between (its share of building the track included), per vertex, "
              "beside the median render time of one frame.", "",
              "| method | interp ms / in-between | interp ns / vertex | render ms / frame | interp / render |",
              "|---|---|---|---|---|"]
    for name, row in cost_rows(result).items():
        lines.append(f"| {name} | {_fmt(row['interp_ms_per_inbetween'], 3)} | {_fmt(row['interp_ns_per_vertex'], 2)} | "
                     f"{_fmt(row['render_ms_per_frame'], 2)} | {_fmt(row['interp_over_render'], 3)} |")
    return "\n".join(lines) + "\n"


def seed_sentence(result: ExperimentResult, comparison: dict | None = None) -> str:
    """One honest sentence: why our figures differ from the seed's, and whether its ranking holds."""
    comparison = comparison or seed_comparison(result)
    ours = comparison["our_mean_psnr"]
    if len(ours) < 2:
        return "Fewer than two of the seed's methods were run, so its ranking cannot be checked."
    order = " > ".join(comparison["our_ranking"])
    seed_order = " > ".join(comparison["seed_ranking"])
    verdict = "holds" if comparison["ranking_holds"] else "does not hold"
    return (f"Our figures differ from the seed's because {difference_reasons(result)}; "
            f"the seed's ranking ({seed_order}) {verdict} here ({order}).")


def difference_reasons(result: ExperimentResult) -> str:
    """Why our PSNR cannot equal the seed's: what differs between the two set-ups."""
    same_model = result.model_name.lower() == "jeep1.ms3d" and result.triangle_count == 2032
    model = "the model is the seed's Psionic jeep but" if same_model else (
        f"the model ({result.model_name}, not the seed's Psionic jeep),")
    return (f"{model} the camera, the lighting and texture filtering (the seed drew with OpenGL on a graphics "
            "card), the rasteriser's coverage and the background's share of the frame differ, and PSNR depends on "
            "all of them")


def table_csv(result: ExperimentResult) -> str:
    """One row per method and interpolated frame, then one ``mean`` row per method."""
    import csv
    import io

    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    if not result.is_wheel_study:  # a file's own animation: no wheels, no seed figures
        fields = [key for key in FRAME_FIELDS if key != "wheel_radius_change_pct"]
        writer.writerow(["method", *fields])
        for name, method in result.methods.items():
            for frame in method.frames:
                writer.writerow([name, *(_csv_value(frame[key]) for key in fields)])
            writer.writerow([name, "mean", "", *(_csv_value(method.mean[key]) for key in fields[2:])])
        return buffer.getvalue()
    writer.writerow(["method", *FRAME_FIELDS, "seed_psnr"])
    for name, method in result.methods.items():
        for row, frame in enumerate(method.frames):
            seed = SEED_PSNR.get(name)
            seed_value = seed[row] if seed is not None and len(method.frames) == len(seed) else ""
            writer.writerow([name, *(_csv_value(frame[key]) for key in FRAME_FIELDS), seed_value])
        writer.writerow([name, "mean", "", *(_csv_value(method.mean[key]) for key in MEAN_FIELDS),
                         SEED_MEAN_PSNR.get(name, "")])
    return buffer.getvalue()


def _csv_value(value):
    if isinstance(value, float):
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    return value
