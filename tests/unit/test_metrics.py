"""cablelift.metrics: Tables II–V from logged arrays, on a hand-computed synthetic log, and a
saved log giving back its flight's own statistics."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

import cablelift
from cablelift import _native
from cablelift.metrics import compute, euler_rpy, stats


def _quat_z(angle: float) -> list[float]:
    return [math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)]


def _synthetic() -> dict[str, Any]:
    """Four rows, the middle two in the trajectory window; robot 1's estimate only in row 2."""
    n, robots = 4, 2
    nan = math.nan
    log: dict[str, Any] = {
        "t": np.array([0.0, 1.0, 2.0, 3.0]),
        "phase": np.array(["lift", "fly", "fly", "land"]),
        "payload_position": np.zeros((n, 3)),
        "payload_position_des": np.array([[9, 9, 9], [0.3, -0.4, 0.0], [-0.1, 0.2, 0.0], [9, 9, 9]], float),
        "payload_velocity": np.zeros((n, 3)),
        "payload_angular_velocity": np.zeros((n, 3)),
        "payload_velocity_des": np.zeros((n, 3)),
        # True yaw 3.1 rad, desired −3.1 rad in row 1: the error wraps to 0.2 − 2π + 6 = −0.0832.
        "payload_quaternion_wxyz": np.array([_quat_z(0.0), _quat_z(3.1), _quat_z(0.5), _quat_z(0.0)]),
        "payload_quaternion_wxyz_des": np.array([_quat_z(0.0), _quat_z(-3.1), _quat_z(0.4), _quat_z(0.0)]),
        "est_payload_position": np.array([[nan] * 3, [nan] * 3, [0.01, 0.0, -0.02], [nan] * 3]),
        "est_payload_quaternion_wxyz": np.array([[nan] * 4, [nan] * 4, _quat_z(0.45), [nan] * 4]),
        "est_payload_velocity": np.array([[nan] * 3, [nan] * 3, [0.1, 0.0, 0.0], [nan] * 3]),
        "est_payload_angular_velocity": np.array([[nan] * 3, [nan] * 3, [0.0, 0.0, -0.3], [nan] * 3]),
        "est_payload_nees": np.array([nan, nan, 12.5, nan]),
        "est_cable_nees": np.array([[1.0, 1.0], [3.0, 5.0], [5.0, 7.0], [1.0, 1.0]]),
    }
    down = np.array([0.0, 0.0, -1.0])
    tilted = np.array([math.sin(0.1), 0.0, -math.cos(0.1)])  # φ_y = −atan(−ξ₁/ξ₃) = −0.1
    xi = np.tile(down, (n, robots, 1))
    xi_est = xi.copy()
    xi_est[1, 0] = tilted  # robot 1, row 1: e_angle = (0 + 0.1) / 2 = 0.05
    rate = np.zeros((n, robots, 3))
    rate_est = rate.copy()
    rate_est[2, 1] = [0.3, 0.4, 0.0]  # robot 2, row 2: e_ξ̇ = 0.5
    log.update(cable_direction=xi, est_cable_direction=xi_est, cable_rate=rate, est_cable_rate=rate_est)
    return log


def test_stats_of_a_known_sample() -> None:
    s = stats([-3.0, 4.0])
    assert s == pytest.approx({"mean": 3.5, "rmse": math.sqrt(12.5), "std": 0.5, "max": 4.0})
    # A statistic over no sample does not exist: NaN (null in metrics.json), never a zero.
    assert all(math.isnan(v) for v in stats([]).values()) and set(stats([])) == {"mean", "rmse", "std", "max"}


