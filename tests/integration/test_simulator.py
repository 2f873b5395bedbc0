"""The simulator from Python: batches in Rust with the GIL released, state as numpy arrays,
clear errors that lose nothing."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

import cablelift
from cablelift import Config, Simulator


def test_initial_state_is_the_scenarios_start() -> None:
    config = Config.default()
    sim = Simulator(config)
    s = sim.state
    np.testing.assert_array_equal(s.payload_position, [0, 0, 0])
    np.testing.assert_array_equal(s.payload_quaternion_wxyz, [1, 0, 0, 0])
    # Robots at rest l − start_slack above their attach points: slack by start_slack.
    slack = config.get("phases.start_slack")
    np.testing.assert_allclose(s.robot_position, config.attach_points + [0, 0, 0.5 - slack])
    np.testing.assert_allclose(sim.cable_lengths(), 0.5 - slack)
    assert s.robot_position.shape == (3, 3) and s.rotor_speed.shape == (3, 4)
    assert not s.cable_taut.any()


def test_take_off_tautens_the_cables_and_lifts_the_payload() -> None:
    sim = Simulator(Config.default())
    w = 0.92 * Config.default().get("team.airframe.rotor.speed_max")
    sim.step(np.full((3, 4), w), steps=1500)
    s = sim.state
    assert s.cable_taut.all()
    assert (s.cable_tension > 0).all()
    assert s.payload_position[2] > 0.05, "the payload has left the ground"
    # Taut cables are at their length to well below a micrometre.
    np.testing.assert_allclose(sim.cable_lengths(), 0.5, atol=1e-6)
    # The cables hang from the robots down to the attach points.
    assert (sim.cable_directions()[:, 2] < -0.9).all()
    assert sim.time == pytest.approx(1.5)


def test_a_taut_hover_is_an_equilibrium() -> None:
    sim = Simulator(Config.default())
    hover = sim.hover_state(1.0)
    sim.set_state(hover)
    sim.step(hover.rotor_speed, steps=1000)
    s = sim.state
    np.testing.assert_allclose(s.payload_position, [0, 0, 1.0], atol=1e-9)
    np.testing.assert_allclose(s.robot_velocity, 0.0, atol=1e-9)
    # Each cable carries a third of the payload's weight.
    np.testing.assert_allclose(s.cable_tension, 0.25 * 9.81 / 3, rtol=1e-9)


def test_state_round_trips_and_reset_restores_the_start() -> None:
    sim = Simulator(Config.default())
    start = sim.state
    sim.step(np.full((3, 4), 1500.0), steps=200)
    moved = sim.state
    sim.reset()
    np.testing.assert_array_equal(sim.state.robot_position, start.robot_position)
    sim.set_state(moved)
    after = sim.state
    for name in ("payload_position", "robot_position", "robot_quaternion_wxyz", "rotor_speed"):
        np.testing.assert_array_equal(getattr(after, name), getattr(moved, name))


@pytest.mark.parametrize(
    "command",
    [np.zeros((2, 4)), np.zeros((3, 3)), np.full((3, 4), np.nan), np.full((3, 4), -5.0),
     [[1.0, 2.0]], np.zeros(12), np.zeros((3, 4, 1)), 1500.0],
)
def test_bad_commands_are_value_errors_and_change_nothing(command: object) -> None:
    sim = Simulator(Config.default())
    before = sim.state
    with pytest.raises(ValueError):
        sim.step(command)  # type: ignore[arg-type]
    np.testing.assert_array_equal(sim.state.robot_position, before.robot_position)
    assert sim.time == 0.0


def test_a_state_that_blows_up_names_the_body_and_is_rolled_back() -> None:
    sim = Simulator(Config.default())
    wild = sim.state.replace(robot_velocity=np.array([[0, 0, 0], [1e200, 0, 0], [0, 0, 0.0]]))
    sim.set_state(wild)
    with pytest.raises(cablelift.SimulationError, match="robot 2") as info:
        sim.step(np.full((3, 4), 1000.0), steps=5)
    assert (info.value.body, info.value.quantity) == ("robot 2", "velocity")
    np.testing.assert_array_equal(sim.state.robot_velocity, wild.robot_velocity)


def test_bad_states_and_backends_are_refused() -> None:
    sim = Simulator(Config.default())
    s = sim.state
    with pytest.raises(cablelift.InputError, match="robot_position"):
        sim.set_state(s.replace(robot_position=np.zeros((2, 3))))
    with pytest.raises(cablelift.InputError, match="unit quaternion"):
        sim.set_state(s.replace(payload_quaternion_wxyz=np.array([2.0, 0, 0, 0])))
    with pytest.raises(cablelift.InputError, match="not finite"):
        sim.set_state(s.replace(payload_velocity=np.array([np.inf, 0, 0])))
    with pytest.raises(cablelift.InputError, match="analytic"):
        Simulator(Config.default(), backend="rapier")
    with pytest.raises(cablelift.InputError, match="steps"):
        sim.step(np.full((3, 4), 1000.0), steps=-1)


def test_steps_run_with_the_gil_released() -> None:
    # While the worker is inside step, the main thread must keep running Python: if the GIL
    # were held, no main-thread sample could fall in the middle of the worker's step.
    sim = Simulator(Config.default())
    hover = sim.hover_state(1.0)
    sim.set_state(hover)
    window: list[float] = []

    def run() -> None:
        window.append(time.perf_counter())
        sim.step(hover.rotor_speed, steps=1_500_000)
        window.append(time.perf_counter())

    worker = threading.Thread(target=run)
    samples: list[float] = []
    worker.start()
    while worker.is_alive():
        samples.append(time.perf_counter())
    worker.join()
    start, end = window
    middle = [t for t in samples if start + 0.2 * (end - start) < t < end - 0.2 * (end - start)]
    assert middle, f"the main thread never ran during the {end - start:.3f} s step"
    assert sim.time == pytest.approx(1500.0)


def test_hover_state_reports_its_equilibrium_tensions() -> None:
    sim = Simulator(Config.default())
    np.testing.assert_allclose(sim.hover_state(1.0).cable_tension, 0.25 * 9.81 / 3)
    assert sim.hover_state(1.0).cable_taut.all()


def test_a_snapshot_restored_in_another_simulator_continues_bit_for_bit() -> None:
    # Gusts draw from the plant's own stream: the snapshot carries it (and the solver's warm
    # start), so a second simulator of the scenario restored from it steps as the first does;
    # the bodies' state alone (set_state) does not.
    config = Config.default().with_overrides({"wind.gust_std": 0.8, "seed": 3})
    w = 0.9 * config.get("team.airframe.rotor.speed_max")
    cmd = np.full((3, 4), w)
    first = Simulator(config)
    first.step(cmd, 700)
    snap = first.snapshot()
    assert snap.time == pytest.approx(first.time)
    middle = first.state
    first.step(cmd, 700)
    second = Simulator(config)
    second.restore(snap)
    second.step(cmd, 700)
    for name in ("payload_position", "payload_quaternion_wxyz", "robot_velocity", "cable_tension"):
        np.testing.assert_array_equal(getattr(second.state, name), getattr(first.state, name))
    third = Simulator(config)
    third.set_state(middle)
    third.step(cmd, 700)
    assert not np.array_equal(third.state.payload_position, first.state.payload_position)
    square = Simulator(cablelift.load_config("square4"))
    before = square.state
    with pytest.raises(cablelift.InputError, match="another team"):
        square.restore(snap)
    np.testing.assert_array_equal(square.state.robot_position, before.robot_position)
