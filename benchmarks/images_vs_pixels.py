"""The circle flown on rendered images against the same flight in ``pixels`` mode.

    python benchmarks/images_vs_pixels.py [--seeds 6] [--scenario circle]

Flies the scenario with ``measurement = "pixels"`` and with ``"images"`` on the same seeds and
prints, for every entry of the paper's Tables II–V (tracking mean and RMSE, cable angle and
rate mean and std per robot, pose RMSE, velocity RMSE), the mean over the seeds in each mode
with its spread across seeds (std / mean: an entry whose spread is large cannot be compared
closely on a few seeds), the ratio of the means (target within 20 %), the median of the
per-seed ratios (a seed gives both modes the same VIO, gyro and network noise), and whether
the images runs still beat the paper. Then the tag detector's error in the images runs and
their speed against real time (target ≥ 5×).
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np

import cablelift
from cablelift import paper, sweep


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    parser.add_argument("--seeds", type=int, default=6)
    parser.add_argument("--scenario", default="circle")
    args = parser.parse_args()
    base = cablelift.load_config(args.scenario)
    reference = paper.entries(str(base.get("trajectory.kind")))
    if not reference:
        parser.error(f"the paper did not fly {args.scenario}'s trajectory: nothing to compare with")
    runs: dict[str, list[dict[str, float]]] = {"pixels": [], "images": []}
    speed: list[float] = []
    detection: list[dict[str, float]] = []
    for seed in range(args.seeds):
        for mode in ("pixels", "images"):
            config = base.with_assignments([f"seed={seed}", f'measurement="{mode}"'])
            summary = cablelift.fly(config)
            runs[mode].append(sweep.entries(summary.metrics))
            if mode == "images":
                speed.append(summary.realtime_factor)
                detection.append(summary.metrics["detection"])
    print(f"{args.scenario}, seeds 0..{args.seeds - 1}: mean over seeds of each entry")
    print(f"{'entry':30s} {'pixels':>9s} {'(spread)':>9s} {'images':>9s} {'(spread)':>9s} {'ratio':>6s} "
          f"{'paired':>6s} {'paper':>9s}")
    off = beaten = 0
    for name, ref in reference.items():
        p = np.array([r[name] for r in runs["pixels"]])
        i = np.array([r[name] for r in runs["images"]])
        ratio = float(i.mean() / p.mean()) if p.mean() != 0.0 else float("nan")
        spread = float(p.std(ddof=1) / p.mean()) if args.seeds > 1 and p.mean() != 0.0 else float("nan")
        spread_i = float(i.std(ddof=1) / i.mean()) if args.seeds > 1 and i.mean() != 0.0 else float("nan")
        # The same seed gives both modes the same VIO, gyro and network noise: the median of
        # the per-seed ratios compares them pair by pair.
        paired = float(np.median(i / p)) if bool((p > 0).all()) else float("nan")
        flag = "" if abs(ratio - 1.0) <= 0.2 else " >20%"
        off += bool(flag)
        better = float(i.mean()) < ref
        beaten += better
        print(f"{name:30s} {p.mean():9.4f} {spread:9.2f} {i.mean():9.4f} {spread_i:9.2f} {ratio:6.2f} "
              f"{paired:6.2f} {ref:9.4f}{' (beaten)' if better else ' (NOT beaten)'}{flag}")
    print(f"entries more than 20 % from the pixels runs: {off} of {len(reference)}")
    print(f"images runs beat the paper on {beaten} of its {len(reference)} entries")
    rms = [d["error_rms_px"] for d in detection]
    pixel = float(base.get("noise.pixel"))
    print(
        f"tag detection in the images runs: {sum(int(d['detected']) for d in detection)} of "
        f"{sum(int(d['frames']) for d in detection)} frames, error against the true projected centre "
        f"RMS {statistics.mean(rms):.3f} px (pixels mode: {pixel * np.sqrt(2):.3f} px, {pixel} px per axis)"
    )
    print(f"images runs: median {statistics.median(speed):.1f}x real time (slowest {min(speed):.1f}x; target >= 5x)")


if __name__ == "__main__":
    main()
