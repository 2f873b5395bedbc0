"""The pose (18)–(20) and the tag geometry (25)–(26) from Python, against the reference
vectors and OpenCV's camera models."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import cablelift
from cablelift.estimation import attach_point_from_pixel, payload_pose

DATA = Path(__file__).parents[2] / "crates/cablelift-core/tests/data"


@pytest.mark.parametrize("method", ["svd", "kabsch"])
def test_pose_reference_vectors(method: str) -> None:
    for case in json.loads((DATA / "payload_pose.json").read_text())["cases"]:
        x, R = payload_pose(case["points"], case["rho"], method=method)
        np.testing.assert_allclose(x, case["x_L"], atol=1e-9)
        np.testing.assert_allclose(R, case["R_L"], atol=1e-9)


def test_pixel_reference_vectors() -> None:
    camera = cablelift.Config.default().with_overrides(
        {"team.airframe.camera.lens": "pinhole"}).camera(0)
    for case in json.loads((DATA / "attach_point_from_pixel.json").read_text())["cases"]:
        p = attach_point_from_pixel(case["pixel"], camera, 0.5)
        assert p is not None
        np.testing.assert_allclose(p, case["p_B"], atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(x=st.floats(-0.8, 0.8), y=st.floats(-0.8, 0.8), lens=st.sampled_from(["pinhole", "fisheye"]))
def test_bearings_invert_opencvs_projection(x: float, y: float, lens: str) -> None:
    # An independent model: cv2.projectPoints / cv2.fisheye.projectPoints.
    k = (0.02, -0.01, 0.003, -0.0005) if lens == "fisheye" else (0.0, 0.0, 0.0, 0.0)
    camera = cablelift.Camera(275.078, 274.931, 319.625, 243.144, lens=lens, distortion=k)
    point = np.array([[[x, y, 1.0]]])
    K = np.array([[275.078, 0, 319.625], [0, 274.931, 243.144], [0, 0, 1.0]])
    if lens == "fisheye":
        pixel, _ = cv2.fisheye.projectPoints(point, np.zeros(3), np.zeros(3), K, np.array(k))
    else:
        pixel, _ = cv2.projectPoints(point, np.zeros(3), np.zeros(3), K, np.zeros(5))
    bearing = camera.bearing(tuple(pixel.reshape(2)))
    assert bearing is not None
    np.testing.assert_allclose(bearing, point.reshape(3) / np.linalg.norm(point), atol=1e-8)


def test_bad_inputs() -> None:
    camera = cablelift.Config.default().camera(0)
    assert camera.lens == "fisheye"
    np.testing.assert_array_equal(camera.R_body_camera, [[0, -1, 0], [-1, 0, 0], [0, 0, -1]])
    with pytest.raises(cablelift.InputError, match="method"):
        payload_pose(np.zeros((3, 3)), np.zeros((3, 3)), method="icp")  # type: ignore[arg-type]
    with pytest.raises(cablelift.InputError, match="collinear"):
        line = [[-1, 0, 0], [0, 0, 0], [1, 0, 0.0]]
        payload_pose(line, line, method="kabsch")
    with pytest.raises(cablelift.InputError):
        cablelift.Camera(-1.0, 1.0, 0.0, 0.0)
    # A camera 20 cm from the robot's centre and a 5 cm cable: a ray from the image's corner
    # never comes that close to the centre.
    pinhole = cablelift.Camera(275.0, 275.0, 320.0, 240.0, p_body_camera=[0.2, 0, 0])
    assert attach_point_from_pixel((0.0, 0.0), pinhole, 0.05) is None


def test_the_range_gate_refuses_tags_off_the_cable_sphere() -> None:
    config = cablelift.load_config("circle")
    camera = config.camera(0)
    # A tag straight below the camera, 0.5 m along its optical axis (the body's −z).
    pixel = (config.get("team.airframe.camera.cx"), config.get("team.airframe.camera.cy"))
    c = np.array(config.get("team.airframe.camera.p_body_camera"))
    on_sphere = float(np.linalg.norm(c + np.array([0.0, 0.0, -0.5])))
    assert attach_point_from_pixel(pixel, camera, on_sphere, range=0.5) is not None
    assert attach_point_from_pixel(pixel, camera, on_sphere + 0.19, range=0.5) is not None
    assert attach_point_from_pixel(pixel, camera, on_sphere + 0.21, range=0.5) is None
    assert attach_point_from_pixel(
        pixel, camera, on_sphere + 0.21, range=0.5, range_gate=0.3) is not None
    # Without a range, only (26) decides.
    assert attach_point_from_pixel(pixel, camera, on_sphere + 0.21) is not None
    with pytest.raises(cablelift.InputError, match="range_gate"):
        attach_point_from_pixel(pixel, camera, 0.5, range=0.5, range_gate=-1.0)
