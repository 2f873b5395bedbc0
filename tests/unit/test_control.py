"""The wrench allocation (9)–(10) from Python."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import cablelift
from cablelift.control import distribute_wrench

VECTORS = Path(__file__).parents[2] / "crates/cablelift-core/tests/data/distribute_wrench.json"


def hat(v: np.ndarray) -> np.ndarray:
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def test_reference_vectors_are_reproduced() -> None:
    for case in json.loads(VECTORS.read_text())["cases"]:
        mu = distribute_wrench(case["rho"], case["R_L"], case["F"], case["M"])
        scale = np.abs(case["mu_des"]).max()
        np.testing.assert_allclose(mu, case["mu_des"], rtol=0, atol=1e-9 * scale)


@settings(max_examples=100, deadline=None)
@given(
    rho=arrays(np.float64, (5, 3), elements=st.floats(-0.5, 0.5)),
    force=arrays(np.float64, 3, elements=st.floats(-5, 5)),
    moment=arrays(np.float64, 3, elements=st.floats(-1, 1)),
)
def test_the_forces_apply_the_wrench_and_agree_with_numpy_pinv(
    rho: np.ndarray, force: np.ndarray, moment: np.ndarray
) -> None:
    # An independent formulation: the pseudoinverse of the 6 × 3n matrix P from numpy.
    P = np.vstack([np.hstack([np.eye(3)] * 5), np.hstack([hat(r) for r in rho])])
    # cablelift refuses P when λ_min/λ_max of P Pᵀ is at most 1e-9; away from that border
    # (by a factor of 100 either way, for rounding) the outcome is certain.
    sv = np.linalg.svd(P, compute_uv=False)
    ratio = (sv[-1] / sv[0]) ** 2
    assume(not 1e-11 <= ratio <= 1e-7)
    if ratio < 1e-11:
        with pytest.raises(cablelift.InputError):
            distribute_wrench(rho, np.eye(3), force, moment)
        return
    c, s = np.cos(0.7), np.sin(0.7)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    mu = distribute_wrench(rho, R, force, moment)
    expected = (R @ (np.linalg.pinv(P) @ np.concatenate([R.T @ force, moment])).reshape(5, 3).T).T
    np.testing.assert_allclose(mu, expected, atol=1e-8 * (1 + np.abs(expected).max()))
    np.testing.assert_allclose(mu.sum(axis=0), force, atol=1e-9 * (1 + np.abs(force).max()))


def test_collinear_attach_points_are_an_input_error() -> None:
    with pytest.raises(cablelift.InputError, match="rank"):
        distribute_wrench([[-1, 0, 0], [0, 0, 0], [1, 0, 0.0]], np.eye(3), [0, 0, 1.0], [0, 0, 0.0])
