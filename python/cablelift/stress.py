"""A robustness study: each fault kind alone, over the same seeds, and what the team made of it.

    result = cablelift.stress.run(cablelift.load_config("circle"), seeds=20)
    print(result.table())

Every case of :func:`cases` gives the scenario one fault (or one condition of the world: a steady
wind, a lossy network) and flies it on seeds 0…N−1 beside the scenario as it is; a case's
``[[faults]]`` replace the scenario's own, so that each fault is flown alone. For each case
the table gives the share of flights that completed (a failure is counted, never averaged in),
the flights a team that lost robots (or a rotor) set down early and safely (``landed_early``,
touching down at no more than :data:`SAFE_TOUCHDOWN`), the payload's peak and RMS distance from its reference over
the trajectory (of the flights that completed: a statistic over no flight is shown as "—"), the
closest two robots came (over every flight), and how the other flights ended. The faults' times are drawn per seed inside the trajectory,
so a case is flown at many moments of it.

The robots are told of no fault. What they detect of one (missed messages, their own rotors,
their own tag) is what their on-board stack makes of their sensors.
"""

from __future__ import annotations

import collections
import dataclasses
import json
import math
import os
import statistics
from collections.abc import Callable
from pathlib import Path
from typing import Any

from cablelift import sweep
from cablelift._native import Config, InputError


#: The floor's friction the steady-wind case flies on when the scenario's floor is frictionless
#: (a plastic or wooden payload on a lab floor, μ ≈ 0.3–0.5).
WIND_FLOOR_FRICTION = 0.4

#: The fastest a payload may touch down for an early landing to count as safe, m/s.
SAFE_TOUCHDOWN = 0.5


@dataclasses.dataclass(frozen=True)
class Case:
    """One line of the study: ``name``, what it does in words, and the overrides that add it
    to a scenario."""

    name: str
    description: str
    overrides: dict[str, Any]


def _window(config: Config, duration: float) -> list[float]:
    """Start times, s into the trajectory, that keep a fault of ``duration`` s inside it with a
    second to spare at each end (for a trajectory too short for that, its middle)."""
    length = float(config.trajectory_duration)
    latest = length - duration - 1.0
    if latest <= 1.0:
        middle = max(0.0, 0.5 * (length - duration))
        return [middle, middle]
    return [1.0, latest]


