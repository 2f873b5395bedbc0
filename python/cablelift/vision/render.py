"""Ray-cast images of a robot's downward tag camera: the payload's roundel tags, its top face
and a textured floor.

Each ray of the camera model (:mod:`.camera`; a fisheye's bearings by Newton's method, cast
once per camera and cached) is written ``d = R (a, b, 1)``. Where it meets a plane
``z_F = h`` of a frame F, the plane's coordinates are a ratio of affine functions of
``(a, b)``: a homography of ``(a, b)``.

* The floor (z = :data:`FLOOR_Z`, a periodic checker with smooth noise) and the payload's top
  face (a light grey convex hull of the attach points grown by 5 cm, drawn anti-aliased in L)
  are textures: their coordinates are cast exactly every :data:`STRIDE` px
  (``cv2.perspectiveTransform``), interpolated between, and sampled once per pixel by
  ``cv2.remap`` with bilinear filtering. Rays that miss a plane (above the horizon, or the
  face's plane behind the camera) are found exactly per pixel when the image's border says
  some may.
* The roundels (a black ring of outer diameter 0.068 m and inner 0.035 m on a white disc of
  0.09 m, on the top face at each attach point) are cast exactly at ``supersample²`` samples
  per pixel on the pixels around each one's image and box-filtered: each pixel keeps the
  share of its value that the roundel does not cover.

Then the optics and sensor: Gaussian defocus, motion blur along a line, gain and a linear
illumination gradient, Gaussian noise, rounding to 8 bits.

Time for a 640 × 480 image of the scenario's fisheye with three tags in view, blur, motion,
gradient and noise, OpenCV on one thread (``python -c "import cablelift.vision.render as r;
r._time_it()"``): a median of 12–15 ms at ``supersample`` 1 to 3 on the machine this was
written on (up to 22 ms at 3 when it was busy); the floor and face cost the same at any
``supersample``, the roundels grow with it and with their size in the image.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt

from .. import _native
from .camera import CameraModel, bearings, camera_pose_in_world, check_position, check_rotation, project_points

__all__ = [
    "FLOOR_Z",
    "MARGIN_DIAMETER",
    "RING_INNER_DIAMETER",
    "RING_OUTER_DIAMETER",
    "RenderedImage",
    "render_camera_image",
]

F64 = npt.NDArray[np.float64]
F32 = npt.NDArray[np.float32]

#: Outer diameter of a roundel's black ring, m.
RING_OUTER_DIAMETER = 0.068
#: Diameter of the white disc inside the ring, m.
RING_INNER_DIAMETER = 0.035
#: Diameter of the white margin around the ring, m.
MARGIN_DIAMETER = 0.09
#: Height of the floor in the world, m.
FLOOR_Z = -0.011
#: How far the payload's top face extends beyond the attach points' convex hull, m.
FACE_MARGIN = 0.05

# Grey levels (0–255) of the materials before gain and noise.
WHITE = 235.0
BLACK = 20.0
FACE = 175.0
UNDERSIDE = 60.0
BACKGROUND = 110.0  # a ray above the horizon

FLOOR_RESOLUTION = 0.002  # m per texel
FLOOR_TILE = 256  # texels; the floor's texture repeats every 0.512 m
FACE_RESOLUTION = 0.002  # m per texel


@dataclass(frozen=True, eq=False)
class RenderedImage:
    """A rendered camera image and where the tags are in it.

    ``image``: (height, width) uint8. ``centers``: (n, 2) pixels of the tags' centres through
    the camera model (no blur or noise; with ``motion``, the mid-exposure position), NaN for a
    centre behind the camera, beyond the lens's field or outside the image. ``visible``: (n,)
    whether each centre is in the image and the camera is on the tag's printed side.
    ``origin``: the pixel of the full image at which ``image`` starts, (0, 0) unless a region
    of interest was rendered; ``centers`` are in full-image pixels either way.
    """

    image: npt.NDArray[np.uint8]
    centers: F64
    visible: npt.NDArray[np.bool_]
    origin: tuple[int, int] = (0, 0)


STRIDE = 4  # px between the exactly cast rays of the floor's and the face's texture maps


@dataclass(frozen=True, eq=False)
class _Grid:
    """The rays of one camera on a grid of samples: ``(a, b) = (d_x / d_z, d_y / d_z)``."""

    a: F64  # (rows, cols)
    b: F64
    invalid: npt.NDArray[np.bool_] | None  # samples without a ray (fisheye beyond 90°)


def _cast(camera: CameraModel, us: F64, vs: F64) -> _Grid:
    hs, ws = len(vs), len(us)
    if camera.lens == "pinhole":
        a = np.broadcast_to(((us - camera.cx) / camera.fx)[None, :], (hs, ws)).copy()
        b = np.broadcast_to(((vs - camera.cy) / camera.fy)[:, None], (hs, ws)).copy()
        return _Grid(a, b, None)
    uu, vv = np.meshgrid(us, vs)
    d = bearings(camera, np.stack([uu.ravel(), vv.ravel()], axis=1))
    bad = ~np.isfinite(d[:, 2]) | (d[:, 2] <= 1e-9)
    d[bad] = (0.0, 0.0, 1.0)
    a = (d[:, 0] / d[:, 2]).reshape(hs, ws)
    b = (d[:, 1] / d[:, 2]).reshape(hs, ws)
    return _Grid(a, b, bad.reshape(hs, ws) if bad.any() else None)


def _camera_of(key: tuple[Any, ...]) -> CameraModel:
    fx, fy, cx, cy, lens, distortion, width, height = key
    return CameraModel(fx, fy, cx, cy, lens=lens, distortion=distortion, width=width, height=height)


@functools.lru_cache(maxsize=8)
def _samples(key: tuple[Any, ...], ss: int) -> _Grid:
    """The supersampled grid: sample i of pixel u at u + (i + 1/2) / ss - 1/2 (pixel centres
    at integers, as in OpenCV)."""
    camera = _camera_of(key)
    us = (np.arange(camera.width * ss) + 0.5) / ss - 0.5
    vs = (np.arange(camera.height * ss) + 0.5) / ss - 0.5
    return _cast(camera, us, vs)


@dataclass(frozen=True, eq=False)
class _Coarse:
    ab: F32  # (rows, cols, 2): (a, b) every STRIDE px, one row and column beyond each side
    border: F64  # (M, 2): (a, b) on the image's border, for bounding linear functions
    pixels: F32  # (H, W, 2): (a, b) at every pixel, for the horizon test
    invalid: npt.NDArray[np.bool_] | None  # pixels without a ray


@functools.lru_cache(maxsize=8)
def _coarse(key: tuple[Any, ...]) -> _Coarse:
    camera = _camera_of(key)
    s = STRIDE
    # Samples at s (j - 1) + (s - 1) / 2: cv2.resize by s (INTER_LINEAR, half-pixel centres)
    # puts them at s + s (j - 1) + (s - 1) / 2, i.e. pixel x lands at x + s; crop [s, s + W).
    us = s * (np.arange(camera.width // s + 2, dtype=np.float64) - 1.0) + 0.5 * (s - 1)
    vs = s * (np.arange(camera.height // s + 2, dtype=np.float64) - 1.0) + 0.5 * (s - 1)
    grid = _cast(camera, us, vs)
    full = _samples(key, 1)
    ok = np.ones(full.a.shape, dtype=bool) if full.invalid is None else ~full.invalid
    edge = np.zeros(full.a.shape, dtype=bool)
    edge[[0, -1], :] = True
    edge[:, [0, -1]] = True
    if full.invalid is not None:
        # The boundary of the pixels with a ray: those next to one without.
        edge |= cv2.dilate(full.invalid.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    edge &= ok
    out = _Coarse(
        ab=np.ascontiguousarray(np.stack([grid.a, grid.b], axis=2), dtype=np.float32),
        border=np.stack([full.a[edge], full.b[edge]], axis=1),
        pixels=np.ascontiguousarray(np.stack([full.a, full.b], axis=2), dtype=np.float32),
        invalid=full.invalid,
    )
    for arr in (out.ab, out.border, out.pixels):
        arr.setflags(write=False)
    return out


def _texture_map(coarse: _Coarse, H: F64, window: tuple[int, int, int, int]) -> F32:
    """Texture coordinates at every pixel of ``window`` (u0, v0, u1, v1): exact every STRIDE
    px, bilinear between (the map is smooth away from the horizon; well below 0.05 px off at
    tag ranges). Only the coarse cells around the window are resized: bilinear resizing by an
    integer factor is the same on any block of whole cells, away from the block's edge."""
    u0, v0, u1, v1 = window
    s = STRIDE
    # Pixel x sits at x + s in the resized coarse grid; take the cells around the window with
    # one cell to spare on each side.
    c0, r0 = max((u0 + s) // s - 1, 0), max((v0 + s) // s - 1, 0)
    rows, cols = coarse.ab.shape[:2]
    c1, r1 = min((u1 + s) // s + 2, cols), min((v1 + s) // s + 2, rows)
    block = np.ascontiguousarray(coarse.ab[r0:r1, c0:c1])
    m = cv2.perspectiveTransform(block.reshape(-1, 1, 2), H).reshape(r1 - r0, c1 - c0, 2)
    big = cv2.resize(m, ((c1 - c0) * s, (r1 - r0) * s), interpolation=cv2.INTER_LINEAR)
    x0, y0 = u0 + s - c0 * s, v0 + s - r0 * s
    out: F32 = np.asarray(big, dtype=np.float32)[y0 : y0 + (v1 - v0), x0 : x0 + (u1 - u0)]
    return out


FLOOR_SPAN = 2048  # texels of the floor's texture in memory (4 m): remap is fast inside it


@functools.lru_cache(maxsize=1)
def _floor_texture() -> F32:
    """A periodic floor: a checker of 0.128 m squares with smooth deterministic noise, tiled
    over FLOOR_SPAN texels."""
    n = FLOOR_TILE
    i = np.arange(n)
    checker = ((i[:, None] // 64 + i[None, :] // 64) % 2).astype(np.float32)
    rng = np.random.default_rng(20240611)
    noise = rng.standard_normal((n, n)).astype(np.float32)
    tiled = np.tile(noise, (3, 3))
    smooth = np.asarray(cv2.GaussianBlur(tiled, (0, 0), 3.0), dtype=np.float32)[n : 2 * n, n : 2 * n]
    smooth /= float(np.std(smooth))
    fine = np.asarray(cv2.GaussianBlur(tiled, (0, 0), 0.8), dtype=np.float32)[n : 2 * n, n : 2 * n]
    fine /= float(np.std(fine))
    tile = 85.0 + 40.0 * checker + 12.0 * smooth + 5.0 * fine
    reps = FLOOR_SPAN // n
    out: F32 = np.ascontiguousarray(np.tile(tile, (reps, reps)), dtype=np.float32)
    out.setflags(write=False)
    return out


@functools.lru_cache(maxsize=16)
def _face_texture(tags_key: bytes, n: int) -> tuple[F32, float]:
    """The payload's top face as an alpha mask in L: (texture, half extent in m)."""
    tags = np.frombuffer(tags_key, dtype=np.float64).reshape(n, 3)
    extent = float(np.max(np.hypot(tags[:, 0], tags[:, 1]), initial=0.0)) + FACE_MARGIN + 0.01
    size = int(math.ceil(2.0 * extent / FACE_RESOLUTION)) + 1
    shift = 4  # sub-texel precision of the drawing
    scale = float(1 << shift) / FACE_RESOLUTION
    pts = np.round((tags[:, :2] + extent) * scale).astype(np.int32)
    radius = int(round(FACE_MARGIN * scale))
    mask = np.zeros((size, size), dtype=np.uint8)
    if n >= 3:
        hull = cv2.convexHull(pts.reshape(-1, 1, 2))
        cv2.fillConvexPoly(mask, hull, 255, cv2.LINE_AA, shift)
        hull_pts = hull.reshape(-1, 2)
    else:
        hull_pts = pts
    for j in range(len(hull_pts)):
        p = hull_pts[j].astype(np.float64)
        q = hull_pts[(j + 1) % len(hull_pts)].astype(np.float64)
        cv2.circle(mask, (int(p[0]), int(p[1])), radius, 255, -1, cv2.LINE_AA, shift)
        # A band of half-width FACE_MARGIN along each hull edge.
        e = q - p
        length = float(np.hypot(e[0], e[1]))
        if length > 0:
            nrm = np.array([-e[1], e[0]]) / length * radius
            quad = np.array([p + nrm, q + nrm, q - nrm, p - nrm]).round().astype(np.int32)
            cv2.fillConvexPoly(mask, quad, 255, cv2.LINE_AA, shift)
    tex: F32 = mask.astype(np.float32) / 255.0
    tex.setflags(write=False)
    return tex, extent


def _plane_homography(R_fc: F64, c_f: F64, h: float, texture: F64) -> F64:
    """The 3 × 3 map from ``(a, b, 1)`` to homogeneous coordinates ``T [x, y, 1]`` of the point
    where the ray meets the plane ``z_F = h`` (camera rotation ``R_fc`` and centre ``c_f`` in
    F; ``T`` an affine map of the plane's x, y). Scaled so that the third coordinate is
    positive exactly for rays that meet the plane in front of the camera."""
    m = R_fc
    dh = float(h) - float(c_f[2])
    # x = c_x + dh d_x / d_z (and y alike) with d = R_fc (a, b, 1); the ray meets the plane in
    # front of the camera where t = dh / d_z > 0.
    rows = np.stack([c_f[0] * m[2] + dh * m[0], c_f[1] * m[2] + dh * m[1], m[2]])
    if dh < 0.0:
        rows = -rows
    result: F64 = texture @ rows
    return result


def _misses(H: F64, coarse: _Coarse) -> npt.NDArray[np.bool_] | None:
    """The pixels whose rays miss the plane of ``H`` (None if none does). The third coordinate
    is linear in (a, b), so it is smallest on the border of the image's (a, b) region."""
    den = coarse.border @ H[2, :2] + H[2, 2]
    if float(np.min(den, initial=np.inf)) > 0.0:
        return None
    h, w = coarse.pixels.shape[:2]
    full = cv2.transform(coarse.pixels, H[2:3]).reshape(h, w)
    out: npt.NDArray[np.bool_] = full <= 0.0
    return out


def _check_tags(tags: npt.ArrayLike) -> F64:
    t = np.asarray(tags, dtype=np.float64)
    if t.ndim == 1 and t.shape == (3,):
        t = t[None, :]
    if t.ndim != 2 or t.shape[1] != 3:
        raise _native.InputError(f"tags has shape {t.shape}, expected (n, 3)")
    if not np.all(np.isfinite(t)):
        raise _native.InputError("tags must be finite (attach points in the payload frame, m)")
    return np.ascontiguousarray(t)


def _check_nonnegative(value: float, name: str) -> float:
    v = float(value)
    if not (math.isfinite(v) and v >= 0.0):
        raise _native.InputError(f"{name} must be finite and non-negative, got {value}")
    return v


def _motion_kernel(dx: float, dy: float) -> F32 | None:
    """A normalised line kernel of the displacement (dx, dy) px, centred."""
    length = math.hypot(dx, dy)
    if length < 1e-3:
        return None
    half = int(math.ceil(max(abs(dx), abs(dy)) / 2.0)) + 1
    size = 2 * half + 1
    kernel = np.zeros((size, size), dtype=np.float64)
    samples = max(2, int(math.ceil(4.0 * length)) + 1)
    s = np.linspace(-0.5, 0.5, samples)
    x = half + s * dx
    y = half + s * dy
    x0 = np.floor(x).astype(int)
    y0 = np.floor(y).astype(int)
    fx = x - x0
    fy = y - y0
    for ox, oy, w in ((0, 0, (1 - fx) * (1 - fy)), (1, 0, fx * (1 - fy)), (0, 1, (1 - fx) * fy), (1, 1, fx * fy)):
        np.add.at(kernel, (y0 + oy, x0 + ox), w)
    kernel /= kernel.sum()
    return kernel.astype(np.float32)


@functools.lru_cache(maxsize=8)
def _ramps(height: int, width: int) -> tuple[F32, F32]:
    gx = ((np.arange(width, dtype=np.float32) - np.float32(0.5 * (width - 1))) / np.float32(width))[None, :]
    gy = ((np.arange(height, dtype=np.float32) - np.float32(0.5 * (height - 1))) / np.float32(height))[:, None]
    return gx, gy


def render_camera_image(
    camera: CameraModel,
    robot_position: npt.ArrayLike,
    robot_R: npt.ArrayLike,
    payload_position: npt.ArrayLike,
    payload_R: npt.ArrayLike,
    tags: npt.ArrayLike,
    *,
    floor: bool = True,
    supersample: int = 3,
    blur_sigma: float = 0.0,
    motion: tuple[float, float] | npt.ArrayLike | None = None,
    gain: float = 1.0,
    gradient: float | tuple[float, float] = 0.0,
    noise_sigma: float = 0.0,
    rng: np.random.Generator | None = None,
    roi: tuple[int, int, int, int] | None = None,
) -> RenderedImage:
    """The image of ``camera`` on a robot at ``robot_position`` (m, world) with attitude
    ``robot_R`` (body to world), of a payload at ``payload_position`` with attitude
    ``payload_R`` (L to world) carrying a roundel at each of ``tags`` (attach points in L, m,
    (n, 3)) on its top face (normal z_L).

    ``floor``: draw the textured floor at z = :data:`FLOOR_Z` (else a uniform background).
    ``supersample``: samples per pixel along each axis, box-filtered down. ``blur_sigma``:
    Gaussian defocus, px. ``motion``: the tag's image displacement during the exposure
    ``(dx, dy)``, px, a line blur centred on the mid-exposure image. ``gain``: brightness
    factor. ``gradient``: a linear illumination change, the fraction of brightness gained
    across the image's width (a float) or ``(across width, across height)``. ``noise_sigma``:
    Gaussian sensor noise, grey levels, drawn from ``rng`` (a fresh unseeded generator if
    None). ``roi``: ``(u0, v0, width, height)`` px, render only that part of the image (cut
    to the image; a tracking window costs a fraction of a full frame). Raises
    :class:`cablelift.InputError` (a ``ValueError``) on a bad argument.
    """
    if not isinstance(camera, CameraModel):
        raise _native.InputError(
            f"camera must be a cablelift.vision.CameraModel, got {type(camera).__name__} "
            "(CameraModel.from_config(config, k) builds robot k's)"
        )
    if isinstance(supersample, bool) or not isinstance(supersample, (int, np.integer)) or not 1 <= supersample <= 8:
        raise _native.InputError(f"supersample must be an integer in 1..8, got {supersample!r}")
    ss = int(supersample)
    blur_sigma = _check_nonnegative(blur_sigma, "blur_sigma")
    gain = _check_nonnegative(gain, "gain")
    noise_sigma = _check_nonnegative(noise_sigma, "noise_sigma")
    g = np.asarray(gradient, dtype=np.float64).reshape(-1)
    if g.shape not in ((1,), (2,)) or not np.all(np.isfinite(g)):
        raise _native.InputError(f"gradient must be a finite number or pair, got {gradient!r}")
    grad_x, grad_y = (float(g[0]), 0.0) if g.shape == (1,) else (float(g[0]), float(g[1]))
    if motion is not None:
        mv = np.asarray(motion, dtype=np.float64)
        if mv.shape != (2,) or not np.all(np.isfinite(mv)):
            raise _native.InputError(f"motion must be a finite (dx, dy) in px, got {motion!r}")
    if rng is not None and not isinstance(rng, np.random.Generator):
        raise _native.InputError("rng must be a numpy.random.Generator or None")
    R_wc, p_wc = camera_pose_in_world(camera, robot_position, robot_R)
    p_wl = check_position(payload_position, "payload_position")
    R_wl = check_rotation(payload_R, "payload_R")
    rho = _check_tags(tags)

    key = camera.key()
    coarse = _coarse(key)
    if roi is None:
        window = (0, 0, camera.width, camera.height)
    else:
        r = np.asarray(roi, dtype=np.float64).reshape(-1)
        if r.shape != (4,) or not np.all(np.isfinite(r)) or r[2] < 1 or r[3] < 1:
            raise _native.InputError(f"roi must be (u0, v0, width, height) px, got {roi!r}")
        u0, v0 = int(max(r[0], 0)), int(max(r[1], 0))
        u1 = int(min(r[0] + r[2], camera.width))
        v1 = int(min(r[1] + r[3], camera.height))
        if u0 >= u1 or v0 >= v1:
            raise _native.InputError(f"roi {roi!r} lies outside the {camera.width}×{camera.height} image")
        window = (u0, v0, u1, v1)
    wu0, wv0, wu1, wv1 = window
    width, height = wu1 - wu0, wv1 - wv0
    crop = (slice(wv0, wv1), slice(wu0, wu1))

    # The floor, sampled once per pixel from its (bilinearly filtered) texture.
    if floor:
        span = FLOOR_SPAN * FLOOR_RESOLUTION
        period = FLOOR_TILE * FLOOR_RESOLUTION
        # The texture's origin: half its span before the camera's nadir, on a whole period.
        origin = np.floor((p_wc[:2] - 0.5 * span) / period) * period
        T = np.array(
            [[1.0 / FLOOR_RESOLUTION, 0.0, -origin[0] / FLOOR_RESOLUTION],
             [0.0, 1.0 / FLOOR_RESOLUTION, -origin[1] / FLOOR_RESOLUTION],
             [0.0, 0.0, 1.0]]
        )
        H = _plane_homography(R_wc, p_wc, FLOOR_Z, T)
        fmap = _texture_map(coarse, H, window)
        img: F32 = np.asarray(
            cv2.remap(_floor_texture(), fmap, None, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP),
            dtype=np.float32,
        )
        sky = _misses(H, coarse)
        if sky is not None:
            img[sky[crop]] = BACKGROUND
    else:
        img = np.full((height, width), BACKGROUND, dtype=np.float32)

    # The payload's top face, at the attach points' mean height in L: its outline texture,
    # drawn anti-aliased, sampled once per pixel.
    R_lc = R_wl.T @ R_wc
    c_l = R_wl.T @ (p_wc - p_wl)
    if len(rho):
        face_h = float(np.mean(rho[:, 2]))
        tex, extent = _face_texture(rho.tobytes(), len(rho))
        T = np.array(
            [[1.0 / FACE_RESOLUTION, 0.0, extent / FACE_RESOLUTION],
             [0.0, 1.0 / FACE_RESOLUTION, extent / FACE_RESOLUTION],
             [0.0, 0.0, 1.0]]
        )
        H = _plane_homography(R_lc, c_l, face_h, T)
        pmap = _texture_map(coarse, H, window)
        alpha = np.asarray(
            cv2.remap(tex, pmap, None, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0.0),
            dtype=np.float32,
        )
        behind = _misses(H, coarse)
        if behind is not None:
            alpha[behind[crop]] = 0.0
        shade = FACE if c_l[2] > face_h else UNDERSIDE
        # img += alpha (shade - img)
        tmp = np.subtract(np.float32(shade), img)
        tmp *= alpha
        img += tmp

    # The roundels, analytically at ss × ss samples per pixel around each one's image.
    facing = c_l[2] > rho[:, 2]
    if np.any(facing):
        samples = _samples(key, ss)
        for k in np.flatnonzero(facing):
            _draw_tag(img, samples, camera, ss, R_lc, c_l, rho[k], (wu0, wv0))

    if coarse.invalid is not None:
        img[coarse.invalid[crop]] = 0.0

    # Optics and sensor.
    if blur_sigma > 0.0:
        img = np.asarray(cv2.GaussianBlur(img, (0, 0), blur_sigma, borderType=cv2.BORDER_REFLECT), dtype=np.float32)
    if motion is not None:
        kernel = _motion_kernel(float(mv[0]), float(mv[1]))
        if kernel is not None:
            img = np.asarray(cv2.filter2D(img, -1, kernel, borderType=cv2.BORDER_REFLECT), dtype=np.float32)
    if grad_x != 0.0 or grad_y != 0.0:
        rx, ry = _ramps(camera.height, camera.width)
        rx, ry = rx[:, wu0:wu1], ry[wv0:wv1, :]
        img *= np.float32(gain) * (np.float32(1.0) + np.float32(grad_x) * rx + np.float32(grad_y) * ry)
    elif gain != 1.0:
        img *= gain
    if noise_sigma > 0.0:
        generator = rng if rng is not None else np.random.default_rng()
        noise = generator.standard_normal(img.shape, dtype=np.float32)
        noise *= noise_sigma
        img += noise
    np.maximum(img, 0.0, out=img)
    image = np.asarray(cv2.convertScaleAbs(img), dtype=np.uint8)

    # Where the tags' centres are.
    p_tags_c = (p_wl + rho @ R_wl.T - p_wc) @ R_wc
    centers = project_points(camera, p_tags_c)
    inside = (
        (centers[:, 0] >= 0.0) & (centers[:, 0] < camera.width)
        & (centers[:, 1] >= 0.0) & (centers[:, 1] < camera.height)
    )
    centers[~inside] = np.nan
    return RenderedImage(image=image, centers=centers, visible=inside & facing, origin=(wu0, wv0))


_POLYGON16 = np.stack(
    [np.cos(np.arange(16) * np.pi / 8.0), np.sin(np.arange(16) * np.pi / 8.0), np.zeros(16)], axis=1
)


def _draw_tag(
    img: F32,
    samples: _Grid,
    camera: CameraModel,
    ss: int,
    R_lc: F64,
    c_l: F64,
    rho: F64,
    origin: tuple[int, int] = (0, 0),
) -> None:
    """Draws the roundel at ``rho`` (in L; its plane z_L = rho_z) into ``img``, the part of
    the image from pixel ``origin``: on the pixels around its image, each pixel's ss × ss
    samples are shaded exactly and those on the roundel replace their share of the pixel's
    value."""
    ou, ov = origin
    height, width = img.shape
    height, width = height + ov, width + ou
    r_m = 0.5 * MARGIN_DIAMETER
    # A 16-gon around the margin (vertices at r / cos(pi / 16)) contains it, and so does its
    # image while in front of the camera (away from the fisheye's rim the lens is locally
    # affine: 2 px of padding cover the rest).
    outline = rho + (r_m / math.cos(math.pi / 16.0)) * _POLYGON16
    uv = project_points(camera, (outline - c_l) @ R_lc)
    if np.all(np.isfinite(uv)):
        u0 = max(int(np.floor(uv[:, 0].min())) - 2, ou)
        u1 = min(int(np.ceil(uv[:, 0].max())) + 3, width)
        v0 = max(int(np.floor(uv[:, 1].min())) - 2, ov)
        v1 = min(int(np.ceil(uv[:, 1].max())) + 3, height)
    else:
        u0, u1, v0, v1 = ou, width, ov, height  # the roundel reaches beyond the lens's field
    if u0 >= u1 or v0 >= v1:
        return
    T = np.array([[1.0, 0.0, -rho[0]], [0.0, 1.0, -rho[1]], [0.0, 0.0, 1.0]])
    H = _plane_homography(R_lc, c_l, float(rho[2]), T)
    a = samples.a[v0 * ss : v1 * ss, u0 * ss : u1 * ss]
    b = samples.b[v0 * ss : v1 * ss, u0 * ss : u1 * ss]
    den = H[2, 0] * a + H[2, 1] * b + H[2, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        x = (H[0, 0] * a + H[0, 1] * b + H[0, 2]) / den
        y = (H[1, 0] * a + H[1, 1] * b + H[1, 2]) / den
    r2 = x * x + y * y
    on_tag = (den > 0.0) & (r2 <= r_m * r_m)
    if samples.invalid is not None:
        on_tag &= ~samples.invalid[v0 * ss : v1 * ss, u0 * ss : u1 * ss]
    if not on_tag.any():
        return
    ro = 0.5 * RING_OUTER_DIAMETER
    ri = 0.5 * RING_INNER_DIAMETER
    black = (r2 <= ro * ro) & (r2 >= ri * ri)
    shade = np.where(on_tag, np.where(black, np.float32(BLACK), np.float32(WHITE)), np.float32(0.0))
    h, w = v1 - v0, u1 - u0
    # Means over each pixel's ss × ss samples: INTER_AREA by a whole factor is exactly that.
    cover = cv2.resize(on_tag.astype(np.float32), (w, h), interpolation=cv2.INTER_AREA)
    value = cv2.resize(shade.astype(np.float32), (w, h), interpolation=cv2.INTER_AREA)
    sub = img[v0 - ov : v1 - ov, u0 - ou : u1 - ou]
    sub *= 1.0 - cover
    sub += value


def _time_it() -> None:
    import time

    cv2.setNumThreads(1)  # one core

    config = _native.Config.load("circle")
    camera = CameraModel.from_config(config, 0)
    rho = np.asarray(config.attach_points)
    R = np.eye(3)
    payload = np.array([0.0, 0.0, 0.3])
    robot = payload + rho[0] * np.array([1.0, 1.0, 0.0]) + np.array([0.1, 0.0, 0.55])
    rng = np.random.default_rng(0)
    for ss in (1, 2, 3):
        render_camera_image(camera, robot, R, payload, R, rho, supersample=ss)
        times = []
        for _ in range(30):
            t0 = time.perf_counter()
            out = render_camera_image(
                camera, robot, R, payload, R, rho, supersample=ss, blur_sigma=0.7,
                motion=(2.0, 1.0), gradient=0.1, noise_sigma=2.0, rng=rng,
            )
            times.append(time.perf_counter() - t0)
        print(
            f"supersample={ss}: median {1e3 * float(np.median(times)):.1f} ms, "
            f"min {1e3 * min(times):.1f} ms; visible {out.visible.tolist()}"
        )


if __name__ == "__main__":
    _time_it()
