"""Accuracy and robustness of the roundel detector on a rendered test set.

    python benchmarks/vision_set.py [--images 1000] [--seed 0] [--distractors N]

The images are rendered by :func:`cablelift.vision.render_camera_image` with the circle
scenario's camera (robot 0's: the 640 × 480 equidistant fisheye) and robot 0's attach point as
the only tag. Each scene draws:

* the camera-to-tag range, 0.3–1.2 m (uniform);
* the tag's tilt, 0–40° (uniform): the angle between the tag's normal and its line of sight to
  the camera, set by tilting the payload about a random axis across the line of sight;
* the tag's centre at a uniformly random pixel, redrawn until the white margin lies fully
  inside the image;
* defocus σ 0–1.2 px, motion blur of 0–3 px in a random direction, noise σ 0–4 grey levels,
  gain 0.6–1.4, an illumination gradient of up to ±30 % across each axis; the robot's height
  (1.6–2.4 m above the floor), place and yaw.

A fraction of the scenes (10 %) get a dark bar or blob drawn over part of the tag's margin and
ring; they are counted apart from the fully visible tags. The distractor images hold no real
tag that may be reported: the same kind of scene with no tag; a dark filled disc, and rings
with inner/outer diameter ratios 0.25 and 0.8 (on a white margin, tilted, blurred and noisy);
and a real tag whose ring is cut by the image's border. Any detection on them is false.

The detector runs on the full frame with no prediction, with ``correct_perspective`` off and
on. Printed: the detection rate on fully visible tags (target ≥ 99.5 %), the RMS and 99th
percentile of the centre error against the true projected centre (target RMS ≤ 0.15 px), the
error by range and tilt, the false detections on distractors (target 0), how the occluded tags
fared, and the median times of a full-frame detection (target ≤ 1 ms; over every image, over
the images of a visible tag, and over the others, where the detector searches every level to
the end) and of a detection in the tracking window predicted 3 px from the tag (target
≤ 0.2 ms), all on one core (``cv2.setNumThreads(1)``), each the median of three calls on the
same image.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import cv2
import numpy as np
import numpy.typing as npt

import cablelift
from cablelift.vision import CameraModel, RoundelDetector, bearings, camera_pose_in_world, project_points
from cablelift.vision.render import (
    MARGIN_DIAMETER,
    RING_INNER_DIAMETER,
    RING_OUTER_DIAMETER,
    render_camera_image,
)

F64 = npt.NDArray[np.float64]
Gray = npt.NDArray[np.uint8]

RANGE_M = (0.3, 1.2)
MAX_TILT_DEG = 40.0
OCCLUDED_FRACTION = 0.1
#: A detection farther than this from the true centre is a wrong centre, px.
WRONG_PX = 1.0
SUPERSAMPLE = 3
DISTRACTOR_KINDS = ("no_tag", "disc", "ring_0.25", "ring_0.8", "border_cut")
RANGE_BINS = (0.3, 0.6, 0.9, 1.2)
TILT_BINS = (0.0, 40.0 / 3.0, 80.0 / 3.0, 40.0)


@dataclass(frozen=True)
class Sample:
    """One test image. ``kind`` is ``"tag"`` (fully visible), ``"occluded"`` or one of
    :data:`DISTRACTOR_KINDS`; ``center`` the true projected centre for the first two."""

    kind: str
    image: Gray
    center: tuple[float, float] | None
    range_m: float
    tilt_deg: float
    off_axis_deg: float


@dataclass(frozen=True)
class _Scene:
    robot_position: F64
    robot_R: F64
    payload_position: F64
    payload_R: F64
    range_m: float
    tilt_deg: float
    off_axis_deg: float
    outline_px: F64  # (48, 2) the white margin's outline
    ring_px: F64  # (48, 2) the ring's outer edge


def _rot_z(angle: float) -> F64:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _unit_perpendicular(v: F64, rng: np.random.Generator) -> F64:
    """A unit vector perpendicular to the unit vector ``v``, at a random azimuth about it."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(v[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(v, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(v, e1)
    phi = float(rng.uniform(0.0, 2.0 * math.pi))
    out: F64 = math.cos(phi) * e1 + math.sin(phi) * e2
    return out


