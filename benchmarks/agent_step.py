"""Speed of one robot's whole on-board step: cablelift's Rust agent against the same step in NumPy.

    python benchmarks/agent_step.py [SCENARIO] [--steps 2500] [--repeats 5]

The step is what every robot computes at 250 Hz in flight: the cable EKF's process update
(27)–(29), every tenth step a detection fused with (30) (the camera's 25 Hz; in Rust it arrives 32 ms
after its exposure and the filter replays the 8 steps since), the payload ESKF's
prediction with the commanded wrench, the pose of the shared attach points (18)–(20) with its
covariance, the ESKF's pose and velocity updates, the payload controller (6)–(8), the
allocation (9)–(10), the cable controller (11)–(16), the attitude controller (13) and the rotor
mixer. cablelift times its agent in Rust (`cablelift._native.time_agent_step`, robot 1 of the
scenario 3 s into its trajectory). The NumPy version below does the same arithmetic with the
idioms a NumPy user would write (dense matrices, `np.linalg`), on the same dimensions (a 6-state
cable filter, an 18-state payload filter, n attach points).

Printed: median time per step over the repeats for both, their ratio, and the share of the
4 ms control period (the budget: 10 µs, 0.25 %).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import cablelift
from cablelift import _native


def hat(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def vee(m: np.ndarray) -> np.ndarray:
    return np.array([m[2, 1], m[0, 2], m[1, 0]])


def expm_so3(w: np.ndarray) -> np.ndarray:
    theta = np.linalg.norm(w)
    k = hat(w)
    if theta < 1e-12:
        return np.eye(3) + k
    return np.eye(3) + np.sin(theta) / theta * k + (1 - np.cos(theta)) / theta**2 * k @ k


class NumpyAgent:
    """Robot 1's on-board step, in NumPy."""

    def __init__(self, config: cablelift.Config) -> None:
        self.n = config.robots
        self.m = float(config.get("team.airframe.mass"))
        self.l = float(config.get("team.robots[0].cable_length"))
        self.rho = np.array([config.get(f"team.robots[{k}].attach_point") for k in range(self.n)])
        self.m_l = config.payload_mass
        self.j_l = np.diag(config.get("payload.inertia"))
        self.j_k = np.diag(config.get("team.airframe.inertia"))
        self.g = float(config.get("physics.gravity"))
        gains = {k: np.asarray(config.get(f"gains.{k}")) for k in (
            "payload.kp", "payload.kd", "payload.ki", "payload.kr", "payload.komega",
            "robot.kr", "robot.komega", "cable.kxi", "cable.komega")}
        self.gains = gains
        self.dt = 0.004
        # Cable EKF.
        self.x = np.array([0.05, 0.02, -0.998, 0.01, 0.0, 0.0005])
        self.x[:3] /= np.linalg.norm(self.x[:3])
        self.p = np.eye(6) * 1e-4
        self.q = 0.2
        # Payload ESKF (18 error states).
        self.pos = np.array([0.3, 0.5, 0.3])
        self.rot = expm_so3(np.array([0.01, -0.02, 0.3]))
        self.vel = np.array([-0.5, 0.3, 0.0])
        self.omega = np.array([0.0, 0.0, 0.05])
        self.P = np.eye(18) * 1e-4
        self.integral = np.zeros(3)
        # Allocation: P† for [F; M] in L (precomputed once, as the Rust agent factorises once).
        blocks = [np.vstack([np.eye(3), hat(r)]) for r in self.rho]
        self.pinv = np.linalg.pinv(np.hstack(blocks))
        arm = float(config.get("team.airframe.arm_length")) / np.sqrt(2)
        kf = float(config.get("team.airframe.rotor.thrust_coefficient"))
        c = float(config.get("team.airframe.rotor.moment_coefficient")) / kf
        forward = np.array([[1, 1, 1, 1], [arm, arm, -arm, -arm], [-arm, arm, arm, -arm],
                            [-c, c, -c, c]])
        self.mix = np.linalg.inv(forward)
        self.kf = kf
        self.speed_max = float(config.get("team.airframe.rotor.speed_max"))
        self.speed_min = float(config.get("team.airframe.rotor.speed_min"))
        rng = np.random.default_rng(0)
        self.points = self.pos + (self.rot @ self.rho.T).T + rng.normal(0, 0.003, (self.n, 3))
        self.point_velocity = self.vel + rng.normal(0, 0.02, (self.n, 3))

    def cable_predict(self, thrust: np.ndarray, accel: np.ndarray) -> None:
        xi, v = self.x[:3], self.x[3:]
        f = (thrust - self.m * accel) / (self.m * self.l)

        def deriv(x: np.ndarray) -> np.ndarray:
            xi, v = x[:3], x[3:]
            return np.concatenate([v, np.cross(xi, np.cross(xi, f)) - xi * (v @ v)])

        a = np.zeros((6, 6))
        a[:3, 3:] = np.eye(3)
        a[3:, :3] = np.eye(3) * (xi @ f - v @ v) + np.outer(xi, f)
        a[3:, 3:] = -2 * np.outer(xi, v)
        ad = a * self.dt
        phi = np.eye(6) + ad + ad @ ad / 2
        k1 = deriv(self.x)
        self.x = self.x + deriv(self.x + k1 * self.dt / 2) * self.dt
        pi = np.eye(3) - np.outer(xi, xi)
        q2, dt = self.q**2, self.dt
        qd = np.block([[pi * q2 * dt**3 / 3, pi * q2 * dt**2 / 2],
                       [pi * q2 * dt**2 / 2, pi * q2 * dt]])
        j = self.retract()
        self.p = j @ (phi @ self.p @ phi.T + qd) @ j.T

    def retract(self) -> np.ndarray:
        xi = self.x[:3] / np.linalg.norm(self.x[:3])
        v = self.x[3:] - xi * (xi @ self.x[3:])
        self.x = np.concatenate([xi, v])
        pi = np.eye(3) - np.outer(xi, xi)
        return np.block([[pi, np.zeros((3, 3))], [-np.outer(xi, v), pi]])

    def cable_update(self, r: np.ndarray, rate: np.ndarray, z: np.ndarray, cov: np.ndarray) -> None:
        rt = r.T
        xi, v = self.x[:3], self.x[3:]
        hp = rt @ xi * self.l
        to = z[:3] / np.linalg.norm(z[:3])
        axis = np.cross(hp / self.l, to)
        angle = np.arctan2(np.linalg.norm(axis), hp / self.l @ to)
        nu_p = np.cross(axis / max(np.linalg.norm(axis), 1e-15), hp / self.l) * angle * self.l
        om = hat(rate)
        hv = (rt @ v - om @ rt @ xi) * self.l
        h = np.block([[rt * self.l, np.zeros((3, 3))], [-(om @ rt) * self.l, rt * self.l]])
        nu = np.concatenate([nu_p, z[3:] - hv])
        s = h @ self.p @ h.T + cov
        nis = nu @ np.linalg.solve(s, nu)
        if nis > 22.46:
            return
        k = np.linalg.solve(s, h @ self.p).T
        a = np.eye(6) - k @ h
        self.p = a @ self.p @ a.T + k @ cov @ k.T
        self.x = self.x + k @ nu
        j = self.retract()
        self.p = j @ self.p @ j.T

    def eskf_predict(self, accel: np.ndarray, alpha: np.ndarray, growth: np.ndarray) -> None:
        dt = self.dt
        self.pos = self.pos + self.vel * dt + accel * dt**2 / 2
        self.vel = self.vel + accel * dt
        self.rot = self.rot @ expm_so3((self.omega + alpha * dt / 2) * dt)
        self.omega = self.omega + alpha * dt
        phi = np.eye(18)
        phi[0:3, 6:9] = np.eye(3) * dt
        phi[3:6, 3:6] = expm_so3(-self.omega * dt)
        phi[3:6, 9:12] = np.eye(3) * dt
        q = np.zeros((18, 18))
        for pos, vel, sigma in ((0, 6, 0.5), (3, 9, 1.0)):
            s2 = sigma**2
            q[pos:pos + 3, pos:pos + 3] = np.eye(3) * s2 * dt**3 / 3
            q[pos:pos + 3, vel:vel + 3] = np.eye(3) * s2 * dt**2 / 2
            q[vel:vel + 3, pos:pos + 3] = np.eye(3) * s2 * dt**2 / 2
            q[vel:vel + 3, vel:vel + 3] = np.eye(3) * s2 * dt
        q[12:, 12:] = growth * dt
        self.P = phi @ self.P @ phi.T + q

    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        p = self.points
        rows = np.array([p[i] - p[j] for i in range(self.n) for j in range(i + 1, self.n)])
        _, _, vt = np.linalg.svd(rows)
        e3 = vt[2] / np.linalg.norm(vt[2])
        if e3 @ np.cross(p[2] - p[0], p[1] - p[0]) < 0:
            e3 = -e3
        e2 = (p[0] - p[2]) / np.linalg.norm(p[0] - p[2])
        e1 = np.cross(e2, e3)
        e1 /= np.linalg.norm(e1)
        r = np.column_stack([e1, np.cross(e3, e1), e3])
        x = np.mean(p - (r @ self.rho.T).T, axis=0)
        return x, r

    def fit_gains(self) -> list[np.ndarray]:
        centre = self.rho.mean(axis=0)
        a = [hat(self.rot @ (r - centre)) for r in self.rho]
        spread_inv = np.linalg.inv(-sum(ak @ ak for ak in a))
        rc = hat(self.rot @ centre)
        gains = []
        for ak in a:
            g_theta = spread_inv @ ak
            gains.append(np.vstack([np.eye(3) / self.n + rc @ g_theta, self.rot.T @ g_theta]))
        return gains

    def eskf_update(self, nu: np.ndarray, h: np.ndarray, cov: np.ndarray) -> None:
        s = h @ self.P @ h.T + cov
        if nu @ np.linalg.solve(s, nu) > 27.86:
            return
        k = np.linalg.solve(s, h @ self.P).T
        d = k @ nu
        self.P = self.P - k @ h @ self.P
        self.pos = self.pos + d[0:3]
        self.rot = self.rot @ expm_so3(d[3:6])
        self.vel = self.vel + d[6:9]
        self.omega = self.omega + d[9:12]

    def step(self, i: int) -> np.ndarray:
        thrust = np.array([0.2, -0.1, 3.27])
        accel = np.array([-0.6, 0.0, self.g])
        r_k = expm_so3(np.array([0.03, -0.02, 0.1]))
        gyro = np.array([0.01, 0.02, 0.0])
        self.cable_predict(thrust, accel)
        if i % 10 == 0:
            z = np.concatenate([r_k.T @ self.x[:3] * self.l + 1e-3, r_k.T @ self.x[3:] * self.l])
            self.cable_update(r_k, gyro, z, np.eye(6) * 1e-5)
        gains = self.fit_gains()
        growth = sum(g @ (np.eye(3) * 1e-6) @ g.T for g in gains)
        self.eskf_predict(accel - np.array([0, 0, self.g]), np.zeros(3), growth)
        x, r = self.pose()
        cov = sum(g @ (np.eye(3) * 3e-5) @ g.T for g in gains)
        h_pose = np.zeros((6, 18))
        h_pose[0:3, 0:3] = h_pose[0:3, 12:15] = np.eye(3)
        h_pose[3:6, 3:6] = h_pose[3:6, 15:18] = np.eye(3)
        nu = np.concatenate([x - self.pos, vee(self.rot.T @ r - r.T @ self.rot) / 2])
        self.eskf_update(nu, h_pose, cov)
        fit = sum(g @ v for g, v in zip(gains, self.point_velocity, strict=True))
        h_vel = np.zeros((6, 18))
        h_vel[0:3, 6:9] = h_vel[3:6, 9:12] = np.eye(3)
        self.eskf_update(fit - np.concatenate([self.vel, self.omega]), h_vel, cov)
        return self.control(r_k, gyro)

    def control(self, r_k: np.ndarray, gyro: np.ndarray) -> np.ndarray:
        g = self.gains
        x_des, v_des, a_des = np.array([0.3, 0.5, 0.3]), np.array([-0.5, 0.3, 0.0]), np.zeros(3)
        e_x, e_v = x_des - self.pos, v_des - self.vel
        self.integral = np.clip(self.integral + e_x * self.dt, -0.1, 0.1)
        a_lc = g["payload.kp"] * e_x + g["payload.kd"] * e_v + g["payload.ki"] * self.integral \
            + a_des + np.array([0, 0, self.g])
        e_r = vee(self.rot.T - self.rot) / 2
        e_w = -self.omega
        moment = g["payload.kr"] * e_r + g["payload.komega"] * e_w
        mu = (self.pinv @ np.concatenate([self.rot.T @ (a_lc * self.m_l), moment])).reshape(-1, 3)
        mu = (self.rot @ mu.T).T
        mu_k = mu[0]
        xi, v = self.x[:3], self.x[3:]
        omega = np.cross(xi, v)
        xi_des = -mu_k / np.linalg.norm(mu_k)
        a_kc = a_lc + self.rot @ np.cross(self.omega, np.cross(self.omega, self.rho[0]))
        xh2 = hat(xi) @ hat(xi)
        e_xi = np.cross(xi_des, xi)
        e_om = omega
        u_par = xi * (xi @ mu_k) + xi * (self.m * self.l * omega @ omega) + xi * self.m * (xi @ a_kc)
        inner = -g["cable.kxi"] * e_xi - g["cable.komega"] * e_om
        u = u_par + np.cross(xi, inner) * self.m * self.l - xh2 @ a_kc * self.m
        b3 = u / np.linalg.norm(u)
        b2 = np.cross(b3, np.array([1.0, 0, 0]))
        b2 /= np.linalg.norm(b2)
        r_des = np.column_stack([np.cross(b2, b3), b2, b3])
        f = u @ (r_k @ np.array([0, 0, 1.0]))
        e_rk = vee(r_des.T @ r_k - r_k.T @ r_des) / 2
        m_k = -g["robot.kr"] * e_rk - g["robot.komega"] * gyro + np.cross(gyro, self.j_k @ gyro)
        thrusts = self.mix @ np.concatenate([[f], m_k])
        return np.sqrt(np.clip(thrusts / self.kf, self.speed_min**2, self.speed_max**2))


def time_numpy(config: cablelift.Config, steps: int) -> float:
    agent = NumpyAgent(config)
    start = time.perf_counter()
    for i in range(steps):
        agent.step(i)
    return (time.perf_counter() - start) / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="circle")
    parser.add_argument("--steps", type=int, default=2500)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    config = cablelift.load_config(args.scenario)
    rust = statistics.median(_native.time_agent_step(config, args.steps, args.repeats))
    numpy_steps = max(args.steps // 10, 50)
    numpy = statistics.median(time_numpy(config, numpy_steps) for _ in range(args.repeats))
    period = 1.0 / float(config.get("rates.control"))
    print(f"{args.scenario}: one robot's on-board step (estimation + control), "
          f"median of {args.repeats} repeats")
    print(f"  cablelift (Rust): {rust * 1e6:8.2f} µs per step, "
          f"{100 * rust / period:.3f} % of the {period * 1e3:.0f} ms period (budget 10 µs, 0.25 %)")
    print(f"  NumPy:            {numpy * 1e6:8.2f} µs per step, "
          f"{100 * numpy / period:.3f} % of the period")
    print(f"  speed-up: {numpy / rust:.0f}×")


if __name__ == "__main__":
    main()
