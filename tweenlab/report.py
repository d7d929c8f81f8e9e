"""``DIR/report.md``: the experiment's table, sheet and plots, and a plain reading written from the numbers.

Every sentence about *our* results is chosen by comparing measured values
(rankings, signs, thresholds stated in the text), so the reading cannot claim
what the run did not show.  What the seed found is quoted from its Table 1 and
observations (``../shared/SEED_NOTES.md``).
"""
from __future__ import annotations

import math
from pathlib import Path

from .explain import key_frame_psnr, method_explanations
from .experiment import SEED_MEAN_PSNR, SEED_METHODS, ExperimentResult
from .experiment_tables import difference_reasons, ranking, seed_comparison, table_markdown

#: Below this |wheel-radius change| (percent) we call a wheel's size kept.
RADIUS_KEPT_PCT = 0.5
#: A velocity jump below this (model units per key interval) counts as none (rounding, finite steps).
JUMP_NONE = 1e-3


def _db(value: float) -> str:
    return "infinite" if math.isinf(value) else f"{value:.2f} dB"


def _pct(value: float) -> str:
    return f"{value:+.2f} %"


def reading(result: ExperimentResult) -> list[str]:
    """The plain-words reading, one paragraph per list entry (a file's own animation: ``animation_report``)."""
    if not result.is_wheel_study:
        from .animation_report import reading as animation_reading

        return animation_reading(result)
    methods = result.methods
    means = {name: method.mean for name, method in methods.items()}
    paragraphs = []

    paragraphs.append(
        "**What the seed found.** On the Psionic jeep at 784x364 with OpenGL, Catmull-Rom scored "
        f"{SEED_MEAN_PSNR['catmull-rom']:.2f} dB mean PSNR, linear {SEED_MEAN_PSNR['linear']:.2f} dB and the uniform "
        f"cubic B-spline {SEED_MEAN_PSNR['bspline']:.2f} dB. Linear cuts the wheel's circular path with chords, "
        "so the wheel deforms in every in-between; the B-spline never reaches the keys and shrinks the wheel, yet it "
        "looked the smoothest to the eye, so PSNR alone was judged not enough."
    )

    comparison = seed_comparison(result)
    ours = comparison["our_mean_psnr"]
    if len(ours) >= 2:
        listed = ", ".join(f"{name} {_db(ours[name])}" for name in comparison["our_ranking"])
        holds = "the same order as the seed's" if comparison["ranking_holds"] else (
            f"not the seed's order ({' > '.join(comparison['seed_ranking'])})")
        sentence = f"**What we found.** Mean PSNR of the seed's three methods here: {listed}: {holds}."
        gaps = [f"{name} {ours[name] - SEED_MEAN_PSNR[name]:+.1f} dB" for name in ours if math.isfinite(ours[name])]
        if gaps:
            sentence += (f" Our figures sit apart from the seed's ({', '.join(gaps)}) because {difference_reasons(result)}; "
                         "only differences within one run compare.")
        paragraphs.append(sentence)
    geometric = {name: means[name]["rms_vertex_error"] for name in means}
    order = ranking(geometric, higher_is_better=False)
    psnr_order = ranking({name: means[name]["psnr"] for name in means})
    sentence = ("By RMS vertex distance to the exact pose the methods rank "
                + " < ".join(f"{name} ({geometric[name]:.4g})" for name in order) + " model units")
    sentence += "; PSNR ranks them the same way." if order == psnr_order else (
        f"; PSNR ranks them {' > '.join(psnr_order)}, not quite the same way.")
    paragraphs.append(sentence)

    if "linear" in methods:
        frames = methods["linear"].frames
        fractions = [frame["t"] - math.floor(frame["t"]) for frame in frames]
        middle = [frame["max_vertex_error"] for frame, u in zip(frames, fractions) if abs(u - 0.5) < 1e-9]
        near_keys = [frame["max_vertex_error"] for frame, u in zip(frames, fractions) if abs(u - 0.5) > 1e-9]
        if middle and near_keys:
            elsewhere = (f"{min(near_keys):.4g}" if f"{min(near_keys):.4g}" == f"{max(near_keys):.4g}"
                         else f"{min(near_keys):.4g}..{max(near_keys):.4g}")
            figures = f"max vertex error {max(middle):.4g} mid-interval, {elsewhere} elsewhere"
            if min(middle) > max(near_keys):
                where = (f"largest mid-interval and smaller next to the keys, as the seed saw ({figures}): the chord is "
                         "farthest from the arc at its middle")
            else:
                where = f"not largest mid-interval, unlike what the seed saw ({figures})"
            paragraphs.append(
                f"Linear's error is {where}; its wheels change radius by "
                f"{_pct(means['linear']['wheel_radius_change_pct'])} on average."
            )

    # Where PSNR and the eye disagree: per-frame accuracy against smoothness of motion.
    if "bspline" in methods and "linear" in methods:
        spline, linear = methods["bspline"], methods["linear"]
        lower = spline.mean["psnr"] < linear.mean["psnr"]
        jump_linear = linear.jumps.get("velocity_jump", 0.0)
        jump_spline = spline.jumps.get("velocity_jump", 0.0)
        change = spline.mean["wheel_radius_change_pct"]
        verb = "shrinks" if change < 0 else "grows"
        text = (f"**Where PSNR and the eye disagree.** The B-spline scores {'below' if lower else 'above'} linear in PSNR "
                f"({_db(spline.mean['psnr'])} against {_db(linear.mean['psnr'])}) and {verb} the wheels by {_pct(change)}")
        if jump_linear > JUMP_NONE and jump_spline < JUMP_NONE:
            text += (f", but it moves without jerks: at the interior keys linear's vertex velocity jumps by up to "
                     f"{jump_linear:.3g} units per key interval (and its acceleration is an impulse there), the "
                     f"B-spline's by {jump_spline:.1g}. PSNR compares each frame with its reference one at a time and "
                     "cannot see a change of speed between frames; the seed's viewers, following the motion, judged "
                     "the B-spline the smoothest.")
            changes = [frame["wheel_radius_change_pct"] for frame in spline.frames]
            if max(changes) - min(changes) < 0.1:
                text += (f" Its radius change is the same in every frame (from {min(changes):+.3f} to "
                         f"{max(changes):+.3f} %), so it reads as a slightly {'smaller' if change < 0 else 'larger'} "
                         "wheel, not as motion.")
        elif result.settings.keys < 3:
            text += "; with only two keys there is no interior key where the velocities could jump."
        else:
            text += "."
        if "catmull-rom" in methods:
            jumps_cr = methods["catmull-rom"].jumps
            jump_cr = jumps_cr.get("acceleration_jump", 0.0)
            if jump_cr > JUMP_NONE and jumps_cr.get("velocity_jump", 1.0) < JUMP_NONE:
                text += (f" Catmull-Rom keeps the velocity continuous (C1) but its acceleration jumps by up to "
                         f"{jump_cr:.3g} at the keys")
                if spline.jumps.get("acceleration_jump", 1.0) < JUMP_NONE:
                    text += "; the B-spline keeps the acceleration continuous too (C2)"
                text += "."
        paragraphs.append(text)

    beyond = []
    if "bspline-interp" in methods:
        prefiltered = methods["bspline-interp"]
        change = prefiltered.mean["wheel_radius_change_pct"]
        # Every frame, not the mean: a wheel that shrinks in one frame and grows in the next averages to 0.
        kept = max(abs(frame["wheel_radius_change_pct"]) for frame in prefiltered.frames) < RADIUS_KEPT_PCT
        smooth = max(prefiltered.jumps.get("velocity_jump", 1.0), prefiltered.jumps.get("acceleration_jump", 1.0)) < JUMP_NONE
        text = (f"the prefiltered B-spline (`bspline-interp`) passes through every key"
                f"{' and stays C2' if smooth else ''}; its wheels change radius by {_pct(change)} on average, "
                f"{'so the shrinking is gone' if kept else 'so some distortion remains'}, "
                f"and its PSNR is {_db(prefiltered.mean['psnr'])}")
        if "catmull-rom" in methods:
            better = prefiltered.mean["psnr"] > methods["catmull-rom"].mean["psnr"]
            text += f", {'above' if better else 'below'} Catmull-Rom's {_db(methods['catmull-rom'].mean['psnr'])}"
            if smooth:
                text += (": smoother and more accurate here" if better else
                         ": smoother motion (C2) is not the same thing as more accurate frames")
        beyond.append(text)
    if "natural" in methods:
        natural = methods["natural"].mean
        frames = methods["natural"].frames
        text = (f"the natural spline (C2, zero acceleration at the first and last key instead of the seed's auxiliary "
                f"keys) gets {_db(natural['psnr'])}")
        if len(frames) > 2:
            ends_error = max(frames[0]["max_vertex_error"], frames[-1]["max_vertex_error"])
            inner_error = max(frame["max_vertex_error"] for frame in frames[1:-1])
            if ends_error > inner_error:
                text += (f"; its error is largest in the first and last in-betweens ({ends_error:.3g} against "
                         f"{inner_error:.3g} inside), where it forces zero acceleration on a wheel whose vertices "
                         "do accelerate (they travel on circles)")
        beyond.append(text)
    if "pose" in methods:
        pose = methods["pose"].mean
        exact = math.isinf(pose["psnr"]) and pose["max_vertex_error"] < 1e-9
        if exact:
            beyond.append("interpolating the pose (`pose`: translation and wheel angle, then posing the mesh) reproduces the "
                          "reference exactly (infinite PSNR, no vertex error): the motion is linear in those numbers, every "
                          "method here reproduces straight lines, and only vertex positions, which travel on circles, suffer")
        else:
            beyond.append(f"interpolating the pose (`pose`) gets {_db(pose['psnr'])} with max vertex error "
                          f"{pose['max_vertex_error']:.3g}")
    if beyond:
        joined = "; ".join(beyond)
        paragraphs.append("**What the methods beyond the seed change.** " + joined[0].upper() + joined[1:] + ".")
    return paragraphs


