"""Estimation: the payload's pose from shared attach points (17)–(20), and the attach point a
robot's camera sees (25)–(26)."""

from __future__ import annotations

from typing import Literal

import numpy as np
import numpy.typing as npt

from cablelift import _native
from cablelift._native import Camera

Array = npt.NDArray[np.float64]


def payload_pose(
    points: npt.ArrayLike, rho: npt.ArrayLike, method: Literal["svd", "kabsch"] = "svd"
) -> tuple[Array, Array]:
    """The payload's pose ``(x_L (3,), R_L (3, 3))`` from its attach points ``points`` (m, (m, 3),
    world frame) of attach points ``rho`` (m, (m, 3), payload frame).

    ``"svd"`` is (18)–(20) as in the paper: it presumes attach points in a plane parallel to the
    payload's x–y plane, numbered clockwise from above with ``rho[0] − rho[2]`` along +y.
    ``"kabsch"`` is the orthogonal Procrustes fit, for any attach geometry."""
    return _native.payload_pose(points, rho, method)


def attach_point_from_pixel(pixel: npt.ArrayLike, camera: Camera, cable_length: float) -> Array | None:
    """(25)–(26): the attach point in the robot's body frame (m, (3,)) from the tag's pixel,
    or ``None`` when the pixel's ray has no point at the cable's length in front of the camera
    (not a valid detection)."""
    u, v = (float(x) for x in np.asarray(pixel, dtype=np.float64).reshape(2))
    return _native.attach_point_from_pixel((u, v), camera, cable_length)
