"""Whole flights: :func:`fly` runs every phase of a scenario in Rust and summarises it, with
the statistics of the paper's Tables II–V."""

from __future__ import annotations

import dataclasses
from typing import Any

from cablelift import _native
from cablelift._native import Config

AXES = ("x", "y", "z", "roll", "pitch", "yaw")


@dataclasses.dataclass(frozen=True)
class FlightSummary:
    """Tracking over the trajectory window, and the flight's safety margins.

    ``rmse`` maps ``x y z`` (m) and ``roll pitch yaw`` (rad) to the root-mean-square error of
    the payload against its reference over the window; ``saturated_fraction`` is the share of
    the window with a rotor at its speed limit; ``min_robot_distance`` (m) is the closest two
    robots came and ``min_gear_clearance`` (m) the lowest a landing gear came to the ground,
    over the whole flight; ``max_cable_angle`` (rad) the largest cable angle from vertical in
    the window.

    ``metrics`` holds the paper's statistics over the window, in the layout of ``metrics.json``:
    ``tracking`` and ``pose_estimation`` (keys ``x y z roll pitch yaw``), ``velocity_estimation``
    (``vx vy vz wx wy wz``), each ``{mean, rmse, std, max}`` of the absolute error; ``cable``,
    one entry per robot with ``angle`` (33) and ``rate`` (34) statistics and the cable filter's
    mean NEES; ``payload_nees`` (robot 1's payload filter) and ``window``. The estimates are
    robot 1's, against the simulator's truth."""

    rmse: dict[str, float]
    saturated_fraction: float
    all_taut: bool
    min_robot_distance: float
    min_gear_clearance: float
    max_cable_angle: float
    window: tuple[float, float]
    last_phase: str
    simulated_s: float
    wall_s: float
    metrics: dict[str, Any]

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.simulated_s / self.wall_s if self.wall_s > 0 else float("inf")


def fly(config: Config) -> FlightSummary:
    """Flies the scenario (rest, take-off, calibration, lift, transfer, trajectory, landing) in
    Rust with the GIL released. With ``state = "estimated"`` (the default) every robot flies on
    its own sensors and the attach points the others send it; with ``"truth"`` its controllers
    read the simulator's true state."""
    data = _native.fly(config)
    return FlightSummary(
        rmse=dict(zip(AXES, data["rmse"], strict=True)),
        saturated_fraction=data["saturated_fraction"],
        all_taut=data["all_taut"],
        min_robot_distance=data["min_robot_distance"],
        min_gear_clearance=data["min_gear_clearance"],
        max_cable_angle=data["max_cable_angle"],
        window=tuple(data["window"]),
        last_phase=data["last_phase"],
        simulated_s=data["simulated_s"],
        wall_s=data["wall_s"],
        metrics=data["metrics"],
    )
