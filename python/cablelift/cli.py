"""The ``cablelift`` command."""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from cablelift import report
from cablelift._native import CableliftError, Config, __version__, builtin_scenarios, load_config
from cablelift.experiment import Experiment, check_run_folder, json_safe
from cablelift.metrics import AXES

DESCRIPTION = """\
cablelift flies a team of quadrotors that carry one rigid payload on cables, as in Li, Ge and
Loianno (RA-L 2021): every robot estimates its own cable and the payload from its own camera,
VIO and rotor speeds, and controls its part of the load.

A SCENARIO is the name of a built-in scenario (see `cablelift scenarios`) or the path of a TOML
scenario file, which may start with `extends = "circle"` and set only the keys it changes.
"""

EPILOG = """\
examples:
  cablelift run circle --out runs/circle    fly the paper's circle on on-board sensing, print
                                            Tables II–V beside the paper's, and write the run
                                            folder (metrics, log, report, plots, recording)
  cablelift run circle --measurement images --out runs/circle-images
  cablelift run lissajous --set trajectory.periods=2
  cablelift sweep circle --seeds 20         20 seeds on every core: mean ± std of each entry
  cablelift scenarios                       list the built-in scenarios
  cablelift show my.toml --set payload.mass=0.3 --set team.robots[*].cable_length=1.0

run folder (--out DIR):
  metrics.json   Tables II–V, NEES, window, timing, scenario, seed, robots, measurement
  log.npz        one row per 4 ms control step: truth, reference, estimates, cables, rotors
  report.md      Tables II–V beside the paper's, the scenario's parameters, timing
  plots/*.png    the paper's Fig. 5–7, tensions, rotor speeds, estimation error with ±3σ
  recording.rrd  a Rerun recording: `rerun DIR/recording.rrd` to view it

exit status: 0 on success, 1 when runs of a sweep failed (they are listed), 2 on a bad
scenario, bad arguments or a folder that would be overwritten, 130 when interrupted (Ctrl-C:
no half-written metrics.json is left).
"""


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="cablelift",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"cablelift {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    run = sub.add_parser(
        "run",
        help="fly a scenario, print Tables II–V and write its run folder",
        description=(
            "Fly every phase of a scenario — rest, take-off until the cables are taut,\n"
            "calibration, lift, transfer, the trajectory, landing — and print the payload's\n"
            "tracking RMSE over the trajectory window with the flight's margins, and the\n"
            "paper's Tables II–V for this run beside the paper's figures. With --out, write\n"
            "the run folder. A progress bar is shown when stderr is a terminal."
        ),
        epilog=(
            "The flight runs in Rust; in images mode Python renders every camera frame and\n"
            "the roundel detector finds the tag in it (about 6x real time).\n\n"
            "examples:\n"
            "  cablelift run circle --out runs/circle\n"
            "  cablelift run circle --seed 3 --measurement images --out runs/c3 --force\n"
            "  cablelift run hexagon6 --state truth\n"
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    run.add_argument("scenario", metavar="SCENARIO", help="built-in name or path to a .toml file")
    run.add_argument("--out", metavar="DIR", help="write the run folder here (created if missing)")
    run.add_argument("--force", action="store_true",
                     help="overwrite the run in an existing, non-empty --out folder")
    _add_run_options(run)
    _add_set(run)
    run.set_defaults(handler=_run)

    sweep = sub.add_parser(
        "sweep",
        help="fly a scenario on many seeds in parallel and summarise every table entry",
        description=(
            "Fly a scenario once per seed (0 … N−1), in parallel on the local cores or on an\n"
            "existing Ray cluster, and print the mean ± std of every entry of Tables II–V and\n"
            "of the filters' NEES over the runs. Runs that fail are counted and listed with\n"
            "their seed and error, not dropped. The same seeds give the same numbers on\n"
            "either executor."
        ),
        epilog=(
            "examples:\n"
            "  cablelift sweep circle --seeds 20\n"
            "  cablelift sweep circle --seeds 50 --set noise.pixel=1.0 --workers 8 --out sweeps/p1\n"
            "  cablelift sweep lissajous --seeds 100 --executor ray --address auto\n\n"
            "With --out DIR: DIR/sweep.json (every run's metrics and the summary) and\n"
            "DIR/summary.txt (the printed summary)."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sweep.add_argument("scenario", metavar="SCENARIO", help="built-in name or path to a .toml file")
    sweep.add_argument("--seeds", type=int, required=True, metavar="N", help="number of seeds, 0 … N−1")
    sweep.add_argument("--workers", type=int, metavar="W",
                       help="local worker processes (default: one per core)")
    sweep.add_argument("--executor", choices=["local", "ray"], default="local",
                       help="where the runs go: local processes, or a Ray cluster "
                       '(pip install "cablelift[ray]")')
    sweep.add_argument("--address", metavar="ADDR",
                       help="the Ray cluster's address, as for ray.init (e.g. auto, ray://host:10001)")
    sweep.add_argument("--out", metavar="DIR", help="write sweep.json and summary.txt here")
    sweep.add_argument("--force", action="store_true", help="overwrite an existing, non-empty --out")
    _add_run_options(sweep, seed=False)
    _add_set(sweep)
    sweep.set_defaults(handler=_sweep)

    scenarios = sub.add_parser(
        "scenarios",
        help="list the built-in scenarios, one line each",
        description="List the built-in scenarios with the number of robots and what they fly.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    scenarios.set_defaults(handler=_scenarios)

    show = sub.add_parser(
        "show",
        help="print a scenario with every key resolved",
        description=(
            "Load a scenario, resolve `extends` and --set overrides, validate it, and print it\n"
            "as TOML: every key and its value, ready to save and edit."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    show.add_argument("scenario", metavar="SCENARIO", help="built-in name or path to a .toml file")
    _add_set(show)
    show.set_defaults(handler=_show)
    return parser


def _add_run_options(parser: argparse.ArgumentParser, *, seed: bool = True) -> None:
    if seed:
        parser.add_argument("--seed", type=int, help="seed of the run (overrides the scenario's)")
    parser.add_argument(
        "--state",
        choices=["truth", "estimated"],
        help="what the controllers read: the true state, or the robots' own estimates",
    )
    parser.add_argument(
        "--measurement",
        choices=["pixels", "images"],
        help="camera measurements: the tag's projected pixel with noise (fast, in Rust), or "
        "rendered images searched by the roundel detector (the perception path)",
    )


def _add_set(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help=(
            "override one key (repeatable): a key path such as team.robots[2].mass or "
            "gains.payload.kp, and a TOML value (0.3, [1, 2, 3], true) or a bare word"
        ),
    )


def _load(args: argparse.Namespace) -> Config:
    config = load_config(args.scenario)
    if args.set:
        config = config.with_assignments(args.set)
    return config


def _configured(args: argparse.Namespace) -> Config:
    config = _load(args)
    overrides: dict[str, object] = {}
    if getattr(args, "seed", None) is not None:
        overrides["seed"] = args.seed
    if args.state is not None:
        overrides["state"] = args.state
    if args.measurement is not None:
        overrides["measurement"] = args.measurement
    return config.with_overrides(overrides) if overrides else config


def _check_out(out: str | None, force: bool) -> None:
    """Refuses a non-empty output folder before a long run, not after it."""
    if out is not None:
        check_run_folder(out, force)


def _run(args: argparse.Namespace) -> int:
    config = _configured(args)
    _check_out(args.out, args.force)
    print(f"{config.name}: {config.robots} robots, {config.get('trajectory.kind')} trajectory, "
          f"state {config.get('state')}, measurement {config.get('measurement')}, seed {config.seed}")
    result = Experiment(config).run()
    s = result.summary
    m = result.metrics
    start, end = m["window"]["start_s"], m["window"]["end_s"]
    print(f"trajectory window {start:.2f}–{end:.2f} s, flight ended in phase '{s['last_phase']}'")
    print("tracking RMSE:  " + "  ".join(
        f"{axis} {m['tracking'][axis]['rmse']:.4f} {'m' if axis in 'xyz' else 'rad'}" for axis in AXES))
    print(f"cables taut throughout the window: {'yes' if s['all_taut'] else 'no'}; "
          f"largest cable angle {s['max_cable_angle']:.3f} rad")
    print(f"rotors at their limit: {100 * s['saturated_fraction']:.2f} % of the window")
    print(f"closest robots: {s['min_robot_distance']:.3f} m; "
          f"lowest landing gear: {s['min_gear_clearance']:.3f} m above the ground")
    if config.get("state") == "estimated":
        print()
        print(report.tables(m, str(config.get("trajectory.kind"))))
        print()
        print(f"payload filter NEES {m['payload_nees']:.2f} (12 dof); cable filters "
              + ", ".join(f"{c['nees']:.2f}" for c in m["cable"]) + " (4 dof)")
    if "detection" in m:
        d = m["detection"]
        print(f"tag detection: {d['detected']}/{d['frames']} frames, centre error RMS "
              f"{d['error_rms_px']:.3f} px")
    t = m["timing"]
    print(f"simulated {t['simulated_s']:.1f} s in {t['wall_s']:.2f} s ({t['realtime_factor']:.1f}× real time)")
    if args.out is not None:
        folder = result.save(args.out, force=args.force)
        print(f"run folder: {folder} (metrics.json, log.npz, report.md, plots/, recording.rrd)")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from cablelift import sweep

    config = _configured(args)
    _check_out(args.out, args.force)
    print(f"{config.name}: {args.seeds} seeds, {config.robots} robots, state {config.get('state')}, "
          f"measurement {config.get('measurement')}, executor {args.executor}")
    result = sweep.run(config, args.seeds, workers=args.workers, executor=args.executor,
                       address=args.address)
    text = result.table()
    print(text)
    if args.out is not None:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "summary.txt").write_text(text + "\n", encoding="utf-8")
        tmp = out / ".sweep.json.part"
        tmp.write_text(json.dumps(json_safe(result.to_dict()), indent=1) + "\n", encoding="utf-8")
        os.replace(tmp, out / "sweep.json")
        print(f"sweep folder: {out} (sweep.json, summary.txt)")
    return 0 if not result.failures else 1


def _scenarios(args: argparse.Namespace) -> int:
    names = builtin_scenarios()
    width = max(len(n) for n in names)
    for name in names:
        config = load_config(name)
        print(f"{name:<{width}}  {config.robots} robots  {config.description}")
    return 0


def _show(args: argparse.Namespace) -> int:
    config = _load(args)
    print(f"# {config.name}: {config.description}")
    print(f"# from {config.origin}")
    print(config.to_toml(), end="")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    args = _parser().parse_args(argv)
    try:
        status: int = args.handler(args)
    except CableliftError as error:
        print(f"cablelift: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("cablelift: interrupted; nothing more was written", file=sys.stderr)
        return 130
    return status


if __name__ == "__main__":
    sys.exit(main())
