"""Type stubs of the native core (``cablelift._native``); checked with ``mypy.stubtest``."""

import os
from collections.abc import Iterable, Sequence
from typing import Any, Literal, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "Agent",
    "CableEkf",
    "CableliftError",
    "Camera",
    "Config",
    "ConfigError",
    "Flight",
    "InputError",
    "InternalError",
    "ModelError",
    "PayloadEskf",
    "PlantSnapshot",
    "SimulationError",
    "Simulator",
    "__version__",
    "_panic_barrier_selftest",
    "attach_point_from_pixel",
    "builtin_scenario_text",
    "builtin_scenarios",
    "cable_angles",
    "chi_square_quantile",
    "distribute_wrench",
    "error_stats",
    "euler_rpy",
    "flight_metrics",
    "fly",
    "load_config",
    "payload_pose",
    "taut_accelerations",
    "time_agent_step",
]

__version__: str

class CableliftError(Exception):
    """Root of every error cablelift raises."""

class ConfigError(CableliftError, ValueError):
    """A scenario could not be read; ``origin``, ``key`` and ``reason`` say where and why."""

    origin: str
    key: str
    reason: str

class ModelError(ConfigError):
    """A scenario that reads fine but describes a team that cannot exist or cannot fly."""

class InputError(CableliftError, ValueError):
    """An argument out of its domain: wrong shape, not finite, out of range."""

class SimulationError(CableliftError, RuntimeError):
    """A simulation that cannot go on; ``body`` and ``quantity`` say what became non-finite."""

    body: str
    quantity: str

class InternalError(CableliftError, RuntimeError):
    """A bug in cablelift: a Rust panic stopped at the boundary."""

@final
class Config:
    """The immutable parameters of one run, validated."""

    @staticmethod
    def default() -> Config: ...
    @staticmethod
    def load(path_or_name: str | os.PathLike[str]) -> Config: ...
    @staticmethod
    def from_toml(text: str, origin: str = "<string>") -> Config: ...
    @staticmethod
    def from_dict(data: dict[str, Any], origin: str = "<dict>") -> Config: ...
    def with_overrides(self, overrides: dict[str, Any]) -> Config: ...
    def with_assignments(self, assignments: Sequence[str]) -> Config: ...
    def get(self, key: str) -> Any: ...
    def to_dict(self) -> dict[str, Any]: ...
    def to_toml(self, *, comments: bool = False) -> str: ...
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def overrides(self) -> list[str]: ...
    @property
    def origin(self) -> str: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def robots(self) -> int: ...
    @property
    def planned_duration(self) -> float: ...
    @property
    def trajectory_duration(self) -> float: ...
    @property
    def time_limit(self) -> float: ...
    @property
    def physics_step(self) -> float: ...
    @property
    def payload_mass(self) -> float: ...
    @property
    def payload_inertia(self) -> npt.NDArray[np.float64]: ...
    @property
    def attach_points(self) -> npt.NDArray[np.float64]: ...
    @property
    def cable_lengths(self) -> npt.NDArray[np.float64]: ...
    @property
    def rotor_speed_limits(self) -> npt.NDArray[np.float64]: ...
    @property
    def robot_masses(self) -> npt.NDArray[np.float64]: ...
    def camera_rotation(self, k: int) -> npt.NDArray[np.float64]: ...
    def camera_position(self, k: int) -> npt.NDArray[np.float64]: ...
    def camera(self, k: int) -> Camera: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...

def load_config(path_or_name: str | os.PathLike[str]) -> Config: ...
def builtin_scenarios() -> list[str]: ...
def builtin_scenario_text(name: str) -> str: ...
def _panic_barrier_selftest() -> None: ...

@final
class PlantSnapshot:
    @property
    def time(self) -> float: ...

@final
class Simulator:
    """Native plant of ``cablelift.Simulator``."""

    def __new__(cls, config: Config, backend: str = "analytic") -> Simulator: ...
    def step(self, rotor_speed_cmd: npt.ArrayLike, steps: int = 1) -> None: ...
    def state(self) -> dict[str, Any]: ...
    def set_state(self, state: dict[str, Any]) -> None: ...
    def snapshot(self) -> PlantSnapshot: ...
    def restore(self, snapshot: PlantSnapshot) -> None: ...
    def initial_state(self) -> dict[str, Any]: ...
    def hover_state(self, height: float) -> dict[str, Any]: ...
    @property
    def max_cable_stretch(self) -> float: ...
    @property
    def time(self) -> float: ...