def _circle_px(camera: CameraModel, R_wc: F64, p_wc: F64, center_w: F64, R_wl: F64, radius: float) -> F64:
    angles = np.linspace(0.0, 2.0 * math.pi, 48, endpoint=False)
    local = radius * np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1)
    pts_w = center_w + local @ R_wl.T
    return project_points(camera, (pts_w - p_wc) @ R_wc)


def _scene(camera: CameraModel, rho: F64, rng: np.random.Generator, pixel: tuple[float, float]) -> _Scene:
    """A robot and payload pose that puts the tag's centre at ``pixel`` at a random range and
    tilt."""
    yaw = float(rng.uniform(0.0, 2.0 * math.pi))
    robot_R = _rot_z(yaw)
    robot_position = np.array([rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0), rng.uniform(1.6, 2.4)])
    R_wc, p_wc = camera_pose_in_world(camera, robot_position, robot_R)
    bearing_c = bearings(camera, np.array([pixel]))[0]
    range_m = float(rng.uniform(*RANGE_M))
    tilt = math.radians(float(rng.uniform(0.0, MAX_TILT_DEG)))
    tag_w = p_wc + range_m * (R_wc @ bearing_c)
    sight = (p_wc - tag_w) / range_m  # from the tag to the camera
    normal = math.cos(tilt) * sight + math.sin(tilt) * _unit_perpendicular(sight, rng)
    x_axis = _unit_perpendicular(normal, rng)
    payload_R = np.stack([x_axis, np.cross(normal, x_axis), normal], axis=1)
    payload_position = tag_w - payload_R @ rho
    off_axis = math.degrees(math.acos(max(-1.0, min(1.0, float(bearing_c[2])))))
    return _Scene(
        robot_position=robot_position,
        robot_R=robot_R,
        payload_position=payload_position,
        payload_R=payload_R,
        range_m=range_m,
        tilt_deg=math.degrees(tilt),
        off_axis_deg=off_axis,
        outline_px=_circle_px(camera, R_wc, p_wc, tag_w, payload_R, 0.5 * MARGIN_DIAMETER),
        ring_px=_circle_px(camera, R_wc, p_wc, tag_w, payload_R, 0.5 * RING_OUTER_DIAMETER),
    )


def _inside(camera: CameraModel, px: F64, margin: float) -> npt.NDArray[np.bool_]:
    ok: npt.NDArray[np.bool_] = (
        np.isfinite(px).all(axis=1)
        & (px[:, 0] >= margin) & (px[:, 0] <= camera.width - 1 - margin)
        & (px[:, 1] >= margin) & (px[:, 1] <= camera.height - 1 - margin)
    )
    return ok


@dataclass(frozen=True)
class _Optics:
    blur_sigma: float
    motion: tuple[float, float]
    noise_sigma: float
    gain: float
    gradient: tuple[float, float]


def _optics(rng: np.random.Generator) -> _Optics:
    length = float(rng.uniform(0.0, 3.0))
    direction = float(rng.uniform(0.0, 2.0 * math.pi))
    return _Optics(
        blur_sigma=float(rng.uniform(0.0, 1.2)),
        motion=(length * math.cos(direction), length * math.sin(direction)),
        noise_sigma=float(rng.uniform(0.0, 4.0)),
        gain=float(rng.uniform(0.6, 1.4)),
        gradient=(float(rng.uniform(-0.3, 0.3)), float(rng.uniform(-0.3, 0.3))),
    )


