"""A look-at camera as a value, its text form for the command line, and a default that frames a model."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .transforms import TransformError, look_at, orthographic, perspective


class CameraError(ValueError):
    """A camera description that cannot be used: the message names the field and the value."""


PROJECTIONS = ("perspective", "orthographic")

#: Largest coordinate magnitude a camera, a translation or a framed point may have: squares of
#: differences (lengths, the projection's products) must stay below float64's 1.8e308.
COORDINATE_LIMIT = 1e150


def check_coordinates(values, field: str, error: type[ValueError] = ValueError) -> np.ndarray:
    """``values`` as float64 if every one is finite and within ``COORDINATE_LIMIT``; else ``error`` naming ``field``."""
    array = np.asarray(values, dtype=np.float64)
    if not np.isfinite(array).all():
        raise error(f"{field} {_shown(values)}: expected finite numbers")
    if array.size and float(np.abs(array).max()) > COORDINATE_LIMIT:
        raise error(f"{field} {_shown(values)}: beyond +-{COORDINATE_LIMIT:g}, where lengths and projections "
                    "overflow float64")
    return array


def _shown(values) -> str:
    if isinstance(values, str):
        return repr(values)
    if np.size(values) > 3:
        return f"{float(np.nanmax(np.abs(np.asarray(values, dtype=np.float64)))):g}"
    return ",".join(f"{float(value):g}" for value in np.asarray(values, dtype=np.float64).reshape(-1))


@dataclass(frozen=True)
class Camera:
    """A camera at ``eye`` looking at ``target`` with ``up`` roughly up.

    ``fov_y_deg`` is the vertical field of view (perspective); ``ortho_height`` the
    height of the view volume in world units (orthographic; default: the height
    the perspective view would show at the target's distance).  ``near``/``far``
    are distances along the view direction.
    """

    eye: tuple[float, float, float] = (0.0, 0.0, 5.0)
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov_y_deg: float = 35.0
    near: float = 0.1
    far: float = 100.0
    projection: str = "perspective"
    ortho_height: float | None = None

    def __post_init__(self):
        if self.projection not in PROJECTIONS:
            raise CameraError(f"camera projection must be one of {PROJECTIONS}, got {self.projection!r}")
        for name in ("eye", "target", "up"):
            check_coordinates(getattr(self, name), f"camera {name}", CameraError)
        for name in ("fov_y_deg", "near", "far") + (("ortho_height",) if self.ortho_height is not None else ()):
            check_coordinates(getattr(self, name), f"camera {name}", CameraError)
        try:
            with np.errstate(all="ignore"):  # overflow is checked just below, on the results, naming the inputs
                matrices = (self.view_matrix(), self.projection_matrix(1.0))
        except TransformError as error:
            raise CameraError(f"camera {self.describe()}: {error}") from None
        if not all(np.isfinite(matrix).all() for matrix in matrices):
            raise CameraError(f"camera {self.describe()}: its view or projection matrix overflows float64 "
                              "(eye, target, near and far too far apart)")

    def view_matrix(self) -> np.ndarray:
        """World -> view space (4x4), see ``transforms.look_at``."""
        return look_at(self.eye, self.target, self.up)

    def projection_matrix(self, aspect: float) -> np.ndarray:
        """View -> clip space (4x4) for an image of ``aspect = width / height``."""
        if self.projection == "perspective":
            return perspective(self.fov_y_deg, aspect, self.near, self.far)
        height = self.ortho_height
        if height is None:
            distance = float(np.linalg.norm(np.subtract(self.target, self.eye)))
            height = 2.0 * distance * np.tan(np.deg2rad(self.fov_y_deg) / 2.0)
        if not (np.isfinite(height) and height > 0):
            raise TransformError(f"ortho height must be positive, got {height!r}")
        half_h = height / 2.0
        half_w = half_h * aspect
        return orthographic(-half_w, half_w, -half_h, half_h, self.near, self.far)

    def view_projection(self, aspect: float) -> np.ndarray:
        """``projection @ view``: world -> clip space."""
        return self.projection_matrix(aspect) @ self.view_matrix()

    def describe(self) -> str:
        """The camera in the text form ``parse_camera`` reads back."""
        fields = [
            "eye=" + ",".join(f"{v:.6g}" for v in self.eye),
            "target=" + ",".join(f"{v:.6g}" for v in self.target),
            "up=" + ",".join(f"{v:.6g}" for v in self.up),
            f"fov={self.fov_y_deg:.6g}",
            f"near={self.near:.6g}",
            f"far={self.far:.6g}",
        ]
        if self.projection != "perspective":
            fields.append(f"projection={self.projection}")
        if self.ortho_height is not None:
            fields.append(f"ortho_height={self.ortho_height:.6g}")
        return " ".join(fields)


def pixel_camera(width: int, height: int) -> "Camera":
    """Orthographic camera looking down -z where world (x, y) = screen (x, height - y): one world unit per
    pixel, so a test can place triangle corners on pixel centres (i + 0.5)."""
    return Camera(eye=(width / 2, height / 2, 10.0), target=(width / 2, height / 2, 0.0), near=1.0, far=20.0,
                  projection="orthographic", ortho_height=float(height))


def parse_triple(text: str, field: str, kind=float, error: type[ValueError] = CameraError,
                 names: str = "X,Y,Z") -> tuple:
    """Read ``'X,Y,Z'`` as three finite ``kind`` values (``float`` or ``int``).

    ``field`` names the value in the message of ``error`` (a ``ValueError`` subclass,
    default ``CameraError``), e.g. ``"--translate"`` or ``"camera field eye"``; ``names`` are the
    three values' names in it (``"R,G,B"`` for a colour).
    The one reader of such triples: the camera text and the command line's options.  Cost: O(len(text)).
    """
    try:
        values = tuple(kind(part) for part in text.split(","))
    except ValueError:
        raise error(f"{field} {text!r}: expected three comma-separated numbers {names}") from None
    if len(values) != 3 or not all(np.isfinite(values)):
        raise error(f"{field} {text!r}: expected three finite comma-separated numbers {names}")
    if kind is float:
        check_coordinates(values, field, error)
    return values


_VECTOR_FIELDS = {"eye": "eye", "target": "target", "up": "up"}
_NUMBER_FIELDS = {"fov": "fov_y_deg", "near": "near", "far": "far", "ortho_height": "ortho_height", "ortho": "ortho_height"}


def parse_camera(text: str, base: Camera | None = None) -> Camera:
    """Read ``'eye=X,Y,Z target=X,Y,Z up=0,1,0 fov=35 near=N far=F'`` (any subset, any order).

    Also ``projection=perspective|orthographic`` and ``ortho_height=H`` (``ortho=H``
    implies orthographic).  Fields not given come from ``base`` (default: ``Camera()``).
    Raises ``CameraError`` naming the offending field.
    """
    base = base or Camera()
    changes: dict = {}
    for token in text.replace(";", " ").split():
        key, sep, value = token.partition("=")
        key = key.strip().lower()
        if not sep:
            raise CameraError(f"camera field {token!r} is not of the form key=value")
        if key in _VECTOR_FIELDS:
            changes[_VECTOR_FIELDS[key]] = parse_triple(value, f"camera field {key}")
        elif key in _NUMBER_FIELDS:
            try:
                number = float(value)
            except ValueError:
                raise CameraError(f"camera field {key}={value!r}: expected a number") from None
            check_coordinates(number, f"camera field {key}", CameraError)
            changes[_NUMBER_FIELDS[key]] = number
            if key == "ortho":
                changes["projection"] = "orthographic"
        elif key == "projection":
            names = {"perspective": "perspective", "orthographic": "orthographic", "ortho": "orthographic"}
            if value not in names:
                raise CameraError(f"camera field projection={value!r}: expected perspective or orthographic")
            changes["projection"] = names[value]
        else:
            raise CameraError(f"unknown camera field {key!r} in {text!r}; known: eye target up fov near far projection ortho_height")
    return dataclasses.replace(base, **changes)


#: Where the default camera sits relative to the model's centre: in front (-z is
#: the jeep's front), to its left and above, so wheels, side and bonnet all show.
DEFAULT_VIEW_DIRECTION = (-0.62, 0.42, -0.66)


def default_camera(points_world: np.ndarray, aspect: float, fov_y_deg: float = 35.0,
                   direction=DEFAULT_VIEW_DIRECTION, margin: float = 1.1, source: str = "") -> Camera:
    """A perspective camera that frames ``points_world`` (N, 3) in an image of ``aspect = width / height``.

    The target ``c`` starts at the bounding-box centre; the eye is ``c + d * direction``.
    With the view basis ``s`` (right), ``u`` (up), ``f`` (forward) and ``r = p - c``,
    a point is in view when ``|r.s| <= (d + r.f) tan(fov_x / 2)`` and likewise for
    ``u``; ``d`` is the smallest distance meeting this for every point with the
    half-angles' tangents shrunk by ``margin``; ``c`` then slides across the view
    until the projected extent is centred (three rounds).  near/far bracket the points.
    Non-finite points are ignored; ``source`` (the model's file) starts the error message when there
    are none.  Cost: O(N).
    """
    points = np.asarray(points_world, dtype=np.float64).reshape(-1, 3)
    points = points[np.all(np.isfinite(points), axis=1)]
    if len(points) == 0:
        where = f"{source}: " if source else ""
        raise CameraError(f"{where}default_camera: no finite points to frame (a model without triangles has none)")
    check_coordinates(points, "default_camera: the points to frame (the posed, translated model) reach", CameraError)
    if not (np.isfinite(aspect) and aspect > 0):
        raise CameraError(f"default_camera: aspect must be positive, got {aspect!r}")
    low, high = points.min(axis=0), points.max(axis=0)
    centre = (low + high) / 2.0
    view = np.asarray(direction, dtype=np.float64)
    view = view / np.linalg.norm(view)
    forward = -view
    side = np.cross(forward, (0.0, 1.0, 0.0))
    side /= np.linalg.norm(side)
    up = np.cross(side, forward)
    tan_y = np.tan(np.deg2rad(fov_y_deg) / 2.0) / margin
    tan_x = tan_y * aspect
    radius = max(float(np.linalg.norm(points - centre, axis=1).max()), 1e-6)
    for _ in range(3):  # fit the distance, then slide the target so the projection is centred, and again
        relative = points - centre
        along = relative @ forward
        needed = np.maximum(np.abs(relative @ side) / tan_x, np.abs(relative @ up) / tan_y) - along
        distance = max(float(needed.max()), 1e-3 * radius)
        depth = np.maximum(distance + along, 1e-9 * radius)
        x_ndc = (relative @ side) / (depth * tan_x)
        y_ndc = (relative @ up) / (depth * tan_y)
        centre = centre + side * (x_ndc.max() + x_ndc.min()) / 2.0 * distance * tan_x \
            + up * (y_ndc.max() + y_ndc.min()) / 2.0 * distance * tan_y
    relative = points - centre
    along = relative @ forward
    distance = max(float((np.maximum(np.abs(relative @ side) / tan_x, np.abs(relative @ up) / tan_y) - along).max()),
                   1e-3 * radius)
    eye = centre + view * distance
    near = max(0.5 * (distance + float(along.min())), 1e-3 * distance)
    far = 2.0 * (distance + float(along.max())) + radius
    return Camera(tuple(eye.tolist()), tuple(centre.tolist()), (0.0, 1.0, 0.0), fov_y_deg, near, far)
