"""RoundelDetector on synthetic images with exactly known ellipse centres.

Tags are rendered analytically: every pixel is the mean of an 8×8 grid of sub-samples, each
inside or outside the exact ellipses (the same as drawing at 8× and shrinking with
INTER_AREA), then blurred and given Gaussian noise. The true centre of such a tag is the
common centre of its ellipses.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import numpy.typing as npt
import pytest

from cablelift.vision.detector import Detection, RoundelDetector

import cv2

RATIO = 0.035 / 0.068
H, W = 480, 640
SUPER = 8


def _rho2(
    u: npt.NDArray[np.float64], v: npt.NDArray[np.float64], a: float, b: float, angle: float
) -> npt.NDArray[np.float64]:
    c, s = math.cos(angle), math.sin(angle)
    x = c * u + s * v
    y = -s * u + c * v
    out: npt.NDArray[np.float64] = (x / a) ** 2 + (y / b) ** 2
    return out


def render(
    center: tuple[float, float],
    outer: float,
    *,
    aspect: float = 1.0,
    angle: float = 0.0,
    ratio: float = RATIO,
    black: float = 40.0,
    white: float = 210.0,
    background: float | None = None,
    margin: float = 1.6,
    blur: float = 0.7,
    noise: float = 2.0,
    filled: bool = False,
    rng: np.random.Generator | None = None,
    shape: tuple[int, int] = (H, W),
) -> npt.NDArray[np.uint8]:
    """A roundel of outer diameter `outer` px (major axis) centred exactly at `center` (u, v)."""
    rng = rng if rng is not None else np.random.default_rng(0)
    bg = white if background is None else background
    img = np.full(shape, bg, dtype=np.float64)
    a, b = 0.5 * outer, 0.5 * outer * aspect
    cu, cv = center
    reach = a * margin + 3.0
    x0, x1 = max(0, int(cu - reach)), min(shape[1], int(cu + reach) + 2)
    y0, y1 = max(0, int(cv - reach)), min(shape[0], int(cv + reach) + 2)
    # Sub-sample k of pixel j sits at j - 0.5 + (k + 0.5) / SUPER (pixel centres at integers).
    sub = (np.arange(SUPER) + 0.5) / SUPER - 0.5
    us = (np.arange(x0, x1)[:, None] + sub[None, :]).ravel() - cu
    vs = (np.arange(y0, y1)[:, None] + sub[None, :]).ravel() - cv
    r2 = _rho2(us[None, :], vs[:, None], a, b, angle)
    hi = np.full(r2.shape, bg)
    hi[r2 <= margin**2] = white
    ring = r2 <= 1.0 if filled else (r2 <= 1.0) & (r2 > ratio**2)
    hi[ring] = black
    patch = hi.reshape(y1 - y0, SUPER, x1 - x0, SUPER).mean(axis=(1, 3))
    img[y0:y1, x0:x1] = patch
    if blur > 0:
        img = np.asarray(cv2.GaussianBlur(img, (0, 0), blur), dtype=np.float64)
    img += rng.normal(0.0, noise, img.shape)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def random_tag(rng: np.random.Generator) -> tuple[npt.NDArray[np.uint8], tuple[float, float]]:
    outer = float(rng.uniform(15.0, 60.0))
    aspect = float(rng.uniform(math.cos(math.radians(40.0)), 1.0))
    reach = 0.5 * outer * 1.6 + 4
    center = (float(rng.uniform(reach, W - reach)), float(rng.uniform(reach, H - reach)))
    black = float(rng.uniform(10, 70))
    white = float(rng.uniform(160, 240))
    background = white if rng.random() < 0.5 else float(rng.uniform(80, white))
    img = render(
        center,
        outer,
        aspect=aspect,
        angle=float(rng.uniform(0, math.pi)),
        black=black,
        white=white,
        background=background,
        blur=float(rng.uniform(0.4, 1.0)),
        noise=float(rng.uniform(0.5, 3.0)),
        rng=rng,
    )
    return img, center


@pytest.fixture(scope="module")
def tags() -> list[tuple[npt.NDArray[np.uint8], tuple[float, float]]]:
    rng = np.random.default_rng(20240607)
    return [random_tag(rng) for _ in range(300)]


def test_detection_rate_and_centre_accuracy(
    tags: list[tuple[npt.NDArray[np.uint8], tuple[float, float]]],
) -> None:
    det = RoundelDetector()
    errors = []
    misses = 0
    for img, center in tags:
        d = det.detect(img)
        if d is None:
            misses += 1
            continue
        assert isinstance(d, Detection)
        assert 0.0 < d.quality <= 1.0
        errors.append(math.hypot(d.center[0] - center[0], d.center[1] - center[1]))
    rate = 1.0 - misses / len(tags)
    rms = math.sqrt(float(np.mean(np.square(errors))))
    assert rate >= 0.99, f"detection rate {rate:.3f}"
    assert rms <= 0.15, f"centre RMS error {rms:.3f} px (max {max(errors):.3f})"


def test_axes_match_the_rendered_ellipses() -> None:
    img = render((300.3, 200.7), 40.0, aspect=0.8, angle=0.6)
    d = RoundelDetector().detect(img)
    assert d is not None
    assert d.outer_axes[0] == pytest.approx(20.0, abs=1.0)
    assert d.outer_axes[1] == pytest.approx(16.0, abs=1.0)
    assert d.inner_axes[0] == pytest.approx(20.0 * RATIO, abs=1.0)
    assert d.inner_axes[1] == pytest.approx(16.0 * RATIO, abs=1.0)


def test_perspective_correction_leaves_concentric_tags_alone() -> None:
    img = render((321.25, 240.6), 45.0, aspect=0.85, angle=1.0, noise=1.0)
    plain = RoundelDetector(correct_perspective=False).detect(img)
    corrected = RoundelDetector(correct_perspective=True).detect(img)
    assert plain is not None and corrected is not None
    assert math.dist(plain.center, corrected.center) < 0.1
    assert math.dist(corrected.center, (321.25, 240.6)) < 0.15


def _perspective_tag(tilt_deg: float, distance: float, f: float = 275.0) -> tuple[
    npt.NDArray[np.uint8], tuple[float, float]
]:
    """A tag on a plane tilted about the x axis, seen by a pinhole camera at `distance`: drawn by
    warping a fronto-parallel rendering with the plane's homography; returns the image and the
    projection of the tag's true centre."""
    scale = 8.0  # px per mm on the flat rendering
    size = 200
    flat = render((size / 2 - 0.5, size / 2 - 0.5), 68.0 * scale / 4, noise=0.0, blur=0.0,
                  shape=(size, size))
    # Flat pixel (x, y) -> plane point in metres, centre of the tag at the origin.
    m_per_px = 0.068 / (68.0 * scale / 4)
    t = math.radians(tilt_deg)
    rot = np.array([[1, 0, 0], [0, math.cos(t), -math.sin(t)], [0, math.sin(t), math.cos(t)]])
    centre = np.array([0.0, 0.0, distance])
    k = np.array([[f, 0, 320.0], [0, f, 240.0], [0, 0, 1]])
    to_plane = np.array([[m_per_px, 0, -(size / 2 - 0.5) * m_per_px],
                         [0, m_per_px, -(size / 2 - 0.5) * m_per_px], [0, 0, 1]])
    plane_to_cam = np.column_stack([rot[:, 0], rot[:, 1], centre])
    hom = k @ plane_to_cam @ to_plane
    img = cv2.warpPerspective(flat, hom, (W, H), flags=cv2.INTER_AREA,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=210)
    img = cv2.GaussianBlur(img, (0, 0), 0.5)
    p = k @ centre
    return np.asarray(img, dtype=np.uint8), (float(p[0] / p[2]), float(p[1] / p[2]))


