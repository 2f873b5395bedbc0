"""How the estimation errors grow with the tag's pixel noise (or the VIO drift).

    python examples/noise_sweep.py [--quantity pixel|vio_drift] [--values 0.25 0.5 1 2]
                                   [--seeds 8] [--out runs/noise] [--quick]

For each value the circle is flown on ``--seeds`` seeds in parallel; the plot
``OUT/noise_sweep.png`` shows robot 1's payload pose RMSE (x, y, yaw) and the mean cable angle
error against the value, mean ± std over the seeds, and ``OUT/noise_sweep.json`` keeps the
numbers. ``pixel`` sets ``noise.pixel`` (px, 1σ in pixels mode); ``vio_drift`` sets
``noise.vio_drift_per_distance`` (the drift as a fraction of the distance travelled).

``--quick`` sweeps two values on one seed of a quarter lap (for CI).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from matplotlib.figure import Figure

import cablelift
from cablelift import sweep

KEYS = {"pixel": ("noise.pixel", "tag pixel noise (px, 1σ)", [0.25, 0.5, 1.0, 2.0]),
        "vio_drift": ("noise.vio_drift_per_distance", "VIO drift (fraction of distance)",
                      [0.0, 0.003, 0.01, 0.03])}
ENTRIES = [("pose_estimation.x.rmse", "pose x RMSE (m)"), ("pose_estimation.y.rmse", "pose y RMSE (m)"),
           ("pose_estimation.yaw.rmse", "pose yaw RMSE (rad)"), ("cable.1.angle.mean", "cable 1 e_angle (rad)")]


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    parser.add_argument("--quantity", choices=sorted(KEYS), default="pixel")
    parser.add_argument("--values", type=float, nargs="+", default=None)
    parser.add_argument("--seeds", type=int, default=8)
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--scenario", default="circle")
    parser.add_argument("--out", default="runs/noise")
    parser.add_argument("--quick", action="store_true", help="two values, one seed, a quarter lap")
    args = parser.parse_args()
    key, label, defaults = KEYS[args.quantity]
    values = args.values if args.values is not None else defaults
    seeds = args.seeds
    base = cablelift.load_config(args.scenario)
    if args.quick:
        values, seeds = values[:2], 1
        base = base.with_overrides({"trajectory.periods": 0.25})
    rows = []
    for value in values:
        result = sweep.run(base.with_overrides({key: value}), seeds, workers=args.workers)
        row = {"value": value, "failed": len(result.failures),
               **{name: result.summary[name] for name, _ in ENTRIES}}
        rows.append(row)
        print(f"{key} = {value:g}: " + ", ".join(
            f"{name} {row[name]['mean']:.4f} ± {row[name]['std']:.4f}" for name, _ in ENTRIES)
            + (f" ({row['failed']} runs failed)" if row["failed"] else ""))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "noise_sweep.json").write_text(json.dumps({"key": key, "seeds": seeds, "rows": rows}, indent=1))
    fig = Figure(figsize=(10, 7), layout="constrained")
    axs = fig.subplots(2, 2).ravel()
    for ax, (name, title) in zip(axs, ENTRIES, strict=True):
        ax.errorbar([r["value"] for r in rows], [r[name]["mean"] for r in rows],
                    yerr=[r[name]["std"] for r in rows], marker="o", capsize=3)
        ax.set_xlabel(label)
        ax.set_ylabel(title)
        ax.grid(alpha=0.3)
    fig.suptitle(f"{args.scenario}: estimation error against {label}, mean ± std over {seeds} seeds")
    fig.savefig(out / "noise_sweep.png", dpi=120)
    print(f"plot: {out / 'noise_sweep.png'}")


if __name__ == "__main__":
    main()