def test_a_synthetic_log_gives_the_hand_computed_tables() -> None:
    m = compute(_synthetic())
    assert m["window"] == {"start_s": 1.0, "end_s": 2.0}
    assert m["samples"] == 2
    # Tracking x: errors 0.3 and −0.1 → mean 0.2, RMSE √0.05, std 0.1, max 0.3.
    assert m["tracking"]["x"] == pytest.approx({"mean": 0.2, "rmse": math.sqrt(0.05), "std": 0.1, "max": 0.3})
    # Yaw: wrapped 3.1 − (−3.1) − 2π = 6.2 − 2π, and 0.1.
    wrapped = abs(6.2 - 2 * math.pi)
    assert m["tracking"]["yaw"]["max"] == pytest.approx(0.1)
    assert m["tracking"]["yaw"]["mean"] == pytest.approx((wrapped + 0.1) / 2)
    # Estimation: row 2 only.
    assert m["pose_estimation"]["z"]["mean"] == pytest.approx(0.02)
    assert m["pose_estimation"]["yaw"]["mean"] == pytest.approx(0.05)
    assert m["velocity_estimation"]["vx"]["rmse"] == pytest.approx(0.1)
    assert m["velocity_estimation"]["wz"]["max"] == pytest.approx(0.3)
    assert m["payload_nees"] == pytest.approx(12.5)
    # Cables: robot 1's angle error 0.05 then 0; robot 2's rate error 0 then 0.5.
    c1, c2 = m["cable"]
    assert (c1["robot"], c2["robot"]) == (1, 2)
    assert c1["angle"] == pytest.approx({"mean": 0.025, "rmse": math.sqrt(0.05**2 / 2), "std": 0.025, "max": 0.05})
    assert c2["rate"]["mean"] == pytest.approx(0.25) and c2["rate"]["max"] == pytest.approx(0.5)
    assert c1["nees"] == pytest.approx(4.0) and c2["nees"] == pytest.approx(6.0)


def test_euler_angles_of_random_rotations() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        r, p, y = rng.uniform(-math.pi, math.pi), rng.uniform(-1.5, 1.5), rng.uniform(-math.pi, math.pi)
        # The quaternion of R = R_z(y) R_y(p) R_x(r), in closed form from the half angles.
        cr, sr = math.cos(r / 2), math.sin(r / 2)
        cp, sp = math.cos(p / 2), math.sin(p / 2)
        cy, sy = math.cos(y / 2), math.sin(y / 2)
        q = [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
             cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy]
        np.testing.assert_allclose(euler_rpy(q), [r, p, y], atol=1e-9)


def _flatten(d: Any, prefix: str = "") -> dict[str, float]:
    out: dict[str, float] = {}
    if isinstance(d, dict):
        for k, v in d.items():
            out.update(_flatten(v, f"{prefix}{k}."))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            out.update(_flatten(v, f"{prefix}{i}."))
    else:
        out[prefix[:-1]] = float(d)
    return out


@pytest.mark.parametrize("scenario", ["circle", "square4"])
def test_a_logs_arrays_give_back_the_flights_own_statistics_exactly(scenario: str) -> None:
    # The log as log.npz holds it (through numpy's own file), read back by compute, against
    # the statistics the flight computed on its rows in memory: the same numbers to the bit.
    import io

    config = cablelift.load_config(scenario).with_overrides({"trajectory.periods": 0.5})
    flight = _native.Flight(config)
    while not flight.done:
        flight.advance(flight.time + 5.0)
    buffer = io.BytesIO()
    np.savez(buffer, **{k: np.asarray(v) for k, v in flight.log().items()})
    buffer.seek(0)
    saved = dict(np.load(buffer))
    from_file = _flatten(compute(saved))
    in_flight = _flatten(flight.summary()["metrics"])
    assert from_file.keys() == in_flight.keys()
    for key, value in in_flight.items():
        assert from_file[key] == value or (math.isnan(value) and math.isnan(from_file[key])), key


def test_a_log_missing_an_array_or_of_the_wrong_shape_is_refused() -> None:
    log = _synthetic()
    with pytest.raises(cablelift.InputError, match="no `cable_rate`"):
        compute({k: v for k, v in log.items() if k != "cable_rate"})
    with pytest.raises(cablelift.InputError, match="`payload_position` has shape"):
        compute({**log, "payload_position": np.zeros((4, 2))})
    with pytest.raises(cablelift.InputError, match='unknown phase "hover"'):
        compute({**log, "phase": np.array(["lift", "hover", "fly", "land"])})


def test_a_sweep_statistic_is_made_of_the_runs_that_have_the_number_and_says_how_many(
        monkeypatch: pytest.MonkeyPatch) -> None:
    from cablelift import sweep

    # One entry per run, read straight from its metrics: numbers, null and NaN among them.
    monkeypatch.setattr(sweep, "entries", lambda m: {"x": sweep._number(m["v"]), "only_nan": math.nan})
    runs = [{"ok": True, "metrics": {"v": v}} for v in (1.0, None, 3.0, math.nan, 5.0)]
    summary = sweep._summarise([*runs, {"ok": False, "metrics": {"v": 100.0}}])
    assert summary["x"]["n"] == 3
    assert summary["x"]["mean"] == pytest.approx(3.0)
    assert summary["x"]["std"] == pytest.approx(float(np.std([1.0, 3.0, 5.0], ddof=1)))
    assert "only_nan" not in summary