def test_perspective_correction_moves_towards_the_true_centre() -> None:
    img, true_centre = _perspective_tag(40.0, 0.3)
    plain = RoundelDetector(correct_perspective=False).detect(img)
    corrected = RoundelDetector(correct_perspective=True).detect(img)
    assert plain is not None and corrected is not None
    assert math.dist(corrected.center, true_centre) < 0.5 * math.dist(plain.center, true_centre)


def test_tracking_window_finds_the_same_centre() -> None:
    img = render((412.4, 133.8), 37.0, aspect=0.9, angle=0.3)
    det = RoundelDetector()
    full = det.detect(img)
    assert full is not None
    guess = (full.center[0] + 6.0, full.center[1] - 4.0)
    tracked = det.detect(img, guess)
    assert tracked is not None
    assert math.dist(full.center, tracked.center) < 0.05


def test_tracking_without_known_size_uses_a_fixed_window() -> None:
    img = render((100.2, 380.9), 30.0)
    d = RoundelDetector().detect(img, (102.0, 378.0))
    assert d is not None
    assert math.dist(d.center, (100.2, 380.9)) < 0.15


def test_tracking_falls_back_to_the_full_frame() -> None:
    img = render((500.0, 100.0), 30.0)
    d = RoundelDetector().detect(img, (100.0, 400.0), predicted_size=30.0)
    assert d is not None
    assert math.dist(d.center, (500.0, 100.0)) < 0.15


