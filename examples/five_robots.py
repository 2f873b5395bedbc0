"""Five robots carry a payload of your own shape, built in Python rather than TOML.

    python examples/five_robots.py [--out runs/five] [--quick]

The payload is a flat plate cut to a polygon (here a regular pentagon of 0.4 m corner radius;
edit CORNERS for any convex outline), one robot at each corner. Its mass properties come from
the outline: ``payload.shape = {kind = "plate", …}`` makes cablelift compute the plate's
centroid (the payload frame's origin) and its inertia about it, from the polygon's edges. The
scenario starts from the paper's circle (airframe, sensing, gains) and replaces the payload and
the team; the pose of the payload comes from the Procrustes fit of the attach points
(``estimation.pose = "kabsch"``), which takes any geometry.

``--quick`` flies a quarter of a lap (for CI); without it the circle's two laps.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

import cablelift

#: The plate's corners in its own frame, m, counter-clockwise seen from above.
CORNERS = [(0.4 * math.cos(2 * math.pi * k / 5), 0.4 * math.sin(2 * math.pi * k / 5)) for k in range(5)]
MASS = 0.45  # kg
THICKNESS = 0.022  # m: attach points on the top face, contact points on the bottom


def five_robot_config(quick: bool) -> cablelift.Config:
    data = cablelift.load_config("circle").to_dict()
    data["name"] = "five_robots"
    data["description"] = "Five robots fly a 450 g pentagonal plate around the paper's circle."
    data["payload"]["mass"] = MASS
    del data["payload"]["inertia"]  # from the shape
    data["payload"]["shape"] = {"kind": "plate", "corners": [list(c) for c in CORNERS], "thickness": THICKNESS}
    data["payload"]["contact_points"] = [[u, v, -THICKNESS / 2] for u, v in CORNERS]
    data["estimation"]["pose"] = "kabsch"
    # Clockwise seen from above, as the scenarios number their robots.
    data["team"]["robots"] = [
        {"attach_point": [u, v, THICKNESS / 2], "cable_length": 0.5} for u, v in CORNERS[::-1]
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
    inertia = np.diag(config.payload_inertia)
    print(f"{config.name}: {config.robots} robots, plate inertia diag {np.round(inertia, 5)} kg m²")
    result = cablelift.Experiment(config).run()
    m = result.metrics
    print("tracking RMSE: " + ", ".join(f"{a} {m['tracking'][a]['rmse']:.4f}" for a in ("x", "y", "z", "yaw")))
    print("pose RMSE:     " + ", ".join(f"{a} {m['pose_estimation'][a]['rmse']:.4f}" for a in ("x", "y", "z", "yaw")))
    print(f"outcome: {result.outcome}; flight ended in '{result.summary['last_phase']}', "
          f"{m['timing']['realtime_factor']:.0f}× real time")
    if args.out:
        print(f"run folder: {result.save(args.out, force=True)}")


if __name__ == "__main__":
    main()
