"""The ``cablelift`` command."""

from __future__ import annotations

import argparse
import io
import json
import os
import re
import sys
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

from cablelift import interrupts, paper, report
from cablelift._native import CableliftError, Config, InputError, __version__, builtin_scenarios, load_config
from cablelift.experiment import (
    Experiment,
    Result,
    RunFolderError,
    atomic_write_text,
    check_run_folder,
    estimated_run_bytes,
    json_safe,
)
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
  cablelift compare circle-real             the paper's algorithm and cablelift's in the unkind
                                            world, entry by entry beside the real flights
  cablelift stress circle --seeds 20        each fault kind alone (gusts, wind, false detections,
                                            message loss, a blind camera, VIO faults, a weak
                                            rotor, a payload mass change, a lost robot)
  cablelift scenarios                       list the built-in scenarios
  cablelift show my.toml --set payload.mass=0.3 --set team.robots[*].cable_length=1.0

run folder (--out DIR):
  metrics.json   Tables II–V, NEES, window, timing, scenario, seed, robots, measurement
  log.npz        one row per 4 ms control step: truth, reference, estimates, cables, rotors
  report.md      Tables II–V beside the paper's, the scenario's parameters, timing
  plots/*.png    the paper's Fig. 5–7, tensions, rotor speeds, estimation error with ±3σ
  recording.rrd  a Rerun recording: `rerun DIR/recording.rrd` to view it

exit status: 0 on success; 1 when runs of a sweep did not complete (they are listed with
their outcome); 2 on a bad scenario, bad arguments, or an output folder that cannot be
written (refused before flying; a failure while writing after the flight saves the run in a
temporary folder instead and names it); 3 when the flight did not complete (its outcome
says why and when; the run folder is still written); 130 on Ctrl-C and 143 on SIGTERM, with
no half-written file left and no worker process left behind.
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

    compare = sub.add_parser(
        "compare",
        help="fly the paper's algorithm and cablelift's on the same seeds, beside the real flights",
        description=(
            "Fly a scenario once per seed (0 … N−1) under algorithm = \"paper\" and under\n"
            "algorithm = \"cablelift\", in the same world, and print every entry of the paper's\n"
            "Tables II–V: the real flights' figure, each profile's mean over its completed\n"
            "flights, the paper profile's ratio to the real flights and cablelift's ratio to the\n"
            "paper profile. Flights that fail are counted and listed, not averaged in."
        ),
        epilog=(
            "examples:\n"
            "  cablelift compare circle-real --seeds 20\n"
            "  cablelift compare lissajous-real --seeds 20 --out runs/compare-lissajous\n\n"
            "With --out DIR: DIR/compare.md (the printed table) and DIR/compare.json."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    compare.add_argument("scenario", metavar="SCENARIO", help="built-in name or path to a .toml file")
    compare.add_argument("--seeds", type=int, default=20, metavar="N", help="number of seeds, 0 … N−1 (20)")
    compare.add_argument("--workers", type=int, metavar="W",
                         help="local worker processes (default: one per core)")
    compare.add_argument("--out", metavar="DIR", help="write compare.md and compare.json here")
    compare.add_argument("--force", action="store_true", help="overwrite an existing, non-empty --out")
    _add_run_options(compare, seed=False)
    _add_set(compare)
    compare.set_defaults(handler=_compare)

    stress = sub.add_parser(
        "stress",
        help="fly each fault kind alone over N seeds and tabulate what the team made of it",
        description=(
            "Fly a scenario once per seed (0 … N−1) with each case of cablelift.stress added\n"
            "alone — a gust, a steady wind, false detections, message loss, a link down, a blind\n"
            "camera, late detections, a VIO jump, drift or reset, a weak rotor, a payload mass\n"
            "change, a lost robot (teams of four or more) — and print per case the flights that\n"
            "completed, the payload's peak and RMS error over the trajectory (completed flights),\n"
            "the closest two robots came, and how the failed flights ended."
        ),
        epilog=(
            "examples:\n"
            "  cablelift stress circle --seeds 20\n"
            "  cablelift stress hexagon6 --seeds 20 --case \"robot lost\" --out runs/stress-hexagon\n\n"
            "With --out DIR: DIR/stress.md (the printed table), DIR/stress.json and DIR/stress.png."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    stress.add_argument("scenario", metavar="SCENARIO", help="built-in name or path to a .toml file")
    stress.add_argument("--seeds", type=int, default=20, metavar="N", help="number of seeds, 0 … N−1 (20)")
    stress.add_argument("--workers", type=int, metavar="W",
                        help="local worker processes (default: one per core)")
    stress.add_argument("--case", action="append", metavar="NAME",
                        help="fly only this case (repeatable; default: every case)")
    stress.add_argument("--out", metavar="DIR", help="write stress.md, stress.json and stress.png here")
    stress.add_argument("--force", action="store_true", help="overwrite an existing, non-empty --out")
    _add_run_options(stress, seed=False)
    _add_set(stress)
    stress.set_defaults(handler=_stress)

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
            "as TOML: every key and its value with the comments of the files it comes from\n"
            "(units, sources), ready to save and edit."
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


def _save(result: Result, out: str, force: bool) -> Path | None:
    """Writes the run folder; when that fails after the flight (the disk filled up, the
    folder was removed), writes it to a fresh temporary folder instead, says both and returns
    ``None``, so that the flight's results are not lost. Raises the original error when both
    fail, after printing the metrics."""
    try:
        return result.save(out, force=force)
    except RunFolderError as error:
        name = re.sub(r"[^A-Za-z0-9_.-]", "_", result.config.name)[:40]
        fallback = Path(tempfile.mkdtemp(prefix=f"cablelift-{name}-seed{result.config.seed}-"))
        try:
            result.save(fallback, force=True)
        except CableliftError:
            print("cablelift: the run folder and a temporary folder could not be written; the "
                  "metrics follow on standard output", file=sys.stderr)
            print(json.dumps(json_safe(result.metrics), indent=2))
            raise error from None
        print(f"cablelift: error: {error}", file=sys.stderr)
        print(f"cablelift: the run was saved to {fallback} instead", file=sys.stderr)
        return None


def _warn(config: Config) -> None:
    for warning in config.warnings:
        print(f"cablelift: warning: {warning}", file=sys.stderr)


def _run(args: argparse.Namespace) -> int:
    config = _configured(args)
    _warn(config)
    if args.out is not None:
        check_run_folder(args.out, args.force, needs_bytes=estimated_run_bytes(config))
    print(f"{config.name}: {config.robots} robots, {config.get('trajectory.kind')} trajectory, "
          f"state {config.get('state')}, measurement {config.get('measurement')}, seed {config.seed}")
    with warnings.catch_warnings():
        # The plan's warnings are printed above, once.
        for warning in config.warnings:
            warnings.filterwarnings("ignore", message=re.escape(warning), category=UserWarning)
        result = Experiment(config).run()
    s = result.summary
    m = result.metrics
    outcome = result.outcome
    if outcome.completed:
        print("outcome: completed")
    else:
        print(f"outcome: {outcome.status.upper()}: {outcome.message}")
        print("(the figures below cover only what was flown before the flight ended)")
    start, end = m["window"]["start_s"], m["window"]["end_s"]
    if m["samples"]:
        print(f"trajectory window {start:.2f}–{end:.2f} s ({100 * outcome.trajectory_flown:.0f} % of it "
              f"flown), robot 1's last phase '{s['last_phase']}'")
    else:
        print(f"the trajectory was never reached (robot 1's last phase '{s['last_phase']}'): no error "
              "statistic exists, — below")
    print("tracking RMSE:  " + "  ".join(
        f"{axis} {report.number(m['tracking'][axis]['rmse'])} {'m' if axis in 'xyz' else 'rad'}" for axis in AXES))
    print(f"cables taut throughout the window: {'yes' if s['all_taut'] else 'no'}; "
          f"largest cable angle {report.number(s['max_cable_angle'], '.3f')} rad")
    print(f"rotors at their limit: {report.number(100 * s['saturated_fraction'], '.2f')} % of the window")
    print(f"closest robots: {s['min_robot_distance']:.3f} m; "
          f"lowest landing gear: {s['min_gear_clearance']:.3f} m above the ground")
    if config.get("state") == "estimated":
        print()
        print(report.tables(m, str(config.get("trajectory.kind")), paper_flew=paper.flew(config)))
        print()
        print(f"payload filter NEES {report.number(m['payload_nees'], '.2f')} (12 dof); cable filters "
              + ", ".join(report.number(c["nees"], ".2f") for c in m["cable"]) + " (4 dof)")
    if "detection" in m:
        d = m["detection"]
        print(f"tag detection: {d['detected']}/{d['frames']} frames, centre error RMS "
              f"{d['error_rms_px']:.3f} px")
    t = m["timing"]
    print(f"simulated {t['simulated_s']:.1f} s in {t['wall_s']:.2f} s ({t['realtime_factor']:.1f}× real time)")
    if args.out is not None:
        folder = _save(result, args.out, args.force)
        if folder is None:
            return 2
        print(f"run folder: {folder} (metrics.json, log.npz, report.md, plots/, recording.rrd)")
    return 0 if outcome.completed else 3


def _sweep(args: argparse.Namespace) -> int:
    from cablelift import sweep

    config = _configured(args)
    _warn(config)
    if not 1 <= args.seeds <= sweep.MAX_SEEDS:
        raise InputError(f"--seeds must lie in 1 … {sweep.MAX_SEEDS}, got {args.seeds}")
    out = Path(args.out) if args.out is not None else None
    if out is not None:
        check_run_folder(out, args.force, needs_bytes=sweep.estimated_sweep_bytes(args.seeds))
    print(f"{config.name}: {args.seeds} seeds, {config.robots} robots, state {config.get('state')}, "
          f"measurement {config.get('measurement')}, executor {args.executor}")
    result = sweep.run(config, args.seeds, workers=args.workers, executor=args.executor,
                       address=args.address, out=out, force=args.force)
    text = result.table()
    print(text)
    if out is not None:
        try:
            result.write(out)
        except OSError as error:
            name = re.sub(r"[^A-Za-z0-9_.-]", "_", config.name)[:40]
            fallback = Path(tempfile.mkdtemp(prefix=f"cablelift-sweep-{name}-"))
            print(f"cablelift: error: cannot write {out}: {error.strerror or error}", file=sys.stderr)
            try:
                result.write(fallback)
                print(f"cablelift: the sweep's results were saved to {fallback} instead", file=sys.stderr)
            except OSError:
                print(json.dumps(json_safe(result.to_dict()), indent=1))
            return 2
        print(f"sweep folder: {out} (sweep.json, summary.txt, runs/seed-N.json)")
    return 0 if not result.failures else 1


def _compare(args: argparse.Namespace) -> int:
    from cablelift import compare, sweep

    config = _configured(args)
    _warn(config)
    if not 1 <= args.seeds <= sweep.MAX_SEEDS:
        raise InputError(f"--seeds must lie in 1 … {sweep.MAX_SEEDS}, got {args.seeds}")
    if args.out is not None:
        check_run_folder(args.out, args.force, needs_bytes=2 * sweep.estimated_sweep_bytes(args.seeds))
    print(f"{config.name}: the paper's algorithm and cablelift's, {args.seeds} seeds each")
    result = compare.run(config, args.seeds, workers=args.workers)
    print(result.table())
    if args.out is not None:
        result.write(args.out)
        print(f"comparison folder: {args.out} (compare.md, compare.json)")
    return 0 if not (result.failures("paper") or result.failures("cablelift")) else 1


def _stress(args: argparse.Namespace) -> int:
    from cablelift import stress, sweep

    config = _configured(args)
    _warn(config)
    if not 1 <= args.seeds <= sweep.MAX_SEEDS:
        raise InputError(f"--seeds must lie in 1 … {sweep.MAX_SEEDS}, got {args.seeds}")
    chosen = stress.cases(config)
    if args.case:
        known = {c.name for c in chosen}
        for name in args.case:
            if name not in known:
                raise InputError(f"no stress case {name!r}: the cases are {', '.join(sorted(known))}")
        chosen = [c for c in chosen if c.name in args.case]
    if args.out is not None:
        check_run_folder(args.out, args.force,
                         needs_bytes=len(chosen) * sweep.estimated_sweep_bytes(args.seeds))
    print(f"{config.name}: {len(chosen)} cases, {args.seeds} seeds each")

    def line(done: stress.Line) -> None:
        print(f"  {done.case.name}: {done.completed}/{done.flights} completed", flush=True)

    result = stress.run(config, args.seeds, workers=args.workers, progress=False,
                        only=[c.name for c in chosen], on_case=line)
    print()
    print(result.table())
    if args.out is not None:
        result.write(args.out)
        print(f"stress folder: {args.out} (stress.md, stress.json, stress.png)")
    # Every flight completed, or landed early and safely after losing robots.
    return 0 if all(line.completed + line.landed_safely == line.flights for line in result.lines) else 1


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
    print(config.to_toml(comments=True), end="")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    args = _parser().parse_args(argv)
    # Output that goes to a closed pipe (`cablelift run … | head`) is dropped: the run goes on,
    # writes its folder and keeps its exit status.
    stdout = sys.stdout
    if stdout is None:  # no standard output at all (fd 1 closed): print writes nowhere
        return _main(args)
    sys.stdout = _PipeSafe(stdout)
    try:
        return _main(args)
    finally:
        sys.stdout.flush()
        sys.stdout = stdout


def _main(args: argparse.Namespace) -> int:
    with interrupts.handled():
        try:
            status: int = args.handler(args)
        except CableliftError as error:
            if interrupts.received() is None:
                print(f"cablelift: error: {error}", file=sys.stderr)
                return 2
            status = 0  # an interrupt that became another error: reported below
        except KeyboardInterrupt:
            print("cablelift: interrupted; nothing more was written", file=sys.stderr)
            return interrupts.exit_status(interrupts.received())
        if interrupts.received() is not None:
            # Someone caught the interrupt on its way out; it still ends the run.
            print("cablelift: interrupted", file=sys.stderr)
            return interrupts.exit_status(interrupts.received())
    return status


class _PipeSafe(io.TextIOBase):
    """A text stream that forwards to `stream` until its reader goes away, and then sends the
    rest to nowhere (the file descriptor too, so that the interpreter's last flush is quiet)."""

    def __init__(self, stream: TextIO) -> None:
        super().__init__()
        self._stream = stream
        self._gone = False

    def _drop(self) -> None:
        self._gone = True
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, self._stream.fileno())
            os.close(devnull)
        except (OSError, ValueError):
            pass

    def write(self, text: str) -> int:
        if not self._gone:
            try:
                self._stream.write(text)
            except BrokenPipeError:
                self._drop()
        return len(text)

    def flush(self) -> None:
        if not self._gone:
            try:
                self._stream.flush()
            except BrokenPipeError:
                self._drop()

    def isatty(self) -> bool:
        return not self._gone and self._stream.isatty()

    def fileno(self) -> int:
        return self._stream.fileno()

    def writable(self) -> bool:
        return True

    @property
    def encoding(self) -> str:  # type: ignore[override]
        return str(getattr(self._stream, "encoding", "utf-8"))

    @property
    def errors(self) -> str | None:  # type: ignore[override]
        return getattr(self._stream, "errors", None)

    @property
    def buffer(self) -> Any:
        """The stream's bytes underneath, for code that writes bytes (not guarded)."""
        return self._stream.buffer


if __name__ == "__main__":
    sys.exit(main())
