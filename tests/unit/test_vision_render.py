"""cablelift.vision: the camera model (the on-board Rust projection, called on arrays) against
OpenCV's, and the ray-cast tag camera images."""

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
def test_bearings_invert_the_projection(lens: str) -> None:
    cam = _camera(lens)
    rng = np.random.default_rng(3)
    pixels = np.stack([rng.uniform(0, cam.width, 200), rng.uniform(0, cam.height, 200)], axis=1)
    ours = bearings(cam, pixels)
    np.testing.assert_allclose(np.linalg.norm(ours, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(project_points(cam, ours), pixels, atol=1e-8)
    # OpenCV's own inverse of its model, on the normalised image points.
    undistorted = (
        cv2.undistortPoints(pixels.reshape(-1, 1, 2), cam.K, np.zeros(5))
        if lens == "pinhole"
        else cv2.fisheye.undistortPoints(pixels.reshape(-1, 1, 2), cam.K, np.array(DISTORTION))
    ).reshape(-1, 2)
    np.testing.assert_allclose(ours[:, :2] / ours[:, 2:], undistorted, atol=1e-7)


def test_a_distortion_without_inverse_gives_no_bearing() -> None:
    # θ_d = θ (1 − θ²) peaks at θ_d = 0.385 (θ = 1/√3): a radius beyond it has no θ.
    cam = CameraModel(fx=300.0, fy=300.0, cx=320.0, cy=240.0, lens="fisheye",
                      distortion=(-1.0, 0.0, 0.0, 0.0))
    b = bearings(cam, np.array([[320.0 + 300.0 * 0.2, 240.0], [320.0 + 300.0 * 0.6, 240.0]]))
    assert np.isfinite(b[0]).all() and np.isnan(b[1]).all()
    assert cam.native.bearing((320.0 + 300.0 * 0.6, 240.0)) is None


@pytest.mark.parametrize("lens", ["pinhole", "fisheye"])
def test_attach_point_from_pixel_round_trip(lens: str) -> None:
    # A point 0.5 m from the robot, below it, projected through the lens, is found again by
    # the attach-point geometry (25)–(26) from its pixel.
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


# ---------------------------------------------------------------------------------------------
# Rendered images

from cablelift.vision import RenderedImage, render_camera_image  # noqa: E402

I3 = np.eye(3)
TAG = np.array([[0.0, 0.0, 0.011]])


def _above(cam: CameraModel, point: np.ndarray, height: float) -> np.ndarray:
    """The position of a level robot whose camera is ``height`` above ``point``."""
    return point + np.array([0.0, 0.0, height]) - cam.p_body_camera


def _render(cam: CameraModel, height: float = 0.5, **kw: object) -> RenderedImage:
    return render_camera_image(cam, _above(cam, TAG[0], height), I3, np.zeros(3), I3, TAG, **kw)  # type: ignore[arg-type]


def _outer_diameter(row: np.ndarray, u: float, mid: float) -> float:
    """The ring's outer diameter along an image row, from the centre outwards: the second
    crossing of ``mid`` on each side (white disc, black ring, white margin), interpolated."""
    def edge(step: int) -> float:
        j = int(round(u))
        crossings = 0
        while 0 < j + step < len(row):
            a, b = float(row[j]), float(row[j + step])
            if (a - mid) * (b - mid) < 0:
                crossings += 1
                if crossings == 2:
                    return j + step * (a - mid) / (a - b)
            j += step
        raise AssertionError("no ring edge")
    return edge(1) - edge(-1)


@pytest.mark.parametrize("lens", ["pinhole", "fisheye"])
def test_the_tag_centre_is_white_and_the_ring_has_its_apparent_size(lens: str) -> None:
    cam = _camera(lens, (0.0, 0.0, 0.0, 0.0))
    out = _render(cam, 0.5, supersample=3)
    assert out.image.dtype == np.uint8 and out.image.shape == (cam.height, cam.width)
    assert out.visible.tolist() == [True]
    u, v = out.centers[0]
    np.testing.assert_allclose(out.centers[0], (cam.cx, cam.cy), atol=1e-9)
    assert out.image[int(round(v)), int(round(u))] > 200  # the inner white disc
    # The black ring around it.
    dark = out.image[int(round(v)), int(round(u + cam.fx * 0.0255 / 0.5))]
    assert dark < 60
    measured = _outer_diameter(out.image[int(round(v))].astype(float), u, 0.5 * (235 + 20))
    assert abs(measured - cam.fx * 0.068 / 0.5) < 1.0, measured


def test_supersampling_gives_edge_pixels_intermediate_values() -> None:
    cam = _camera("fisheye", (0.0, 0.0, 0.0, 0.0))
    # The pixels within the ring's outer edge (radius f 0.034 / 0.45 ≈ 20.8 px).
    vv, uu = np.mgrid[0 : cam.height, 0 : cam.width]
    inside = np.hypot(uu - cam.cx, vv - cam.cy) < 20.0

    def intermediate(ss: int) -> int:
        img = _render(cam, 0.45, supersample=ss).image[inside].astype(int)
        return int(np.count_nonzero((img > 30) & (img < 225)))

    assert intermediate(1) == 0  # one sample per pixel: black or white only on the tag
    assert intermediate(3) > 50


def test_noise_is_reproducible_with_a_seeded_generator() -> None:
    cam = _camera()
    kw: dict[str, object] = {"noise_sigma": 4.0, "supersample": 2}
    a = _render(cam, rng=np.random.default_rng(7), **kw).image
    b = _render(cam, rng=np.random.default_rng(7), **kw).image
    c = _render(cam, rng=np.random.default_rng(8), **kw).image
    clean = _render(cam, supersample=2).image
    np.testing.assert_array_equal(a, b)
    assert np.any(a != c)
    assert 2.0 < np.std(a.astype(float) - clean) < 6.0


def test_blur_gain_gradient_and_motion() -> None:
    cam = _camera()
    clean = _render(cam, supersample=2).image.astype(float)
    blurred = _render(cam, supersample=2, blur_sigma=2.0).image.astype(float)
    moved = _render(cam, supersample=2, motion=(8.0, 0.0)).image.astype(float)
    dim = _render(cam, supersample=2, gain=0.5).image.astype(float)
    ramp = _render(cam, supersample=2, gradient=0.4).image.astype(float)
    # Blur lowers the contrast between the ring and the disc; a horizontal motion blurs the
    # centre row's edges, not the centre column's.
    assert np.ptp(blurred[230:256, 300:340]) < np.ptp(clean[230:256, 300:340])
    v, u = int(round(cam.cy)), int(round(cam.cx))
    assert np.abs(np.diff(moved[v, u - 30 : u + 30])).max() < np.abs(np.diff(clean[v, u - 30 : u + 30])).max()
    np.testing.assert_allclose(dim, np.round(clean * 0.5), atol=1.0)
    assert ramp[:, -20:].mean() / ramp[:, :20].mean() > clean[:, -20:].mean() / clean[:, :20].mean() * 1.2


def test_a_tag_behind_the_camera_is_not_visible() -> None:
    cam = _camera("pinhole", (0.0, 0.0, 0.0, 0.0))
    # The camera 0.5 m below the payload's top face, looking down: the tag is behind it.
    out = render_camera_image(cam, _above(cam, TAG[0], -0.5), I3, np.zeros(3), I3, TAG)
    assert out.visible.tolist() == [False]
    assert np.isnan(out.centers).all()
    # Tilted so that the tag is beyond the image's edge.
    c, s = np.cos(1.2), np.sin(1.2)
    tilt = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    out = render_camera_image(cam, _above(cam, TAG[0], 0.5), tilt, np.zeros(3), I3, TAG)
    assert out.visible.tolist() == [False]


def test_several_tags_on_the_scenario_payload() -> None:
    config = cablelift.Config.load("circle")
    cam = CameraModel.from_config(config, 0)
    rho = np.asarray(config.attach_points)
    payload = np.array([0.0, 0.0, 0.3])
    robot = payload + np.array([rho[0, 0] + 0.1, rho[0, 1], 0.55])
    out = render_camera_image(cam, robot, I3, payload, I3, rho, supersample=2)
    assert out.visible.all()
    for u, v in out.centers:
        assert out.image[int(round(v)), int(round(u))] > 200


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"robot_position": [np.nan, 0.0, 1.0]}, "robot_position must be finite"),
        ({"payload_position": [0.0, 0.0]}, "payload_position has shape"),
        ({"robot_R": 2.0 * I3}, "robot_R is not a rotation"),
        ({"payload_R": np.diag([1.0, 1.0, -1.0])}, "payload_R is not a rotation"),
        ({"tags": [[0.0, np.inf, 0.0]]}, "tags must be finite"),
        ({"supersample": 0}, "supersample"),
        ({"noise_sigma": -1.0}, "noise_sigma"),
        ({"motion": (1.0, 2.0, 3.0)}, "motion"),
    ],
)
def test_bad_inputs_raise(change: dict[str, object], message: str) -> None:
    cam = _camera()
    args: dict[str, object] = {
        "robot_position": _above(cam, TAG[0], 0.5), "robot_R": I3,
        "payload_position": np.zeros(3), "payload_R": I3, "tags": TAG,
    }
    args.update(change)
    with pytest.raises(cablelift.InputError, match=message):
        render_camera_image(cam, **args)  # type: ignore[arg-type]
    assert issubclass(cablelift.InputError, ValueError)


