"""Whole flights: :func:`fly` runs every phase of a scenario in Rust and summarises it, with
the statistics of the paper's Tables II–V."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from cablelift import _native
from cablelift._native import Config

AXES = ("x", "y", "z", "roll", "pitch", "yaw")


@dataclasses.dataclass(frozen=True)
class Outcome:
    """How a flight ended. ``status`` is ``"completed"`` (every robot flew its mission and,
    after a landing, set itself down on the ground), ``"aborted"`` or, while it goes on, ``"flying"``. An aborted flight has its
    ``reason`` — ``"diverged"`` (a robot's filter stopped being finite or left its domain),
    ``"numerical_failure"`` (the simulated world could not go on) or ``"time_limit"`` — the
    plant's ``time`` (s), the ``robot`` it concerns (from 1) if one, and a ``message``; the
    other reasons are ``"lost_tag"``, ``"infeasible_thrust"``, ``"robots_too_close"``,
    ``"robot_hit_ground"``, ``"robot_landed_hard"`` (setting itself down faster than 0.5 m/s),
    ``"robot_not_landed"`` (not on the ground at the end), ``"payload_hit_ground"``,
    ``"payload_not_landed"``,
    ``"payload_tilted"``, ``"trajectory_not_flown"`` and ``"landed_early"`` (a team that lost
    robots set the payload down before the trajectory's end because the rest could not carry
    it with margin; the outcome's dict then has the payload's ``touchdown`` speed, m/s).
    ``trajectory_flown`` is the share of the planned trajectory flown."""

    status: str
    reason: str | None = None
    time: float | None = None
    robot: int | None = None
    message: str = ""
    #: Share of the planned trajectory flown, 0 … 1.
    trajectory_flown: float = 0.0

    @property
    def completed(self) -> bool:
        return self.status == "completed"

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Outcome:
        """From ``summary()["outcome"]`` or ``metrics.json``'s ``outcome``."""
        return cls(status=str(data["status"]), reason=data.get("reason"), time=data.get("time"),
                   robot=data.get("robot"), message=str(data.get("message", data["status"])),
                   trajectory_flown=float(data.get("trajectory_flown", 0.0)))

    def __str__(self) -> str:
        return self.message or self.status


@dataclasses.dataclass(frozen=True)
class FlightSummary:
    """Tracking over the trajectory window, the flight's safety margins, and how it ended
    (``outcome``: see :class:`Outcome`; a flight that did not complete says why and when).

    ``rmse`` maps ``x y z`` (m) and ``roll pitch yaw`` (rad) to the root-mean-square error of
    the payload against its reference over the window; ``saturated_fraction`` is the share of
    the window with a rotor at its speed limit; ``min_robot_distance`` (m) is the closest two
    robots came over the whole flight, and ``min_gear_clearance`` (m) the lowest a landing gear
    came to the ground until the robots set themselves down beside the landed payload;
    ``max_cable_angle`` (rad) the largest cable angle from vertical in the window and
    ``peak_error`` (m) the payload's largest distance from its reference there (both NaN
    without a window).

    ``metrics`` holds the paper's statistics over the window, in the layout of ``metrics.json``:
    ``tracking`` and ``pose_estimation`` (keys ``x y z roll pitch yaw``), ``velocity_estimation``
    (``vx vy vz wx wy wz``), each ``{mean, rmse, std, max}`` of the absolute error; ``cable``,
    one entry per robot with ``angle`` (33) and ``rate`` (34) statistics and the cable filter's
    mean NEES; ``payload_nees`` (robot 1's payload filter) and ``window``. The estimates are
    robot 1's, against the simulator's truth. In ``images`` mode ``detection`` adds the camera
    frames rendered, the tags detected, and the RMS and largest distance, px, of the detected
    centres from the true projected ones.

    ``faults`` lists the scenario's ``[[faults]]`` and what the team noticed of each: its
    ``kind``, ``robots`` (from 1), ``started`` (s, or None: the flight ended first), its on-board
    ``detector`` (``"own_tag"``: the robot finds its tag gone; ``"peer_silence"``: the others
    find its messages gone; ``"own_rotors"``: the robot finds a rotor of its own weak;
    ``"none"``: nothing on board looks for it), ``detected`` (s) and ``detected_by`` (the robot
    that noticed first, from 1), and ``time_to_detect`` (s; None when not noticed);
    ``false_alarms`` the peers taken as silent, or rotors as weak, that no fault explains
    (``time``, ``robot``, and ``peer`` or ``rotor``)."""

    rmse: dict[str, float]
    saturated_fraction: float
    all_taut: bool
    min_robot_distance: float
    min_gear_clearance: float
    max_cable_angle: float
    peak_error: float
    window: tuple[float, float]
    last_phase: str
    simulated_s: float
    wall_s: float
    metrics: dict[str, Any]
    outcome: Outcome
    faults: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    false_alarms: list[dict[str, Any]] = dataclasses.field(default_factory=list)

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.simulated_s / self.wall_s if self.wall_s > 0 else float("inf")


#: Called with the plant's time (s) as a flight goes on.
ProgressCallback = Callable[[float], None]
#: Called in ``images`` mode with robot index, exposure time (s), the rendered image (or window
#: of it) and its origin (u0, v0) in the full image.
FrameCallback = Callable[[int, float, Any, tuple[int, int]], None]


def drive(
    config: Config,
    *,
    progress: ProgressCallback | None = None,
    on_frame: FrameCallback | None = None,
    chunk_s: float = 1.0,
    record_inputs: bool = False,
) -> tuple[_native.Flight, dict[str, Any]]:
    """Flies ``config``'s whole flight and returns the finished native flight (its ``log()``)
    and its summary. In ``pixels`` mode the flight runs in Rust, ``chunk_s`` simulated seconds
    per call with the GIL released, and ``progress`` gets the time after each; in ``images``
    mode every camera frame is rendered and detected here (see :func:`fly`). With
    ``record_inputs`` every robot's inputs and commands are kept (``flight.recording(k)``,
    see :mod:`cablelift.agent`)."""
    flight = _native.Flight(config)
    if record_inputs:
        flight.record_inputs()
    if config.get("measurement") == "images":
        return flight, _fly_images(config, flight, progress, on_frame)
    while not flight.done:
        flight.advance(flight.time + chunk_s)
        if progress is not None:
            progress(flight.time)
    return flight, flight.summary()


def _fly_images(
    config: Config,
    flight: _native.Flight,
    progress: ProgressCallback | None = None,
    on_frame: FrameCallback | None = None,
) -> dict[str, Any]:
    """An ``images``-mode flight: at every camera instant each robot's image is rendered from
    the true poses, with the camera's vibration on its mount, its lens's defocus, the blur of
    the tag's motion over the exposure and the sensor's noise (``noise.camera_jitter``,
    ``team.airframe.camera.defocus``, ``exposure``, ``noise.image``), and
    its tag found by the roundel detector; the pixel and the range read from the tag's apparent
    size go back to the robot's agent."""
    import math

    import cv2
    import numpy as np
    import numpy.typing as npt

    from cablelift.vision import (
        CameraModel,
        RoundelDetector,
        camera_pose_in_world,
        project_points,
        render_camera_image,
    )

    robots = config.robots
    cameras = [CameraModel.from_config(config, k) for k in range(robots)]
    rho = np.asarray(config.attach_points)  # in L, about the centre of mass
    lengths = [float(config.get(f"team.robots[{k}].cable_length")) for k in range(robots)]
    diameter = float(config.get("payload.tag_diameter"))
    # The smallest ring accepted: three quarters of the tag at 1.2 m, too large for specks of
    # floor texture that pass every other test (benchmarks/vision_set.py).
    detectors = [
        RoundelDetector(
            outer_diameter=diameter,
            correct_perspective=True,
            min_outer_px=max(5.0, 0.75 * cam.fx * diameter / 1.2),
        )
        for cam in cameras
    ]
    # Before the first detection, look where the cable hanging straight down would put the tag.
    predicted: list[tuple[float, float] | None] = []
    for k, cam in enumerate(cameras):
        below = cam.R_body_camera.T @ (np.array([0.0, 0.0, -lengths[k]]) - cam.p_body_camera)
        u, v = project_points(cam, below[None, :])[0]
        predicted.append((float(u), float(v)) if np.isfinite(u) else None)
    noise = float(config.get("noise.image"))
    jitter = float(config.get("noise.camera_jitter"))
    natives = [config.camera(k) for k in range(robots)]
    defocus = [c.defocus for c in natives]
    exposure = [c.exposure for c in natives]
    # Each robot's tag's true pixel and time at its previous exposure, for the motion blur.
    previous: list[tuple[float, npt.NDArray[np.float64]] | None] = [None] * robots
    rng = np.random.default_rng(int(config.get("seed")))
    size = [cam.fx * diameter / length for cam, length in zip(cameras, lengths, strict=True)]
    frames = 0
    errors: list[float] = []  # detected against true projected centre, px
    while exposures := flight.next_exposures():
        if progress is not None:
            progress(float(exposures[0]["time"]))
        for e in exposures:
            k = int(e["robot"])
            t = float(e["time"])
            # The tag's motion in the image over the exposure, from its true pixel now and at
            # the previous frame (the relative motion changes little in one frame).
            R_wc, p_wc = camera_pose_in_world(cameras[k], e["robot_position"], e["robot_R"])
            tag_w = np.asarray(e["payload_position"]) + np.asarray(e["payload_R"]) @ rho[k]
            now = project_points(cameras[k], ((tag_w - p_wc) @ R_wc)[None, :])[0]
            motion = None
            before = previous[k]
            if before is not None and np.isfinite(now).all() and np.isfinite(before[1]).all():
                motion = (now - before[1]) * (exposure[k] / (t - before[0]))
            previous[k] = (t, now)
            frames += 1
            # The camera's vibration on its mount: the image is taken with the body turned by
            # a small random rotation that no attitude estimate sees.
            robot_R = np.asarray(e["robot_R"], dtype=np.float64)
            if jitter > 0.0:
                shake, _ = cv2.Rodrigues(rng.normal(0.0, jitter, 3))
                robot_R = robot_R @ shake

            def look(roi: tuple[int, int, int, int] | None) -> tuple[float, float, float] | None:
                rendered = render_camera_image(
                    cameras[k], e["robot_position"], robot_R, e["payload_position"],
                    e["payload_R"], rho, supersample=2, blur_sigma=defocus[k], motion=motion,
                    noise_sigma=noise, rng=rng, roi=roi,
                )
                u0, v0 = rendered.origin
                if on_frame is not None:
                    on_frame(k, t, rendered.image, (u0, v0))
                # In a window, the detector's tracking search about the window's centre.
                guess = None if roi is None else (0.5 * roi[2], 0.5 * roi[3])
                found = detectors[k].detect(rendered.image, guess, predicted_size=size[k])
                if found is None:
                    return None
                return found.center[0] + u0, found.center[1] + v0, 2.0 * max(found.outer_axes)

            # First the window around where the tag was (a fraction of a full frame to render),
            # then the whole image.
            hit = None
            last = predicted[k]
            if last is not None:
                u, v = last
                half = int(2.0 * size[k]) + 8
                hit = look((int(u) - half, int(v) - half, 2 * half, 2 * half))
            if hit is None:
                hit = look(None)
            if hit is None:
                flight.deliver(k, t, None)
                continue
            u, v, across = hit
            if np.isfinite(now).all():
                errors.append(math.hypot(u - now[0], v - now[1]))
            # The ring's major axis is not foreshortened by the tag's tilt.
            flight.deliver(k, t, (u, v), cameras[k].fx * diameter / across)
            predicted[k] = (u, v)
            size[k] = across
    data = flight.summary()
    off = np.asarray(errors, dtype=np.float64)
    data["metrics"]["detection"] = {
        "frames": frames,
        "detected": int(off.size),
        "error_rms_px": float(np.sqrt(np.mean(off * off))) if off.size else float("nan"),
        "error_max_px": float(off.max()) if off.size else float("nan"),
    }
    return data


def fly(config: Config) -> FlightSummary:
    """Flies the scenario (rest, take-off, calibration, lift, transfer, trajectory, landing) in
    Rust with the GIL released. With ``state = "estimated"`` (the default) every robot flies on
    its own sensors and the attach points the others send it; with ``"truth"`` its controllers
    read the simulator's true state. With ``measurement = "images"`` every camera image is
    rendered and its tag found by :class:`cablelift.vision.detector.RoundelDetector`, in
    Python at the camera instants; with ``"pixels"`` (the default) the whole flight runs in
    Rust. A flight that does not complete is not an error: ``outcome`` says why it ended."""
    _, data = drive(config)
    return FlightSummary(
        rmse=dict(zip(AXES, data["rmse"], strict=True)),
        saturated_fraction=data["saturated_fraction"],
        all_taut=data["all_taut"],
        min_robot_distance=data["min_robot_distance"],
        min_gear_clearance=data["min_gear_clearance"],
        max_cable_angle=data["max_cable_angle"],
        peak_error=data["peak_error"],
        window=tuple(data["window"]),
        last_phase=data["last_phase"],
        simulated_s=data["simulated_s"],
        wall_s=data["wall_s"],
        metrics=data["metrics"],
        outcome=Outcome.from_dict(data["outcome"]),
        faults=list(data["faults"]["faults"]),
        false_alarms=list(data["faults"]["false_alarms"]),
    )
