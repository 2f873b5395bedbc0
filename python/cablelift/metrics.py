"""The paper's error statistics (Tables II–V) computed from a flight's logged arrays.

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

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["AXES", "VELOCITY_AXES", "cable_angles", "compute", "euler_rpy", "stats"]

F64 = npt.NDArray[np.float64]

AXES = ("x", "y", "z", "roll", "pitch", "yaw")
VELOCITY_AXES = ("vx", "vy", "vz", "wx", "wy", "wz")


def stats(errors: npt.ArrayLike) -> dict[str, float]:
    """``{mean, rmse, std, max}`` of the absolute values of ``errors``; every one NaN when there
    are none (a statistic over an empty window does not exist; ``metrics.json`` writes
    ``null``)."""
    e = np.abs(np.asarray(errors, dtype=np.float64).ravel())
    if e.size == 0:
        return {"mean": math.nan, "rmse": math.nan, "std": math.nan, "max": math.nan}
    mean = float(e.mean())
    ms = float(np.mean(e * e))
    return {
        "mean": mean,
        "rmse": math.sqrt(ms),
        "std": math.sqrt(max(ms - mean * mean, 0.0)),
        "max": float(e.max()),
    }


def euler_rpy(q_wxyz: npt.ArrayLike) -> F64:
    """Roll, pitch, yaw (rad; R = R_z(yaw) R_y(pitch) R_x(roll)) of unit quaternions (…, 4)
    ``w x y z``."""
    q = np.asarray(q_wxyz, dtype=np.float64)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    r20 = 2.0 * (x * z - w * y)
    r21 = 2.0 * (y * z + w * x)
    r22 = 1.0 - 2.0 * (x * x + y * y)
    r10 = 2.0 * (x * y + w * z)
    r00 = 1.0 - 2.0 * (y * y + z * z)
    out: F64 = np.stack(
        [np.arctan2(r21, r22), -np.arcsin(np.clip(r20, -1.0, 1.0)), np.arctan2(r10, r00)], axis=-1
    )
    return out


def _wrap(angle: F64) -> F64:
    out: F64 = (angle + math.pi) % (2.0 * math.pi) - math.pi
    return out


def cable_angles(xi: F64) -> tuple[F64, F64]:
    """(33)'s angles φ_x, φ_y of cable directions (…, 3)."""
    return np.arctan(-xi[..., 1] / xi[..., 2]), -np.arctan(-xi[..., 0] / xi[..., 2])


def _mean(values: F64) -> float:
    """The mean, NaN for no value."""
    return float(values.mean()) if values.size else math.nan


def compute(log: Mapping[str, Any]) -> dict[str, Any]:
    """Tables II–V of a flight log (the arrays of ``log.npz``) over its trajectory window:
    ``tracking``, ``pose_estimation`` (keys ``x y z roll pitch yaw``), ``velocity_estimation``
    (``vx vy vz wx wy wz``), ``cable`` (one entry per robot: ``robot``, ``angle``, ``rate``,
    and the cable filter's mean ``nees``), ``payload_nees``, ``window`` ``{start_s, end_s}``
    and ``samples`` (rows in the window)."""
    t = np.asarray(log["t"], dtype=np.float64)
    fly = np.asarray(log["phase"]) == "fly"

    def rows(name: str) -> F64:
        out: F64 = np.asarray(log[name], dtype=np.float64)[fly]
        return out

    position, position_des = rows("payload_position"), rows("payload_position_des")
    rpy, rpy_des = euler_rpy(rows("payload_quaternion_wxyz")), euler_rpy(rows("payload_quaternion_wxyz_des"))
    tracking_err = np.concatenate([position_des - position, _wrap(rpy - rpy_des)], axis=1)

    est_position = rows("est_payload_position")
    has = np.isfinite(est_position).all(axis=1)
    est_rpy = euler_rpy(rows("est_payload_quaternion_wxyz")[has])
    pose_err = np.concatenate([est_position[has] - position[has], _wrap(est_rpy - rpy[has])], axis=1)
    velocity_err = np.concatenate(
        [
            rows("est_payload_velocity")[has] - rows("payload_velocity")[has],
            rows("est_payload_angular_velocity")[has] - rows("payload_angular_velocity")[has],
        ],
        axis=1,
    )

    xi, xi_est = rows("cable_direction"), rows("est_cable_direction")
    gx, gy = cable_angles(xi)
    vx, vy = cable_angles(xi_est)
    angle_err = 0.5 * (np.abs(gx - vx) + np.abs(gy - vy))
    rate_err = np.linalg.norm(rows("cable_rate") - rows("est_cable_rate"), axis=-1)
    cable_nees = rows("est_cable_nees")
    robots = xi.shape[1] if xi.ndim == 3 else 0
    cable = [
        {
            "robot": k + 1,
            "angle": stats(angle_err[:, k]),
            "rate": stats(rate_err[:, k]),
            "nees": _mean(cable_nees[:, k]),
        }
        for k in range(robots)
    ]
    # Over the rows with an estimate; NaN when one of them is (a covariance that was not
    # positive definite), as the Rust core's statistic.
    payload_nees = rows("est_payload_nees")[has]
    window = t[fly]
    return {
        "tracking": {a: stats(tracking_err[:, i]) for i, a in enumerate(AXES)},
        "pose_estimation": {a: stats(pose_err[:, i]) for i, a in enumerate(AXES)},
        "velocity_estimation": {a: stats(velocity_err[:, i]) for i, a in enumerate(VELOCITY_AXES)},
        "cable": cable,
        "payload_nees": _mean(payload_nees),
        "window": {
            "start_s": float(window[0]) if window.size else math.nan,
            "end_s": float(window[-1]) if window.size else math.nan,
        },
        "samples": int(fly.sum()),
    }
