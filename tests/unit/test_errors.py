"""The exception tree, and the barrier that keeps Rust panics out of Python."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import cablelift
from cablelift import CableliftError, Config


def test_the_tree_is_rooted_at_cablelift_error() -> None:
    assert issubclass(cablelift.ConfigError, CableliftError)
    assert issubclass(cablelift.ConfigError, ValueError)
    assert issubclass(cablelift.ModelError, cablelift.ConfigError)
    assert issubclass(cablelift.InputError, ValueError)
    assert issubclass(cablelift.SimulationError, RuntimeError)
    assert issubclass(cablelift.InternalError, CableliftError)
    for cls in (cablelift.ConfigError, cablelift.ModelError, cablelift.InternalError):
        assert cls.__module__ == "cablelift"


def test_a_panic_becomes_internal_error() -> None:
    with pytest.raises(cablelift.InternalError, match="panic barrier self-test"):
        cablelift._native._panic_barrier_selftest()


# Keys of every kind in the circle scenario, and values of every kind a user could pass.
KEYS = [
    "payload.mass", "payload.inertia", "team.robots[0].attach_point", "team.robots[*].mass",
    "team.airframe.rotor.speed_max", "team.airframe.camera.R_body_camera", "rates.physics",
    "rates.control", "trajectory", "trajectory.kind", "phases.land", "noise", "seed",
    "gains.payload.kp", "team.robots", "network.loss", "name",
]
VALUES = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(min_value=-(2**80), max_value=2**80)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=8),
    lambda children: st.lists(children, max_size=4)
    | st.dictionaries(st.text(max_size=6), children, max_size=3),
    max_leaves=12,
)


@settings(max_examples=300, deadline=None)
@given(key=st.sampled_from(KEYS), value=VALUES)
def test_arbitrary_overrides_give_a_config_or_a_cablelift_error(key: str, value: object) -> None:
    try:
        config = Config.default().with_overrides({key: value})
    except CableliftError:
        return
    # Whatever was accepted is a valid, finite scenario that loads back from its own TOML.
    assert Config.from_toml(config.to_toml()) == config
    assert math.isfinite(config.payload_mass)


@settings(max_examples=200, deadline=None)
@given(text=st.text(max_size=200))
def test_arbitrary_text_is_refused_with_a_config_error(text: str) -> None:
    # Short random text is never a whole scenario: it must be refused cleanly, never crash.
    with pytest.raises(cablelift.ConfigError):
        Config.from_toml(text)


@settings(max_examples=200, deadline=None)
@given(path=st.text(max_size=30))
def test_arbitrary_key_paths_give_a_value_or_an_input_error(path: str) -> None:
    config = Config.default()
    try:
        value = config.get(path)
    except cablelift.InputError:
        return
    # A key that exists reads back as the plain value stored in the document.
    assert value is not None
    assert config.with_overrides({path.strip(): value}) == config
