"""``cablelift.Agent``: a robot's on-board stack built in Python, fed a recorded flight's inputs,
gives that flight's rotor commands to the bit; bad inputs are refused with a clear error and
leave the agent as it was."""

from __future__ import annotations

import copy

import numpy as np
import pytest

import cablelift
from cablelift.agent import record, replay


@pytest.fixture(scope="module")
def recorded() -> tuple[cablelift.Config, list, dict]:
    # Half a period of the paper's circle, every phase from rest to landing, with lossy links.
    config = cablelift.load_config("circle").with_overrides(
        {"trajectory.periods": 0.5, "network.loss": 0.2, "seed": 3}
    )
    recordings, summary = record(config)
    return config, recordings, summary


def test_every_robot_replays_its_flight_bit_for_bit(recorded) -> None:
    config, recordings, summary = recorded
    assert summary["outcome"]["status"] == "completed"
    for k, (inputs, flown) in enumerate(recordings):
        kinds = {kind: sum(1 for i in inputs if i[0] == kind) for kind in
                 ("imu", "detection", "message", "control")}
        assert kinds["imu"] > 1000 and kinds["detection"] > 100 and kinds["message"] > 1000
        assert kinds["control"] == len(flown) > 2000
        commands = replay(cablelift.Agent(config, k), inputs)
        # The bits, not a tolerance: the agent sees nothing but these inputs.
        assert commands.shape == flown.shape
        assert np.array_equal(commands.view(np.uint64), flown.view(np.uint64)), k


def test_the_agents_own_calls_give_what_a_replay_gives(recorded) -> None:
    # The first 4000 inputs of robot 3 fed one call at a time, as a robot's driver would.
    config, recordings, _ = recorded
    inputs, flown = recordings[2]
    agent = cablelift.Agent(config, 2)
    commands = []
    for kind, value in inputs[:4000]:
        if kind == "imu":
            agent.on_imu(**value)
        elif kind == "detection":
            agent.on_detection(**value)
        elif kind == "message":
            agent.on_message(value)
        else:
            commands.append(agent.control(value)["rotor_speeds"])
    got = np.array(commands)
    assert len(got) > 500
    assert np.array_equal(got.view(np.uint64), flown[: len(got)].view(np.uint64))


def test_a_message_round_trips_through_python(recorded) -> None:
    config, recordings, _ = recorded
    inputs, _ = recordings[0]
    message = next(v for kind, v in inputs if kind == "message" and v["attach"] is not None)
    assert set(message) == {"robot", "stamp", "taut_since", "sees_tag", "landing", "attach"}
    assert message["sees_tag"] in (True, False)
    assert message["attach"]["position_covariance"].shape == (3, 3)
    agent = cablelift.Agent(config, 0)
    agent.on_message(message)
    out = agent.control(0.0)
    assert out["rotor_speeds"].shape == (4,)
    assert out["message"]["robot"] == 0 and out["message"]["attach"] is None


def test_bad_inputs_are_refused_and_lose_nothing(recorded) -> None:
    config, recordings, _ = recorded
    inputs, flown = recordings[1]
    imu = next(v for kind, v in inputs if kind == "imu")
    message = next(v for kind, v in inputs if kind == "message" and v["attach"] is not None)
    agent = cablelift.Agent(config, 1)
    assert agent.robot == 1 and agent.phase == "rest" and agent.control_rate > 0
    with pytest.raises(cablelift.InputError, match="robot index 7"):
        cablelift.Agent(config, 7)
    with pytest.raises(cablelift.InputError, match="vio_position has shape"):
        agent.on_imu(**{**imu, "vio_position": [0.0, 0.0]})
    with pytest.raises(cablelift.InputError, match="gyro has non-finite"):
        agent.on_imu(**{**imu, "gyro": [np.nan, 0.0, 0.0]})
    with pytest.raises(cablelift.InputError, match="unit quaternion"):
        agent.on_imu(**{**imu, "vio_attitude": [2.0, 0.0, 0.0, 0.0]})
    broken = copy.deepcopy(message)
    broken["attach"]["position_covariance"] = -np.eye(3)
    with pytest.raises(cablelift.InputError, match="positive semi-definite"):
        agent.on_message(broken)
    broken = {k: v for k, v in message.items() if k != "stamp"}
    with pytest.raises(cablelift.InputError, match="has no `stamp`"):
        agent.on_message(broken)
    with pytest.raises(cablelift.InputError, match="kind 'lidar'"):
        replay(agent, [("lidar", {})])
    with pytest.raises(cablelift.InputError, match="input 0: .*finite number"):
        replay(agent, [("control", float("nan"))])
    with pytest.raises(cablelift.InputError, match=r"input 0: expected a \(kind, value\) pair"):
        replay(agent, [42])
    # A replay stops at the input it cannot read, after feeding those before it.
    other = cablelift.Agent(config, 1)
    with pytest.raises(cablelift.InputError, match="input 1: the imu input has no `gyro`"):
        replay(other, [("control", 0.0), ("imu", {k: v for k, v in imu.items() if k != "gyro"})])
    # None of the refused inputs reached the agent: it still replays the flight to the bit.
    assert np.array_equal(replay(agent, inputs).view(np.uint64), flown.view(np.uint64))


def test_a_recording_needs_estimates_and_the_start() -> None:
    truth = cablelift.load_config("circle").with_overrides({"state": "truth"})
    with pytest.raises(cablelift.InputError, match="truth"):
        cablelift._native.Flight(truth).record_inputs()
    flight = cablelift._native.Flight(cablelift.load_config("circle"))
    assert flight.recording(0) is None
    flight.advance(0.05)
    with pytest.raises(cablelift.InputError, match="start"):
        flight.record_inputs()


def test_a_flight_saved_halfway_and_resumed_gives_the_identical_log() -> None:
    config = cablelift.load_config("circle").with_overrides(
        {"trajectory.periods": 0.5, "wind.gust_std": 0.5, "network.loss": 0.1, "seed": 2}
    )
    flight = cablelift._native.Flight(config)
    flight.advance(12.0)
    saved = flight.copy()
    assert saved.time == flight.time
    for f in (flight, saved):
        while not f.done:
            f.advance(f.time + 5.0)
    a, b = flight.log(), saved.log()
    assert a.keys() == b.keys() and len(a["t"]) > 3000
    for key in a:
        x, y = np.asarray(a[key]), np.asarray(b[key])
        if x.dtype.kind == "f":
            assert np.array_equal(x.view(np.uint64), y.view(np.uint64)), key
        else:
            assert np.array_equal(x, y), key
    assert flight.summary()["rmse"] == saved.summary()["rmse"]
