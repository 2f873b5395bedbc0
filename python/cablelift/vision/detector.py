"""Roundel (WhyCon-style) tag detector: a black ring with a white inner disc on a white margin.

Pipeline, all on OpenCV primitives and whole-array NumPy operations:

1. Segmentation. A pixel is dark when it is darker than ``dark_ratio`` times the brightest
   pixel within reach of it (``cv2.dilate`` with a square wide enough to reach from the middle
   of the thickest ring allowed by ``max_outer_px`` to its white disc or margin) and darker than
   it by ``2 * min_contrast`` grey levels, both on a 3 x 3 box-filtered image. The test is a
   ratio, so it does not depend on gain or a smooth illumination gradient, and it passes over
   floors and textures of moderate contrast, which a threshold on the local mean cuts into
   thousands of specks. The full frame is first searched at half resolution
   (``cv2.pyrDown``; rings over 96 px at quarter resolution); each ring found there is
   confirmed at full resolution in a window around it, and only when none is the
   full-resolution frame is searched, for the small rings that the pyramid's smoothing can
   close up. A search window around a
   predicted position is thresholded with Otsu's method, the window being local enough for one
   global threshold.
2. Candidates. ``cv2.findContours(RETR_CCOMP)`` gives the dark regions and their holes. A ring is
   a dark region with exactly one hole of significant area (specks of noise are ignored) that
   does not touch the border of the searched region.
3. Geometry tests on the ellipses with the same area moments as the two contours
   (``cv2.moments``; as exact as ``cv2.fitEllipse`` on these digital contours, and several
   times faster): outer size within ``[min_outer_px, max_outer_px]``, aspect ratio no lower
   than ``min_aspect``, roundness (contour area over ellipse area, and the RMS distance of the
   outer contour's points from its ellipse), concentricity of the two ellipses, and similar
   aspect ratios of the two (under perspective both projections of concentric circles have the
   same shape to first order). Occlusion: no point of either contour may lie farther than
   ``max_edge_deviation`` from its ellipse; an occluder over the margin and ring, or reaching
   into the inner disc, notches one of the edges even when it hardly changes the RMS.
4. Photometry. The white level ``W`` is the median of a margin annulus just outside the outer
   edge, the dark level ``B`` a low percentile of the ring pixels, the inner level the median of
   the core of the inner disc. Ring and disc must differ from each other and the ring from the
   margin by ``min_contrast`` grey levels.
5. Sub-pixel refinement by grey-level moments. With ``d = (W - I) / (W - B)`` the ink fraction
   of each pixel, the filled outer ellipse is ``d`` outside a mask ``H`` that reaches from the
   inner disc to the middle of the ring, and 1 inside ``H``; the filled inner ellipse is
   ``1 - d`` inside ``H``. Their zeroth and first moments give the two ellipse centres
   ``c_o``, ``c_i`` and areas ``A_o``, ``A_i`` without any dependence on the threshold; the
   area ratio ``sqrt(A_i / A_o)`` is the test against ``inner_diameter / outer_diameter``.
   Blur preserves centroids, so the refined centres are unbiased by the optics' blur as long as
   the margin is uniform.
6. Perspective. A circle of radius ``r`` on a plane seen in perspective projects to an ellipse
   whose centre is displaced from the projection of the circle's centre by ``k r**2`` to first
   order in ``r / Z`` (``k`` depends on the plane's tilt and distance, not on ``r``). With two
   concentric circles, ``c_o = c + k r_o**2`` and ``c_i = c + k r_i**2`` give
   ``c = c_o + (c_i - c_o) * r_o**2 / (r_o**2 - r_i**2)`` (with the physical radii). With
   ``correct_perspective=True`` that estimate is returned; otherwise the centre is the outer
   ellipse's centre ``c_o``. The correction amplifies the noise of ``c_i - c_o`` by
   ``r_o**2 / (r_o**2 - r_i**2)`` (1.36 for the default tag), and it assumes a pinhole image:
   on a fisheye image it is exact to first order in the tag's size, the lens being locally
   affine across a tag (0.04 px RMS on ``benchmarks/vision_set.py``'s fisheye images).

Coordinates follow OpenCV: the centre of pixel ``(row v, column u)`` is at ``(u, v)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Iterator
from typing import TYPE_CHECKING

import cv2
import numpy as np
import numpy.typing as npt

from cablelift._native import InputError

if TYPE_CHECKING:
    from cv2.typing import MatLike

__all__ = ["Detection", "RoundelDetector"]

FloatArray = npt.NDArray[np.float32]
GrayImage = npt.NDArray[np.uint8]

# Side of the search window, px, when the tag's size is not known yet.
_DEFAULT_WINDOW_PX = 80.0


@dataclass(frozen=True)
class Detection:
    """One detected roundel.

    ``center`` is ``(u, v)`` in pixels, sub-pixel; ``quality`` in ``(0, 1]`` says how well the
    blob matches a roundel (1 for a perfect match); ``outer_axes`` and ``inner_axes`` are the
    semi-axes ``(major, minor)`` in pixels of the ellipses fitted to the outer and inner edges.
    """

    center: tuple[float, float]
    quality: float
    outer_axes: tuple[float, float]
    inner_axes: tuple[float, float]


@dataclass(frozen=True)
class _Ellipse:
    cx: float
    cy: float
    a: float  # semi-axis along the direction `angle`, px
    b: float  # the other semi-axis, px
    angle: float  # radians

    @staticmethod
    def of_contour(points: MatLike) -> tuple[_Ellipse, float] | None:
        """The ellipse with the area moments (up to second order) of the polygon ``points``,
        and the polygon's roundness: its area over that ellipse's, 1 for an ellipse and less
        for any other shape (the ellipse has the least second moments for its area)."""
        m = cv2.moments(points)
        area = m["m00"]
        if area <= 0.0:
            return None
        mu20, mu02, mu11 = m["mu20"] / area, m["mu02"] / area, m["mu11"] / area
        half_tr = 0.5 * (mu20 + mu02)
        disc = math.sqrt(max(0.0, 0.25 * (mu20 - mu02) ** 2 + mu11 * mu11))
        lmin = half_tr - disc
        if lmin <= 0.0:
            return None
        a, b = 2.0 * math.sqrt(half_tr + disc), 2.0 * math.sqrt(lmin)
        angle = 0.5 * math.atan2(2.0 * mu11, mu20 - mu02)
        ell = _Ellipse(m["m10"] / area, m["m01"] / area, a, b, angle)
        return ell, min(1.0, area / ell.area)

    @property
    def major(self) -> float:
        return max(self.a, self.b)

    @property
    def minor(self) -> float:
        return min(self.a, self.b)

    @property
    def area(self) -> float:
        return math.pi * self.a * self.b

    def rho2(self, dx: FloatArray, dy: FloatArray) -> FloatArray:
        """Squared normalised radius (1 on the ellipse) at offsets ``dx`` (row), ``dy`` (column)
        from the ellipse's centre."""
        c, s = math.cos(self.angle), math.sin(self.angle)
        ia2, ib2 = 1.0 / (self.a * self.a), 1.0 / (self.b * self.b)
        qa = c * c * ia2 + s * s * ib2
        qb = 2.0 * c * s * (ia2 - ib2)
        qc = s * s * ia2 + c * c * ib2
        out: FloatArray = (qa * dx * dx + qb * dx * dy + qc * dy * dy).astype(np.float32)
        return out


