"""cablelift.Experiment, its run folder, the command line and sweeps."""

from __future__ import annotations

import json
import math
import os
import shutil
import importlib.util
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import cablelift
from cablelift import sweep, viz
from cablelift.experiment import Experiment, Result, RunFolderError, load_log
from cablelift.metrics import AXES, VELOCITY_AXES, compute

SHORT = {"trajectory.periods": 0.5}
LOG_ARRAYS = {
    # name: shape after the row count (n robots as "n")
    "t": (), "payload_position": (3,), "payload_quaternion_wxyz": (4,), "payload_velocity": (3,),
    "payload_angular_velocity": (3,), "payload_position_des": (3,), "payload_velocity_des": (3,),
    "payload_quaternion_wxyz_des": (4,), "est_payload_position": (3,),
    "est_payload_quaternion_wxyz": (4,), "est_payload_velocity": (3,),
    "est_payload_angular_velocity": (3,), "cable_direction": ("n", 3), "cable_rate": ("n", 3),
    "est_cable_direction": ("n", 3), "est_cable_rate": ("n", 3), "robot_position": ("n", 3),
    "cable_tension": ("n",), "rotor_speed": ("n", 4),
}


@pytest.fixture(scope="module")
def result() -> Result:
    return Experiment(cablelift.load_config("circle").with_overrides(SHORT)).run(progress=False)