def test_the_vision_camera_is_the_scenarios_camera() -> None:
    # A robot with a camera of its own: the vision model takes each robot's resolved camera,
    # every field as the native one has it.
    base = cablelift.load_config("circle")
    own = dict(base.get("team.airframe.camera"), fx=300.0, lens="pinhole")
    config = base.with_overrides({"team.robots[1].camera": own})
    native = config.camera(1)
    model = CameraModel.from_config(config, 1)
    assert (model.fx, model.fy, model.cx, model.cy) == (300.0, native.fy, native.cx, native.cy)
    assert model.lens == "pinhole" and (model.width, model.height) == (640, 480)
    assert np.array_equal(model.R_body_camera, native.R_body_camera)
    assert CameraModel.from_config(config, 0).lens == "fisheye"


def test_a_region_of_interest_is_the_same_pixels_as_the_full_image() -> None:
    config = cablelift.load_config("circle")
    cam = CameraModel.from_config(config, 0)
    rho = np.array([config.get(f"team.robots[{k}].attach_point") for k in range(3)])
    c, s = np.cos(0.2), np.sin(0.2)
    robot_R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    robot = rho[0] + np.array([0.02, -0.03, 0.5])
    full = render_camera_image(cam, robot, robot_R, np.zeros(3), np.eye(3), rho, supersample=2)
    u, v = full.centers[0]
    for roi in ((int(u) - 60, int(v) - 50, 120, 100), (-30, -20, 100, 90), (600, 440, 100, 100)):
        part = render_camera_image(
            cam, robot, robot_R, np.zeros(3), np.eye(3), rho, supersample=2, roi=roi
        )
        u0, v0 = part.origin
        h, w = part.image.shape
        assert (u0, v0) == (max(roi[0], 0), max(roi[1], 0))
        assert np.array_equal(part.image, full.image[v0 : v0 + h, u0 : u0 + w]), roi
        assert np.allclose(part.centers, full.centers, equal_nan=True)
    with pytest.raises(cablelift.InputError, match="roi"):
        render_camera_image(cam, robot, robot_R, np.zeros(3), np.eye(3), rho, roi=(700, 0, 10, 10))
