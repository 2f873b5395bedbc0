"""The benchmark scripts run (shortened), so that they do not rot. Speed itself is measured by
running them in full, not here."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import cablelift

BENCHMARKS = Path(__file__).parents[2] / "benchmarks"


def test_sim_speed_runs_and_reports_both_engines() -> None:
    pytest.importorskip("mujoco")
    result = subprocess.run(
        [sys.executable, str(BENCHMARKS / "sim_speed.py"), "--seconds", "0.5", "--repeats", "1"],
        capture_output=True, text=True, check=True,
    )
    out = result.stdout
    assert "cablelift (analytic)" in out and "MuJoCo" in out
    assert "cheaper per simulated second than MuJoCo" in out


def test_the_mujoco_model_has_the_team_of_the_scenario() -> None:
    mujoco = pytest.importorskip("mujoco")
    sys.path.insert(0, str(BENCHMARKS))
    try:
        import sim_speed
    finally:
        sys.path.pop(0)
    config = cablelift.Config.default()
    model = mujoco.MjModel.from_xml_string(sim_speed.mujoco_model(config))
    assert model.nbody == 1 + 1 + config.robots  # world, payload, robots
    assert model.ntendon == config.robots
    assert list(model.tendon_range[:, 1]) == list(config.cable_lengths)
    total = sum(model.body_mass)
    assert total == pytest.approx(config.payload_mass + config.robot_masses.sum())


def test_agent_step_runs_and_reports_rust_beside_numpy() -> None:
    result = subprocess.run(
        [sys.executable, str(BENCHMARKS / "agent_step.py"), "--steps", "100", "--repeats", "1"],
        capture_output=True, text=True, check=True,
    )
    out = result.stdout
    assert "cablelift (Rust)" in out and "NumPy" in out and "speed-up" in out
    rust = float(out.split("cablelift (Rust):")[1].split("µs")[0])
    numpy = float(out.split("NumPy:")[1].split("µs")[0])
    assert 0 < rust < numpy