class TestSet:
    """Generator of the test images for one scenario's camera and tag."""

    def __init__(self, scenario: str = "circle", robot: int = 0) -> None:
        config = cablelift.load_config(scenario)
        self.camera = CameraModel.from_config(config, robot)
        self.rho = np.asarray(config.get(f"team.robots[{robot}].attach_point"), dtype=np.float64)

    def _render(self, scene: _Scene, optics: _Optics, rng: np.random.Generator, *, tag: bool = True,
                sensor: bool = True) -> tuple[Gray, F64]:
        """The scene's image and the tags' true centres; without ``sensor`` no blur, motion or
        noise (added by the caller after drawing)."""
        out = render_camera_image(
            self.camera, scene.robot_position, scene.robot_R, scene.payload_position, scene.payload_R,
            self.rho[None, :] if tag else np.zeros((0, 3)),
            supersample=SUPERSAMPLE,
            blur_sigma=optics.blur_sigma if sensor else 0.0,
            motion=optics.motion if sensor else None,
            gain=optics.gain,
            gradient=optics.gradient,
            noise_sigma=optics.noise_sigma if sensor else 0.0,
            rng=rng,
        )
        return out.image, out.centers

    def _visible_scene(self, rng: np.random.Generator) -> _Scene:
        """A scene whose tag's white margin lies fully inside the image (2 px from the border)."""
        while True:
            pixel = (float(rng.uniform(0.0, self.camera.width)), float(rng.uniform(0.0, self.camera.height)))
            scene = self._scene(rng, pixel)
            if scene is not None and bool(_inside(self.camera, scene.outline_px, 2.0).all()):
                return scene

    def _scene(self, rng: np.random.Generator, pixel: tuple[float, float]) -> _Scene | None:
        scene = _scene(self.camera, self.rho, rng, pixel)
        if not np.isfinite(scene.outline_px).all():
            return None
        return scene

    def _border_cut_scene(self, rng: np.random.Generator) -> _Scene:
        """A scene whose tag's centre is in the image and its ring's outer edge partly outside."""
        w, h = self.camera.width, self.camera.height
        while True:
            # The ring's radius in px is about f × r / range; put the centre within it of an edge.
            reach = float(rng.uniform(0.1, 0.85)) * self.camera.fx * 0.5 * RING_OUTER_DIAMETER / RANGE_M[1]
            edge = int(rng.integers(4))
            along = float(rng.uniform(0.1, 0.9))
            pixel = [(reach, along * h), (w - 1 - reach, along * h), (along * w, reach), (along * w, h - 1 - reach)][edge]
            scene = self._scene(rng, pixel)
            if scene is None:
                continue
            ring_in = _inside(self.camera, scene.ring_px, 0.0)
            if not bool(ring_in.all()) and bool(ring_in.any()):
                return scene

    def samples(self, images: int, distractors: int, seed: int,
                occluded_fraction: float = OCCLUDED_FRACTION) -> Iterator[Sample]:
        """``images`` tag images (about ``occluded_fraction`` of them occluded), then
        ``distractors`` distractor images cycling through :data:`DISTRACTOR_KINDS`."""
        rng = np.random.default_rng(seed)
        for _ in range(images):
            scene = self._visible_scene(rng)
            optics = _optics(rng)
            image, centers = self._render(scene, optics, rng)
            kind = "tag"
            if rng.uniform() < occluded_fraction:
                kind = "occluded"
                image = _occlude(image, scene, rng)
            c = centers[0]
            yield Sample(kind, image, (float(c[0]), float(c[1])), scene.range_m, scene.tilt_deg, scene.off_axis_deg)
        for i in range(distractors):
            kind = DISTRACTOR_KINDS[i % len(DISTRACTOR_KINDS)]
            optics = _optics(rng)
            if kind == "border_cut":
                scene = self._border_cut_scene(rng)
                image, _ = self._render(scene, optics, rng)
            else:
                scene = self._visible_scene(rng)
                if kind == "no_tag":
                    image, _ = self._render(scene, optics, rng, tag=False)
                else:
                    base, _ = self._render(scene, optics, rng, tag=False, sensor=False)
                    ratio = {"disc": 0.0, "ring_0.25": 0.25, "ring_0.8": 0.8}[kind]
                    image = _sensor(_draw_ring(base, ratio, optics.gain, rng), optics, rng)
            yield Sample(kind, image, None, scene.range_m, scene.tilt_deg, scene.off_axis_deg)


