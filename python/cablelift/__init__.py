"""cablelift: a team of quadrotors carrying one rigid payload on cables.

Estimation, control and simulation of the system of Li, Ge and Loianno, "Cooperative
Transportation of Cable Suspended Payloads With MAVs Using Monocular Vision and Inertial
Sensing" (RA-L 2021), with a Rust core. Start with :func:`load_config`.
"""

from cablelift._native import (
    CableliftError,
    Camera,
    Config,
    ConfigError,
    InputError,
    InternalError,
    ModelError,
    SimulationError,
    __version__,
    builtin_scenario_text,
    builtin_scenarios,
    load_config,
)
from cablelift import agent, compare, control, dynamics, estimation, metrics, stress, sweep
from cablelift.agent import Agent
from cablelift.experiment import Experiment, Result
from cablelift.sim import SimState, Simulator
from cablelift.world import FlightSummary, fly

__all__ = [
    "Agent",
    "CableliftError",
    "Camera",
    "Config",
    "ConfigError",
    "Experiment",
    "FlightSummary",
    "InputError",
    "InternalError",
    "ModelError",
    "Result",
    "SimState",
    "SimulationError",
    "Simulator",
    "__version__",
    "agent",
    "builtin_scenario_text",
    "builtin_scenarios",
    "compare",
    "control",
    "dynamics",
    "estimation",
    "fly",
    "load_config",
    "metrics",
    "stress",
    "sweep",
]
