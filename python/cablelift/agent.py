"""One robot's on-board stack in Python, and flights replayed through it.

:class:`Agent` is the stack a robot runs (the Rust ``cablelift_onboard::agent::Agent``), built
from a configuration and a robot index: what that robot is told (its airframe, the cables, the
attach geometry, gains, filter tuning, and the noise it assumes of its sensors: the
configuration's ``[belief]`` where it differs from the world). It sees only what it is fed:

- ``agent.on_imu(stamp, vio_position, vio_velocity, vio_attitude, gyro, rotor_speeds)``: one
  IMU-rate reading of its VIO (position, velocity and attitude ``[w, x, y, z]`` in its own VIO
  frame), gyro and measured rotor speeds, on the robot's own clock;
- ``agent.on_detection(stamp, pixel, range)``: a tag detection of its camera, stamped at its
  exposure, fed when it comes out of the image processing;
- ``agent.on_message(message)``: another robot's message, a dict as ``control`` returns it;
- ``agent.control(time)``: one control step, ``{"rotor_speeds": (4,), "message": dict}``.

Recorded data, simulated or from real robots, is a list of inputs ``(kind, value)`` in the order
they reached the robot: ``("imu", kwargs of on_imu)``, ``("detection", kwargs of
on_detection)``, ``("message", message)``, ``("control", time)``. :func:`record` flies a
configuration and returns each robot's; :func:`replay` feeds a list to an agent. A new agent of
the same configuration fed a flight's inputs gives the flight's rotor commands to the bit; data
logged on a robot in this form replays the same way, to compare a change of the stack against
what flew.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
import numpy.typing as npt

from cablelift._native import Agent, Config

#: One input of a robot's stack: ``(kind, value)``, see the module's documentation.
Input = tuple[str, Any]

__all__ = ["Agent", "Input", "record", "replay"]


def replay(agent: Agent, inputs: Iterable[Input]) -> npt.NDArray[np.float64]:
    """Feeds ``inputs`` to ``agent`` in their order (in Rust, with no Python call per input)
    and returns the rotor speeds it commands at each control step, ``(m, 4)`` rad/s. An input
    that cannot be read, or of an unknown kind, is an ``InputError`` naming its index, raised
    before it is fed."""
    return agent.replay(inputs)


def record(
    config: Config,
) -> tuple[list[tuple[list[Input], npt.NDArray[np.float64]]], dict[str, Any]]:
    """Flies ``config`` (``state = "estimated"``) with every robot's inputs recorded; returns,
    per robot, its inputs and the rotor speeds it commanded at each control step (``(m, 4)``
    rad/s), and the flight's summary as :func:`cablelift.world.drive` gives it."""
    from cablelift._native import InternalError
    from cablelift.world import drive

    flight, summary = drive(config, record_inputs=True)
    recordings = []
    for k in range(config.robots):
        recording = flight.recording(k)
        if recording is None:
            raise InternalError(f"robot {k}'s flight was asked to record and holds no recording")
        recordings.append(recording)
    return recordings, summary