@pytest.mark.parametrize(
    "kwargs",
    [
        pytest.param({"filled": True}, id="dark filled disc"),
        pytest.param({"ratio": 0.25}, id="inner ratio 0.25"),
        pytest.param({"ratio": 0.8}, id="inner ratio 0.8"),
    ],
)
@pytest.mark.parametrize("outer", [20.0, 45.0])
def test_distractors_are_not_detected(kwargs: dict[str, object], outer: float) -> None:
    img = render((320.0, 240.0), outer, aspect=0.9, **kwargs)  # type: ignore[arg-type]
    assert RoundelDetector().detect(img) is None
    assert RoundelDetector().detect(img, (320.0, 240.0)) is None


def test_occluded_tags_are_missed_or_found_near_their_centre() -> None:
    """Dark and grey blobs of several sizes over the ring's edges, all round a small and a
    large tag. The edge-deviation test rejects the tags whose
    blob moves the centre; without them the detector accepts more of them, further off."""
    center = (311.3, 207.6)
    strict = RoundelDetector()
    loose = RoundelDetector(max_edge_deviation=100.0)
    errors: dict[str, list[float]] = {"strict": [], "loose": []}
    for outer in (24.0, 50.0):
        clean = render(center, outer, aspect=0.85, angle=0.4, black=30.0, white=220.0)
        for pos, size, shade, k in itertools.product((0.45, 0.5, 0.55), (0.06, 0.1, 0.14), (30, 90), range(8)):
            phi = 2.0 * math.pi * k / 8 + 0.2
            img = clean.copy()
            at = (center[0] + pos * outer * math.cos(phi), center[1] + pos * outer * math.sin(phi))
            cv2.circle(img, (round(16 * at[0]), round(16 * at[1])), round(16 * size * outer), shade, -1, cv2.LINE_AA, 4)
            for name, det in (("strict", strict), ("loose", loose)):
                d = det.detect(img)
                if d is not None:
                    errors[name].append(math.dist(d.center, center))
    # 37 of 384 found, at most 0.27 px off; the loose detector finds 167, up to 0.47 px off.
    assert max(errors["strict"]) <= 0.3, max(errors["strict"])
    assert len(errors["loose"]) > 2 * len(errors["strict"])
    assert max(errors["loose"]) > 1.5 * max(errors["strict"])


def test_a_notch_in_the_inner_disc_rejects_the_tag() -> None:
    center = (200.4, 300.2)
    img = render(center, 44.0, black=30.0, white=220.0)
    r_inner = 0.5 * 44.0 * RATIO
    # A dark spot on the inner disc's edge, inside the ring: the margin is untouched.
    at = (center[0] + r_inner * 0.9, center[1])
    cv2.circle(img, (round(16 * at[0]), round(16 * at[1])), round(16 * 0.3 * r_inner), 30, -1, cv2.LINE_AA, 4)
    assert RoundelDetector(correct_perspective=True).detect(img) is None
    # Without the edge test, the perspective correction, which leans on the inner disc, would
    # put the centre a pixel off.
    loose = RoundelDetector(correct_perspective=True, max_edge_deviation=100.0).detect(img)
    assert loose is not None and math.dist(loose.center, center) > 0.8


