"""Reproduce the paper's Tables II–V for both of its flights, the circle and the lissajous.

    python examples/reproduce_tables.py [--seeds 10] [--workers 2] [--out runs/tables] [--quick]

Each flight is flown on ``--seeds`` seeds (in parallel); the printed tables give the mean ± std
over the seeds beside the paper's figures, and ``OUT/tables.md`` keeps them. ``OUT/circle`` and
``OUT/lissajous`` are the run folders of seed 0 (report, plots, recording). Edit FLIGHTS to add
your own variants (a ``--set``-style list of assignments per flight).

``--quick`` flies two seeds of a quarter of each trajectory (for CI).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cablelift
from cablelift import paper, sweep

#: name -> (scenario, assignments)
FLIGHTS: dict[str, tuple[str, list[str]]] = {
    "circle": ("circle", []),
    "lissajous": ("lissajous", []),
}

AXES = ("x", "y", "z", "roll", "pitch", "yaw")
VELOCITY = ("vx", "vy", "vz", "wx", "wy", "wz")


def cell(summary: dict[str, dict[str, float]], key: str, reference: float | None) -> str:
    s = summary[key]
    ours = f"{s['mean']:.4f} ± {s['std']:.4f}"
    if reference is None:
        return f"{ours} | –"
    return f"{'**' + ours + '**' if s['mean'] < reference else ours} | {reference:.4f}"


def tables(name: str, result: sweep.SweepResult, kind: str) -> str:
    s = result.summary
    ref = paper.entries(kind)
    ok = len(result.runs) - len(result.failures)

    def c(key: str) -> str:
        return cell(s, key, ref.get(key))

    lines = [f"## {name}: mean ± std over {ok} seeds ({len(result.failures)} failed), paper beside", ""]
    lines += ["Table II, tracking error", "", "| axis | mean | paper | RMSE | paper |", "|---|---|---|---|---|"]
    lines += [f"| {a} | {c(f'tracking.{a}.mean')} | {c(f'tracking.{a}.rmse')} |" for a in AXES]
    lines += ["", "Table III, cable estimation error", "",
              "| robot | e_angle mean | paper | e_angle std | paper | e_ξ̇ mean | paper | e_ξ̇ std | paper |",
              "|---|---|---|---|---|---|---|---|---|"]
    k = 1
    while f"cable.{k}.angle.mean" in s:
        cells = [c(f"cable.{k}.{q}") for q in ("angle.mean", "angle.std", "rate.mean", "rate.std")]
        lines.append(f"| {k} | " + " | ".join(cells) + " |")
        k += 1
    lines += ["", "Table IV, pose estimation RMSE", "", "| axis | RMSE | paper |", "|---|---|---|"]
    lines += [f"| {a} | {c(f'pose_estimation.{a}.rmse')} |" for a in AXES]
    lines += ["", "Table V, velocity estimation RMSE", "", "| axis | RMSE | paper |", "|---|---|---|"]
    lines += [f"| {a} | {c(f'velocity_estimation.{a}.rmse')} |" for a in VELOCITY]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--workers", type=int, default=None, help="local processes (default: the cores)")
    parser.add_argument("--out", default="runs/tables")
    parser.add_argument("--quick", action="store_true", help="two seeds of a quarter trajectory (for CI)")
    args = parser.parse_args()
    seeds = 2 if args.quick else args.seeds
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    text = ["# Tables II–V of Li, Ge and Loianno (RA-L 2021), reproduced\n"]
    for name, (scenario, assignments) in FLIGHTS.items():
        config = cablelift.load_config(scenario).with_assignments(assignments)
        if args.quick:
            config = config.with_overrides({"trajectory.periods": 0.25})
        result = sweep.run(config, seeds, workers=args.workers)
        part = tables(name, result, str(config.get("trajectory.kind")))
        print(part)
        text.append(part)
        cablelift.Experiment(config).run().save(out / name, force=True)
    (out / "tables.md").write_text("\n".join(text), encoding="utf-8")
    print(f"tables: {out / 'tables.md'}; run folders of seed 0: {out / 'circle'}, {out / 'lissajous'}")


if __name__ == "__main__":
    main()