class RoundelDetector:
    """Detects one roundel tag (black ring, white inner disc, white margin) in a grey image.

    Parameters
    ----------
    outer_diameter, inner_diameter:
        Physical diameters of the ring's outer edge and of the white inner disc, m. Only their
        ratio matters for detection; both are used by the perspective correction.
    min_outer_px, max_outer_px:
        Range of the outer diameter (major axis) in pixels.
    window:
        Side of the tracking search window as a multiple of the expected outer diameter.
    min_aspect:
        Lowest minor/major axis ratio accepted (cos 60° by default, for tilts well past 40°).
    ratio_tolerance:
        Relative tolerance on the measured diameter ratio against ``inner/outer``.
    min_roundness:
        Lowest ratio of the outer contour's area to that of the ellipse with the same second
        moments (1 for an ellipse, 0.955 for a square).
    max_residual:
        Largest RMS distance, px, of the outer contour's points from that ellipse, plus 2 % of
        its semi-major axis.
    max_offset:
        Largest distance between the two ellipses' centres as a fraction of the outer
        semi-major axis (plus half a pixel for quantisation).
    min_contrast:
        Least grey-level difference between ring and inner disc and between ring and margin.
    dark_ratio:
        Segmentation of a full frame: a pixel is dark below this fraction of the brightest
        pixel near it (a roundel's ring is below a third of its margin, a floor's checker
        rarely below two thirds of its light squares).
    max_edge_deviation:
        Largest distance, px, of any point of the outer or of the inner contour from its
        ellipse, plus 1 % of that ellipse's semi-major axis. An occluder that reaches the ring
        or the inner disc notches one of the two edges and fails it.
    correct_perspective:
        Return the first-order perspective-corrected centre (see the module docstring; on by
        default) instead of the outer ellipse's centre, which is off the projected centre by
        up to 1.5 px for a near, tilted tag.

    ``detect`` remembers the last detection's outer diameter to size its tracking window.
    """

    def __init__(
        self,
        outer_diameter: float = 0.068,
        inner_diameter: float = 0.035,
        *,
        min_outer_px: float = 8.0,
        max_outer_px: float = 250.0,
        window: float = 3.0,
        min_aspect: float = 0.5,
        ratio_tolerance: float = 0.2,
        min_roundness: float = 0.9,
        max_residual: float = 0.6,
        max_offset: float = 0.15,
        min_contrast: float = 20.0,
        dark_ratio: float = 0.5,
        max_edge_deviation: float = 1.0,
        correct_perspective: bool = True,
    ) -> None:
        if not (math.isfinite(outer_diameter) and math.isfinite(inner_diameter)):
            raise InputError("roundel diameters must be finite")
        if not 0.0 < inner_diameter < outer_diameter:
            raise InputError(
                f"need 0 < inner_diameter < outer_diameter, got {inner_diameter} and {outer_diameter}"
            )
        if not 5.0 <= min_outer_px < max_outer_px:
            raise InputError(
                f"need 5 <= min_outer_px < max_outer_px, got {min_outer_px} and {max_outer_px}"
            )
        if not window >= 1.5:
            raise InputError(f"window must be at least 1.5 outer diameters, got {window}")
        if not 0.0 < min_aspect <= 1.0:
            raise InputError(f"min_aspect must be in (0, 1], got {min_aspect}")
        if not 0.0 < ratio_tolerance < 1.0:
            raise InputError(f"ratio_tolerance must be in (0, 1), got {ratio_tolerance}")
        if not 0.0 < min_roundness <= 1.0:
            raise InputError(f"min_roundness must be in (0, 1], got {min_roundness}")
        if not max_residual > 0.0:
            raise InputError(f"max_residual must be positive, got {max_residual}")
        if not max_offset > 0.0:
            raise InputError(f"max_offset must be positive, got {max_offset}")
        if not min_contrast > 0.0:
            raise InputError(f"min_contrast must be positive, got {min_contrast}")
        if not 0.0 < dark_ratio < 1.0:
            raise InputError(f"dark_ratio must be in (0, 1), got {dark_ratio}")
        if not max_edge_deviation > 0.0:
            raise InputError(f"max_edge_deviation must be positive, got {max_edge_deviation}")
        self.outer_diameter = float(outer_diameter)
        self.inner_diameter = float(inner_diameter)
        self.ratio = self.inner_diameter / self.outer_diameter
        self.min_outer_px = float(min_outer_px)
        self.max_outer_px = float(max_outer_px)
        self.window = float(window)
        self.min_aspect = float(min_aspect)
        self.ratio_tolerance = float(ratio_tolerance)
        self.min_roundness = float(min_roundness)
        self.max_residual = float(max_residual)
        self.max_offset = float(max_offset)
        self.min_contrast = float(min_contrast)
        self.dark_ratio = float(dark_ratio)
        self.max_edge_deviation = float(max_edge_deviation)
        self.correct_perspective = bool(correct_perspective)
        # The full-resolution search is for the small rings the pyramid's smoothing can close
        # up (up to 48 px across; larger ones it finds): its local maximum must reach from the
        # middle of such a ring to its white, plus the blur.
        reach = 0.25 * (1.0 - self.ratio) * min(self.max_outer_px, 48.0) + 3.0
        self._kernel_full = cv2.getStructuringElement(cv2.MORPH_RECT, (2 * math.ceil(reach) + 1,) * 2)
        # The pyramid's levels: (scale, neighbourhood, smallest and largest bounding-box side
        # in the level's pixels). Half resolution takes rings up to 96 px across, quarter
        # resolution the larger ones, from 80 px.
        self._levels: list[tuple[int, MatLike, float, float]] = []
        for scale, lo_px, hi_px in ((2, self.min_outer_px, 96.0), (4, 80.0, self.max_outer_px)):
            lo_px, hi_px = max(lo_px, self.min_outer_px), min(hi_px, self.max_outer_px)
            if lo_px > hi_px:
                continue
            r = 0.25 * (1.0 - self.ratio) * hi_px / scale + 2.0
            kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (2 * math.ceil(r) + 1,) * 2)
            self._levels.append((scale, kernel, 0.8 * lo_px / scale, hi_px / scale + 2.0))
        self._floor = min(255, int(round(2.0 * self.min_contrast)))
        # Factor of the perspective correction, r_o^2 / (r_o^2 - r_i^2).
        self._persp = 1.0 / (1.0 - self.ratio * self.ratio)
        self._last_outer_px: float | None = None

    # ----------------------------------------------------------------------------------------
    def detect(
        self,
        gray: npt.NDArray[np.generic],
        predicted: tuple[float, float] | None = None,
        *,
        predicted_size: float | None = None,
    ) -> Detection | None:
        """The best roundel in ``gray`` (2-D ``uint8``), or ``None`` when none passes the tests.

        With ``predicted`` ``(u, v)``, a window of ``window`` × the expected outer diameter
        (``predicted_size``, else the last detection's, else a fixed 80 px) centred there is
        searched first, then the whole frame if nothing is found in it.
        Float images are refused (``ValueError``): convert them to ``uint8`` first, e.g.
        ``np.clip(x * 255, 0, 255).astype(np.uint8)`` for an image in [0, 1].
        """
        img = _check_image(gray)
        found: Detection | None = None
        if predicted is not None:
            pu, pv = _check_point(predicted)
            size = predicted_size if predicted_size is not None else self._last_outer_px
            if size is not None and not (math.isfinite(size) and size > 0.0):
                raise InputError(f"predicted_size must be positive and finite, got {size}")
            side = _DEFAULT_WINDOW_PX if size is None else max(self.window * size, size + 12.0)
            h, w = img.shape
            half = 0.5 * side
            x0, x1 = max(0, int(pu - half)), min(w, int(pu + half) + 1)
            y0, y1 = max(0, int(pv - half)), min(h, int(pv + half) + 1)
            if x1 - x0 >= 8 and y1 - y0 >= 8:
                roi = img[y0:y1, x0:x1]
                _, binary = cv2.threshold(roi, 0, 255, cv2.THRESH_BINARY_INV | cv2.THRESH_OTSU)
                found = self._search(img, binary, x0, y0)
        if found is None:
            found = self._search_pyramid(img)
        if found is None:
            found = self._search(img, self._segment_full(cv2.blur(img, (3, 3))), 0, 0)
        if found is not None:
            self._last_outer_px = 2.0 * found.outer_axes[0]
        return found

    # ----------------------------------------------------------------------------------------
    def _segment(self, img: MatLike, kernel: MatLike) -> MatLike:
        """The pyramid's segmentation: 255 where ``img`` is below ``dark_ratio`` of, and
        ``2 * min_contrast`` below, the brightest pixel within ``kernel``; 0 elsewhere."""
        return self._darker(img, cv2.dilate(img, kernel))

    def _darker(self, x: MatLike, bright: MatLike) -> MatLike:
        """255 where ``x`` is below ``dark_ratio`` of ``bright`` and ``2 * min_contrast``
        below it."""
        # x < ratio * bright, as x / ratio < bright (saturating at 255, never below).
        by_ratio = cv2.compare(cv2.convertScaleAbs(x, alpha=1.0 / self.dark_ratio), bright, cv2.CMP_LT)
        by_level = cv2.compare(cv2.add(x, self._floor), bright, cv2.CMP_LT)
        return cv2.bitwise_and(by_ratio, by_level)

    def _segment_full(self, img: MatLike) -> MatLike:
        """The full-resolution segmentation: 255 where ``img`` is below the midpoint of the
        darkest and the brightest pixel near it (Bernsen's local threshold), that
        neighbourhood's darkest pixel being below ``dark_ratio`` of its brightest and
        ``2 * min_contrast`` below it. Slower than :meth:`_segment` and more inclusive: a
        small ring of grey ink, blurred, has no pixel below half its white, but its middle is
        still below the midpoint."""
        kernel = self._kernel_full
        bright = cv2.dilate(img, kernel)
        darkest = cv2.erode(img, kernel)
        below_mid = cv2.compare(img, cv2.addWeighted(bright, 0.5, darkest, 0.5, 0.0), cv2.CMP_LT)
        return cv2.bitwise_and(below_mid, self._darker(darkest, bright))

    def _search_pyramid(self, img: GrayImage) -> Detection | None:
        """Rings found at half resolution, each confirmed in a full-resolution window; if none
        is, the largest rings at quarter resolution. Each level searches a fixed range of ring
        sizes with a small neighbourhood for its local maximum, which keeps it cheap."""
        h, w = img.shape
        if min(h, w) < 32:
            return None
        best: Detection | None = None
        level: MatLike = img
        for scale, kernel, lo, hi in self._levels:
            # The Gaussian pyramid: its 5 x 5 smoothing keeps the noise from breaking the
            # floor into specks with holes, which a 2 x 2 box average does not.
            level = cv2.pyrDown(level)
            if min(level.shape) < 8:
                break
            binary = self._segment(level, kernel)
            contours, hierarchy = cv2.findContours(binary, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE)
            if hierarchy is None:
                continue
            hier = hierarchy[0]
            for i in np.flatnonzero((hier[:, 3] < 0) & (hier[:, 2] >= 0)):
                x, y, bw, bh = cv2.boundingRect(contours[int(i)])
                side = max(bw, bh)
                if not lo <= side <= hi:
                    continue
                # A ring's largest hole spans about `ratio` of it, near its middle (loosely:
                # the disc is a few pixels wide at this scale).
                hx, hy, hw, hh = max(
                    (cv2.boundingRect(contours[j]) for j in _children(hier, int(i))),
                    key=lambda r: r[2] * r[3],
                )
                if not 0.5 * self.ratio * side - 1.5 <= max(hw, hh) <= 0.85 * side:
                    continue
                reach = 0.2 * side + 1.0
                if abs(2 * hx + hw - 2 * x - bw) > 2 * reach or abs(2 * hy + hh - 2 * y - bh) > 2 * reach:
                    continue
                cu, cv = int(scale * (x + 0.5 * bw)), int(scale * (y + 0.5 * bh))
                half = int(0.8 * scale * side) + 6
                x0, x1 = max(0, cu - half), min(w, cu + half + 1)
                y0, y1 = max(0, cv - half), min(h, cv + half + 1)
                _, window = cv2.threshold(
                    img[y0:y1, x0:x1], 0, 255, cv2.THRESH_BINARY_INV | cv2.THRESH_OTSU
                )
                det = self._search(img, window, x0, y0)
                if det is not None and (best is None or det.quality > best.quality):
                    best = det
            if best is not None:
                # A coarser level would only see this ring again, merged with its surround.
                break
        return best

    def _search(self, img: GrayImage, binary: MatLike, x0: int, y0: int) -> Detection | None:
        """Best candidate among the dark regions of ``binary`` (a region of ``img`` at x0, y0)."""
        contours, hierarchy = cv2.findContours(binary, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
        if hierarchy is None or len(contours) == 0:
            return None
        hier = hierarchy[0]
        bh, bw = binary.shape
        min_area = 0.25 * math.pi * (self.min_outer_px * 0.5) ** 2 * self.min_aspect
        max_side = self.max_outer_px + 2.0
        outer_ids = np.flatnonzero((hier[:, 3] < 0) & (hier[:, 2] >= 0))
        best: Detection | None = None
        for i in outer_ids:
            outer = contours[int(i)]
            if len(outer) < 12:
                continue
            x, y, w, h = cv2.boundingRect(outer)
            if x <= 0 or y <= 0 or x + w >= bw or y + h >= bh:
                continue  # cut by the border of the searched region
            if max(w, h) < self.min_outer_px * 0.8 or max(w, h) > max_side:
                continue
            outer_area = cv2.contourArea(outer)
            if outer_area < min_area:
                continue
            # The holes: exactly one of significant area.
            hole = -1
            holes = 0
            j = int(hier[i, 2])
            while j >= 0:
                if cv2.contourArea(contours[j]) > 0.02 * outer_area or len(contours[j]) >= 12:
                    holes += 1
                    hole = j
                j = int(hier[j, 0])
            if holes != 1 or len(contours[hole]) < 5:
                continue
            det = self._evaluate(img, outer, contours[hole], x0, y0)
            if det is not None and (best is None or det.quality > best.quality):
                best = det
        return best

    def _evaluate(
        self,
        img: GrayImage,
        outer_c: MatLike,
        inner_c: MatLike,
        x0: int,
        y0: int,
    ) -> Detection | None:
        """Tests one ring candidate; its refined detection, or None."""
        fit_o = _Ellipse.of_contour(outer_c)
        fit_i = _Ellipse.of_contour(inner_c)
        if fit_o is None or fit_i is None:
            return None
        eo, round_o = fit_o
        ei, round_i = fit_i
        # Size and shape of the outer edge.
        if not self.min_outer_px <= 2.0 * eo.major <= self.max_outer_px:
            return None
        aspect_o = eo.minor / eo.major
        aspect_i = ei.minor / ei.major
        if aspect_o < self.min_aspect:
            return None
        # The inner fit is coarse on small discs: allow a quantisation term.
        if abs(aspect_o - aspect_i) > 0.15 + 1.0 / ei.major:
            return None
        if round_o < self.min_roundness or round_i < self.min_roundness - 0.15 - 1.0 / ei.minor:
            return None
        # Distance of the outer contour's points from the ellipse, px (RMS).
        pts = outer_c.reshape(-1, 2).astype(np.float32)
        rho = np.sqrt(eo.rho2(pts[:, 0] - np.float32(eo.cx), pts[:, 1] - np.float32(eo.cy)))
        dev = rho - np.float32(1.0)
        residual = math.sqrt(float(np.dot(dev, dev)) / dev.size) * math.sqrt(eo.a * eo.b)
        # Digitisation alone leaves about 0.3 px.
        if residual > self.max_residual + 0.02 * eo.major:
            return None
        # A notch in either edge (an occluder over the margin or into the inner disc) moves a
        # few of its points well off the ellipse, though it hardly changes the RMS: test the
        # largest distance too. Digitisation alone leaves at most about 0.85 px.
        pts_i = inner_c.reshape(-1, 2).astype(np.float32)
        rho_pts_i = np.sqrt(ei.rho2(pts_i[:, 0] - np.float32(ei.cx), pts_i[:, 1] - np.float32(ei.cy)))
        dev_o = float(np.abs(dev).max()) * math.sqrt(eo.a * eo.b)
        dev_i = float(np.abs(rho_pts_i - 1.0).max()) * math.sqrt(ei.a * ei.b)
        if dev_o > self.max_edge_deviation + 0.01 * eo.major or dev_i > self.max_edge_deviation + 0.01 * ei.major:
            return None
        offset = math.hypot(eo.cx - ei.cx, eo.cy - ei.cy)
        if offset > self.max_offset * eo.major + 0.5:
            return None
        # Rough ratio from the contours (the refined one is tested below).
        rough = math.sqrt(ei.area / eo.area)
        if abs(rough / self.ratio - 1.0) > 2.0 * self.ratio_tolerance + 1.0 / ei.minor:
            return None

        # Region of interest around the tag in full-image coordinates.
        cx, cy = eo.cx + x0, eo.cy + y0
        eo = _Ellipse(cx, cy, eo.a, eo.b, eo.angle)
        ei = _Ellipse(ei.cx + x0, ei.cy + y0, ei.a, ei.b, ei.angle)
        pad = 0.3 * eo.major + 4.0
        ih, iw = img.shape
        rx0, rx1 = max(0, int(cx - eo.major - pad)), min(iw, int(cx + eo.major + pad) + 2)
        ry0, ry1 = max(0, int(cy - eo.major - pad)), min(ih, int(cy + eo.major + pad) + 2)
        roi = img[ry0:ry1, rx0:rx1].astype(np.float32)
        dx = (np.arange(rx0, rx1, dtype=np.float32) - np.float32(cx))[None, :]
        dy = (np.arange(ry0, ry1, dtype=np.float32) - np.float32(cy))[:, None]
        # Squared normalised radii about each ellipse (1 on it).
        rho2_o = eo.rho2(dx, dy)
        rho2_i = ei.rho2(dx + np.float32(cx - ei.cx), dy + np.float32(cy - ei.cy))

        # Photometry: margin (white), ring (dark), inner disc core (white).
        edge = 2.5 / eo.minor  # ~2.5 px beyond the binarised edge, past the blur
        width = max(0.12, 1.5 / eo.minor)
        margin = (rho2_o > (1.0 + edge) ** 2) & (rho2_o < (1.0 + edge + width) ** 2)
        r_m = ei.major / eo.major
        ring_mid = 0.5 * (1.0 + 1.0 / r_m)  # middle of the ring in inner-radius units
        mid, half = 0.5 * (1.0 + r_m), 0.25 * (1.0 - r_m)
        ring = (rho2_o > (mid - half) ** 2) & (rho2_o < (mid + half) ** 2)  # its central half
        core = rho2_i < max(0.5, 1.0 - 1.5 / ei.minor) ** 2
        if not (margin.any() and ring.any() and core.any()):
            return None
        outside = _quantile(roi[margin], 0.5)
        dark = _quantile(roi[ring], 0.1)
        inner = _quantile(roi[core], 0.5)
        if outside - dark < self.min_contrast or inner - dark < self.min_contrast:
            return None
        if abs(inner - outside) > 0.5 * (max(inner, outside) - dark):
            return None
        # The white level: a narrow margin can let a darker background into the annulus, and
        # blur can darken the core of a small inner disc, so take the brighter of the two.
        white = max(outside, inner)
        contrast = white - dark

        # Grey-level moments of the filled outer and inner ellipses.
        d = (np.float32(white) - roi) * np.float32(1.0 / contrast)
        hmask = rho2_i < ring_mid**2
        f_in = (np.float32(1.0) - d) * hmask
        f_out = d * (rho2_o < (1.0 + edge) ** 2)
        f_out[hmask] = 1.0
        m_in = cv2.moments(f_in)
        m_out = cv2.moments(f_out)
        if m_in["m00"] <= 0.0 or m_out["m00"] <= m_in["m00"]:
            return None
        co = (m_out["m10"] / m_out["m00"] + rx0, m_out["m01"] / m_out["m00"] + ry0)
        ci = (m_in["m10"] / m_in["m00"] + rx0, m_in["m01"] / m_in["m00"] + ry0)
        ratio = math.sqrt(m_in["m00"] / m_out["m00"])
        ratio_err = ratio / self.ratio - 1.0
        if abs(ratio_err) > self.ratio_tolerance:
            return None
        shift = math.hypot(co[0] - cx, co[1] - cy)
        if shift > 0.1 * eo.major + 1.0:
            return None
        if self.correct_perspective:
            k = self._persp
            center = (co[0] + (ci[0] - co[0]) * k, co[1] + (ci[1] - co[1]) * k)
        else:
            center = co

        # Quality: product of scores in (0, 1].
        q_ratio = math.exp(-0.5 * (ratio_err / (0.5 * self.ratio_tolerance)) ** 2)
        q_offset = math.exp(-0.5 * (math.hypot(co[0] - ci[0], co[1] - ci[1]) / (0.1 * eo.major + 0.5)) ** 2)
        q_aspect = math.exp(-0.5 * ((aspect_o - aspect_i) / (0.1 + 1.0 / ei.major)) ** 2)
        q_contrast = min(1.0, contrast / (3.0 * self.min_contrast))
        q_shape = round_o * math.exp(-0.5 * (max(0.0, residual - 0.3) / 0.3) ** 2)
        quality = max(1e-6, q_ratio * q_offset * q_aspect * q_shape * q_contrast)
        return Detection(
            center=(float(center[0]), float(center[1])),
            quality=float(quality),
            outer_axes=(eo.major, eo.minor),
            inner_axes=(ei.major, ei.minor),
        )


def _children(hier: npt.NDArray[np.int32], i: int) -> Iterator[int]:
    """Indices of contour ``i``'s holes in a ``RETR_CCOMP`` hierarchy."""
    j = int(hier[i, 2])
    while j >= 0:
        yield j
        j = int(hier[j, 0])


def _quantile(values: FloatArray, q: float) -> float:
    """The ``q`` quantile of a non-empty 1-D array (lower of the two middle values; faster than
    ``np.quantile`` on the few hundred values it gets)."""
    k = int(q * (values.size - 1))
    return float(np.partition(values, k)[k])


def _check_point(p: tuple[float, float]) -> tuple[float, float]:
    try:
        u, v = float(p[0]), float(p[1])
    except (TypeError, ValueError, IndexError) as e:
        raise InputError(f"predicted must be a (u, v) pair of numbers, got {p!r}") from e
    if not (math.isfinite(u) and math.isfinite(v)):
        raise InputError(f"predicted must be finite, got {p!r}")
    return u, v


def _check_image(gray: object) -> GrayImage:
    if not isinstance(gray, np.ndarray):
        raise InputError(f"image must be a numpy array, got {type(gray).__name__}")
    if gray.ndim != 2:
        raise InputError(f"image must be 2-D (grayscale), got shape {gray.shape}")
    if gray.size == 0:
        raise InputError(f"image is empty, shape {gray.shape}")
    if gray.dtype != np.uint8:
        if np.issubdtype(gray.dtype, np.floating) and bool(np.isnan(gray).any()):
            raise InputError("image contains NaN; it must be a uint8 grayscale image")
        raise InputError(
            f"image must be uint8, got {gray.dtype}; convert it first "
            "(e.g. np.clip(x * 255, 0, 255).astype(np.uint8) for floats in [0, 1])"
        )
    if not gray.flags.c_contiguous:
        gray = np.ascontiguousarray(gray)
    out: GrayImage = gray
    return out