#: The key-frame table's opening sentence and column header (``k`` the frame index, ``t`` its time) for the wheel study.
KEY_FRAME_INTRO = ("PSNR (dB) of the key frames, which the table above leaves out: a method that passes through its keys "
                   "scores infinite there; the approximating B-spline does not.")
KEY_FRAME_COLUMN = "key frame {k} (t = {t:.3g})"


def key_frame_lines(result: ExperimentResult, intro: str = KEY_FRAME_INTRO, column: str = KEY_FRAME_COLUMN) -> list[str]:
    """A table of each method's key frames scored against the reference (the seed scored only in-betweens)."""
    scores = key_frame_psnr(result)
    keys = [int(index) for index in result.is_key.nonzero()[0]]
    lines = [intro, "",
             "| method | " + " | ".join(column.format(k=k, t=result.times[k]) for k in keys) + " |",
             "|---|" + "---|" * len(keys)]
    for name, values in scores.items():
        lines.append(f"| {name} | " + " | ".join(_db(value) for value in values) + " |")
    return lines + [""]


def write_report(result: ExperimentResult, out_dir: str | Path) -> Path:
    """Write ``out_dir/report.md`` (and ``out_dir/plots/*.png`` when matplotlib is installed)."""
    if not result.is_wheel_study:
        from .animation_report import write_report as write_animation_report

        return write_animation_report(result, out_dir)
    from imaging import atomic_output

    from .plots import PlotsUnavailable, write_plots
    from .sequence import load_mesh

    out_dir = Path(out_dir)
    settings = result.settings
    plot_lines = []
    mesh = load_mesh(settings.model)
    try:
        keys = max(settings.keys, 5)
        methods = [name for name in result.methods if name != "pose"]
        paths = write_plots(out_dir / "plots", mesh=mesh, keys=keys, angle=settings.angle, step=settings.step,
                            methods=methods)
        paths.update(write_plots(out_dir / "plots", bounce=True, keys=keys, methods=methods, kernels=False))
        from .plots import rim_circle_figure, rim_paths, save_figure

        # A full turn of keys so the whole circle shows (at most 50 keys).
        circle_keys = int(min(max(settings.keys, math.ceil(360.0 / max(abs(settings.angle), 1e-9)) + 1), 50))
        save_figure(rim_circle_figure(rim_paths(mesh, keys=circle_keys, angle=settings.angle, step=settings.step,
                                                methods=methods)), out_dir / "plots" / "rim.png")
        plot_lines += [
            "![a rim point in the y-z plane against the true circle](plots/rim.png)",
            "",
            f"The shrink you cannot see in the frames: a tread point about the exact axle over {circle_keys} keys, per "
            "method, its radial error magnified ten times, against the true circle (grey).",
            "",
            "![a rim point: position, velocity, acceleration](plots/motion.png)",
            "",
            f"A point on the front right wheel's tread under the same motion ({keys} keys), per method: linear's velocity "
            "steps at every key (C0), Catmull-Rom's acceleration steps (C1), the cubic splines' does not (C2).",
            "",
            "![the bouncing ball](plots/bounce.png)",
            "",
            "The seed's bouncing ball: the true height is a parabola per bounce, the velocity reverses at each contact.",
            "",
            "![one kernel, two domains](plots/kernels.png)",
            "",
            "The same kernels weight keys in time and pixels in space: their shapes (left) and frequency responses (right).",
        ]
    except PlotsUnavailable as error:
        plot_lines.append(f"(Plots skipped: {error}.)")
    lines = [
        "# tweenlab experiment report",
        "",
        f"The seed's experiment on {result.model_name}: {settings.keys} keys, {settings.inbetweens} in-betweens per "
        f"interval, {settings.width}x{settings.height}; per key interval every wheel turns {settings.angle:g} degrees "
        f"rolling forward and the model moves {settings.step:g} units towards -z. Camera: `{result.camera_text}`.",
        "",
        "## Table",
        "",
        table_markdown(result),
        *key_frame_lines(result),
        "## Sheet",
        "",
        "![sheet](sheet.png)",
        "",
        f"Frame {result.sheet_index} (t = {result.times[result.sheet_index]:.3g}): the reference, each method, the "
        "difference amplified, and the nearest wheel enlarged.",
        "",
        "## Plots",
        "",
        *plot_lines,
        "",
        "## Reading",
        "",
    ]
    for paragraph in reading(result):
        lines += [paragraph, ""]
    lines += ["## Why: formulas, predicted beside measured", ""]
    for paragraph in method_explanations(result, mesh):
        lines += [paragraph, ""]
    if not all(name in result.methods for name in SEED_METHODS):
        lines += ["(Not every one of the seed's methods was run, so part of the comparison is missing.)", ""]
    path = out_dir / "report.md"
    with atomic_output(path) as temporary:
        temporary.write_text("\n".join(lines), encoding="utf-8")
    return path
