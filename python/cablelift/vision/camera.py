"""The tag camera's model for the vision code: the on-board stack's own (Rust
``cablelift_onboard::estimation::tag``), called on arrays of points and pixels.

A pixel ``(u, v)`` and the normalised image point ``(x, y) = ((u - cx) / fx, (v - cy) / fy)``
are related to a point ``p`` of the camera frame (z along the optical axis) by

* the pinhole ``(x, y) = (p_x / p_z, p_y / p_z)``, defined for ``p_z > 0``;
* OpenCV's equidistant fisheye: with ``θ`` the angle of ``p`` from the optical axis,
  ``θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸)`` and ``(x, y) = θ_d (p_x, p_y) / |p_xy|``,
  defined for ``θ < 90°``.

:class:`CameraModel` adds the image size and checked NumPy views of the camera's pose to the
native :class:`cablelift.Camera`; it is built from a scenario with
:meth:`CameraModel.from_config`, and :func:`project_points` and :func:`bearings` run the native
camera's ``project`` and ``bearings``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from .. import _native

__all__ = [
    "CameraModel",
    "bearings",
    "camera_pose_in_world",
    "check_position",
    "check_rotation",
    "project_points",
]

F64 = npt.NDArray[np.float64]
Lens = Literal["pinhole", "fisheye"]

def _vector3(value: npt.ArrayLike, name: str) -> F64:
    v = np.asarray(value, dtype=np.float64)
    if v.shape != (3,):
        raise _native.InputError(f"{name} has shape {v.shape}, expected (3,)")
    if not np.all(np.isfinite(v)):
        raise _native.InputError(f"{name} must be finite, got {v.tolist()}")
    return v


def check_position(value: npt.ArrayLike, name: str) -> F64:
    """``value`` as a finite (3,) float64 array; :class:`cablelift.InputError` otherwise."""
    return _vector3(value, name)


def check_rotation(value: npt.ArrayLike, name: str, tol: float = 1e-6) -> F64:
    """``value`` as a (3, 3) rotation matrix; :class:`cablelift.InputError` unless it is one
    (finite, orthonormal within ``tol``, determinant +1)."""
    r = np.asarray(value, dtype=np.float64)
    if r.shape != (3, 3):
        raise _native.InputError(f"{name} has shape {r.shape}, expected (3, 3)")
    if not np.all(np.isfinite(r)):
        raise _native.InputError(f"{name} must be finite")
    err = float(np.max(np.abs(r.T @ r - np.eye(3))))
    if err > tol or np.linalg.det(r) <= 0.0:
        raise _native.InputError(
            f"{name} is not a rotation matrix (|RᵀR - I| = {err:.3g}, det = {np.linalg.det(r):.3g})"
        )
    return r


@dataclass(frozen=True, eq=False)
class CameraModel:
    """A robot's tag camera: intrinsics (px), lens, image size and pose in the body frame.

    ``R_body_camera`` is R_C^B (camera to body) and ``p_body_camera`` is x_C^B (m), as in
    the scenario's ``team.airframe.camera``.
    """

    fx: float
    fy: float
    cx: float
    cy: float
    lens: Lens = "pinhole"
    distortion: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    width: int = 640
    height: int = 480
    R_body_camera: F64 = field(default_factory=lambda: np.eye(3))
    p_body_camera: F64 = field(default_factory=lambda: np.zeros(3))
    #: The same camera as the native :class:`cablelift.Camera`, made once.
    native: _native.Camera = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.lens not in ("pinhole", "fisheye"):
            raise _native.InputError(f'lens must be "pinhole" or "fisheye", got {self.lens!r}')
        for name in ("fx", "fy"):
            f = getattr(self, name)
            if not (math.isfinite(f) and f > 0.0):
                raise _native.InputError(f"{name} must be positive and finite (px), got {f}")
        for name in ("cx", "cy"):
            if not math.isfinite(getattr(self, name)):
                raise _native.InputError(f"{name} must be finite (px)")
        if len(self.distortion) != 4 or not all(math.isfinite(k) for k in self.distortion):
            raise _native.InputError("distortion must be 4 finite numbers k1…k4")
        if self.width < 1 or self.height < 1:
            raise _native.InputError(f"image size must be positive, got {self.width}×{self.height}")
        r = check_rotation(self.R_body_camera, "R_body_camera")
        p = check_position(self.p_body_camera, "p_body_camera")
        r.setflags(write=False)
        p.setflags(write=False)
        object.__setattr__(self, "R_body_camera", r)
        object.__setattr__(self, "p_body_camera", p)
        object.__setattr__(self, "distortion", tuple(float(k) for k in self.distortion))
        object.__setattr__(self, "native", self.to_native())

    @classmethod
    def from_dict(cls, spec: dict[str, Any]) -> CameraModel:
        """From a camera table as in the scenario (``config.get("team.airframe.camera")``)."""
        d = spec.get("distortion", (0.0, 0.0, 0.0, 0.0))
        return cls(
            fx=float(spec["fx"]),
            fy=float(spec["fy"]),
            cx=float(spec["cx"]),
            cy=float(spec["cy"]),
            lens=spec.get("lens", "pinhole"),
            distortion=(float(d[0]), float(d[1]), float(d[2]), float(d[3])),
            width=int(spec.get("width", 640)),
            height=int(spec.get("height", 480)),
            R_body_camera=np.asarray(spec.get("R_body_camera", np.eye(3)), dtype=np.float64),
            p_body_camera=np.asarray(spec.get("p_body_camera", np.zeros(3)), dtype=np.float64),
        )

    @classmethod
    def from_native(cls, camera: _native.Camera) -> CameraModel:
        """The same camera as a native :class:`cablelift.Camera`."""
        lens: Lens = "fisheye" if camera.lens == "fisheye" else "pinhole"
        return cls(
            fx=camera.fx,
            fy=camera.fy,
            cx=camera.cx,
            cy=camera.cy,
            lens=lens,
            distortion=camera.distortion,
            width=camera.width,
            height=camera.height,
            R_body_camera=np.asarray(camera.R_body_camera, dtype=np.float64),
            p_body_camera=np.asarray(camera.p_body_camera, dtype=np.float64),
        )

    @classmethod
    def from_config(cls, config: _native.Config, k: int) -> CameraModel:
        """Robot ``k``'s camera as the scenario resolves it (the airframe's, with whatever
        robot ``k``'s entry overrides)."""
        if not 0 <= k < config.robots:
            raise _native.InputError(f"robot index {k} out of range (the team has {config.robots})")
        return cls.from_native(config.camera(k))

    def to_native(self) -> _native.Camera:
        """The same camera as the native :class:`cablelift.Camera`."""
        return _native.Camera(
            self.fx,
            self.fy,
            self.cx,
            self.cy,
            lens=self.lens,
            distortion=self.distortion,
            R_body_camera=self.R_body_camera,
            p_body_camera=self.p_body_camera,
        )

    @property
    def K(self) -> F64:
        """The intrinsic matrix, (3, 3)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def shape(self) -> tuple[int, int]:
        """The image's ``(height, width)``."""
        return (self.height, self.width)

    def key(self) -> tuple[Any, ...]:
        """The parameters that fix the camera's rays (a hashable cache key)."""
        return (self.fx, self.fy, self.cx, self.cy, self.lens, self.distortion, self.width, self.height)