def test_square_ring_is_not_detected() -> None:
    img = np.full((H, W), 210, dtype=np.uint8)
    cv2.rectangle(img, (300, 200), (340, 240), 40, -1)
    cv2.rectangle(img, (310, 210), (330, 230), 210, -1)
    img = np.asarray(cv2.GaussianBlur(img, (0, 0), 0.7), dtype=np.uint8)
    assert RoundelDetector().detect(img) is None


@pytest.mark.parametrize("center", [(10.0, 240.0), (320.0, 472.0), (636.0, 3.0)])
def test_tag_cut_by_the_border_is_not_detected(center: tuple[float, float]) -> None:
    img = render(center, 40.0)
    assert RoundelDetector().detect(img) is None
    assert RoundelDetector().detect(img, center, predicted_size=40.0) is None


def test_random_noise_gives_no_detection() -> None:
    rng = np.random.default_rng(5)
    det = RoundelDetector()
    for _ in range(5):
        img = rng.integers(0, 256, (H, W), dtype=np.uint8)
        assert det.detect(img) is None
        smooth = cv2.GaussianBlur(img, (0, 0), 2.0)
        smooth = cv2.normalize(smooth, None, 0, 255, cv2.NORM_MINMAX)
        assert det.detect(smooth) is None


@pytest.mark.parametrize("value", [0, 1, 128, 254, 255])
def test_constant_images_give_no_detection(value: int) -> None:
    img = np.full((H, W), value, dtype=np.uint8)
    det = RoundelDetector()
    assert det.detect(img) is None
    assert det.detect(img, (320.0, 240.0)) is None


def test_tiny_images_give_no_detection() -> None:
    det = RoundelDetector()
    for shape in [(1, 1), (3, 7), (20, 20)]:
        img = np.full(shape, 200, dtype=np.uint8)
        assert det.detect(img) is None
        assert det.detect(img, (0.0, 0.0)) is None


def test_non_contiguous_view_is_accepted() -> None:
    img = render((200.0, 150.0), 30.0)
    wide = np.zeros((H, 2 * W), dtype=np.uint8)
    wide[:, ::2] = img
    d = RoundelDetector().detect(wide[:, ::2])
    assert d is not None
    assert math.dist(d.center, (200.0, 150.0)) < 0.15


@pytest.mark.parametrize(
    ("image", "message"),
    [
        pytest.param(np.zeros((48, 64), dtype=np.float32), "uint8", id="float"),
        pytest.param(np.full((48, 64), np.nan), "NaN", id="nan"),
        pytest.param(np.zeros((48, 64, 3), dtype=np.uint8), "2-D", id="colour"),
        pytest.param(np.zeros((64,), dtype=np.uint8), "2-D", id="1-D"),
        pytest.param(np.zeros((0, 64), dtype=np.uint8), "empty", id="empty"),
        pytest.param(np.zeros((48, 64), dtype=np.uint16), "uint8", id="uint16"),
        pytest.param(np.zeros((48, 64), dtype=bool), "uint8", id="bool"),
        pytest.param([[0, 1], [2, 3]], "numpy array", id="list"),
    ],
)
def test_bad_images_raise_value_error(image: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        RoundelDetector().detect(image)  # type: ignore[arg-type]


def test_bad_prediction_and_parameters_raise_value_error() -> None:
    img = np.full((48, 64), 200, dtype=np.uint8)
    with pytest.raises(ValueError, match="finite"):
        RoundelDetector().detect(img, (math.nan, 3.0))
    with pytest.raises(ValueError, match="pair"):
        RoundelDetector().detect(img, (1.0,))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="predicted_size"):
        RoundelDetector().detect(img, (1.0, 2.0), predicted_size=-1.0)
    with pytest.raises(ValueError, match="inner_diameter"):
        RoundelDetector(0.03, 0.05)
    with pytest.raises(ValueError, match="min_outer_px"):
        RoundelDetector(min_outer_px=300.0)
    with pytest.raises(ValueError, match="window"):
        RoundelDetector(window=1.0)
    with pytest.raises(ValueError, match="dark_ratio"):
        RoundelDetector(dark_ratio=1.0)
    with pytest.raises(ValueError, match="max_edge_deviation"):
        RoundelDetector(max_edge_deviation=0.0)