@pytest.fixture(scope="module")
def folder(result: Result, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return result.save(tmp_path_factory.mktemp("run") / "circle")


def test_the_run_folder_holds_every_file_of_the_contract(folder: Path) -> None:
    names = {p.name for p in folder.iterdir()}
    assert names == {"metrics.json", "log.npz", "report.md", "plots", "recording.rrd"}
    plots = {p.name for p in (folder / "plots").iterdir()}
    from cablelift.report import FIGURES

    assert plots == {f"{name}.{fmt}" for name, _ in FIGURES for fmt in ("png", "pdf")}
    for p in plots:
        head = (folder / "plots" / p).read_bytes()[:8]
        assert head == (b"\x89PNG\r\n\x1a\n" if p.endswith(".png") else b"%PDF-1.4"[:5] + head[5:8]), p
    # The report shows every figure.
    report = (folder / "report.md").read_text()
    assert all(f"(plots/{name}.png)" in report for name, _ in FIGURES)
    assert not any(p.name.endswith(".part") for p in folder.rglob("*"))


def test_metrics_json_has_the_contract_layout(folder: Path, result: Result) -> None:
    m = json.loads((folder / "metrics.json").read_text())
    for table, axes in (("tracking", AXES), ("pose_estimation", AXES), ("velocity_estimation", VELOCITY_AXES)):
        assert set(m[table]) == set(axes)
        for a in axes:
            assert {"mean", "rmse", "std", "max"} <= set(m[table][a])
    assert [c["robot"] for c in m["cable"]] == [1, 2, 3]
    for c in m["cable"]:
        for q in ("angle", "rate"):
            assert {"mean", "std", "rmse"} <= set(c[q])
    assert set(m["window"]) == {"start_s", "end_s"} and m["window"]["end_s"] > m["window"]["start_s"]
    assert set(m["timing"]) == {"wall_s", "simulated_s", "realtime_factor"}
    t = m["timing"]
    assert t["realtime_factor"] == pytest.approx(t["simulated_s"] / t["wall_s"])
    assert (m["scenario"], m["seed"], m["robots"], m["measurement"]) == ("circle", 0, 3, "pixels")


def test_log_npz_has_one_row_per_control_step_and_gives_back_the_metrics(folder: Path, result: Result) -> None:
    log = load_log(folder)
    rows = len(log["t"])
    np.testing.assert_allclose(np.diff(log["t"]), 1.0 / 250.0, atol=1e-9)
    for name, shape in LOG_ARRAYS.items():
        expect = (rows, *[3 if s == "n" else s for s in shape])
        assert log[name].shape == expect, name
    again = compute(log)
    saved = json.loads((folder / "metrics.json").read_text())
    for table in ("tracking", "pose_estimation", "velocity_estimation"):
        for axis, values in again[table].items():
            for stat, v in values.items():
                assert saved[table][axis][stat] == pytest.approx(v, rel=1e-12)


def test_the_recording_is_a_valid_rerun_file(folder: Path) -> None:
    rerun = Path(sys.executable).with_name("rerun")
    assert rerun.exists(), "the rerun-sdk package installs the rerun command"
    done = subprocess.run([str(rerun), "rrd", "verify", str(folder / "recording.rrd")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr


def test_the_report_shows_every_table_entry_beside_the_paper(folder: Path, result: Result) -> None:
    text = (folder / "report.md").read_text()
    for title in ("Table II", "Table III", "Table IV", "Table V"):
        assert title in text
    m = result.metrics
    for a in AXES:
        assert f"{m['tracking'][a]['rmse']:.4f}" in text
        assert f"{m['pose_estimation'][a]['rmse']:.4f}" in text
    assert "0.1115" in text and "0.2005" in text  # the paper's circle x RMSE and wz RMSE
    assert "× real time" in text


def test_a_non_empty_folder_is_kept_unless_forced(result: Result, tmp_path: Path) -> None:
    out = tmp_path / "run"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    with pytest.raises(RunFolderError, match="not empty"):
        result.save(out, recording=False, plots=False)
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    result.save(out, force=True, recording=False, plots=False)
    assert (out / "metrics.json").exists() and (out / "notes.txt").read_text() == "mine"


def test_a_save_without_plots_or_recording_leaves_no_earlier_ones(folder: Path, result: Result,
                                                                 tmp_path: Path) -> None:
    out = tmp_path / "run"
    shutil.copytree(folder, out)
    assert (out / "recording.rrd").exists() and any((out / "plots").iterdir())
    result.save(out, force=True, recording=False, plots=False)
    assert sorted(p.name for p in out.iterdir()) == ["log.npz", "metrics.json", "report.md"]
    text = (out / "report.md").read_text()
    assert "plots/" not in text and "No figures were written" in text


def test_an_interrupted_save_leaves_no_metrics_json(result: Result, tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    def interrupted(*_: Any) -> None:
        raise KeyboardInterrupt

    out = tmp_path / "run"
    result.save(out, recording=False, plots=False)
    monkeypatch.setattr(viz, "record", interrupted)
    with pytest.raises(KeyboardInterrupt):
        result.save(out, force=True, plots=False)
    assert not (out / "metrics.json").exists()  # the old run's metrics went first
    assert not any(p.name.endswith(".part") for p in out.iterdir())


def _cli(*args: str, **kwargs: Any) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "cablelift", *args], capture_output=True, text=True,
                          timeout=300, **kwargs)


def test_the_command_line_writes_the_folder_and_refuses_to_overwrite_it(tmp_path: Path) -> None:
    out = tmp_path / "c"
    done = _cli("run", "circle", "--set", "trajectory.periods=0.5", "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert "Table V" in done.stdout and "0.2005" in done.stdout
    assert (out / "metrics.json").exists()
    again = _cli("run", "circle", "--set", "trajectory.periods=0.5", "--out", str(out))
    assert again.returncode == 2 and "--force" in again.stderr


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["run", "circel"], ["circle", "lissajous", "square4", "hexagon6"]),
        (["run", "circle", "--set", "payload.mas=1"], ["payload.mas", "unknown field"]),
        (["run", "circle", "--set", "payload.mass=heavy"], ["payload.mass"]),
        (["run", "circle", "--set", "payload.mass=-1"], ["payload.mass", "positive"]),
        (["sweep", "circle", "--seeds", "2", "--set", "noise.pixle=1"], ["noise.pixle"]),
    ],
)
def test_bad_input_is_named(args: list[str], words: list[str]) -> None:
    done = _cli(*args)
    assert done.returncode == 2
    for w in words:
        assert w in done.stderr