def cases(config: Config) -> list[Case]:
    """The study's cases for ``config``'s team: every fault kind, and the steady wind and lossy
    network the scenario keys give. A robot lost needs a team of at least four (three cables at
    least must stay); the other faults hit the last robot, or all of them where so named."""
    n = int(config.robots)
    last = n - 1
    try:
        frictionless = float(config.get("physics.ground_friction")) == 0.0
    except InputError:  # not written: the default, frictionless
        frictionless = True
    every = list(range(n))
    lost = [Case("robot lost", f"robot {n} lost (rotors stop, cable released) at a random time",
                 {"faults": [{"kind": "robot_lost", "robots": [last], "start": _window(config, 0.0)}]})] if n >= 4 else []
    return [
        Case("none", "the scenario as it is", {}),
        Case("gust 3 m/s", "a 2 s gust of 3 m/s (1 − cos), horizontal",
             {"faults": [{"kind": "gust", "start": _window(config, 2.0), "duration": 2.0,
                          "speed": 3.0, "direction": [1.0, 1.0, 0.0]}]}),
        Case("steady wind 3 m/s", "a steady 3 m/s wind along x for the whole flight" + (
                 f" (on a floor with μ = {WIND_FLOOR_FRICTION}: on the scenario's frictionless one "
                 "the payload would slide downwind before the lift)" if frictionless else ""),
             {"wind.velocity": [3.0, 0.0, 0.0],
              **({"physics.ground_friction": WIND_FLOOR_FRICTION} if frictionless else {})}),
        Case("false detections 10 %", "every robot: 10 % of frames a false detection anywhere in the image",
             {"faults": [{"kind": "false_detections", "robots": every, "start": 0.0, "rate": 0.1,
                          "pattern": "random"}]}),
        Case("reflections 10 %", "every robot: 10 % of frames a reflection 25 px beside the tag",
             {"faults": [{"kind": "false_detections", "robots": every, "start": 0.0, "rate": 0.1,
                          "pattern": "reflection"}]}),
        Case("second tag 10 %", "every robot: 10 % of frames a second tag 0.6 m beside the payload",
             {"faults": [{"kind": "false_detections", "robots": every, "start": 0.0, "rate": 0.1,
                          "pattern": "second_tag"}]}),
        Case("message loss 60 %", "60 % of the robots' messages lost, the whole flight",
             {"network.loss": 0.6}),
        Case("link down 1 s", f"robot {n}'s links to all others down for 1 s",
             {"faults": [{"kind": "link", "robots": [last], "start": _window(config, 1.0),
                          "duration": 1.0, "loss": 1.0}]}),
        Case("camera blind 2 s", f"robot {n}'s camera sees nothing for 2 s",
             {"faults": [{"kind": "camera_blind", "robots": [last], "start": _window(config, 2.0),
                          "duration": 2.0}]}),
        Case("detection latency +0.1 s", f"robot {n}'s detections 0.1 s late for 2 s",
             {"faults": [{"kind": "detection_latency", "robots": [last], "start": _window(config, 2.0),
                          "duration": 2.0, "latency": 0.1}]}),
        Case("VIO jump 0.1 m", f"robot {n}'s VIO jumps 0.1 m sideways",
             {"faults": [{"kind": "vio_jump", "robots": [last], "start": _window(config, 0.0),
                          "offset": [0.1, 0.0, 0.0]}]}),
        Case("VIO drift 0.1 m/s", f"robot {n}'s VIO drifts at 0.1 m/s for 2 s",
             {"faults": [{"kind": "vio_drift", "robots": [last], "start": _window(config, 2.0),
                          "duration": 2.0, "drift": 0.1}]}),
        Case("VIO reset", f"robot {n}'s VIO restarts at its position in flight",
             {"faults": [{"kind": "vio_reset", "robots": [last], "start": _window(config, 0.0)}]}),
        Case("rotor at 70 %", f"one rotor of robot {n} at 70 % of its thrust for the rest of the flight",
             {"faults": [{"kind": "rotor", "robots": [last], "start": _window(config, 0.0),
                          "rotor": 0, "factor": 0.7}]}),
        Case("payload mass +20 %", "the payload 20 % heavier at a random time (a pick-up)",
             {"faults": [{"kind": "payload_mass", "start": _window(config, 0.0), "factor": 1.2}]}),
        *lost,
    ]


@dataclasses.dataclass(frozen=True)
class Line:
    """One case's flights, summarised."""

    case: Case
    flights: int
    completed: int
    landed_safely: int
    peak_error: float | None
    rms_error: float | None
    closest: float | None
    failures: dict[str, int]
    #: Of the flights whose fault started and has an on-board detector: how many, in how many
    #: it was noticed, and the median time from its start to the first notice, s.
    detectable: int
    detected: int
    time_to_detect: float | None
    #: Peers taken as silent that no fault explains, over every flight.
    false_alarms: int

    @property
    def success(self) -> float:
        return self.completed / self.flights if self.flights else math.nan


