"""Why each method scores as it does: the formulas, and their predictions beside what the experiment measured.

Every vertex of a turning wheel sits at ``axle + rho e^(i phi)`` in the y-z plane (complex numbers), and
the translation is linear in time, which every method reproduces.  A method whose weights at fraction ``u``
are ``w_j(u)`` over keys at angles ``k theta`` therefore gives ``axle + rho e^(i phi) sum_j w_j e^(i k_j theta)``:
the wheel is turned *and scaled* by the complex number ``z(u) = sum_j w_j(u) e^(i k_j theta)``.  So

* the radius changes by ``|z(u)| - 1`` (the same for every vertex: the wheel stays a circle),
* a vertex at radius ``rho`` misses its exact position by ``rho |z(u) - e^(i u theta)|``,

and both are computed here by running the very same track on the unit circle (keys ``e^(i k theta)``,
the experiment's ends and phantoms), which is that sum evaluated.  Closed forms for the seed's methods:

* linear: ``z = (1 - u) + u e^(i theta)``; mid-interval the chord is inside the arc by the sagitta
  ``rho (1 - cos(theta/2))``; the velocity jumps at a key by ``2 rho (1 - cos theta)`` (per key interval).
* B-spline: at a key ``z = (e^(-i theta) + 4 + e^(i theta)) / 6 = (4 + 2 cos theta) / 6``.
* Catmull-Rom reproduces quadratics, so its error is third order in ``theta``; its acceleration jumps by
  ``rho |e^(-2 i theta) - 2 e^(-i theta) + 2 e^(i theta) - e^(2 i theta)| = 4 rho sin theta (1 - cos theta)``.
  Linear's velocity jump over Catmull-Rom's acceleration jump is ``1 / (2 sin theta)``: 1 exactly at 30
  degrees, a coincidence of the angle.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .experiment import OWN_ENDS, ExperimentResult
from .motion import RollingMotion

#: Relative agreement under which a prediction "matches" the measurement (the measured figures carry the
#: mesh's rounding and, for the radius, the RMS over a wheel whose vertex mean is not exactly its axle).
AGREEMENT = 0.05


@dataclass(frozen=True)
class CirclePrediction:
    """A method on the unit circle at the experiment's in-between times."""

    radius_pct: np.ndarray        # per frame: 100 (|z| - 1)
    error_per_radius: np.ndarray  # per frame: |z - e^(i u theta)|


def tread_radius(mesh, wheels) -> float:
    """Largest distance of a wheel vertex from its part's pivot in the y-z plane (the tread)."""
    radii = []
    for name in wheels:
        part = mesh.part_index(name)
        members = mesh.positions[mesh.vertex_parts == part]
        radii.append(np.linalg.norm(members[:, 1:] - np.asarray(mesh.part_pivots[part])[1:], axis=1).max())
    return float(max(radii))


def circle_prediction(method: str, angle_deg: float, keys: int, frame_times, ends: str) -> CirclePrediction:
    """Run ``method`` on unit-circle keys ``e^(i k theta)`` as the experiment runs it on the vertices."""
    import interp

    theta = math.radians(angle_deg)

    def on_circle(t):
        t = np.asarray(t, dtype=np.float64)
        return np.stack([np.cos(t * theta), np.sin(t * theta)], axis=-1)

    key_times = np.arange(keys, dtype=np.float64)
    if method in OWN_ENDS:
        track = interp.Track(key_times, on_circle(key_times), method)
    else:
        phantoms = (on_circle(-1.0), on_circle(float(keys))) if ends == "explicit" else None
        track = interp.Track(key_times, on_circle(key_times), method, ends, phantoms)
    times = np.asarray(frame_times, dtype=np.float64)
    values = track(times)
    return CirclePrediction(100.0 * (np.linalg.norm(values, axis=1) - 1.0),
                            np.linalg.norm(values - on_circle(times), axis=1))


def _agree(predicted: float, measured: float) -> str:
    if abs(measured - predicted) <= AGREEMENT * max(abs(predicted), abs(measured), 1e-12):
        return "they agree"
    return "they differ: the model's wheels are not all alike, or the frames were not the seed's set-up"


def _jumps_at(rho: float, angle_deg: float) -> str:
    theta = math.radians(angle_deg)
    return f"{2 * rho * (1 - math.cos(theta)):.3g} and {4 * rho * math.sin(theta) * (1 - math.cos(theta)):.3g}"


