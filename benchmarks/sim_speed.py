"""Speed of the simulator: 60 simulated seconds of the default team, against MuJoCo.

    python benchmarks/sim_speed.py [SCENARIO] [--seconds 60] [--repeats 5]

Both engines fly the same open-loop flight from the scenario's start (payload on the ground,
cables slack): every robot's rotors hold its weight and a share of the payload's, rocked by
±2 % on opposite rotor pairs, so the robots climb, the cables tauten, the payload is lifted and
the team climbs on, rocking. cablelift steps its analytic plant in batches of 100 steps (one
Python call per 0.1 s). MuJoCo (from PyPI) models the payload and the robots as free bodies and
each cable as a spatial tendon limited to its length; thrust and moments go through first-order
actuators with the rotors' time constant (cablelift's own speed lag), the same contact points
touch the ground plane, and `mj_step(..., nstep=100)` runs each batch in C. MuJoCo gets no air
drag, so the comparison leans its way.

Printed: median wall time per simulated second over the repeats, the real-time factor, and the
largest cable stretch (distance beyond the cable's length) each engine allowed, measured over a
separate pass that looks at every step. The targets are 3000× real time for cablelift and at
least 5× less time per simulated second than MuJoCo, at equal or smaller stretch.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np

import cablelift

BATCH = 100


def rotor_commands(config: cablelift.Config, hover: np.ndarray, t: float) -> np.ndarray:
    """Rotor speeds (n, 4) at time t: hover speeds rocked ±2 % on opposite pairs."""
    phase = 2 * np.pi * 0.7 * t + np.arange(config.robots)
    a = 0.02 * np.sin(phase)[:, None]
    return hover[:, None] * (1 + a * np.array([1.0, -1.0, 1.0, -1.0]))


def hover_speeds(config: cablelift.Config) -> np.ndarray:
    g = config.get("physics.gravity")
    kf = config.get("team.airframe.rotor.thrust_coefficient")
    thrust = (config.robot_masses + config.payload_mass / config.robots) * g
    return np.sqrt(thrust / (4 * kf))


def command_schedule(config: cablelift.Config, seconds: float) -> list[np.ndarray]:
    """The rotor speed commands of every batch, computed before any timing starts."""
    hover = hover_speeds(config)
    batches = int(round(seconds / (BATCH * config.physics_step)))
    return [rotor_commands(config, hover, b * BATCH * config.physics_step) for b in range(batches)]


def run_cablelift(config: cablelift.Config, schedule: list[np.ndarray]) -> float:
    sim = cablelift.Simulator(config)
    start = time.perf_counter()
    for commands in schedule:
        sim.step(commands, steps=BATCH)
    return time.perf_counter() - start


def cablelift_stretch(config: cablelift.Config, schedule: list[np.ndarray]) -> float:
    sim = cablelift.Simulator(config)
    for commands in schedule:
        sim.step(commands, steps=BATCH)
    return sim.max_cable_stretch


def mujoco_model(config: cablelift.Config) -> str:
    """MJCF of the team: free bodies, limited spatial tendons as cables, filtered actuators."""
    d = config.to_dict()
    g = d["physics"]["gravity"]
    dt = config.physics_step
    airframe = d["team"]["airframe"]
    tau = airframe["rotor"]["time_constant"]
    inertia = lambda j: " ".join(f"{v:.9g}" for v in (j if isinstance(j[0], float) else np.diag(j)))
    slack = d["phases"]["start_slack"]
    contacts = d["payload"].get("contact_points") or [r["attach_point"] for r in d["team"]["robots"]]
    ground = min(c[2] for c in contacts)
    lines = [
        '<mujoco model="cablelift-team">',
        f'  <option timestep="{dt}" gravity="0 0 {-g}" integrator="Euler"/>',
        "  <worldbody>",
        f'    <geom type="plane" size="50 50 0.1" pos="0 0 {ground}" contype="1" conaffinity="1" '
        'condim="1"/>',
        '    <body name="payload" pos="0 0 0">',
        "      <freejoint/>",
        f'      <inertial pos="0 0 0" mass="{config.payload_mass}" diaginertia="{inertia(d["payload"]["inertia"])}"/>',
    ]
    for i, c in enumerate(contacts):
        # A small sphere resting on the plane at the contact point; condim 1: frictionless,
        # like cablelift's ground.
        foot = f"{c[0]} {c[1]} {c[2] + 0.002}"
        lines.append(f'      <geom name="foot{i}" type="sphere" size="0.002" pos="{foot}" '
                     'contype="0" conaffinity="1" condim="1" mass="0"/>')
    for k, r in enumerate(d["team"]["robots"]):
        lines.append(f'      <site name="attach{k}" pos="{" ".join(map(str, r["attach_point"]))}"/>')
    lines.append("    </body>")
    for k, r in enumerate(d["team"]["robots"]):
        x, y, z = r["attach_point"]
        z += r["cable_length"] - slack
        lines += [
            f'    <body name="robot{k}" pos="{x} {y} {z}">',
            "      <freejoint/>",
            f'      <inertial pos="0 0 0" mass="{airframe["mass"]}" diaginertia="{inertia(airframe["inertia"])}"/>',
            f'      <geom type="sphere" size="{airframe["gear_height"]}" contype="0" conaffinity="1" '
            'condim="1" mass="0"/>',
            f'      <site name="robot{k}"/>',
            "    </body>",
        ]
    lines += ["  </worldbody>", "  <tendon>"]
    for k, r in enumerate(d["team"]["robots"]):
        lines.append(f'    <spatial name="cable{k}" limited="true" range="0 {r["cable_length"]}">'
                     f'<site site="robot{k}"/><site site="attach{k}"/></spatial>')
    lines += ["  </tendon>", "  <actuator>"]
    for k in range(config.robots):
        for gear in ("0 0 1 0 0 0", "0 0 0 1 0 0", "0 0 0 0 1 0", "0 0 0 0 0 1"):
            lines.append(f'    <general site="robot{k}" gear="{gear}" dyntype="filter" '
                         f'dynprm="{tau}" gainprm="1" ctrllimited="false"/>')
    lines += ["  </actuator>", "</mujoco>"]
    return "\n".join(lines)


def wrench_controls(config: cablelift.Config, speeds: np.ndarray) -> np.ndarray:
    """Thrust and body moments (n·4 controls) of rotor speeds, as cablelift's rotors give."""
    rotor = config.get("team.airframe.rotor")
    kf, km = rotor["thrust_coefficient"], rotor["moment_coefficient"]
    a = config.get("team.airframe.arm_length") / np.sqrt(2)
    f = kf * np.clip(speeds, rotor["speed_min"], rotor["speed_max"]) ** 2
    thrust = f.sum(axis=1)
    mx = a * (f[:, 0] + f[:, 1] - f[:, 2] - f[:, 3])
    my = -a * (f[:, 0] - f[:, 1] - f[:, 2] + f[:, 3])
    mz = km / kf * (-f[:, 0] + f[:, 1] - f[:, 2] + f[:, 3])
    return np.column_stack([thrust, mx, my, mz]).ravel()


