"""The plant alone: :class:`Simulator` steps the team's physics, :class:`SimState` is a snapshot."""

from __future__ import annotations

import dataclasses
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from cablelift import _native
from cablelift._native import Config

Array = npt.NDArray[np.float64]


@dataclasses.dataclass(frozen=True)
class SimState:
    """The team at one instant. Positions in m and in the inertial frame (z up), quaternions
    ``[w, x, y, z]`` body to world, angular velocities in rad/s in each body's own frame,
    rotor speeds in rad/s, tensions in N. Robot arrays have one row per robot."""

    time: float
    payload_position: Array
    payload_quaternion_wxyz: Array
    payload_velocity: Array
    payload_angular_velocity: Array
    robot_position: Array
    robot_quaternion_wxyz: Array
    robot_velocity: Array
    robot_angular_velocity: Array
    rotor_speed: Array
    cable_tension: Array
    cable_taut: npt.NDArray[np.bool_]

    @classmethod
    def _from_native(cls, data: dict[str, Any]) -> SimState:
        return cls(**data)

    def _to_native(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name in ("time", "cable_taut"):
                out[f.name] = value
                continue
            try:
                out[f.name] = np.ascontiguousarray(value, dtype=np.float64)
            except (TypeError, ValueError) as error:
                raise _native.InputError(f"`{f.name}` must be an array of numbers, got {value!r}") from error
        return out

    def replace(self, **changes: Any) -> SimState:
        """A copy with some fields replaced (the other arrays are shared, not copied)."""
        return dataclasses.replace(self, **changes)


def _rotate(q_wxyz: Array, v: Array) -> Array:
    """Rotates v by the unit quaternion q = [w, x, y, z] (both (..., 4) and (..., 3))."""
    w = q_wxyz[..., :1]
    u = q_wxyz[..., 1:]
    t = 2.0 * np.cross(u, v)
    return np.asarray(v + w * t + np.cross(u, t), dtype=np.float64)


class Simulator:
    """The physics of one scenario's team: rigid payload and robots, cables that go slack and
    taut, rotors with speed lag and limits, drag and wind, the ground.

    ``step`` runs whole batches of physics steps in Rust with the GIL released; ``state`` is a
    :class:`SimState` of numpy arrays. One simulator is not for two threads at once: reading
    ``state`` from another thread while ``step`` runs raises ``InputError``. A long ``step``
    looks at Python's signals every 0.2 simulated seconds, so Ctrl-C stops it. The plant starts as the scenario says: payload at rest on
    the ground at the origin, robots at rest above their attach points with slack cables.
    """

    def __init__(self, config: Config, backend: Literal["analytic", "rapier"] = "analytic") -> None:
        self.config = config
        self._native = _native.Simulator(config, backend)

    def step(self, rotor_speed_cmd: npt.ArrayLike, steps: int = 1) -> None:
        """Runs ``steps`` physics steps holding the rotor speed commands (rad/s, shape (n, 4)).

        Raises ``ValueError`` (``InputError``) for a wrong shape or a non-finite or negative
        command, and ``SimulationError`` naming the body if the state became non-finite; either
        way the state is left as it was before the call.
        """
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 0:
            raise _native.InputError(f"steps must be a non-negative integer, got {steps!r}")
        self._native.step(rotor_speed_cmd, int(steps))

    @property
    def state(self) -> SimState:
        """The state now (a snapshot: later steps do not change it)."""
        return SimState._from_native(self._native.state())

    def set_state(self, state: SimState) -> None:
        """Replaces the state (checked: shapes, finite numbers, unit quaternions)."""
        self._native.set_state(state._to_native())

    def snapshot(self) -> _native.PlantSnapshot:
        """Everything of the plant that evolves: the bodies, the gust stream, the wind and the
        solver's warm start. ``restore`` of it, in this simulator or another of the same
        scenario, continues bit for bit (``set_state`` replaces the bodies only: the gusts go
        on from the simulator's own stream)."""
        return self._native.snapshot()

    def restore(self, snapshot: _native.PlantSnapshot) -> None:
        """Puts back a ``snapshot``; one of another team raises ``InputError`` and changes
        nothing."""
        self._native.restore(snapshot)

    def reset(self) -> None:
        """Back to the scenario's initial state."""
        self._native.set_state(self._native.initial_state())

    def hover_state(self, height: float) -> SimState:
        """A taut hover: payload level at rest ``height`` m above the origin, cables vertical,
        each robot's rotors carrying its weight and an equal share of the payload's. Its
        ``rotor_speed`` rows are the commands that hold it."""
        return SimState._from_native(self._native.hover_state(height))

    @property
    def time(self) -> float:
        """Simulated time, s."""
        return self._native.time

    @property
    def max_cable_stretch(self) -> float:
        """Largest ‖x_k − p_k‖ − l_k seen at the start of a step since the state was set, m."""
        return self._native.max_cable_stretch

    def cable_directions(self, state: SimState | None = None) -> Array:
        """Unit vectors ξ_k from each robot to its attach point, (n, 3)."""
        s = self.state if state is None else state
        attach = s.payload_position + _rotate(
            np.broadcast_to(s.payload_quaternion_wxyz, (self.config.robots, 4)),
            self.config.attach_points,
        )
        offset = attach - s.robot_position
        return np.asarray(offset / np.linalg.norm(offset, axis=1, keepdims=True), dtype=np.float64)

    def cable_lengths(self, state: SimState | None = None) -> Array:
        """Distances ‖p_k − x_k‖ from each robot to its attach point, (n,), m."""
        s = self.state if state is None else state
        attach = s.payload_position + _rotate(
            np.broadcast_to(s.payload_quaternion_wxyz, (self.config.robots, 4)),
            self.config.attach_points,
        )
        return np.asarray(np.linalg.norm(attach - s.robot_position, axis=1), dtype=np.float64)