def method_explanations(result: ExperimentResult, mesh) -> list[str]:
    """One paragraph per vertex method: the reason, its formula, the predicted figure beside the measured one."""
    settings = result.settings
    theta_deg = settings.angle
    theta = math.radians(theta_deg)
    rho = tread_radius(mesh, RollingMotion(settings.angle, settings.step).wheels)
    frame_times = [frame["t"] for frame in next(iter(result.methods.values())).frames]
    fractions = np.array([t - math.floor(t) for t in frame_times])
    interior = settings.keys >= 3  # jumps happen at interior keys only
    paragraphs = [
        f"**Why, method by method.** Every wheel vertex turns about its axle; a method blends the keys' rotations "
        f"into a complex factor z(u) = sum_j w_j(u) e^(i k_j theta) that turns *and scales* the wheel (theta = "
        f"{theta_deg:g} degrees per key, tread radius r = {rho:.4g} model units). The predictions below evaluate "
        "exactly that sum (the same track run on the unit circle, with this run's ends) and the closed forms beside it; "
        "the measured figures are the table's means over the in-betweens."
    ]
    for name, method in result.methods.items():
        if name == "pose":
            continue
        mean = method.mean
        circle = circle_prediction(name, theta_deg, settings.keys, frame_times,
                                   "extrapolate" if name in OWN_ENDS else settings.ends)
        radius_pred, radius_meas = float(np.mean(circle.radius_pct)), mean["wheel_radius_change_pct"]
        error_pred, error_meas = rho * float(np.mean(circle.error_per_radius)), mean["max_vertex_error"]
        common = (f"Predicted mean radius change {radius_pred:+.3f} %, measured {radius_meas:+.3f} % ({_agree(radius_pred, radius_meas)}); "
                  f"predicted mean max vertex error r |z(u) - e^(i u theta)| = {error_pred:.4g}, measured {error_meas:.4g}.")
        velocity, acceleration = method.jumps.get("velocity_jump", 0.0), method.jumps.get("acceleration_jump", 0.0)
        if name == "linear":
            middle = [frame["max_vertex_error"] for frame, u in zip(method.frames, fractions) if abs(u - 0.5) < 1e-9]
            sagitta = rho * (1.0 - math.cos(theta / 2.0))
            jump = 2.0 * rho * (1.0 - math.cos(theta))
            text = (f"**linear** blends two keys, (1 - u) Q_i + u Q_i+1: every rim point moves on the chord, inside the "
                    f"arc by up to the sagitta r (1 - cos(theta/2)) = {sagitta:.4g} mid-interval"
                    + (f" (measured: {max(middle):.4g})" if middle else "")
                    + f", so the wheel shrinks by up to {100 * (math.cos(theta / 2) - 1):+.2f} % at u = 1/2. {common}")
            if interior:
                text += (f" Its velocity is the chord's slope and turns by theta at each key: it jumps by "
                         f"2 r (1 - cos theta) = {jump:.4g} per key interval (measured {velocity:.4g}).")
        elif name == "catmull-rom":
            jump = 4.0 * rho * math.sin(theta) * (1.0 - math.cos(theta))
            ratio = 2.0 * math.sin(theta)
            text = (f"**catmull-rom** weights four keys so that every quadratic is reproduced exactly "
                    "(`interp.testing.assert_reproduces_polynomial('catmull-rom', 2)`): on an arc only the third-order "
                    f"term is left, which is why its error is about two orders below linear's. {common}")
            if interior:
                text += (f" Its velocity is continuous (C1); its acceleration jumps by r |e^(-2i theta) - 2 e^(-i theta) "
                         f"+ 2 e^(i theta) - e^(2i theta)| = 4 r sin theta (1 - cos theta) = {jump:.4g} (measured "
                         f"{acceleration:.4g}).")
            if interior and "linear" in result.methods:
                text += (f" Linear's velocity jump over this acceleration jump is 1 / (2 sin theta) = {1 / ratio:.3g}"
                         + (": at 30 degrees 2 sin theta = 1, so the two figures coincide, a coincidence of the angle, "
                            f"not one number printed twice (at 20 degrees they would be {_jumps_at(rho, 20.0)})."
                            if abs(ratio - 1.0) < 1e-9 else
                            f"; they coincide only at 30 degrees (2 sin theta = 1), here {2 * rho * (1 - math.cos(theta)):.4g} "
                            f"against {jump:.4g}."))
        elif name == "bspline":
            at_key = 100.0 * ((4.0 + 2.0 * math.cos(theta)) / 6.0 - 1.0)
            text = (f"**bspline** treats the keys as control points: at a key it gives (P_i-1 + 4 P_i + P_i+1) / 6, which "
                    f"pulls a point on a circle inside it to (4 + 2 cos theta) / 6 of its radius: {at_key:+.3f} % at the "
                    f"keys, and nearly the same between them (the weights are a smoothing filter, not an interpolation). "
                    f"{common} It is C2: no velocity or acceleration jumps (measured {velocity:.2g} and "
                    f"{acceleration:.2g}); its key frames are not the keys (see the key-frame table).")
        elif name == "bspline-interp":
            text = ("**bspline-interp** prefilters the keys (the inverse of the (1, 4, 1) / 6 filter, a global solve) so "
                    f"that the same C2 B-spline passes through them; the shrink is gone. {common}")
        elif name == "natural":
            text = ("**natural** is the C2 spline with zero acceleration at the first and last key (no phantoms): a "
                    "global solve; a rim point does accelerate (it travels on a circle), so the end in-betweens err most. "
                    f"{common}")
        else:
            text = f"**{name}** (a kernel registered by name). {common}"
        paragraphs.append(text)
    return paragraphs


def key_frame_psnr(result: ExperimentResult) -> dict[str, list[float]]:
    """PSNR (dB) of each method's key frames against the reference: infinite where a method passes its keys."""
    from imaging import mse, psnr_from_mse

    keys = [int(index) for index in np.flatnonzero(result.is_key)]
    scores = {}
    for name, images in result.method_images.items():
        scores[name] = [float(psnr_from_mse(mse(images[k], result.reference_images[k]), 255.0)) for k in keys]
    return scores
