"""How fast whole closed-loop flights run on one core, against real time.

    python benchmarks/loop_speed.py [SCENARIO ...] [--flights 15] [--target 100] [--both]

Flies each scenario (default: ``circle``, ``circle-real`` and ``lissajous-real``) ``--flights``
times in this process (with ``--both``, under each algorithm profile, ``paper`` and
``cablelift``, instead of the scenario's own), one after the other (seeds 0…4 in turn), the scenarios interleaved so
that a slow spell of a shared machine falls on all of them alike, and prints for each the
median, first and third quartile of its flights' real-time factor (simulated seconds per wall
second, take-off to landing, every robot's on-board stack and the plant in Rust) beside the
target. The figure is a median over flights measured in one run: quote it with its quartiles,
not as a single fastest time.
"""

from __future__ import annotations

import argparse
import statistics

import cablelift


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenarios", nargs="*", default=["circle", "circle-real", "lissajous-real"])
    parser.add_argument("--flights", type=int, default=15)
    parser.add_argument("--target", type=float, default=100.0, help="real-time factor to compare with")
    parser.add_argument("--both", action="store_true",
                        help="fly each scenario under both algorithm profiles")
    args = parser.parse_args()
    if args.flights < 1:
        parser.error("--flights must be at least 1")
    configs = {}
    for name in args.scenarios:
        config = cablelift.load_config(name)
        if args.both:
            for profile in ("paper", "cablelift"):
                configs[f"{name} ({profile})"] = config.with_overrides({"algorithm": profile})
        else:
            configs[name] = config
    factors: dict[str, list[float]] = {name: [] for name in configs}
    outcomes: dict[str, list[str]] = {name: [] for name in configs}
    for i in range(args.flights):
        for name, config in configs.items():
            summary = cablelift.fly(config.with_overrides({"seed": i % 5}))
            factors[name].append(summary.realtime_factor)
            outcomes[name].append(summary.outcome.status)
    print(f"{args.flights} flights each, one core, real-time factor (target {args.target:g}×)")
    for name, f in factors.items():
        q1, median, q3 = statistics.quantiles(f, n=4) if len(f) > 1 else (f[0], f[0], f[0])
        done = sum(1 for o in outcomes[name] if o == "completed")
        verdict = "meets" if median >= args.target else "below"
        print(f"  {name:26s} median {median:6.1f}×  quartiles {q1:6.1f}–{q3:6.1f}×  "
              f"{verdict} the target  ({done}/{len(f)} completed)")


if __name__ == "__main__":
    main()