def project_points(camera: CameraModel, points_camera: npt.ArrayLike) -> F64:
    """Pixels (N, 2) of points (N, 3) given in the camera frame (m).

    A row is NaN for a point behind the camera (pinhole), at 90° or more from the optical axis
    (fisheye), or not finite. Points outside the image keep their pixel coordinates (the
    on-board ``project`` also rejects those; compare with ``0 <= u < width``,
    ``0 <= v < height``).
    """
    return camera.native.project(points_camera)


def bearings(camera: CameraModel, pixels: npt.ArrayLike) -> F64:
    """Unit bearings (N, 3) in the camera frame of pixels (N, 2): the inverse of
    :func:`project_points` (for the fisheye, θ from θ_d by Newton's method). NaN rows for
    pixels that are not finite, whose angle would reach 90°, or where the distortion has no
    inverse."""
    return camera.native.bearings(pixels)


def camera_pose_in_world(
    camera: CameraModel, robot_position: npt.ArrayLike, robot_R: npt.ArrayLike
) -> tuple[F64, F64]:
    """``(R_world_camera, p_world_camera)`` of a robot's camera: ``R_WB R_C^B`` and
    ``p_WB + R_WB x_C^B``, with ``robot_R`` (R_WB, body to world) and ``robot_position`` (m).

    A point ``q`` of the world is ``R_world_camera.T @ (q - p_world_camera)`` in the camera
    frame."""
    p = check_position(robot_position, "robot_position")
    r = check_rotation(robot_R, "robot_R")
    return r @ camera.R_body_camera, p + r @ camera.p_body_camera
