"""The reduced taut model from Python, against the reference vectors of the equations."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import cablelift
from cablelift.dynamics import taut_accelerations

VECTORS = Path(__file__).parents[2] / "crates/cablelift-core/tests/data/taut_dynamics.json"


def test_reference_vectors_are_reproduced() -> None:
    cases = json.loads(VECTORS.read_text())["cases"]
    config = cablelift.Config.default()
    for case in cases:
        acc, alpha, omega_dot = taut_accelerations(
            config, case["R_L"], case["Omega_L"], case["xi"], case["omega"], case["thrusts"]
        )
        # Both sides solve the same linear system exactly: agreement to rounding.
        np.testing.assert_allclose(acc, case["x_L_ddot"], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(alpha, case["Omega_L_dot"], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(omega_dot, case["omega_dot"], rtol=1e-9, atol=1e-12)
        assert omega_dot.shape == (3, 3)


def test_static_hover_has_no_acceleration() -> None:
    # Level payload, vertical cables, each robot lifting itself and a third of the payload.
    config = cablelift.Config.default()
    g = 9.81
    thrust = (config.robot_masses + config.payload_mass / 3) * g
    acc, alpha, omega_dot = taut_accelerations(
        config, np.eye(3), np.zeros(3), [[0, 0, -1.0]] * 3, np.zeros((3, 3)),
        np.column_stack([np.zeros(3), np.zeros(3), thrust]),
    )
    np.testing.assert_allclose(acc, 0.0, atol=1e-12)
    np.testing.assert_allclose(alpha, 0.0, atol=1e-11)
    np.testing.assert_allclose(omega_dot, 0.0, atol=1e-12)


@pytest.mark.parametrize(
    ("args", "words"),
    [
        ((np.eye(2), np.zeros(3), [[0, 0, -1.0]] * 3, np.zeros((3, 3)), np.zeros((3, 3))), "R_L"),
        ((np.eye(3) * 2, np.zeros(3), [[0, 0, -1.0]] * 3, np.zeros((3, 3)), np.zeros((3, 3))),
         "not a rotation"),
        ((np.eye(3), np.zeros(3), [[0, 0, -1.0]] * 2, np.zeros((3, 3)), np.zeros((3, 3))), "xi"),
        ((np.eye(3), np.zeros(3), [[0, 0, -2.0]] * 3, np.zeros((3, 3)), np.zeros((3, 3))),
         "unit"),
        ((np.eye(3), [np.nan, 0, 0], [[0, 0, -1.0]] * 3, np.zeros((3, 3)), np.zeros((3, 3))),
         "Omega_L"),
        ((np.eye(3), np.zeros((3, 1)), [[0, 0, -1.0]] * 3, np.zeros((3, 3)), np.zeros((3, 3))),
         "Omega_L"),
        ((np.eye(3).ravel(), np.zeros(3), [[0, 0, -1.0]] * 3, np.zeros((3, 3)), np.zeros((3, 3))),
         "R_L"),
    ],
)
def test_bad_arguments_are_input_errors(args: tuple[object, ...], words: str) -> None:
    with pytest.raises(cablelift.InputError, match=words):
        taut_accelerations(cablelift.Config.default(), *args)  # type: ignore[arg-type]
