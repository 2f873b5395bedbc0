"""Five robots carry a payload of your own shape, built in Python rather than TOML.

    python examples/five_robots.py [--out runs/five] [--quick]

The payload is a flat plate cut to a polygon (here a regular pentagon of 0.4 m corner radius;
edit CORNERS for any convex outline), one robot at each corner. Its mass properties follow from
the outline: area, centroid and the plate's second moments, from Green's theorem over the
polygon's edges. The scenario starts from the paper's circle (airframe, sensing, gains) and
replaces the payload and the team; the pose of the payload comes from the Procrustes fit of the
attach points (``estimation.pose = "kabsch"``), which takes any geometry.

``--quick`` flies a quarter of a lap (for CI); without it the circle's two laps.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

import cablelift

#: The plate's corners in the payload frame L, m, counter-clockwise seen from above.
CORNERS = [(0.4 * math.cos(2 * math.pi * k / 5), 0.4 * math.sin(2 * math.pi * k / 5)) for k in range(5)]
MASS = 0.45  # kg
THICKNESS = 0.022  # m: attach points on the top face, contact points on the bottom


def plate_inertia(corners: list[tuple[float, float]], mass: float) -> tuple[np.ndarray, np.ndarray]:
    """Centroid (2,) and inertia (3, 3) about it of a thin uniform plate with this polygonal
    outline (counter-clockwise), from the polygon's area moments (Green's theorem)."""
    p = np.asarray(corners, dtype=float)
    x, y = p[:, 0], p[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = cross.sum() / 2.0
    cx = ((x + xn) * cross).sum() / (6.0 * area)
    cy = ((y + yn) * cross).sum() / (6.0 * area)
    # Second moments about the origin, then moved to the centroid (parallel axes).
    ixx = ((y * y + y * yn + yn * yn) * cross).sum() / 12.0 - area * cy * cy  # ∫ y² dA
    iyy = ((x * x + x * xn + xn * xn) * cross).sum() / 12.0 - area * cx * cx  # ∫ x² dA
    ixy = ((x * yn + 2 * x * y + 2 * xn * yn + xn * y) * cross).sum() / 24.0 - area * cx * cy
    density = mass / area
    inertia = density * np.array([[ixx, -ixy, 0.0], [-ixy, iyy, 0.0], [0.0, 0.0, ixx + iyy]])
    return np.array([cx, cy]), inertia


def five_robot_config(quick: bool) -> cablelift.Config:
    centroid, inertia = plate_inertia(CORNERS, MASS)
    corners = np.asarray(CORNERS) - centroid  # the payload frame's origin at the centre of mass
    data = cablelift.load_config("circle").to_dict()
    data["name"] = "five_robots"
    data["description"] = "Five robots fly a 450 g pentagonal plate around the paper's circle."
    data["payload"]["mass"] = MASS
    data["payload"]["inertia"] = np.diag(inertia).tolist()  # principal: the pentagon is symmetric
    data["payload"]["contact_points"] = [[float(u), float(v), -THICKNESS / 2] for u, v in corners]
    data["estimation"]["pose"] = "kabsch"
    # Clockwise seen from above, as the scenarios number their robots.
    data["team"]["robots"] = [
        {"attach_point": [float(u), float(v), THICKNESS / 2], "cable_length": 0.5}
        for u, v in corners[::-1]
    ]
    if quick:
        data["trajectory"]["periods"] = 0.25
    return cablelift.Config.from_dict(data, origin="examples/five_robots.py")


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    parser.add_argument("--out", default=None, help="write the run folder here")
    parser.add_argument("--quick", action="store_true", help="a quarter of a lap (for CI)")
    args = parser.parse_args()
    config = five_robot_config(args.quick)
    _, inertia = plate_inertia(CORNERS, MASS)
    print(f"{config.name}: {config.robots} robots, plate inertia diag {np.round(np.diag(inertia), 5)} kg m²")
    result = cablelift.Experiment(config).run()
    m = result.metrics
    print("tracking RMSE: " + ", ".join(f"{a} {m['tracking'][a]['rmse']:.4f}" for a in ("x", "y", "z", "yaw")))
    print("pose RMSE:     " + ", ".join(f"{a} {m['pose_estimation'][a]['rmse']:.4f}" for a in ("x", "y", "z", "yaw")))
    print(f"flight ended in '{result.summary['last_phase']}', {m['timing']['realtime_factor']:.0f}× real time")
    if args.out:
        print(f"run folder: {result.save(args.out, force=True)}")


if __name__ == "__main__":
    main()
