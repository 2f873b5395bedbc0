"""A flight that does not complete is reported as such everywhere: the command line's output and
exit status, metrics.json, report.md, FlightSummary and sweeps; and no statistic is made of an
empty trajectory window."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

import cablelift
from cablelift import sweep


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "cablelift", *args], capture_output=True, text=True, timeout=300)


def test_an_aborted_flight_is_exit_status_3_and_says_why_everywhere(tmp_path: Path) -> None:
    out = tmp_path / "run"
    # The paper's robots start 0.534 m apart and come closer as the cables take the load in
    # the take-off: a 0.53 m separation is allowed at the start and ends the flight then.
    done = _cli("run", "circle", "--set", "safety.min_robot_distance=0.53", "--out", str(out))
    assert done.returncode == 3, done.stderr
    assert "outcome: ABORTED: aborted at 1.112 s: robots 1 and 3 came 0.530 m apart" in done.stdout
    assert "the trajectory was never reached" in done.stdout
    assert "x — m" in done.stdout  # no error statistic of an empty window
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["outcome"]["status"] == "aborted" and metrics["outcome"]["reason"] == "robots_too_close"
    assert metrics["outcome"]["robot"] == 1 and metrics["outcome"]["trajectory_flown"] == 0.0
    assert metrics["tracking"]["x"]["rmse"] is None and metrics["window"]["start_s"] is None
    assert metrics["samples"] == 0
    report = (out / "report.md").read_text().splitlines()
    assert report[2].startswith("**Outcome: ABORTED**")
    assert "**" not in "\n".join(line for line in report if line.startswith("| x"))  # nothing beats the paper


def test_plans_beyond_the_rotors_are_refused_before_flying() -> None:
    for setting, words in (("payload.mass=0.53", ["team.robots[0]", "99.1 %", "97 %"]),
                           ("trajectory.radius=5", ["phase transfer", "more than its rotors give"])):
        done = _cli("run", "circle", "--set", setting)
        assert done.returncode == 2, done.stderr
        for w in words:
            assert w in done.stderr
        assert "outcome" not in done.stdout


def test_a_plan_near_the_limit_flies_with_a_warning() -> None:
    config = cablelift.load_config("circle").with_overrides({"payload.mass": 0.5})
    assert len(config.warnings) == 3 and "96.8 %" in config.warnings[0]
    with pytest.warns(UserWarning, match="96.8 %"):
        cablelift.Experiment(config.with_overrides({"trajectory.periods": 0.2})).run(progress=False)


def test_the_doubled_circle_reports_what_it_flew() -> None:
    # Whatever the doubled circle does, the report agrees with itself: completed means the
    # whole trajectory flown, anything else names its reason and the exit status is 3.
    config = cablelift.load_config("circle").with_overrides({"trajectory.period": 3.0, "trajectory.periods": 4})
    summary = cablelift.fly(config)
    if summary.outcome.completed:
        assert summary.outcome.trajectory_flown == 1.0
        assert summary.window[1] - summary.window[0] == pytest.approx(12.0, abs=0.01)
    else:
        assert summary.outcome.reason is not None and summary.outcome.time is not None
        assert summary.outcome.trajectory_flown < 1.0


def test_a_sweep_counts_aborted_runs_and_averages_only_completed_ones(monkeypatch: pytest.MonkeyPatch) -> None:
    # Seed 1's flight is made to abort for real (its robots come closer in the take-off than a
    # separation it is given); seed 0's completes.
    original = cablelift.Experiment.run

    def run(self: cablelift.Experiment, progress: bool | None = None) -> cablelift.Result:
        if self.config.seed == 1:
            self.config = self.config.with_overrides({"safety.min_robot_distance": 0.53})
        return original(self, progress)

    monkeypatch.setattr(cablelift.Experiment, "run", run)
    config = cablelift.load_config("circle").with_overrides({"trajectory.periods": 0.3})
    result = sweep.run(config, [0, 1], workers=1, progress=False)
    assert [r["seed"] for r in result.failures] == [1]
    failed = result.failures[0]
    assert failed["outcome"]["reason"] == "robots_too_close" and "did not complete" in failed["error"]
    assert result.summary["tracking.x.rmse"]["n"] == 1
    completed = next(r for r in result.runs if r["ok"])
    assert result.summary["tracking.x.rmse"]["mean"] == completed["metrics"]["tracking"]["x"]["rmse"]
    assert "1 of 2 runs completed, 1 did not (50 %)" in result.table()


def test_a_sweep_of_aborted_runs_only_has_no_statistic() -> None:
    config = cablelift.load_config("circle").with_overrides({"safety.min_robot_distance": 0.53})
    result = sweep.run(config, 2, workers=1, progress=False)
    assert len(result.failures) == 2 and result.summary == {}
    assert "no run completed: no statistic exists" in result.table()


def test_fly_and_metrics_json_agree_on_an_aborted_flight() -> None:
    # A trajectory 2 mm above the ground and a wind blowing down: the payload touches it.
    config = cablelift.load_config("circle").with_overrides({"trajectory.height": 0.002, "wind.velocity": [0, 0, -3]})
    summary = cablelift.fly(config)
    result = cablelift.Experiment(config).run(progress=False)
    assert summary.outcome == result.outcome and summary.outcome.reason == "payload_hit_ground"
    for table in ("tracking", "pose_estimation"):
        for axis, s in summary.metrics[table].items():
            a, b = s["rmse"], result.metrics[table][axis]["rmse"]
            assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-9)
