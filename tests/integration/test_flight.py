"""Whole flights from Python, on the true state."""

from __future__ import annotations

import pytest

import cablelift


@pytest.mark.parametrize("name", ["circle", "lissajous", "square4", "hexagon6"])
def test_builtin_flights_track_within_two_centimetres(name: str) -> None:
    summary = cablelift.fly(cablelift.load_config(name))
    assert summary.last_phase == "done"
    assert all(summary.rmse[a] <= 0.02 for a in ("x", "y", "z")), summary.rmse
    assert all(summary.rmse[a] <= 0.02 for a in ("roll", "pitch", "yaw")), summary.rmse
    assert summary.all_taut
    assert summary.saturated_fraction <= 0.01
    assert summary.min_gear_clearance > 0
    assert summary.realtime_factor > 1
