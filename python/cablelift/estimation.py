"""Estimation: the payload's pose from shared attach points (17)–(20), the attach point a
robot's camera sees (25)–(26), and the two filters of the on-board stack.

:class:`CableEkf` is one robot's cable EKF (27)–(30): the cable direction ξ (unit, from the robot
to the attach point, world frame) and its rate ξ̇, predicted at the IMU rate from the thrust and
the attach point's acceleration, corrected by the attach point seen in the body frame at its
exposure time (late detections are fused where they belong, within ``history`` seconds).

:class:`PayloadEskf` is the payload's error-state Kalman filter (21)–(24): position, attitude
(``attitude_wxyz``), velocity and body angular velocity, corrected by the pose computed from the
attach points (and optionally their velocities), with the pose measurement's bias from the
robots' VIO drift in its error state.

Every update returns ``(outcome, nis)``: ``outcome`` is ``"applied"``, ``"rejected"`` (outside
the χ² gate), ``"too_old"`` (older than the cable filter's history, or before its first
``predict``) or ``"singular"`` (innovation covariance not positive definite), and ``nis`` the
normalised innovation squared (``None`` for the last two). Only ``"applied"`` changes the filter.
Arrays are float64; wrong shapes, non-finite values and out-of-range tuning raise
:class:`cablelift.InputError` naming the argument.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import numpy.typing as npt

from cablelift import _native
from cablelift._native import CableEkf, Camera, PayloadEskf, chi_square_quantile

__all__ = ["CableEkf", "Camera", "PayloadEskf", "attach_point_from_pixel", "chi_square_quantile", "payload_pose"]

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


def attach_point_from_pixel(
    pixel: npt.ArrayLike,
    camera: Camera,
    cable_length: float,
    *,
    range: float | None = None,
    range_gate: float = 0.2,
) -> Array | None:
    """(25)–(26): the attach point in the robot's body frame (m, (3,)) from the tag's pixel,
    or ``None`` when the pixel's ray has no point at the cable's length in front of the camera
    (not a valid detection).

    With ``range`` (m, the camera-to-tag distance read from the tag's apparent size), the real
    robots' check comes first: the detection is also ``None`` when that range puts the tag
    ``range_gate`` (m) or more off the cable's length from the robot."""
    try:
        uv = np.asarray(pixel, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise _native.InputError(f"pixel must be two numbers (u, v), got {pixel!r}") from error
    if uv.shape != (2,):
        raise _native.InputError(f"pixel must be two numbers (u, v), shape (2,), got shape {uv.shape}")
    u, v = float(uv[0]), float(uv[1])
    return _native.attach_point_from_pixel(
        (u, v), camera, cable_length, range=range, range_gate=range_gate
    )