def run_mujoco(mujoco, model, config: cablelift.Config, schedule: list[np.ndarray], every_step: bool):
    data = mujoco.MjData(model)
    lengths = np.array([r["cable_length"] for r in config.get("team.robots")])
    # The actuators start where cablelift's rotors start: holding each robot's own weight.
    own = np.sqrt(config.robot_masses * config.get("physics.gravity")
                  / (4 * config.get("team.airframe.rotor.thrust_coefficient")))
    data.act[:] = wrench_controls(config, np.repeat(own[:, None], 4, axis=1))
    controls = [wrench_controls(config, commands) for commands in schedule]
    stretch = 0.0
    start = time.perf_counter()
    for ctrl in controls:
        data.ctrl[:] = ctrl
        if every_step:
            for _ in range(BATCH):
                mujoco.mj_step(model, data)
                stretch = max(stretch, float(np.max(data.ten_length - lengths)))
        else:
            mujoco.mj_step(model, data, nstep=BATCH)
    return time.perf_counter() - start, stretch


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenario", nargs="?", default="circle")
    parser.add_argument("--seconds", type=float, default=60.0, help="simulated seconds per run")
    parser.add_argument("--repeats", type=int, default=5,
                        help="MuJoCo runs (cablelift, being cheaper, runs 4× as many); medians are printed")
    parser.add_argument("--no-mujoco", action="store_true", help="time cablelift alone")
    args = parser.parse_args()
    try:
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[-1]})  # one core
    except (AttributeError, OSError):
        pass
    config = cablelift.load_config(args.scenario)
    print(f"scenario {config.name}: {config.robots} robots, physics step {config.physics_step * 1e3:g} ms, "
          f"{args.seconds:g} s simulated per run")

    schedule = command_schedule(config, args.seconds)
    run_cablelift(config, schedule)  # warm-up
    our_walls = [run_cablelift(config, schedule) for _ in range(4 * args.repeats)]
    ours = statistics.median(our_walls) / args.seconds
    our_stretch = cablelift_stretch(config, schedule)
    rows = [("cablelift (analytic)", ours, our_stretch)]

    if not args.no_mujoco:
        try:
            import mujoco
        except ImportError:
            print("MuJoCo is not installed (pip install mujoco); timing cablelift alone", file=sys.stderr)
        else:
            model = mujoco.MjModel.from_xml_string(mujoco_model(config))
            walls = [run_mujoco(mujoco, model, config, schedule, False)[0] for _ in range(args.repeats)]
            _, mj_stretch = run_mujoco(mujoco, model, config, schedule, True)
            rows.append((f"MuJoCo {mujoco.__version__}", statistics.median(walls) / args.seconds, mj_stretch))

    print(f"{'engine':<22} {'wall per sim s':>15} {'real-time factor':>17} {'max cable stretch':>18}")
    for name, per_second, stretch in rows:
        print(f"{name:<22} {per_second * 1e3:>12.3f} ms {1 / per_second:>16.0f}× {stretch:>16.3e} m")
    spread = sorted(w / args.seconds for w in our_walls)
    print(f"cablelift runs: fastest {1 / spread[0]:.0f}×, median {1 / ours:.0f}×, slowest {1 / spread[-1]:.0f}× real time")
    print(f"target: ≥ 3000× real time -> {'met' if 1 / ours >= 3000 else 'NOT met'} ({1 / ours:.0f}×, median)")
    if len(rows) == 2:
        ratio = rows[1][1] / ours
        met = ratio >= 5 and our_stretch <= rows[1][2]
        print(f"cablelift is {ratio:.1f}× cheaper per simulated second than MuJoCo, stretch "
              f"{our_stretch:.1e} m vs {rows[1][2]:.1e} m -> target (≥ 5× at equal or smaller "
              f"stretch) {'met' if met else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
