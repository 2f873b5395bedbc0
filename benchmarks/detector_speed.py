"""Speed of the roundel detector on 640×480 grayscale frames.

    python benchmarks/detector_speed.py [--frames 50] [--repeats 20]

Each frame holds one tag (outer diameter 15–60 px, tilted up to 40°, blurred, noisy) at a
random place on a white floor. Timed: `RoundelDetector.detect` on the full frame, and with the
previous detection's centre as the prediction (tracking window of 3 outer diameters). Printed:
the median time per call of each over all frames and repeats, and the detection rate. The
targets are ≤ 1 ms for the full frame and ≤ 0.2 ms for the tracking window.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import cv2
import numpy as np
import numpy.typing as npt

from cablelift.vision.detector import RoundelDetector

H, W = 480, 640
SUPER = 8
RATIO = 0.035 / 0.068


def frame(rng: np.random.Generator) -> tuple[npt.NDArray[np.uint8], tuple[float, float]]:
    """A frame with one tag rendered by 8×8 supersampling of the exact ellipses."""
    outer = float(rng.uniform(15.0, 60.0))
    a = 0.5 * outer
    b = a * float(rng.uniform(math.cos(math.radians(40.0)), 1.0))
    ang = float(rng.uniform(0.0, math.pi))
    reach = 1.6 * a + 4.0
    cu, cv = float(rng.uniform(reach, W - reach)), float(rng.uniform(reach, H - reach))
    white, black = float(rng.uniform(160, 240)), float(rng.uniform(10, 70))
    img = np.full((H, W), white)
    x0, x1, y0, y1 = int(cu - reach), int(cu + reach) + 2, int(cv - reach), int(cv + reach) + 2
    sub = (np.arange(SUPER) + 0.5) / SUPER - 0.5
    us = (np.arange(x0, x1)[:, None] + sub).ravel()[None, :] - cu
    vs = (np.arange(y0, y1)[:, None] + sub).ravel()[:, None] - cv
    c, s = math.cos(ang), math.sin(ang)
    r2 = ((c * us + s * vs) / a) ** 2 + ((-s * us + c * vs) / b) ** 2
    hi = np.where((r2 <= 1.0) & (r2 > RATIO**2), black, white)
    img[y0:y1, x0:x1] = hi.reshape(y1 - y0, SUPER, x1 - x0, SUPER).mean(axis=(1, 3))
    img = np.asarray(cv2.GaussianBlur(img, (0, 0), float(rng.uniform(0.4, 1.0))))
    img += rng.normal(0.0, 2.0, img.shape)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8), (cu, cv)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, default=50)
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    rng = np.random.default_rng(1)
    frames = [frame(rng) for _ in range(args.frames)]
    det = RoundelDetector()
    full_times: list[float] = []
    window_times: list[float] = []
    found = 0
    for img, _ in frames:
        first = det.detect(img)
        if first is None:
            continue
        found += 1
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            det.detect(img)
            full_times.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            det.detect(img, first.center)
            window_times.append(time.perf_counter() - t0)
    print(f"frames: {args.frames} 640x480, detected {found}/{args.frames}")
    print(f"full frame:       median {1e3 * statistics.median(full_times):.3f} ms (target 1 ms)")
    print(f"tracking window:  median {1e3 * statistics.median(window_times):.3f} ms (target 0.2 ms)")


if __name__ == "__main__":
    main()
