"""Whole flights from Python: on the true state (the controllers alone) and on on-board sensing
(the default), against the paper's Tables II–V."""

from __future__ import annotations

import math

import pytest

import cablelift
from cablelift import paper


@pytest.mark.parametrize("name", ["circle", "lissajous", "square4", "hexagon6"])
def test_builtin_flights_on_the_true_state_track_within_two_centimetres(name: str) -> None:
    config = cablelift.load_config(name).with_overrides({"state": "truth"})
    summary = cablelift.fly(config)
    assert summary.last_phase == "done"
    assert all(summary.rmse[a] <= 0.02 for a in ("x", "y", "z")), summary.rmse
    assert all(summary.rmse[a] <= 0.02 for a in ("roll", "pitch", "yaw")), summary.rmse
    assert summary.all_taut
    assert summary.saturated_fraction <= 0.01
    assert summary.min_gear_clearance > 0
    assert summary.realtime_factor > 1


@pytest.mark.parametrize("name", ["circle", "lissajous"])
def test_flights_on_board_sensing_beat_the_papers_tables(name: str) -> None:
    summary = cablelift.fly(cablelift.load_config(name))
    m = summary.metrics
    assert summary.last_phase == "done"
    for axis, (mean, rmse) in paper.TRACKING[name].items():
        assert m["tracking"][axis]["mean"] <= mean and m["tracking"][axis]["rmse"] <= rmse, axis
        assert m["pose_estimation"][axis]["rmse"] <= paper.POSE_RMSE[name][axis], axis
    for mine, (angle_mean, angle_std, rate_mean, rate_std) in zip(
        m["cable"], paper.CABLE[name], strict=True
    ):
        assert mine["angle"]["mean"] <= angle_mean and mine["angle"]["std"] <= angle_std
        assert mine["rate"]["mean"] <= rate_mean and mine["rate"]["std"] <= rate_std
    for axis, rmse in paper.VELOCITY_RMSE.get(name, {}).items():
        assert m["velocity_estimation"][axis]["rmse"] <= rmse, axis
    # The statistics are consistent with each other: rmse² = mean² + std², max ≥ rmse.
    for stats in m["tracking"].values():
        assert stats["rmse"] ** 2 == pytest.approx(stats["mean"] ** 2 + stats["std"] ** 2)
        assert stats["max"] >= stats["rmse"]
    start, end = summary.window
    assert (m["window"]["start_s"], m["window"]["end_s"]) == (start, end)


def test_a_seed_changes_the_noise_and_repeats_exactly() -> None:
    base = cablelift.load_config("circle").with_overrides({"trajectory.periods": 0.5})
    a = cablelift.fly(base).metrics
    b = cablelift.fly(base).metrics
    c = cablelift.fly(base.with_overrides({"seed": 7})).metrics
    assert a["pose_estimation"] == b["pose_estimation"]
    assert a["pose_estimation"] != c["pose_estimation"]


def test_a_flight_on_rendered_images_flies_like_one_on_pixels() -> None:
    # Half a lap in images mode: every camera image rendered, every tag found by the roundel
    # detector. Short, because rendering runs in Python; `cablelift run circle --measurement
    # images` flies the whole circle.
    config = cablelift.load_config("circle").with_overrides({"trajectory.periods": 0.5})
    pixels = cablelift.fly(config).metrics
    images = cablelift.fly(config.with_overrides({"measurement": "images"}))
    assert images.last_phase == "done"
    m = images.metrics
    for axis in ("x", "y", "z"):
        assert m["tracking"][axis]["rmse"] <= 0.02, axis
        assert m["pose_estimation"][axis]["rmse"] <= 2 * pixels["pose_estimation"][axis]["rmse"] + 0.002
    for mine in m["cable"]:
        assert mine["angle"]["mean"] <= 0.005 and mine["rate"]["mean"] <= 0.05
    # Every frame's tag found; the detected centres off the true ones by the camera's jitter on
    # its mount (about each tilt axis σ = f × jitter px), the detector adding hardly anything.
    d = m["detection"]
    assert d["detected"] == d["frames"] > 0
    camera = config.camera(0)
    expected = math.sqrt(2.0) * camera.fx * float(config.get("noise.camera_jitter"))
    assert 0.8 * expected <= d["error_rms_px"] <= 1.2 * expected
    # Without the jitter, only the detector's own error is left (0.04 px on the vision set).
    still = cablelift.fly(config.with_overrides({"measurement": "images", "noise.camera_jitter": 0.0}))
    assert still.metrics["detection"]["error_rms_px"] <= 0.15