def _occlude(image: Gray, scene: _Scene, rng: np.random.Generator) -> Gray:
    """The image with a dark bar or blob over part of the tag's margin and ring."""
    out = image.copy()
    ring = scene.ring_px
    center = ring.mean(axis=0)
    radius = float(np.mean(np.hypot(*(ring - center).T)))  # the ring's mean radius, px
    phi = float(rng.uniform(0.0, 2.0 * math.pi))
    direction = np.array([math.cos(phi), math.sin(phi)])
    shade = int(rng.uniform(10.0, 70.0))
    s = 16.0  # sub-pixel precision of the drawing (shift 4)
    if rng.uniform() < 0.5:
        start = center + 1.8 * radius * direction
        end = center + float(rng.uniform(0.3, 1.0)) * radius * direction
        thickness = max(2, int(round(float(rng.uniform(0.3, 1.0)) * radius)))
        cv2.line(out, tuple(int(v) for v in np.round(start * s)), tuple(int(v) for v in np.round(end * s)),
                 shade, thickness, cv2.LINE_AA, 4)
    else:
        blob = center + float(rng.uniform(0.9, 1.3)) * radius * direction
        size = float(rng.uniform(0.3, 0.7)) * radius
        cv2.circle(out, tuple(int(v) for v in np.round(blob * s)), int(round(size * s)), shade, -1, cv2.LINE_AA, 4)
    return out


def _draw_ring(base: Gray, ratio: float, gain: float, rng: np.random.Generator) -> Gray:
    """``base`` with a roundel-like distractor: a dark ring of inner/outer diameter ``ratio``
    (0 for a filled disc) on a white margin, as a tilted ellipse at a random place."""
    out = base.copy()
    h, w = out.shape
    outer = float(rng.uniform(15.0, 60.0))
    aspect = float(rng.uniform(math.cos(math.radians(MAX_TILT_DEG)), 1.0))
    angle = float(rng.uniform(0.0, 180.0))
    margin = MARGIN_DIAMETER / RING_OUTER_DIAMETER
    reach = 0.5 * outer * margin + 4.0
    cu, cv = float(rng.uniform(reach, w - reach)), float(rng.uniform(reach, h - reach))
    s = 16.0
    c = (int(round(cu * s)), int(round(cv * s)))
    white, black = min(255, int(235 * gain)), int(20 * gain)

    def ellipse(diameter: float, shade: int) -> None:
        axes = (int(round(0.5 * diameter * s)), int(round(0.5 * diameter * aspect * s)))
        cv2.ellipse(out, c, axes, angle, 0.0, 360.0, shade, -1, cv2.LINE_AA, 4)

    ellipse(outer * margin, white)
    ellipse(outer, black)
    if ratio > 0.0:
        ellipse(outer * ratio, white)
    return out


def _sensor(image: Gray, optics: _Optics, rng: np.random.Generator) -> Gray:
    """Defocus and noise of ``optics`` on a drawn image."""
    img = image.astype(np.float32)
    if optics.blur_sigma > 0.0:
        img = np.asarray(cv2.GaussianBlur(img, (0, 0), optics.blur_sigma), dtype=np.float32)
    img += optics.noise_sigma * rng.standard_normal(img.shape, dtype=np.float32)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


@dataclass
class Result:
    """The detector's figures on a test set. Errors are px, per detection of a fully visible
    tag; ``plain`` with ``correct_perspective=False``, ``corrected`` with True."""

    visible: int = 0
    detected: int = 0
    wrong_plain: int = 0  # detections of a visible tag farther than WRONG_PX from its centre
    wrong_corrected: int = 0
    errors_plain: list[float] = field(default_factory=list)
    errors_corrected: list[float] = field(default_factory=list)
    ranges: list[float] = field(default_factory=list)
    tilts: list[float] = field(default_factory=list)
    off_axis: list[float] = field(default_factory=list)
    occluded: int = 0
    occluded_errors: list[float] = field(default_factory=list)
    distractors: dict[str, int] = field(default_factory=dict)
    false_detections: dict[str, int] = field(default_factory=dict)
    false_sizes_px: list[float] = field(default_factory=list)  # outer diameters of false detections
    times_s: list[float] = field(default_factory=list)  # full frame, every image
    kinds: list[str] = field(default_factory=list)  # the kind of each image of times_s
    times_tag_s: list[float] = field(default_factory=list)  # full frame, images of visible tags
    times_window_s: list[float] = field(default_factory=list)  # tracking window, visible tags

    @property
    def detection_rate(self) -> float:
        return self.detected / self.visible if self.visible else float("nan")

    @property
    def false_total(self) -> int:
        return sum(self.false_detections.values())


