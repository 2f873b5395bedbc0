"""cablelift.vision: the NumPy camera model against OpenCV's and the Rust core's, and the
ray-cast tag camera images."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

import cablelift
from cablelift.vision import CameraModel, bearings, camera_pose_in_world, project_points

DISTORTION = (0.02, -0.01, 0.003, -0.0005)


def _camera(lens: str = "fisheye", distortion: tuple[float, float, float, float] = DISTORTION,
            config: str = "circle") -> CameraModel:
    base = CameraModel.from_config(cablelift.Config.load(config), 0)
    return CameraModel(
        fx=base.fx, fy=base.fy, cx=base.cx, cy=base.cy, lens=lens,  # type: ignore[arg-type]
        distortion=distortion, width=base.width, height=base.height,
        R_body_camera=base.R_body_camera, p_body_camera=base.p_body_camera,
    )


def _points_in_front(rng: np.random.Generator, n: int, max_angle: float) -> np.ndarray:
    theta = rng.uniform(0.0, max_angle, n)
    phi = rng.uniform(-np.pi, np.pi, n)
    dist = rng.uniform(0.2, 3.0, n)
    return np.stack(
        [np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=1
    ) * dist[:, None]


def test_camera_from_config_reads_the_scenario() -> None:
    config = cablelift.Config.load("circle")
    cam = CameraModel.from_config(config, 1)
    spec = config.get("team.airframe.camera")
    assert (cam.fx, cam.fy, cam.cx, cam.cy) == (spec["fx"], spec["fy"], spec["cx"], spec["cy"])
    assert cam.shape == (480, 640) and cam.lens == "fisheye"
    np.testing.assert_array_equal(cam.R_body_camera, config.camera_rotation(1))
    np.testing.assert_array_equal(cam.p_body_camera, config.camera_position(1))
    native = config.camera(1)
    assert native.lens == cam.lens
    with pytest.raises(cablelift.InputError, match="out of range"):
        CameraModel.from_config(config, 3)


def test_pinhole_matches_opencv() -> None:
    cam = _camera("pinhole", (0.0, 0.0, 0.0, 0.0))
    pts = _points_in_front(np.random.default_rng(1), 500, 1.2)
    ours = project_points(cam, pts)
    theirs, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), cam.K, np.zeros(5))
    np.testing.assert_allclose(ours, theirs.reshape(-1, 2), rtol=1e-12, atol=1e-8)


def test_fisheye_matches_opencv() -> None:
    cam = _camera("fisheye")
    pts = _points_in_front(np.random.default_rng(2), 500, 1.45)
    ours = project_points(cam, pts)
    theirs, _ = cv2.fisheye.projectPoints(
        pts.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), cam.K, np.array(DISTORTION)
    )
    np.testing.assert_allclose(ours, theirs.reshape(-1, 2), rtol=1e-12, atol=1e-8)


def test_points_behind_or_beyond_90_degrees_are_nan() -> None:
    pts = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.1, 0.0, 1.0], [np.nan, 0.0, 1.0]])
    for lens in ("pinhole", "fisheye"):
        uv = project_points(_camera(lens), pts)
        assert np.isnan(uv[[0, 1, 3]]).all(), lens
        assert np.isfinite(uv[2]).all(), lens


@pytest.mark.parametrize("lens", ["pinhole", "fisheye"])
def test_bearings_match_rust_and_invert_the_projection(lens: str) -> None:
    cam = _camera(lens)
    native = cam.to_native()
    rng = np.random.default_rng(3)
    pixels = np.stack([rng.uniform(0, cam.width, 200), rng.uniform(0, cam.height, 200)], axis=1)
    ours = bearings(cam, pixels)
    for px, b in zip(pixels, ours, strict=True):
        rust = native.bearing((float(px[0]), float(px[1])))
        assert rust is not None
        np.testing.assert_allclose(b, rust, atol=1e-12)
    np.testing.assert_allclose(project_points(cam, ours), pixels, atol=1e-8)


@pytest.mark.parametrize("lens", ["pinhole", "fisheye"])
def test_attach_point_from_pixel_round_trip(lens: str) -> None:
    # A point 0.5 m from the robot, below it, projected by the NumPy model, is found again by
    # the Rust core from its pixel.
    cam = _camera(lens)
    native = cam.to_native()
    rng = np.random.default_rng(4)
    for _ in range(50):
        x, y = rng.uniform(-0.3, 0.3, 2)
        p_body = np.array([x, y, -np.sqrt(0.25 - x * x - y * y)])
        in_camera = cam.R_body_camera.T @ (p_body - cam.p_body_camera)
        u, v = project_points(cam, in_camera[None, :])[0]
        if not (0 <= u < cam.width and 0 <= v < cam.height):
            continue
        found = cablelift.estimation.attach_point_from_pixel((u, v), native, 0.5)
        assert found is not None
        np.testing.assert_allclose(found, p_body, atol=1e-9)


def test_camera_pose_in_world() -> None:
    cam = _camera()
    angle = 0.3
    R = np.array([[np.cos(angle), -np.sin(angle), 0.0], [np.sin(angle), np.cos(angle), 0.0],
                  [0.0, 0.0, 1.0]])
    p = np.array([1.0, 2.0, 3.0])
    R_wc, p_wc = camera_pose_in_world(cam, p, R)
    np.testing.assert_allclose(R_wc, R @ cam.R_body_camera)
    np.testing.assert_allclose(p_wc, p + R @ cam.p_body_camera)
    with pytest.raises(cablelift.InputError, match="robot_R is not a rotation"):
        camera_pose_in_world(cam, p, 2.0 * R)
    with pytest.raises(cablelift.InputError, match="robot_position must be finite"):
        camera_pose_in_world(cam, [np.nan, 0.0, 0.0], R)