@dataclasses.dataclass(frozen=True)
class StressResult:
    scenario: str
    seeds: int
    lines: tuple[Line, ...]
    runs: dict[str, tuple[dict[str, Any], ...]]

    def table(self) -> str:
        """The study as a Markdown table, then what ended the failed flights."""
        def cell(v: float | None, digits: int = 3) -> str:
            return "—" if v is None or not math.isfinite(v) else f"{v:.{digits}f}"

        out = [f"## {self.scenario}: each fault alone, {self.seeds} seeds", "",
               "| case | completed | landed early, safely | peak error (m) | RMS error (m) | closest robots (m) "
               "| noticed | time to notice (s) | false alarms |",
               "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        for line in self.lines:
            noticed = f"{line.detected}/{line.detectable}" if line.detectable else "—"
            out.append(f"| {line.case.name} | {line.completed}/{line.flights} | {line.landed_safely} "
                       f"| {cell(line.peak_error)} | {cell(line.rms_error)} | {cell(line.closest)} "
                       f"| {noticed} | {cell(line.time_to_detect, 2)} | {line.false_alarms} |")
        failed = [line for line in self.lines if line.failures]
        out += ["", "Landed early, safely: a team that lost robots (or a rotor) set the payload down "
                f"before the trajectory's end, touching down at {SAFE_TOUCHDOWN} m/s or less."]
        out += ["", "Peak and RMS errors: the payload's distance from its reference over the "
                "trajectory, mean over the flights that completed; closest robots: over every "
                "flight. Noticed: of the flights whose fault started and that a robot can notice on "
                "board (its own tag gone; a peer's messages gone; a rotor of its own weak), those "
                "in which one did, and the median time from the fault's start to the first notice "
                "(— for the kinds nothing on board looks for: the team rides those out on its "
                "loops). False alarms: peers taken as silent, or rotors taken as weak, that no "
                "fault explains, over every flight."
                + (" Failed flights ended so:" if failed else " No flight failed.")]
        for line in failed:
            if line.failures:
                ends = "; ".join(f"{count}× {why}" for why, count in line.failures.items())
                out.append(f"- {line.case.name}: {ends}")
        return "\n".join(out)

    def to_dict(self) -> dict[str, Any]:
        return {"scenario": self.scenario, "seeds": self.seeds,
                "cases": [{"name": line.case.name, "description": line.case.description,
                           "overrides": line.case.overrides, "flights": line.flights,
                           "completed": line.completed, "landed_safely": line.landed_safely,
                           "peak_error": line.peak_error,
                           "rms_error": line.rms_error, "closest": line.closest,
                           "failures": line.failures, "detectable": line.detectable,
                           "detected": line.detected, "time_to_detect": line.time_to_detect,
                           "false_alarms": line.false_alarms,
                           "runs": list(self.runs[line.case.name])}
                          for line in self.lines]}

    def write(self, directory: str | os.PathLike[str]) -> Path:
        """Writes ``stress.md``, ``stress.json`` and ``stress.png`` (success rate and peak
        error per case) into ``directory``."""
        from cablelift.experiment import atomic_write_text, json_safe

        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "stress.md", self.table() + "\n")
        atomic_write_text(out / "stress.json", json.dumps(json_safe(self.to_dict()), indent=1) + "\n")
        self.plot(out / "stress.png")
        return out

    def plot(self, path: str | os.PathLike[str]) -> None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        names = [line.case.name for line in self.lines]
        fig, (a, b) = plt.subplots(1, 2, figsize=(12, 0.35 * len(names) + 1.5), sharey=True)
        y = range(len(names))
        a.barh(y, [100 * line.success for line in self.lines], color="tab:blue")
        a.set_xlim(0, 100)
        a.set_xlabel("flights completed (%)")
        a.set_yticks(list(y), names)
        a.invert_yaxis()
        b.barh(y, [line.peak_error if line.peak_error is not None else 0.0 for line in self.lines],
               color="tab:orange")
        b.set_xlabel("peak payload error, completed flights (m)")
        fig.suptitle(f"{self.scenario}: each fault alone, {self.seeds} seeds")
        fig.tight_layout()
        fig.savefig(path, dpi=120)
        plt.close(fig)


def _mean(values: list[float]) -> float | None:
    values = [v for v in values if math.isfinite(v)]
    return statistics.fmean(values) if values else None