def _time(call: Callable[[], object], repeats: int = 3) -> float:
    """Median wall time of ``repeats`` calls, s: the image is in the cache after the first,
    as a frame just captured is, and a one-off hiccup of the machine does not count."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        call()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def evaluate(samples: Iterator[Sample], min_outer_px: float = 12.0) -> Result:
    """Runs the detector (full frame, no prediction) on every sample. ``min_outer_px``: the
    smallest ring the detector accepts; 12 px is three quarters of the camera's smallest tag
    (about 15.6 px at 1.2 m), small enough for every real tag and too large for the specks of
    floor texture that pass every other test at 8–11 px."""
    plain = RoundelDetector(
        RING_OUTER_DIAMETER, RING_INNER_DIAMETER, correct_perspective=False, min_outer_px=min_outer_px
    )
    corrected = RoundelDetector(
        RING_OUTER_DIAMETER, RING_INNER_DIAMETER, correct_perspective=True, min_outer_px=min_outer_px
    )
    tracked = RoundelDetector(
        RING_OUTER_DIAMETER, RING_INNER_DIAMETER, correct_perspective=True, min_outer_px=min_outer_px
    )
    res = Result()
    for s in samples:
        det = plain.detect(s.image)
        res.times_s.append(_time(lambda: plain.detect(s.image)))
        res.kinds.append(s.kind)
        if s.kind in ("tag", "occluded"):
            assert s.center is not None
            if s.kind == "occluded":
                res.occluded += 1
                det_c = corrected.detect(s.image)
                if det_c is not None:
                    # With the perspective correction, as the flights use the detector.
                    res.occluded_errors.append(math.dist(det_c.center, s.center))
                continue
            res.visible += 1
            res.times_tag_s.append(res.times_s[-1])
            det_c = corrected.detect(s.image)
            if det is None or det_c is None:
                continue
            # Tracking: the window predicted 3 px away from the true centre, sized by the last
            # detection, as a flight predicts it from the previous frame.
            guess = (s.center[0] + 2.1, s.center[1] - 2.1)
            size = 2.0 * det.outer_axes[0]
            res.times_window_s.append(_time(lambda: tracked.detect(s.image, guess, predicted_size=size)))
            res.detected += 1
            e = math.dist(det.center, s.center)
            e_c = math.dist(det_c.center, s.center)
            res.wrong_plain += int(e > WRONG_PX)
            res.wrong_corrected += int(e_c > WRONG_PX)
            res.errors_plain.append(e)
            res.errors_corrected.append(e_c)
            res.ranges.append(s.range_m)
            res.tilts.append(s.tilt_deg)
            res.off_axis.append(s.off_axis_deg)
        else:
            res.distractors[s.kind] = res.distractors.get(s.kind, 0) + 1
            found = det if det is not None else corrected.detect(s.image)
            res.false_detections[s.kind] = res.false_detections.get(s.kind, 0) + int(found is not None)
            if found is not None:
                res.false_sizes_px.append(2.0 * found.outer_axes[0])
    return res


def rms(values: list[float] | npt.NDArray[np.float64]) -> float:
    v = np.asarray(values, dtype=np.float64)
    return float(np.sqrt(np.mean(v * v))) if v.size else float("nan")


def report(res: Result) -> str:
    lines: list[str] = []
    lines.append(
        f"fully visible tags: {res.visible}, detected {res.detected} "
        f"({100.0 * res.detection_rate:.2f} %, target >= 99.5 %); "
        f"detections more than {WRONG_PX:g} px off: {res.wrong_plain} plain, {res.wrong_corrected} corrected"
    )
    for name, errs in (("correct_perspective=False", res.errors_plain), ("correct_perspective=True ", res.errors_corrected)):
        e = np.asarray(errs)
        p99 = float(np.percentile(e, 99)) if e.size else float("nan")
        mx = float(e.max()) if e.size else float("nan")
        lines.append(f"centre error, {name}: RMS {rms(e):.3f} px (target <= 0.15), p99 {p99:.3f} px, max {mx:.3f} px")
    r, t = np.asarray(res.ranges), np.asarray(res.tilts)
    ep, ec = np.asarray(res.errors_plain), np.asarray(res.errors_corrected)
    lines.append("centre error RMS by range and tilt, px: plain / corrected (n)")
    head = "  range \\ tilt   " + "".join(f"{TILT_BINS[j]:>5.1f}-{TILT_BINS[j + 1]:<4.1f}°         " for j in range(3))
    lines.append(head.rstrip())
    for i in range(3):
        cells = []
        for j in range(3):
            m = (r >= RANGE_BINS[i]) & (r < RANGE_BINS[i + 1] + 1e-9) & (t >= TILT_BINS[j]) & (t < TILT_BINS[j + 1] + 1e-9)
            cells.append(f"{rms(ep[m]):.3f} / {rms(ec[m]):.3f} ({int(m.sum()):3d})")
        lines.append(f"  {RANGE_BINS[i]:.1f}-{RANGE_BINS[i + 1]:.1f} m     " + "   ".join(cells))
    a = np.asarray(res.off_axis)
    cells = []
    for lo, hi in ((0.0, 30.0), (30.0, 50.0), (50.0, 90.0)):
        m = (a >= lo) & (a < hi)
        cells.append(f"{lo:.0f}-{hi:.0f}°: {rms(ep[m]):.3f} / {rms(ec[m]):.3f} ({int(m.sum())})")
    lines.append("  by angle off the optical axis (fisheye): " + ", ".join(cells))
    kinds = ", ".join(f"{k} {res.false_detections.get(k, 0)}/{n}" for k, n in res.distractors.items())
    sizes = ", ".join(f"{d:.1f}" for d in res.false_sizes_px)
    lines.append(f"false detections on distractors: {res.false_total}/{sum(res.distractors.values())} (target 0): {kinds}"
                 + (f"; their outer diameters, px: {sizes}" if sizes else ""))
    oe = np.asarray(res.occluded_errors)
    if oe.size:
        occ = (f"detected {oe.size}/{res.occluded}, error median {float(np.median(oe)):.3f} px, "
               f"max {float(oe.max()):.3f} px, {int((oe > WRONG_PX).sum())} more than {WRONG_PX:g} px off")
    else:
        occ = f"detected 0/{res.occluded}"
    lines.append(f"occluded tags (not counted above; corrected centres): {occ}")
    def median_ms(t: list[float]) -> str:
        return f"{1e3 * float(np.median(t)):.3f}" if t else "nan"

    no_find = [t for t, k in zip(res.times_s, res.kinds, strict=True) if k not in ("tag",)]
    lines.append(
        f"detector time, 640x480, median: full frame {median_ms(res.times_s)} ms over every image "
        f"(target <= 1 ms); {median_ms(res.times_tag_s)} ms on images of a visible tag, "
        f"{median_ms(no_find)} ms on the others (occluded tags and distractors, searched to the end); "
        f"tracking window {median_ms(res.times_window_s)} ms (target <= 0.2 ms)"
    )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    parser.add_argument("--images", type=int, default=1000, help="tag images (10 %% of them occluded)")
    parser.add_argument("--distractors", type=int, default=None, help="distractor images (default images / 5)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--min-outer-px", type=float, default=12.0,
                        help="smallest ring the detector accepts, px (default 12)")
    args = parser.parse_args()
    cv2.setNumThreads(1)  # the detector's figures are for one core
    distractors = args.distractors if args.distractors is not None else max(len(DISTRACTOR_KINDS), args.images // 5)
    t0 = time.perf_counter()
    res = evaluate(TestSet().samples(args.images, distractors, args.seed), args.min_outer_px)
    print(f"test set: circle scenario, robot 0's camera, {args.images} tag images + {distractors} distractors, "
          f"seed {args.seed} ({time.perf_counter() - t0:.0f} s)")
    print(report(res))


if __name__ == "__main__":
    main()