def taut_accelerations(
    config: Config,
    R_L: npt.ArrayLike,
    Omega_L: npt.ArrayLike,
    xi: npt.ArrayLike,
    omega: npt.ArrayLike,
    thrusts: npt.ArrayLike,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...

def distribute_wrench(
    rho: npt.ArrayLike, R_L: npt.ArrayLike, F: npt.ArrayLike, M: npt.ArrayLike
) -> npt.NDArray[np.float64]: ...

def time_agent_step(config: Config, steps: int = 2500, repeats: int = 5) -> list[float]: ...

@final
class Flight:
    """A whole flight driven from Python: ``advance`` in ``pixels`` mode, ``next_exposures``
    and ``deliver`` in ``images`` mode; ``log()`` gives its arrays."""

    def __new__(cls, config: Config) -> Flight: ...
    def next_exposures(self) -> list[dict[str, Any]]: ...
    def deliver(
        self,
        robot: int,
        time: float,
        pixel: tuple[float, float] | None,
        range: float | None = None,
    ) -> None: ...
    @property
    def done(self) -> bool: ...
    @property
    def outcome(self) -> dict[str, Any]: ...
    @property
    def time(self) -> float: ...
    def advance(self, until: float) -> None: ...
    def log(self) -> dict[str, Any]: ...
    def summary(self) -> dict[str, Any]: ...
    def copy(self) -> Flight: ...
    def record_inputs(self) -> None: ...
    def recording(
        self, robot: int
    ) -> tuple[list[tuple[str, Any]], npt.NDArray[np.float64]] | None: ...

@final
class Agent:
    """One robot's on-board stack, built from a configuration and a robot index (from 0), fed
    the robot's own readings, detections and the others' messages."""

    def __new__(cls, config: Config, robot: int) -> Agent: ...
    @property
    def robot(self) -> int: ...
    @property
    def phase(self) -> str: ...
    @property
    def control_rate(self) -> float: ...
    def on_imu(
        self,
        stamp: float,
        vio_position: npt.ArrayLike,
        vio_velocity: npt.ArrayLike,
        vio_attitude: npt.ArrayLike,
        gyro: npt.ArrayLike,
        rotor_speeds: npt.ArrayLike,
    ) -> None: ...
    def on_detection(
        self, stamp: float, pixel: npt.ArrayLike, range: float
    ) -> tuple[str, float | None]: ...
    def on_message(self, message: dict[str, Any]) -> None: ...
    def control(self, time: float) -> dict[str, Any]: ...
    def replay(self, inputs: Iterable[tuple[str, Any]]) -> npt.NDArray[np.float64]: ...

@final
class Camera:
    """A robot's tag camera: intrinsics (px), lens, pose in the body frame."""

    def __new__(
        cls,
        fx: float,
        fy: float,
        cx: float,
        cy: float,
        *,
        lens: str = "pinhole",
        distortion: tuple[float, float, float, float] | None = None,
        R_body_camera: npt.ArrayLike | None = None,
        p_body_camera: npt.ArrayLike | None = None,
    ) -> Camera: ...
    def bearing(self, pixel: tuple[float, float]) -> npt.NDArray[np.float64] | None: ...
    def project(self, points: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
    def bearings(self, pixels: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
    @property
    def fx(self) -> float: ...
    @property
    def fy(self) -> float: ...
    @property
    def cx(self) -> float: ...
    @property
    def cy(self) -> float: ...
    @property
    def distortion(self) -> tuple[float, float, float, float]: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def exposure(self) -> float: ...
    @property
    def defocus(self) -> float: ...
    @property
    def lens(self) -> str: ...
    @property
    def R_body_camera(self) -> npt.NDArray[np.float64]: ...
    @property
    def p_body_camera(self) -> npt.NDArray[np.float64]: ...

def payload_pose(
    points: npt.ArrayLike, rho: npt.ArrayLike, method: str = "svd"
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
def attach_point_from_pixel(
    pixel: tuple[float, float],
    camera: Camera,
    cable_length: float,
    *,
    range: float | None = None,
    range_gate: float = 0.2,
) -> npt.NDArray[np.float64] | None: ...

@final
class CableEkf:
    """The cable EKF (27)–(30) of one robot; updates return ``(outcome, nis)``."""

    def __new__(
        cls,
        mass: float,
        cable_length: float,
        *,
        imu_dt: float = 0.004,
        process_noise: float | None = ...,
        initial_direction: float = ...,
        initial_rate: float = ...,
        gate: float = ...,
        history: float = ...,
    ) -> CableEkf: ...
    @staticmethod
    def for_robot(config: Config, k: int) -> CableEkf: ...
    def reset(
        self,
        t: float,
        xi: npt.ArrayLike,
        xi_dot: npt.ArrayLike,
        sigma_direction: float,
        sigma_rate: float,
    ) -> None: ...
    def predict(
        self,
        t: float,
        thrust: npt.ArrayLike,
        acceleration: npt.ArrayLike,
        R: npt.ArrayLike,
        rate: npt.ArrayLike,
    ) -> None: ...
    def update(
        self,
        stamp: float,
        p_body: npt.ArrayLike,
        cov: npt.ArrayLike,
        rate: npt.ArrayLike | None = None,
        rate_cov: npt.ArrayLike | None = None,
        cross_cov: npt.ArrayLike | None = None,
    ) -> tuple[Literal["applied", "rejected", "too_old", "singular"], float | None]: ...
    @property
    def time(self) -> float: ...
    @property
    def direction(self) -> npt.NDArray[np.float64]: ...
    @property
    def direction_rate(self) -> npt.NDArray[np.float64]: ...
    @property
    def angular_rate(self) -> npt.NDArray[np.float64]: ...
    @property
    def covariance(self) -> npt.NDArray[np.float64]: ...
    def nees(self, xi: npt.ArrayLike, xi_dot: npt.ArrayLike) -> float: ...

@final
class PayloadEskf:
    """The payload ESKF (21)–(24); updates return ``(outcome, nis)``."""

    def __new__(
        cls,
        t: float,
        position: npt.ArrayLike,
        attitude_wxyz: npt.ArrayLike,
        velocity: npt.ArrayLike,
        angular_velocity: npt.ArrayLike,
        *,
        sigmas: tuple[float, float, float, float] = ...,
        process_acceleration: float = ...,
        process_angular_acceleration: float = ...,
        gate: float = ...,
    ) -> PayloadEskf: ...
    @staticmethod
    def for_config(
        config: Config,
        t: float,
        position: npt.ArrayLike,
        attitude_wxyz: npt.ArrayLike,
        velocity: npt.ArrayLike,
        angular_velocity: npt.ArrayLike,
        *,
        sigmas: tuple[float, float, float, float] = ...,
    ) -> PayloadEskf: ...
    def predict(
        self,
        t: float,
        acceleration: npt.ArrayLike | None = None,
        angular_acceleration: npt.ArrayLike | None = None,
        bias_growth: npt.ArrayLike | None = None,
    ) -> None: ...
    def update(
        self, position: npt.ArrayLike, attitude_wxyz: npt.ArrayLike, cov: npt.ArrayLike
    ) -> tuple[Literal["applied", "rejected", "too_old", "singular"], float | None]: ...
    def update_velocity(
        self, velocity: npt.ArrayLike, angular_velocity: npt.ArrayLike, cov: npt.ArrayLike
    ) -> tuple[Literal["applied", "rejected", "too_old", "singular"], float | None]: ...
    def update_velocity_correlated(
        self,
        velocity: npt.ArrayLike,
        angular_velocity: npt.ArrayLike,
        cov: npt.ArrayLike,
        lasting: npt.ArrayLike,
        correlation_time: float,
    ) -> tuple[Literal["applied", "rejected", "too_old", "singular"], float | None]: ...
    @property
    def velocity_measurement_error(self) -> npt.NDArray[np.float64]: ...
    @property
    def time(self) -> float: ...
    @property
    def position(self) -> npt.NDArray[np.float64]: ...
    @property
    def attitude_wxyz(self) -> npt.NDArray[np.float64]: ...
    @property
    def velocity(self) -> npt.NDArray[np.float64]: ...
    @property
    def angular_velocity(self) -> npt.NDArray[np.float64]: ...
    @property
    def covariance(self) -> npt.NDArray[np.float64]: ...
    @property
    def measurement_bias(self) -> npt.NDArray[np.float64]: ...
    def nees(
        self,
        position: npt.ArrayLike,
        attitude_wxyz: npt.ArrayLike,
        velocity: npt.ArrayLike,
        angular_velocity: npt.ArrayLike,
    ) -> float: ...

def chi_square_quantile(dof: int, p: float) -> float: ...

def flight_metrics(log: dict[str, Any]) -> dict[str, Any]: ...
def error_stats(errors: npt.ArrayLike) -> dict[str, float]: ...
def euler_rpy(q: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
def cable_angles(xi: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
