"""The paper's error statistics (Tables II–V) computed from a flight's logged arrays, by the Rust
core's one implementation (``cablelift_core::world::metrics``, the same that makes a flight's
summary).

:func:`compute` is the one function behind every ``metrics.json``: it reads only the arrays of
``log.npz`` (see :mod:`cablelift.experiment`), so a saved log gives back the same numbers. Its
definitions follow the paper:

* Table II, tracking: desired minus true payload position (m) and roll, pitch and yaw
  (rad, each wrapped to (−π, π]);
* Table III, cables: e_angle (33), the mean of the absolute errors of the two angles
  φ_x = atan(−ξ₂/ξ₃) and φ_y = −atan(−ξ₁/ξ₃), and e_ξ̇ (34), the norm of the cable rate's error;
* Table IV, pose estimation: robot 1's estimate minus the truth, position and roll, pitch, yaw;
* Table V, velocity estimation: linear (m/s, in I) and angular (rad/s, in L) velocity.

Each entry is ``{mean, rmse, std, max}`` of the absolute error over the trajectory window (the
rows whose ``phase`` is ``"fly"``); estimation entries use the rows where robot 1's payload
filter has an estimate.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

from cablelift import _native

__all__ = ["AXES", "VELOCITY_AXES", "cable_angles", "compute", "euler_rpy", "stats"]

F64 = npt.NDArray[np.float64]

AXES = ("x", "y", "z", "roll", "pitch", "yaw")
VELOCITY_AXES = ("vx", "vy", "vz", "wx", "wy", "wz")


def stats(errors: npt.ArrayLike) -> dict[str, float]:
    """``{mean, rmse, std, max}`` of the absolute values of ``errors``; every one NaN when there
    are none (a statistic over an empty window does not exist; ``metrics.json`` writes
    ``null``). A NaN among the errors makes ``mean``, ``rmse`` and ``std`` NaN."""
    return _native.error_stats(errors)


def euler_rpy(q_wxyz: npt.ArrayLike) -> F64:
    """Roll, pitch, yaw (rad; R = R_z(yaw) R_y(pitch) R_x(roll)) of unit quaternions (…, 4)
    ``w x y z``; NaN rows where a quaternion is not finite, an ``InputError`` for one whose
    norm is off 1 by more than 1e-6."""
    return _native.euler_rpy(q_wxyz)


def cable_angles(xi: npt.ArrayLike) -> tuple[F64, F64]:
    """(33)'s angles φ_x, φ_y of cable directions (…, 3)."""
    angles = _native.cable_angles(xi)
    return angles[..., 0], angles[..., 1]


def compute(log: Mapping[str, Any]) -> dict[str, Any]:
    """Tables II–V of a flight log (the arrays of ``log.npz``) over its trajectory window:
    ``tracking``, ``pose_estimation`` (keys ``x y z roll pitch yaw``), ``velocity_estimation``
    (``vx vy vz wx wy wz``), ``cable`` (one entry per robot: ``robot``, ``angle``, ``rate``,
    and the cable filter's mean ``nees``), ``payload_nees``, ``window`` ``{start_s, end_s}``
    and ``samples`` (rows in the window). A missing array or one of the wrong shape is an
    ``InputError`` naming it."""
    arrays = dict(log)
    if "phase" in arrays:
        arrays["phase"] = [str(p) for p in np.asarray(arrays["phase"]).ravel()]
    return _native.flight_metrics(arrays)
