"""The roundel detector on a small rendered test set (``benchmarks/vision_set.py``'s generator).

60 tag images (range 0.3–1.2 m, tilt up to 40°, blur, motion,
noise, gain, gradient, some occluded) and 20 distractor images. The full figures against the
vision requirement (detection ≥ 99.5 %, centre RMS ≤ 0.15 px, no false detection, by range
and tilt) come from running ``python benchmarks/vision_set.py --images 1000``.
"""

from __future__ import annotations

import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest

BENCHMARKS = Path(__file__).parents[2] / "benchmarks"


@pytest.fixture(scope="module")
def vision_set() -> ModuleType:
    sys.path.insert(0, str(BENCHMARKS))
    try:
        import vision_set
    finally:
        sys.path.pop(0)
    return vision_set


@pytest.fixture(scope="module")
def result(vision_set: ModuleType) -> Any:
    return vision_set.evaluate(vision_set.TestSet().samples(60, 20, seed=0))


def test_the_set_has_visible_occluded_and_every_kind_of_distractor(vision_set: ModuleType, result: Any) -> None:
    assert result.visible + result.occluded == 60
    assert result.visible >= 45
    assert set(result.distractors) == set(vision_set.DISTRACTOR_KINDS)
    assert sum(result.distractors.values()) == 20


def test_detects_fully_visible_tags(result: Any) -> None:
    assert result.detection_rate >= 0.97  # at most one miss in this sample


def test_an_occluded_tag_is_either_missed_or_found_at_its_centre(vision_set: ModuleType, result: Any) -> None:
    assert result.occluded > 0
    assert all(e <= vision_set.WRONG_PX for e in result.occluded_errors), result.occluded_errors


def test_no_false_detection_on_distractors(result: Any) -> None:
    assert result.false_total == 0, result.false_detections


def test_centre_error_is_small(vision_set: ModuleType, result: Any) -> None:
    assert vision_set.rms(result.errors_corrected) <= 0.15
    assert vision_set.rms(result.errors_plain) <= 1.0  # the perspective offset is not corrected
    assert np.isfinite(result.errors_plain).all()


def test_the_sampled_scenes_keep_the_tag_inside_the_image_or_cut_its_ring(vision_set: ModuleType) -> None:
    ts = vision_set.TestSet()
    rng = np.random.default_rng(1)
    for _ in range(20):
        scene = ts._visible_scene(rng)
        assert vision_set._inside(ts.camera, scene.outline_px, 2.0).all()
        assert 0.3 <= scene.range_m <= 1.2 and 0.0 <= scene.tilt_deg <= 40.0
        cut = ts._border_cut_scene(rng)
        inside = vision_set._inside(ts.camera, cut.ring_px, 0.0)
        assert inside.any() and not inside.all()
