"""The ``cablelift`` command."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from cablelift._native import CableliftError, Config, builtin_scenarios, load_config
from cablelift.paper import CABLE as PAPER_CABLE
from cablelift.paper import POSE_RMSE as PAPER_POSE
from cablelift.paper import TRACKING as PAPER_TRACKING
from cablelift.paper import VELOCITY_RMSE as PAPER_VELOCITY
from cablelift.world import AXES, FlightSummary, fly

DESCRIPTION = """\
cablelift flies a team of quadrotors that carry one rigid payload on cables, as in Li, Ge and
Loianno (RA-L 2021): every robot estimates its own cable and the payload from its own camera,
VIO and rotor speeds, and controls its part of the load.

A SCENARIO is the name of a built-in scenario (see `cablelift scenarios`) or the path of a TOML
scenario file, which may start with `extends = "circle"` and set only the keys it changes.
"""

EPILOG = """\
examples:
  cablelift run circle                      fly the paper's circle on on-board sensing, print
                                            Tables II–V beside the paper's
  cablelift run lissajous --set trajectory.periods=2
  cablelift scenarios                       list the built-in scenarios
  cablelift show circle                     print the circle scenario, every key resolved
  cablelift show my.toml --set payload.mass=0.3 --set team.robots[*].cable_length=1.0

exit status: 0 on success, 2 on a bad scenario or bad arguments.
"""


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="cablelift",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    run = sub.add_parser(
        "run",
        help="fly a scenario and print its tracking errors",
        description=(
            "Fly every phase of a scenario — rest, take-off until the cables are taut,\n"
            "calibration, lift, transfer, the trajectory, landing — in Rust, and print the\n"
            "payload's tracking RMSE over the trajectory window with the flight's margins.\n"
            "On on-board sensing (the default) also the paper's Tables II–V for this run:\n"
            "tracking, cable, pose and velocity estimation errors, beside the paper's figures."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    run.add_argument("scenario", metavar="SCENARIO", help="built-in name or path to a .toml file")
    run.add_argument("--seed", type=int, help="seed of the run (overrides the scenario's)")
    run.add_argument(
        "--state",
        choices=["truth", "estimated"],
        help="what the controllers read: the true state, or the robots' own estimates",
    )
    run.add_argument(
        "--measurement",
        choices=["pixels", "images"],
        help="camera measurements: the tag's projected pixel with noise (fast, in Rust), or "
        "rendered images searched by the roundel detector (the perception path)",
    )
    _add_set(run)
    run.set_defaults(handler=_run)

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


def _run(args: argparse.Namespace) -> int:
    config = _load(args)
    overrides: dict[str, object] = {}
    if args.seed is not None:
        overrides["seed"] = args.seed
    if args.state is not None:
        overrides["state"] = args.state
    if args.measurement is not None:
        overrides["measurement"] = args.measurement
    if overrides:
        config = config.with_overrides(overrides)
    print(f"{config.name}: {config.robots} robots, {config.get('trajectory.kind')} trajectory, "
          f"state {config.get('state')}, measurement {config.get('measurement')}")
    summary = fly(config)
    start, end = summary.window
    print(f"trajectory window {start:.2f}–{end:.2f} s, flight ended in phase '{summary.last_phase}'")
    print("tracking RMSE:  " + "  ".join(
        f"{axis} {summary.rmse[axis]:.4f} {'m' if axis in 'xyz' else 'rad'}" for axis in AXES))
    print(f"cables taut throughout the window: {'yes' if summary.all_taut else 'no'}; "
          f"largest cable angle {summary.max_cable_angle:.3f} rad")
    print(f"rotors at their limit: {100 * summary.saturated_fraction:.2f} % of the window")
    print(f"closest robots: {summary.min_robot_distance:.3f} m; "
          f"lowest landing gear: {summary.min_gear_clearance:.3f} m above the ground")
    if config.get("state") == "estimated":
        _print_tables(summary, config.get("trajectory.kind"))
    print(f"simulated {summary.simulated_s:.1f} s in {summary.wall_s:.3f} s "
          f"({summary.realtime_factor:.0f}× real time)")
    return 0


def _print_tables(summary: FlightSummary, kind: object) -> None:
    """Tables II–V of this run, with the paper's figures where it flew the same trajectory."""
    m = summary.metrics
    trajectory = str(kind)

    def paper(value: float | None) -> str:
        return f" ({value:.4f})" if value is not None else ""

    print("paper's figures in parentheses" if trajectory in PAPER_TRACKING
          else "the paper did not fly this trajectory")
    print("tracking mean/RMSE:  " + "  ".join(
        f"{a} {m['tracking'][a]['mean']:.4f}/{m['tracking'][a]['rmse']:.4f}"
        + (f" ({PAPER_TRACKING[trajectory][a][0]:.4f}/{PAPER_TRACKING[trajectory][a][1]:.4f})"
           if trajectory in PAPER_TRACKING else "")
        for a in AXES))
    for k, c in enumerate(m["cable"]):
        ref = PAPER_CABLE.get(trajectory, [])
        theirs = (f" ({ref[k][0]:.4f}/{ref[k][1]:.4f} rad, {ref[k][2]:.4f}/{ref[k][3]:.4f} 1/s)"
                  if k < len(ref) else "")
        print(f"cable {c['robot']} angle mean/std {c['angle']['mean']:.4f}/{c['angle']['std']:.4f} "
              f"rad, rate {c['rate']['mean']:.4f}/{c['rate']['std']:.4f} 1/s{theirs}; "
              f"filter NEES {c['nees']:.2f} (4 dof)")
    pose = PAPER_POSE.get(trajectory, {})
    print("pose estimation RMSE:  " + "  ".join(
        f"{a} {m['pose_estimation'][a]['rmse']:.4f}{paper(pose.get(a))}" for a in AXES))
    velocity = PAPER_VELOCITY.get(trajectory, {})
    print("velocity estimation RMSE:  " + "  ".join(
        f"{a} {m['velocity_estimation'][a]['rmse']:.4f}{paper(velocity.get(a))}"
        for a in ("vx", "vy", "vz", "wx", "wy", "wz")))
    print(f"payload filter NEES {m['payload_nees']:.2f} (12 dof)")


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
    return status


if __name__ == "__main__":
    sys.exit(main())
