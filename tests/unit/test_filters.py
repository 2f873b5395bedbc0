"""The cable EKF (27)–(30) and the payload ESKF (21)–(24) from Python: convergence on exact
measurements, the gate at its χ² quantile, the normalised innovation against its formula, latent
detections, the covariance's rank on S², and the errors of bad arguments."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import cablelift
from cablelift.estimation import CableEkf, PayloadEskf

Array = np.ndarray[Any, np.dtype[np.float64]]

MASS = 0.25
LENGTH = 0.5
DT = 0.004
CAMERA_EVERY = 5  # IMU steps per camera frame (50 Hz)
THRUST = np.array([0.1, 0.05, 5.0])
ACCELERATION = np.array([0.3, -0.2, 9.81])
BODY_RATE = np.array([0.2, -0.1, 0.3])
R0 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


# --- geometry ----------------------------------------------------------------------------------


def hat(v: Array) -> Array:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def rotation(v: Array) -> Array:
    """exp(hat(v)), Rodrigues."""
    angle = float(np.linalg.norm(v))
    if angle < 1e-15:
        return np.eye(3)
    k = hat(v / angle)
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * k @ k


def qmul(a: Array, b: Array) -> Array:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def qexp(v: Array) -> Array:
    angle = float(np.linalg.norm(v))
    if angle < 1e-15:
        return np.array([1.0, 0.0, 0.0, 0.0])
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * v / angle])


def qlog(q: Array) -> Array:
    """The rotation vector of q (the shorter of the two rotations)."""
    q = -q if q[0] < 0 else q
    n = float(np.linalg.norm(q[1:]))
    if n < 1e-300:
        return np.zeros(3)
    return 2.0 * math.atan2(n, q[0]) * q[1:] / n


def qinv(q: Array) -> Array:
    return np.array([q[0], -q[1], -q[2], -q[3]])


def same_rotation(a: Array, b: Array) -> float:
    return float(np.linalg.norm(qlog(qmul(qinv(a), b))))


def chi2_cdf(x: float, dof: int) -> float:
    if dof == 3:
        return math.erf(math.sqrt(x / 2)) - math.sqrt(2 * x / math.pi) * math.exp(-x / 2)
    if dof == 6:
        return 1.0 - math.exp(-x / 2) * (1 + x / 2 + x * x / 8)
    raise ValueError(dof)


def chi2_quantile(p: float, dof: int) -> float:
    lo, hi = 0.0, 200.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if chi2_cdf(mid, dof) < p else (lo, mid)
    return 0.5 * (lo + hi)


def test_quantiles_match_the_tables() -> None:
    assert chi2_quantile(0.999, 3) == pytest.approx(16.266, abs=1e-3)
    assert chi2_quantile(0.95, 6) == pytest.approx(12.592, abs=1e-3)


# --- the cable ---------------------------------------------------------------------------------


def cable_derivative(x: Array, thrust: Array, acceleration: Array) -> Array:
    """(29): ξ̈ = ξ × (ξ × f) − ‖ξ̇‖² ξ with f = (u − m a)/(m l)."""
    xi, v = x[:3], x[3:]
    f = (thrust - MASS * acceleration) / (MASS * LENGTH)
    return np.concatenate([v, np.cross(xi, np.cross(xi, f)) - xi * (v @ v)])


def attitude(t: float) -> Array:
    return R0 @ rotation(BODY_RATE * t)


class Swing:
    """A cable swinging under THRUST and ACCELERATION, integrated by RK4 on a fine grid."""

    def __init__(self, steps: int) -> None:
        f = (THRUST - MASS * ACCELERATION) / (MASS * LENGTH)
        down = -f / np.linalg.norm(f)
        xi = rotation(np.array([0.3, 0.0, 0.0])) @ down
        v = np.cross(np.array([0.0, 0.0, 2.0]), xi)
        x = np.concatenate([xi, v - xi * (xi @ v)])
        self.states = [x.copy()]
        h = DT / 8
        for _ in range(steps):
            for _ in range(8):
                k1 = cable_derivative(x, THRUST, ACCELERATION)
                k2 = cable_derivative(x + 0.5 * h * k1, THRUST, ACCELERATION)
                k3 = cable_derivative(x + 0.5 * h * k2, THRUST, ACCELERATION)
                k4 = cable_derivative(x + h * k3, THRUST, ACCELERATION)
                x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
                x[:3] /= np.linalg.norm(x[:3])
            self.states.append(x.copy())

    def detection(self, k: int) -> tuple[Array, Array]:
        """Exact p^B = l Rᵀ ξ and ṗ^B = l (Rᵀ ξ̇ − Ω × Rᵀ ξ) at step k."""
        R = attitude(k * DT)
        xi, v = self.states[k][:3], self.states[k][3:]
        p = LENGTH * R.T @ xi
        return p, LENGTH * (R.T @ v - np.cross(BODY_RATE, R.T @ xi))


SWING = Swing(500)
POSITION_COV = 1e-6 * np.eye(3)
RATE_COV = 1e-4 * np.eye(3)


def predict_step(ekf: CableEkf, k: int) -> None:
    ekf.predict(k * DT, THRUST, ACCELERATION, attitude(k * DT), BODY_RATE)


def fly(ekf: CableEkf, steps: int, with_rate: bool = True) -> list[str]:
    """Predicts at every IMU step from 0 and fuses an exact detection at every camera frame."""
    outcomes: list[str] = []
    for k in range(steps + 1):
        predict_step(ekf, k)
        if k % CAMERA_EVERY == 0:
            p, p_dot = SWING.detection(k)
            if with_rate:
                outcome, _ = ekf.update(k * DT, p, POSITION_COV, p_dot, RATE_COV)
            else:
                outcome, _ = ekf.update(k * DT, p, POSITION_COV)
            outcomes.append(outcome)
    return outcomes


def uncertain_filter(**tuning: float) -> CableEkf:
    ekf = CableEkf(MASS, LENGTH, **tuning)
    ekf.reset(0.0, np.array([0.0, 0.0, -1.0]), np.zeros(3), 0.5, 2.0)
    return ekf


def near_truth_filter() -> CableEkf:
    """Reset 0.05 rad and 0.1/s off the truth, with 1σ 0.1 rad and 0.3/s."""
    ekf = CableEkf(MASS, LENGTH)
    xi, v = SWING.states[0][:3], SWING.states[0][3:]
    ekf.reset(0.0, rotation(np.array([0.05, 0.0, 0.0])) @ xi, v + 0.1, 0.1, 0.3)
    return ekf


def angle_between(a: Array, b: Array) -> float:
    return math.atan2(float(np.linalg.norm(np.cross(a, b))), float(a @ b))


@pytest.mark.parametrize("with_rate", [True, False])
def test_cable_converges_on_exact_detections(with_rate: bool) -> None:
    ekf = uncertain_filter()
    start_error = angle_between(ekf.direction, SWING.states[0][:3])
    outcomes = fly(ekf, 500, with_rate)
    assert start_error > 0.25
    assert outcomes.count("applied") == len(outcomes)
    truth = SWING.states[500]
    assert ekf.time == pytest.approx(500 * DT)
    assert angle_between(ekf.direction, truth[:3]) < 1e-3
    assert np.linalg.norm(ekf.direction_rate - truth[3:]) < 1e-2
    np.testing.assert_allclose(ekf.angular_rate, np.cross(ekf.direction, ekf.direction_rate))


def test_one_predict_is_the_midpoint_step_on_the_sphere() -> None:
    ekf = CableEkf(MASS, LENGTH)
    xi0 = np.array([0.3, -0.2, -0.9])
    xi0 /= np.linalg.norm(xi0)
    v0 = np.cross(np.array([0.5, 1.0, 0.2]), xi0)
    ekf.reset(1.0, xi0, v0, 0.1, 0.2)
    ekf.predict(1.0, THRUST, ACCELERATION, np.eye(3), np.zeros(3))
    ekf.predict(1.01, 2 * THRUST, ACCELERATION, np.eye(3), np.zeros(3))
    x = np.concatenate([xi0, v0])
    dt = 0.01
    k1 = cable_derivative(x, THRUST, ACCELERATION)
    k2 = cable_derivative(x + 0.5 * dt * k1, THRUST, ACCELERATION)
    x = x + dt * k2
    xi = x[:3] / np.linalg.norm(x[:3])
    np.testing.assert_allclose(ekf.direction, xi, atol=1e-14)
    np.testing.assert_allclose(ekf.direction_rate, x[3:] - xi * (xi @ x[3:]), atol=1e-13)
    assert ekf.time == 1.01


def test_reset_puts_the_state_on_the_manifold() -> None:
    ekf = CableEkf(MASS, LENGTH)
    ekf.reset(2.5, np.array([0.0, 0.0, -2.0]), np.array([0.1, 0.0, 0.3]), 0.05, 0.4)
    assert ekf.time == 2.5
    np.testing.assert_array_equal(ekf.direction, [0.0, 0.0, -1.0])
    np.testing.assert_allclose(ekf.direction_rate, [0.1, 0.0, 0.0], atol=1e-17)
    xi, v = ekf.direction, ekf.direction_rate
    pi = np.eye(3) - np.outer(xi, xi)
    J = np.block([[pi, np.zeros((3, 3))], [-np.outer(xi, v), pi]])
    P0 = np.diag([0.05**2] * 3 + [0.4**2] * 3)
    np.testing.assert_allclose(ekf.covariance, J @ P0 @ J.T, atol=1e-17)


def test_the_covariance_has_rank_four_on_the_tangent_space() -> None:
    ekf = uncertain_filter()
    fly(ekf, 120)
    for _ in range(3):  # after updates and after predicts
        P = ekf.covariance
        assert P.shape == (6, 6)
        np.testing.assert_allclose(P, P.T, rtol=0, atol=1e-15 * np.abs(P).max())
        eig = np.linalg.eigvalsh(P)
        assert np.all(np.abs(eig[:2]) < 1e-12 * eig[-1])
        assert np.all(eig[2:] > 1e-8 * eig[-1])
        xi, v = ekf.direction, ekf.direction_rate
        assert np.linalg.norm(xi) == pytest.approx(1.0, abs=1e-14)
        assert abs(xi @ v) < 1e-14
        # The constraints' gradients [ξ; 0] and [ξ̇; ξ] span the null space.
        for normal in (np.concatenate([xi, np.zeros(3)]), np.concatenate([v, xi])):
            assert np.linalg.norm(P @ normal) < 1e-12 * np.linalg.norm(P)
        predict_step(ekf, 121)


def test_nees_is_the_tangent_error_on_the_pseudo_inverse() -> None:
    ekf = uncertain_filter()
    fly(ekf, 60)
    truth = SWING.states[60] + np.array([0.0, 0.01, 0.0, 0.05, 0.0, -0.02])
    xi, v = ekf.direction, ekf.direction_rate
    pi = np.eye(3) - np.outer(xi, xi)
    J = np.block([[pi, np.zeros((3, 3))], [-np.outer(xi, v), pi]])
    e = J @ (truth - np.concatenate([xi, v]))
    P = ekf.covariance
    w, U = np.linalg.eigh(P)
    keep = w > 1e-9 * np.linalg.norm(P)
    expected = float(np.sum((U[:, keep].T @ e) ** 2 / w[keep]))
    assert ekf.nees(truth[:3], truth[3:]) == pytest.approx(expected, rel=1e-6)


def geodesic_innovation(ekf: CableEkf, R: Array, p: Array) -> Array:
    start = R.T @ ekf.direction
    end = p / np.linalg.norm(p)
    axis = np.cross(start, end)
    angle = math.atan2(float(np.linalg.norm(axis)), float(start @ end))
    return np.cross(axis / np.linalg.norm(axis), start) * angle * LENGTH


def position_nis(ekf: CableEkf, R: Array, p: Array, cov: Array) -> float:
    nu = geodesic_innovation(ekf, R, p)
    S = LENGTH**2 * R.T @ ekf.covariance[:3, :3] @ R + cov
    return float(nu @ np.linalg.solve(S, nu))


def offset_detection(ekf: CableEkf, R: Array, angle: float) -> Array:
    """The predicted detection l Rᵀ ξ turned by `angle` about an axis orthogonal to it."""
    predicted = LENGTH * R.T @ ekf.direction
    axis = np.cross(predicted, np.array([1.0, 0.0, 0.0]))
    return rotation(angle * axis / np.linalg.norm(axis)) @ predicted


def converged(**tuning: float) -> tuple[CableEkf, Array]:
    ekf = uncertain_filter(**tuning)
    fly(ekf, 100)
    return ekf, attitude(100 * DT)


def test_nis_is_the_normalised_geodesic_innovation() -> None:
    ekf, R = converged()
    p = offset_detection(ekf, R, 2e-4)
    expected = position_nis(ekf, R, p, 4 * POSITION_COV)
    outcome, nis = ekf.update(ekf.time, p, 4 * POSITION_COV)
    assert outcome == "applied"
    assert nis == pytest.approx(expected, rel=1e-9)
    # R is body to world: the prediction l Rᵀ ξ itself has no innovation, l R ξ has.
    p_exact = LENGTH * R.T @ ekf.direction
    assert ekf.update(ekf.time, p_exact, POSITION_COV)[1] == pytest.approx(0.0, abs=1e-12)
    assert ekf.update(ekf.time, LENGTH * R @ ekf.direction, POSITION_COV)[0] == "rejected"


def test_an_outlier_is_rejected_and_changes_nothing() -> None:
    ekf, R = converged()
    before = (ekf.direction, ekf.direction_rate, ekf.covariance, ekf.time)
    p = offset_detection(ekf, R, 0.2)
    expected = position_nis(ekf, R, p, POSITION_COV)
    outcome, nis = ekf.update(ekf.time, p, POSITION_COV)
    assert outcome == "rejected"
    assert nis == pytest.approx(expected, rel=1e-9)
    assert nis is not None and nis > chi2_quantile(0.999, 3)
    for a, b in zip(before, (ekf.direction, ekf.direction_rate, ekf.covariance, ekf.time)):
        np.testing.assert_array_equal(a, b)


def defaults_config() -> cablelift.Config:
    """The default scenario with the filters' tuning left to its defaults, and robot 0 of
    MASS on a cable of LENGTH with the IMU at 1/DT."""
    data = cablelift.Config.default().to_dict()
    estimation = data.get("estimation", {})
    estimation.pop("cable", None)
    estimation.pop("payload", None)
    return cablelift.Config.from_dict(data).with_overrides({
        "team.robots[0].mass": MASS, "team.robots[0].cable_length": LENGTH, "rates.imu": 1 / DT,
    })


@pytest.mark.parametrize("gate", [0.999, 0.95])
def test_the_gate_is_the_chi_square_quantile(gate: float) -> None:
    # The geodesic innovation is proportional to the angle: NIS scales as its square.
    quantile = chi2_quantile(gate, 3)
    config = defaults_config().with_overrides({"estimation.cable.gate": gate})
    for ekf in (CableEkf(MASS, LENGTH, gate=gate), CableEkf.for_robot(config, 0)):
        ekf.reset(0.0, np.array([0.0, 0.0, -1.0]), np.zeros(3), 0.5, 2.0)
        fly(ekf, 100)
        R = attitude(100 * DT)
        outcome, probe = ekf.update(ekf.time, offset_detection(ekf, R, 0.3), POSITION_COV)
        assert outcome == "rejected" and probe is not None
        above = offset_detection(ekf, R, 0.3 * math.sqrt(1.001 * quantile / probe))
        below = offset_detection(ekf, R, 0.3 * math.sqrt(0.999 * quantile / probe))
        outcome, nis = ekf.update(ekf.time, above, POSITION_COV)
        assert outcome == "rejected" and nis == pytest.approx(1.001 * quantile, rel=1e-6)
        outcome, nis = ekf.update(ekf.time, below, POSITION_COV)
        assert outcome == "applied" and nis == pytest.approx(0.999 * quantile, rel=1e-6)


@pytest.mark.parametrize("history", [0.2, 0.05])
def test_a_detection_older_than_the_history_is_too_old(history: float) -> None:
    # The filter keeps ceil(history / imu_dt) + 2 process steps.
    kept = (math.ceil(history / DT) + 2) * DT
    ekf = uncertain_filter(history=history)
    assert ekf.update(0.0, SWING.detection(0)[0], POSITION_COV) == ("too_old", None)
    for k in range(101):
        predict_step(ekf, k)
    before = (ekf.direction, ekf.covariance)
    old = round(100 - (kept + 0.01) / DT)
    assert ekf.update(old * DT, SWING.detection(old)[0], POSITION_COV) == ("too_old", None)
    np.testing.assert_array_equal(before[0], ekf.direction)
    np.testing.assert_array_equal(before[1], ekf.covariance)
    recent = round(100 - (kept - 0.01) / DT)
    assert ekf.update(recent * DT, SWING.detection(recent)[0], POSITION_COV)[0] == "applied"


@pytest.mark.parametrize("offset", [0.0, 0.0013])
def test_a_late_detection_is_fused_where_it_belongs(offset: float) -> None:
    # `on_time` fuses the detection stamped s when it is exposed; `late` gets it 40 ms later and
    # must end where `on_time` is.
    on_time, late = near_truth_filter(), near_truth_filter()
    s_step = 30
    stamp = s_step * DT + offset
    p, p_dot = SWING.detection(s_step)
    for k in range(61):
        for ekf in (on_time, late):
            predict_step(ekf, k)
        if k == s_step:
            if offset > 0.0:
                on_time.predict(stamp, THRUST, ACCELERATION, attitude(k * DT), BODY_RATE)
            assert on_time.update(stamp, p, POSITION_COV, p_dot, RATE_COV)[0] == "applied"
        if k == s_step + 10:
            assert np.linalg.norm(late.direction - on_time.direction) > 1e-3
            assert late.update(stamp, p, POSITION_COV, p_dot, RATE_COV)[0] == "applied"
            np.testing.assert_allclose(late.direction, on_time.direction, rtol=0, atol=1e-10)
    np.testing.assert_allclose(late.direction, on_time.direction, rtol=0, atol=1e-10)
    np.testing.assert_allclose(late.direction_rate, on_time.direction_rate, rtol=0, atol=1e-10)
    np.testing.assert_allclose(late.covariance, on_time.covariance, rtol=0, atol=1e-10)


def drive(ekf: CableEkf) -> list[Any]:
    outcomes = fly(ekf, 40)
    return [outcomes, ekf.direction, ekf.direction_rate, ekf.covariance]


def assert_same_run(a: CableEkf, b: CableEkf) -> None:
    np.testing.assert_array_equal(a.covariance, b.covariance)
    for x, y in zip(drive(a), drive(b)):
        np.testing.assert_array_equal(x, y)


def test_for_robot_reads_the_robot_and_the_tuning() -> None:
    config = cablelift.Config.default().with_overrides({
        "team.robots[1].mass": 0.3,
        "team.robots[1].cable_length": 0.6,
        "estimation.cable.process_noise": 0.35,
        "estimation.cable.initial_direction": 0.15,
        "estimation.cable.initial_rate": 0.3,
        "estimation.cable.gate": 0.99,
        "estimation.cable.history": 0.3,
    })
    manual = CableEkf(0.3, 0.6, imu_dt=1.0 / config.get("rates.imu"), process_noise=0.35,
                      initial_direction=0.15, initial_rate=0.3, gate=0.99, history=0.3)
    assert_same_run(CableEkf.for_robot(config, 1), manual)
    # The keyword defaults are those of a scenario that leaves `estimation.cable` out.
    assert_same_run(CableEkf.for_robot(defaults_config(), 0), CableEkf(MASS, LENGTH))
    with pytest.raises(cablelift.InputError, match="robot index 3"):
        CableEkf.for_robot(config, 3)


def test_singular_when_nothing_is_uncertain() -> None:
    ekf = CableEkf(MASS, LENGTH, process_noise=0.0)
    ekf.reset(0.0, np.array([0.0, 0.0, -1.0]), np.zeros(3), 0.0, 0.0)
    ekf.predict(0.0, THRUST, ACCELERATION, np.eye(3), np.zeros(3))
    assert ekf.update(0.0, np.array([0.0, 0.01, -0.5]), np.zeros((3, 3))) == ("singular", None)


def cable_calls() -> list[tuple[str, Callable[[CableEkf], object]]]:
    I3, z = np.eye(3), np.zeros(3)
    p = np.array([0.0, 0.0, -0.5])
    return [
        ("p_body has shape \\(2,\\), expected \\(3,\\)", lambda e: e.update(0.0, [0.0, 0.5], I3)),
        ("p_body has non-finite", lambda e: e.update(0.0, [0.0, np.nan, 0.5], I3)),
        ("p_body must be a non-zero", lambda e: e.update(0.0, z, I3)),
        ("cov has shape \\(3, 2\\)", lambda e: e.update(0.0, p, np.ones((3, 2)))),
        ("cov must be symmetric", lambda e: e.update(0.0, p, np.triu(np.ones((3, 3))))),
        ("cov must be positive semi-definite", lambda e: e.update(0.0, p, -I3)),
        ("stamp must be finite", lambda e: e.update(np.inf, p, I3)),
        ("rate_cov is needed", lambda e: e.update(0.0, p, I3, rate=z)),
        ("give rate too", lambda e: e.update(0.0, p, I3, rate_cov=I3)),
        ("cross_cov has non-finite", lambda e: e.update(0.0, p, I3, z, I3, np.full((3, 3), np.nan))),
        ("joint covariance", lambda e: e.update(0.0, p, I3, z, I3, 2 * I3)),
        ("thrust has non-finite", lambda e: e.predict(1.0, [0, 0, np.nan], z, I3, z)),
        ("acceleration has shape \\(3, 1\\)", lambda e: e.predict(1.0, z, np.zeros((3, 1)), I3, z)),
        ("R: matrix is not a rotation", lambda e: e.predict(1.0, z, z, 2 * I3, z)),
        ("R has shape \\(9,\\)", lambda e: e.predict(1.0, z, z, np.eye(3).ravel(), z)),
        ("rate has non-finite", lambda e: e.predict(1.0, z, z, I3, [np.inf, 0, 0])),
        ("t must be finite", lambda e: e.predict(np.nan, z, z, I3, z)),
        ("xi must be a non-zero", lambda e: e.reset(0.0, z, z, 0.1, 0.1)),
        ("sigma_rate must be non-negative", lambda e: e.reset(0.0, p, z, 0.1, -0.1)),
        ("xi_dot has shape", lambda e: e.nees(p, [0.0])),
    ]


@pytest.mark.parametrize("match,call", cable_calls())
def test_bad_cable_arguments_raise_input_error(match: str, call: Callable[[CableEkf], object]) -> None:
    ekf = CableEkf(MASS, LENGTH)
    ekf.predict(0.0, THRUST, ACCELERATION, np.eye(3), np.zeros(3))
    before = (ekf.direction, ekf.covariance, ekf.time)
    with pytest.raises(cablelift.InputError, match=match):
        call(ekf)
    for a, b in zip(before, (ekf.direction, ekf.covariance, ekf.time)):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("tuning,match", [
    ({"gate": 1.0}, "gate"), ({"gate": 0.0}, "gate"), ({"gate": np.nan}, "gate"),
    ({"process_noise": -0.1}, "process_noise"), ({"initial_direction": np.inf}, "initial_direction"),
    ({"initial_rate": -1.0}, "initial_rate"), ({"history": 0.0}, "history"),
    ({"imu_dt": -0.004}, "imu_dt"), ({"history": 1e4}, "history / imu_dt"),
])
def test_bad_cable_tuning_raises_input_error(tuning: dict[str, float], match: str) -> None:
    with pytest.raises(cablelift.InputError, match=match):
        CableEkf(MASS, LENGTH, **tuning)
    with pytest.raises(cablelift.InputError, match="mass"):
        CableEkf(0.0, LENGTH)
    with pytest.raises(cablelift.InputError, match="cable_length"):
        CableEkf(MASS, np.nan)


# --- the payload -------------------------------------------------------------------------------

X0 = np.array([0.1, -0.2, 1.0])
Q0 = qexp(np.array([0.1, -0.05, 0.4]))
V_TRUE = np.array([0.3, -0.2, 0.1])
W_TRUE = np.array([0.05, 0.1, -0.2])


def pose_at(t: float) -> tuple[Array, Array]:
    """Constant velocity (22): x = x0 + v t, q = q0 ⊗ exp(Ω t) with Ω in L."""
    return X0 + V_TRUE * t, qmul(Q0, qexp(W_TRUE * t))


def test_payload_converges_to_a_constant_velocity() -> None:
    eskf = PayloadEskf(0.0, X0, Q0, np.zeros(3), np.zeros(3), sigmas=(0.01, 0.02, 0.5, 0.5))
    cov = 1e-8 * np.eye(6)
    outcomes = []
    for k in range(1, 151):
        t = 0.02 * k
        eskf.predict(t)
        outcomes.append(eskf.update(*pose_at(t), cov)[0])
    assert outcomes.count("applied") == 150
    x, q = pose_at(3.0)
    assert eskf.time == pytest.approx(3.0)
    assert np.linalg.norm(eskf.velocity - V_TRUE) < 1e-3
    assert np.linalg.norm(eskf.angular_velocity - W_TRUE) < 1e-3
    assert np.linalg.norm(eskf.position - x) < 1e-5
    assert same_rotation(eskf.attitude_wxyz, q) < 1e-5
    assert eskf.attitude_wxyz[0] >= 0.0
    np.testing.assert_array_equal(eskf.measurement_bias, np.zeros(6))


#: The payload ESKF's error state: [δx, δΘ, δv, δΩ, β_x, β_Θ, ψ̄, γ_v, γ_Ω] (ψ̄, the robots'
#: mean VIO heading error, and γ, the velocity measurement's lasting error, have no variance
#: unless the agents' drift and correlated velocity updates set them).
ERROR_DIM = 25


def transition(w: Array, dt: float) -> Array:
    phi = np.eye(ERROR_DIM)
    phi[0:3, 6:9] = dt * np.eye(3)
    phi[3:6, 3:6] = rotation(-w * dt)
    phi[3:6, 9:12] = dt * np.eye(3)
    return phi


def test_payload_predict_is_the_error_state_transition() -> None:
    v0, w0 = np.array([0.2, 0.0, -0.1]), np.array([0.3, -0.2, 0.5])
    a, alpha = np.array([0.1, 0.2, -0.3]), np.array([-0.4, 0.1, 0.2])
    growth = np.diag([1e-4, 2e-4, 3e-4, 1e-5, 2e-5, 3e-5])
    growth[0, 1] = growth[1, 0] = 5e-5
    eskf = PayloadEskf(1.0, X0, Q0, v0, w0, process_acceleration=0.7,
                       process_angular_acceleration=1.3)
    P0 = eskf.covariance
    np.testing.assert_array_equal(np.diag(P0), [0.005**2] * 3 + [0.01**2] * 6 + [0.02**2] * 3 + [0.0] * 13)
    dt = 0.05
    eskf.predict(1.0 + dt, a, alpha, growth)
    w = w0 + 0.5 * dt * alpha
    phi = transition(w, dt)
    Q = np.zeros((ERROR_DIM, ERROR_DIM))
    for pos, vel, sigma in ((0, 6, 0.7), (3, 9, 1.3)):
        for i in range(3):
            Q[pos + i, pos + i] = sigma**2 * dt**3 / 3
            Q[pos + i, vel + i] = Q[vel + i, pos + i] = sigma**2 * dt**2 / 2
            Q[vel + i, vel + i] = sigma**2 * dt
    Q[12:18, 12:18] = growth * dt
    np.testing.assert_allclose(eskf.covariance, phi @ P0 @ phi.T + Q, rtol=0, atol=1e-15)
    np.testing.assert_allclose(eskf.position, X0 + v0 * dt + 0.5 * a * dt**2, atol=1e-15)
    np.testing.assert_allclose(eskf.velocity, v0 + a * dt, atol=1e-15)
    np.testing.assert_allclose(eskf.angular_velocity, w0 + alpha * dt, atol=1e-15)
    assert same_rotation(eskf.attitude_wxyz, qmul(Q0, qexp(w * dt))) < 1e-14
    # A time not after the filter's changes nothing.
    before = eskf.covariance
    eskf.predict(1.0)
    np.testing.assert_array_equal(before, eskf.covariance)
    assert eskf.time == 1.0 + dt


def test_payload_update_is_the_kalman_update_with_the_bias() -> None:
    eskf = PayloadEskf(0.0, X0, Q0, V_TRUE, W_TRUE)
    eskf.predict(0.1, bias_growth=1e-4 * np.eye(6))
    P = eskf.covariance
    x_meas = eskf.position + np.array([0.004, -0.003, 0.002])
    q_meas = qmul(eskf.attitude_wxyz, qexp(np.array([0.005, 0.002, -0.004])))
    R = np.diag([4e-6, 4e-6, 4e-6, 1e-5, 1e-5, 1e-5])
    H = np.zeros((6, ERROR_DIM))
    H[:, 0:6] = np.eye(6)
    H[:, 12:18] = np.eye(6)
    nu = np.concatenate([x_meas - eskf.position, qlog(qmul(qinv(eskf.attitude_wxyz), q_meas))])
    S = H @ P @ H.T + R
    K = P @ H.T @ np.linalg.inv(S)
    delta = K @ nu
    x_before, v_before = eskf.position, eskf.velocity
    outcome, nis = eskf.update(x_meas, q_meas, R)
    assert outcome == "applied"
    assert nis == pytest.approx(float(nu @ np.linalg.solve(S, nu)), rel=1e-9)
    np.testing.assert_allclose(eskf.position, x_before + delta[0:3], atol=1e-14)
    np.testing.assert_allclose(eskf.velocity, v_before + delta[6:9], atol=1e-14)
    np.testing.assert_allclose(eskf.measurement_bias, delta[12:18], atol=1e-14)
    # The attitude's reset (Solà §7.2): G = I − [δθ]×/2 on its rows and columns.
    G = np.eye(ERROR_DIM)
    G[3:6, 3:6] -= 0.5 * hat(delta[3:6])
    np.testing.assert_allclose(eskf.covariance, G @ (P - K @ S @ K.T) @ G.T, rtol=0, atol=1e-13)


def test_payload_velocity_update() -> None:
    eskf = PayloadEskf(0.0, X0, Q0, np.zeros(3), np.zeros(3), sigmas=(0.005, 0.01, 0.5, 0.5))
    P = eskf.covariance
    R = 1e-4 * np.eye(6)
    S = P[6:12, 6:12] + R
    nu = np.concatenate([V_TRUE, W_TRUE])
    outcome, nis = eskf.update_velocity(V_TRUE, W_TRUE, R)
    assert outcome == "applied"
    assert nis == pytest.approx(float(nu @ np.linalg.solve(S, nu)), rel=1e-9)
    K = P[:, 6:12] @ np.linalg.inv(S)
    np.testing.assert_allclose(eskf.velocity, (K @ nu)[6:9], atol=1e-14)
    np.testing.assert_allclose(eskf.position, X0 + (K @ nu)[0:3], atol=1e-14)


def test_payload_velocity_update_with_a_lasting_error() -> None:
    # The lasting error γ starts at its stationary covariance L, uncorrelated with the state,
    # and enters the measurement as [v + γ_v; Ω + γ_Ω]: S = P_vv + L + R, and the gain splits
    # the innovation between the velocity and γ as P and L say.
    sigmas = (0.005, 0.01, 0.5, 0.5)
    eskf = PayloadEskf(0.0, X0, Q0, np.zeros(3), np.zeros(3), sigmas=sigmas)
    P = eskf.covariance
    R = 1e-4 * np.eye(6)
    L = np.diag([4e-3, 3e-3, 2e-3, 1e-2, 2e-2, 3e-2])
    nu = np.concatenate([V_TRUE, W_TRUE])
    outcome, nis = eskf.update_velocity_correlated(V_TRUE, W_TRUE, R, L, 0.02)
    assert outcome == "applied"
    S = P[6:12, 6:12] + L + R
    assert nis == pytest.approx(float(nu @ np.linalg.solve(S, nu)), rel=1e-9)
    np.testing.assert_allclose(eskf.velocity, (P[6:9, 6:12] @ np.linalg.solve(S, nu)), atol=1e-14)
    np.testing.assert_allclose(eskf.velocity_measurement_error, L @ np.linalg.solve(S, nu), atol=1e-14)
    # A zero correlation time is the white update, bit for bit.
    a = PayloadEskf(0.0, X0, Q0, np.zeros(3), np.zeros(3), sigmas=sigmas)
    b = PayloadEskf(0.0, X0, Q0, np.zeros(3), np.zeros(3), sigmas=sigmas)
    assert a.update_velocity_correlated(V_TRUE, W_TRUE, R, L, 0.0) == b.update_velocity(V_TRUE, W_TRUE, R)
    np.testing.assert_array_equal(a.covariance, b.covariance)
    np.testing.assert_array_equal(a.velocity, b.velocity)
    # A time that is no time is refused, and the filter is left as it was.
    for bad in (-1.0, float("nan"), float("inf")):
        before = (a.velocity, a.covariance)
        with pytest.raises(cablelift.InputError, match="correlation time"):
            a.update_velocity_correlated(V_TRUE, W_TRUE, R, L, bad)
        np.testing.assert_array_equal(a.velocity, before[0])
        np.testing.assert_array_equal(a.covariance, before[1])
    with pytest.raises(cablelift.InputError, match="lasting must be positive semi-definite"):
        a.update_velocity_correlated(V_TRUE, W_TRUE, R, -L, 0.02)


def test_payload_gate_and_outliers() -> None:
    quantile = chi2_quantile(0.9999, 6)
    config = defaults_config().with_overrides({"estimation.payload.gate": 0.9999})
    for eskf in (
        PayloadEskf(0.0, X0, Q0, V_TRUE, W_TRUE, gate=0.9999),
        PayloadEskf.for_config(config, 0.0, X0, Q0, V_TRUE, W_TRUE),
    ):
        cov = 1e-6 * np.eye(6)
        offset = np.array([1.0, -2.0, 0.5])
        before = (eskf.position, eskf.attitude_wxyz, eskf.velocity, eskf.covariance)
        outcome, probe = eskf.update(X0 + 0.1 * offset, Q0, cov)
        assert outcome == "rejected" and probe is not None
        for a, b in zip(before, (eskf.position, eskf.attitude_wxyz, eskf.velocity, eskf.covariance)):
            np.testing.assert_array_equal(a, b)
        # A linear innovation: NIS scales as the square of the offset.
        above = X0 + 0.1 * math.sqrt(1.001 * quantile / probe) * offset
        below = X0 + 0.1 * math.sqrt(0.999 * quantile / probe) * offset
        outcome, nis = eskf.update(above, Q0, cov)
        assert outcome == "rejected" and nis == pytest.approx(1.001 * quantile, rel=1e-9)
        outcome, nis = eskf.update(below, Q0, cov)
        assert outcome == "applied" and nis == pytest.approx(0.999 * quantile, rel=1e-9)


def test_payload_for_config_reads_the_tuning() -> None:
    config = cablelift.Config.default().with_overrides({
        "estimation.payload.process_acceleration": 0.8,
        "estimation.payload.process_angular_acceleration": 1.7,
        "estimation.payload.gate": 0.99,
    })
    sigmas = (0.01, 0.02, 0.03, 0.04)
    pairs = [
        (PayloadEskf.for_config(config, 0.5, X0, Q0, V_TRUE, W_TRUE, sigmas=sigmas),
         PayloadEskf(0.5, X0, Q0, V_TRUE, W_TRUE, sigmas=sigmas, process_acceleration=0.8,
                     process_angular_acceleration=1.7, gate=0.99)),
        # The keyword defaults are those of a scenario that leaves `estimation.payload` out.
        (PayloadEskf.for_config(defaults_config(), 0.5, X0, Q0, V_TRUE, W_TRUE),
         PayloadEskf(0.5, X0, Q0, V_TRUE, W_TRUE)),
    ]
    for pair in pairs:
        results = []
        for eskf in pair:
            eskf.predict(0.6)
            x, q = pose_at(0.1)
            outcome = eskf.update(x + np.array([0.01, 0.0, 0.0]), q, 1e-6 * np.eye(6))
            results.append((outcome, eskf.covariance, eskf.position))
        assert results[0][0] == results[1][0]
        np.testing.assert_array_equal(results[0][1], results[1][1])
        np.testing.assert_array_equal(results[0][2], results[1][2])


def test_payload_nees_and_singular() -> None:
    eskf = PayloadEskf(0.0, X0, Q0, V_TRUE, W_TRUE, sigmas=(0.01, 0.02, 0.03, 0.04))
    x, q, v, w = X0 + 0.01, qmul(Q0, qexp(np.array([0.0, 0.02, 0.0]))), V_TRUE - 0.03, W_TRUE
    sigma2 = np.array([0.01**2] * 3 + [0.02**2] * 3 + [0.03**2] * 3 + [0.04**2] * 3)
    e = np.concatenate([[0.01] * 3, [0.0, 0.02, 0.0], [-0.03] * 3, np.zeros(3)])
    assert eskf.nees(x, q, v, w) == pytest.approx(float(np.sum(e**2 / sigma2)), rel=1e-9)
    certain = PayloadEskf(0.0, X0, Q0, V_TRUE, W_TRUE, sigmas=(0.0, 0.0, 0.0, 0.0))
    assert certain.update(X0 + 0.01, Q0, np.zeros((6, 6))) == ("singular", None)
    assert math.isnan(certain.nees(X0, Q0, V_TRUE, W_TRUE))


def payload_calls() -> list[tuple[str, Callable[[PayloadEskf], object]]]:
    I6, z = np.eye(6), np.zeros(3)
    return [
        ("position has shape \\(4,\\)", lambda f: f.update(np.zeros(4), Q0, I6)),
        ("position has non-finite", lambda f: f.update([np.nan, 0, 0], Q0, I6)),
        ("attitude_wxyz has shape \\(3,\\)", lambda f: f.update(X0, Q0[:3], I6)),
        ("attitude_wxyz: .*zero norm", lambda f: f.update(X0, np.zeros(4), I6)),
        ("cov has shape \\(3, 3\\)", lambda f: f.update(X0, Q0, np.eye(3))),
        ("cov must be positive semi-definite", lambda f: f.update(X0, Q0, -I6)),
        ("cov must be symmetric", lambda f: f.update_velocity(z, z, np.triu(np.ones((6, 6))))),
        ("angular_velocity has non-finite", lambda f: f.update_velocity(z, [0, np.inf, 0], I6)),
        ("bias_growth must be positive semi-definite", lambda f: f.predict(1.0, bias_growth=-I6)),
        ("acceleration has shape", lambda f: f.predict(1.0, acceleration=np.zeros((1, 3)))),
        ("angular_acceleration has non-finite", lambda f: f.predict(1.0, None, [np.nan, 0, 0])),
        ("t must be finite", lambda f: f.predict(np.inf)),
        ("velocity has shape", lambda f: f.nees(X0, Q0, [0.0], z)),
    ]


@pytest.mark.parametrize("match,call", payload_calls())
def test_bad_payload_arguments_raise_input_error(
    match: str, call: Callable[[PayloadEskf], object]
) -> None:
    eskf = PayloadEskf(0.0, X0, Q0, V_TRUE, W_TRUE)
    before = (eskf.position, eskf.covariance, eskf.time)
    with pytest.raises(cablelift.InputError, match=match):
        call(eskf)
    for a, b in zip(before, (eskf.position, eskf.covariance, eskf.time)):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("kwargs,match", [
    ({"gate": 1.5}, "gate"), ({"process_acceleration": -1.0}, "process_acceleration"),
    ({"process_angular_acceleration": np.nan}, "process_angular_acceleration"),
    ({"sigmas": (0.1, -0.1, 0.1, 0.1)}, "sigmas"),
])
def test_bad_payload_tuning_raises_input_error(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(cablelift.InputError, match=match):
        PayloadEskf(0.0, X0, Q0, V_TRUE, W_TRUE, **kwargs)
    with pytest.raises(cablelift.InputError, match="t must be finite"):
        PayloadEskf(np.nan, X0, Q0, V_TRUE, W_TRUE)
    with pytest.raises(cablelift.InputError, match="velocity has shape"):
        PayloadEskf(0.0, X0, Q0, np.zeros(2), W_TRUE)