def test_ctrl_c_leaves_no_metrics_json(tmp_path: Path) -> None:
    # An images flight takes seconds: interrupt it midway.
    out = tmp_path / "c"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "cablelift", "run", "circle", "--measurement", "images",
                             "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    assert proc.stdout is not None
    proc.stdout.readline()  # the first line is printed before the flight starts
    time.sleep(1.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err
    assert not (out / "metrics.json").exists()


def test_scenarios_lists_every_built_in_one() -> None:
    done = _cli("scenarios")
    assert done.returncode == 0
    lines = done.stdout.strip().splitlines()
    assert [line.split()[0] for line in lines] == cablelift.builtin_scenarios()


def test_help_reads_like_a_man_page() -> None:
    top = _cli("--help").stdout
    assert "run folder" in top and "exit status" in top and "examples:" in top
    for command in ("run", "sweep", "scenarios", "show"):
        text = _cli(command, "--help").stdout
        assert text.startswith("usage: cablelift " + command)


def test_a_sweep_summarises_its_runs_and_matches_single_runs() -> None:
    config = cablelift.load_config("circle").with_overrides(SHORT)
    result = sweep.run(config, 3, workers=2, progress=False)
    assert [r["seed"] for r in result.runs] == [0, 1, 2] and not result.failures
    singles = [Experiment(config.with_overrides({"seed": s})).run(progress=False).metrics for s in range(3)]
    values = np.array([m["tracking"]["x"]["rmse"] for m in singles])
    s = result.summary["tracking.x.rmse"]
    # Each seed's flight is the same in a worker process as here.
    assert [r["metrics"]["tracking"]["x"]["rmse"] for r in result.runs] == list(values)
    assert s["mean"] == pytest.approx(values.mean()) and s["std"] == pytest.approx(values.std(ddof=1))
    assert s["n"] == 3
    assert "± " in result.table()


def test_a_failed_run_is_counted_not_hidden(monkeypatch: pytest.MonkeyPatch) -> None:
    original = Experiment.run

    def flaky(self: Experiment, progress: bool | None = None) -> Result:
        if self.config.seed == 1:
            raise cablelift.SimulationError("the payload left the arena")
        return original(self, progress)

    monkeypatch.setattr(Experiment, "run", flaky)
    result = sweep.run(cablelift.load_config("circle").with_overrides(SHORT), [0, 1, 2], workers=1,
                       progress=False)
    assert [r["seed"] for r in result.failures] == [1]
    assert "left the arena" in result.failures[0]["error"]
    assert result.summary["tracking.x.rmse"]["n"] == 2
    assert "1 did not" in result.table()


def test_ray_is_optional_and_named_when_missing() -> None:
    if importlib.util.find_spec("ray") is not None:
        pytest.skip("Ray is installed here")
    with pytest.raises(cablelift.InputError, match="cablelift\\[ray\\]"):
        sweep.run(cablelift.load_config("circle"), 1, executor="ray")


def test_nan_never_reaches_metrics_json(result: Result, tmp_path: Path) -> None:
    broken = Result(result.config, {**result.metrics, "payload_nees": math.nan}, result.log, result.summary)
    broken.save(tmp_path / "r", recording=False, plots=False)
    assert json.loads((tmp_path / "r" / "metrics.json").read_text())["payload_nees"] is None


def test_a_script_without_a_main_guard_can_sweep_on_workers(tmp_path: Path) -> None:
    # Spawned workers would run such a script again; the sweep keeps them from importing it.
    script = tmp_path / "study.py"
    script.write_text(
        "import cablelift\n"
        "config = cablelift.load_config('circle').with_overrides({'trajectory.periods': 0.2})\n"
        "study = cablelift.sweep.run(config, seeds=2, workers=2, progress=False)\n"
        "print('runs', [r['ok'] for r in study.runs])\n"
    )
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300,
                          cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip().splitlines() == ["runs [True, True]"]


def test_output_to_a_closed_pipe_is_not_an_error(tmp_path: Path) -> None:
    # The run goes on past its reader: it writes its folder and keeps its exit status.
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "cablelift", "run", "circle", "--set", "trajectory.periods=0.2",
                             "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})  # each line reaches the pipe
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.readline()
    proc.stdout.close()  # what `| head -1` does
    err = proc.stderr.read()
    assert proc.wait(timeout=120) == 0, err
    assert "Traceback" not in err and "BrokenPipeError" not in err, err
    assert json.loads((out / "metrics.json").read_text())["outcome"]["status"] == "completed"