def _safe_landing(run: dict[str, Any]) -> bool:
    """Whether the flight ended with the team setting the payload down early and slowly."""
    outcome = run.get("outcome") or {}
    touchdown = outcome.get("touchdown")
    return (outcome.get("reason") == "landed_early" and touchdown is not None
            and math.isfinite(touchdown) and touchdown <= SAFE_TOUCHDOWN)


def _detections(runs: tuple[dict[str, Any], ...]) -> tuple[int, int, float | None, int]:
    """Over ``runs``: the faults that started and have an on-board detector, how many of them
    were noticed, the median time to notice (s), and the false alarms."""
    detectable = detected = alarms = 0
    delays: list[float] = []
    for r in runs:
        faults = (r.get("metrics") or {}).get("faults") or {}
        alarms += len(faults.get("false_alarms", ()))
        for f in faults.get("faults", ()):
            if f.get("started") is None or f.get("detector") == "none":
                continue
            detectable += 1
            if f.get("time_to_detect") is not None:
                detected += 1
                delays.append(float(f["time_to_detect"]))
    return detectable, detected, (statistics.median(delays) if delays else None), alarms


def _reason(run: dict[str, Any]) -> str:
    """How a flight that failed ended: its outcome's reason and the robot it names, or the
    error that stopped it."""
    outcome = run.get("outcome") or {}
    reason = outcome.get("reason")
    if reason is None:
        return str(run.get("error", "unknown"))
    if reason == "landed_early":
        touchdown = outcome.get("touchdown")
        return f"landed early, touching down at {touchdown:.1f} m/s" if touchdown is not None else str(reason)
    robot = outcome.get("robot")
    return f"{reason} (robot {robot})" if robot is not None else str(reason)


def run(config: Config, seeds: int = 20, *, workers: int | None = None,
        progress: bool | None = None, only: list[str] | None = None,
        on_case: Callable[[Line], None] | None = None) -> StressResult:
    """Flies every case of :func:`cases` (or those named in ``only``) on seeds 0…``seeds``−1."""
    chosen = cases(config)
    if only:
        known = {c.name for c in chosen}
        unknown = [name for name in only if name not in known]
        if unknown:
            raise InputError(f"no stress case {unknown[0]!r}: the cases are {', '.join(sorted(known))}")
        chosen = [c for c in chosen if c.name in only]
    lines = []
    runs: dict[str, tuple[dict[str, Any], ...]] = {}
    for case in chosen:
        result = sweep.run(config.with_overrides(case.overrides) if case.overrides else config,
                           seeds, workers=workers, progress=progress)
        done = [r for r in result.runs if r.get("ok")]
        margins = [r.get("margins", {}) for r in done]
        closest = [r.get("margins", {}).get("min_robot_distance", math.nan) for r in result.runs]
        finite = [c for c in closest if c is not None and math.isfinite(c)]
        safe = [r for r in result.runs if not r.get("ok") and _safe_landing(r)]
        failures = collections.Counter(_reason(r) for r in result.runs
                                       if not r.get("ok") and not _safe_landing(r))
        detectable, detected, delay, alarms = _detections(result.runs)
        line = Line(
            case=case,
            flights=len(result.runs),
            completed=len(done),
            landed_safely=len(safe),
            peak_error=_mean([m.get("peak_error", math.nan) for m in margins]),
            rms_error=_mean([math.sqrt(sum(r["metrics"]["tracking"][a]["rmse"] ** 2 for a in "xyz"))
                             for r in done]),
            closest=min(finite) if finite else None,
            failures=dict(failures.most_common()),
            detectable=detectable,
            detected=detected,
            time_to_detect=delay,
            false_alarms=alarms,
        )
        lines.append(line)
        runs[case.name] = result.runs
        if on_case is not None:
            on_case(line)
    return StressResult(config.name, seeds, tuple(lines), runs)
