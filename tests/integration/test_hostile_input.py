"""What hostile input does: every case ends in a clean CableliftError or a named flight
outcome within seconds, never a crash, a hang or a lost result.

Cases that once crashed the interpreter (unbounded recursion) or hung it (an SVD that never
converged on a non-finite covariance) run in a child process with a time limit, so that a
regression fails the test instead of killing or freezing the suite.
"""

from __future__ import annotations

import errno
import json
import os
import re
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import cablelift
from cablelift import cli, experiment, viz
from cablelift.experiment import Experiment, Result, RunFolderError

SHORT = {"trajectory.periods": 0.3}


def _child(code: str, timeout: float = 60.0) -> subprocess.CompletedProcess[str]:
    """Runs ``code`` in a fresh interpreter; a crash shows as a negative return code."""
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          timeout=timeout)


def _cli(*args: str, timeout: float = 120.0) -> tuple[subprocess.CompletedProcess[str], float]:
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "cablelift", *args], capture_output=True, text=True,
                          timeout=timeout)
    return done, time.perf_counter() - start


# --- values that nest without end --------------------------------------------------------------

def test_a_key_path_of_twenty_thousand_segments_is_refused_on_the_command_line() -> None:
    key = ".".join(["a"] * 20000)
    for command in (["show", "circle"], ["run", "circle"], ["sweep", "circle", "--seeds", "1"]):
        done, _ = _cli(*command, "--set", f"{key}=1", timeout=60)
        assert done.returncode == 2, done.stderr[-500:]
        assert "more than 32 segments" in done.stderr
        assert len(done.stderr) < 1000  # the key is named by its start, not printed whole


def test_deep_and_cyclic_values_are_config_errors_not_crashes() -> None:
    done = _child("""
        import cablelift
        c = cablelift.Config.default()
        key = ".".join(["a"] * 20000)
        cases = {}
        cyclic = []; cyclic.append(cyclic)
        cyclic_dict = {}; cyclic_dict["x"] = cyclic_dict
        deep_list = 1.0
        for _ in range(6900): deep_list = [deep_list]
        deep_dict = {}
        node = deep_dict
        for _ in range(4650): node["a"] = {}; node = node["a"]
        calls = {
            "with_assignments": lambda: c.with_assignments([key + "=1"]),
            "with_overrides key": lambda: c.with_overrides({key: 1}),
            "cyclic list": lambda: c.with_overrides({"payload.mass": cyclic}),
            "cyclic dict": lambda: c.with_overrides({"payload": cyclic_dict}),
            "deep list": lambda: c.with_overrides({"payload.mass": deep_list}),
            "deep dict": lambda: c.with_overrides({"payload": deep_dict}),
            "from_dict deep": lambda: cablelift.Config.from_dict({"extends": "circle", "x": deep_dict}),
            "from_dict deep list": lambda: cablelift.Config.from_dict({"extends": "circle", "x": deep_list}),
            "from_dict cyclic": lambda: cablelift.Config.from_dict(cyclic_dict),
            "toml deep array": lambda: cablelift.Config.from_toml("x = " + "[" * 5000 + "]" * 5000),
            "toml deep table": lambda: cablelift.Config.from_toml("x = " + "{a = " * 3000 + "1" + "}" * 3000),
            "toml long dotted key": lambda: cablelift.Config.from_toml(key + " = 1"),
        }
        for name, call in calls.items():
            try:
                call()
                print(name, "ACCEPTED")
            except cablelift.CableliftError as e:
                print(name, "->", type(e).__name__)
    """)
    assert done.returncode == 0, done.stderr[-2000:]
    lines = done.stdout.strip().splitlines()
    assert len(lines) == 12, done.stdout
    for line in lines:
        # Malformed key paths are InputErrors, values a scenario cannot hold ConfigErrors.
        assert line.endswith(("-> ConfigError", "-> InputError")), line


# --- flights whose filters once spun forever ---------------------------------------------------

HANGS = [
    ("circle", ["rates.imu=10"]),
    ("circle", ["rates.imu=5"]),
    ("circle", ["rates.imu=2"]),
    ("circle", ["rates.imu=0.5"]),
    ("circle", ["team.airframe.rotor.time_constant=1"]),
    ("circle", ["noise.vio_position=1000"]),
    ("circle", ["noise.vio_drift_scale=1e9"]),
    ("square4", ["team.airframe.rotor.moment_coefficient=1e9"]),
    # Cable EKFs that do not recover from their gates: those flights' filters still lose their
    # cables (with the recovery, seed 3 completes).
    ("circle", ["wind.gust_std=3", "seed=2", "state=truth", "estimation.cable.recover=false"]),
    ("circle", ["wind.gust_std=3", "seed=3", "state=truth", "estimation.cable.recover=false"]),
]


@pytest.mark.parametrize(("scenario", "sets"), HANGS, ids=[" ".join(s) for _, s in HANGS])
def test_a_flight_whose_filter_fails_ends_with_a_named_outcome_in_seconds(scenario: str,
                                                                              sets: list[str]) -> None:
    args = ["run", scenario]
    for s in sets:
        args += ["--set", s]
    done, wall = _cli(*args, timeout=60)
    assert wall < 10.0
    assert done.returncode == 3, (done.stdout[-1000:], done.stderr[-1000:])
    outcome = next(line for line in done.stdout.splitlines() if line.startswith("outcome:"))
    # Which failure comes first depends on the case (a filter diverging, a robot falling to the
    # ground or two robots closing in on filters that lag); each is named with its time.
    assert "ABORTED: aborted at" in outcome


def test_the_diverged_outcome_names_robot_filter_and_time() -> None:
    # Gusts of 3 m/s on true state: the controllers fly on the truth, but the filters run on
    # their sensors (cable EKFs that do not recover from their gates), and one of them leaves
    # its domain (which one first is the filters' own business; the outcome must name it).
    config = cablelift.load_config("circle").with_overrides(
        {"state": "truth", "wind.gust_std": 3.0, "estimation.cable.recover": False})
    result = Experiment(config).run(progress=False)
    outcome = result.outcome
    assert not outcome.completed and outcome.status == "aborted"
    assert outcome.reason == "diverged" and outcome.robot in (1, 2, 3)
    assert (f"robot {outcome.robot}'s payload ESKF diverged" in outcome.message
            or f"robot {outcome.robot}'s cable EKF diverged" in outcome.message)
    assert "the step was undone" in outcome.message
    assert outcome.time is not None and 2.0 < outcome.time < config.time_limit
    assert result.metrics["outcome"]["reason"] == "diverged"
    summary = cablelift.fly(config)
    assert summary.outcome == outcome


@pytest.mark.parametrize(("key", "value", "named"), [
    ("phases.landing", 1e150, "phases.landing"),
    ("phases.rest", 3590.0, "phases.rest"),
    ("trajectory.periods", 400, "trajectory"),
])
def test_a_plan_longer_than_an_hour_is_refused_and_names_its_longest_part(key: str, value: float, named: str) -> None:
    config = cablelift.load_config("lissajous")
    planned = config.with_overrides({key: 1.0}).planned_duration
    assert planned < 3600.0
    with pytest.raises(cablelift.ModelError, match=rf"{re.escape(named)}: the flight plan would last .* 3600 s"):
        config.with_overrides({key: value})


@pytest.mark.parametrize("key", ["phases.lift", "phases.landing"])
@pytest.mark.parametrize("value", [5e-324, 1e-6, 0.003])
def test_a_segment_shorter_than_a_control_period_is_refused(key: str, value: float) -> None:
    # 4 ms at 250 Hz: a shorter lift or landing could not be followed, and sampling it for
    # the feasibility check would never end.
    with pytest.raises(cablelift.ModelError, match=rf"{re.escape(key)}: a segment of .* one control period"):
        cablelift.load_config("circle").with_overrides({key: value})
    # One control period passes this check; the rotors are the next one (a 4 ms lift needs
    # more than they give; a 4 ms landing, a descent, is left to the flight's outcome).
    if key == "phases.lift":
        with pytest.raises(cablelift.ModelError, match="maximum thrust"):
            cablelift.load_config("circle").with_overrides({key: 0.004})
    else:
        cablelift.load_config("circle").with_overrides({key: 0.004})


def test_an_absurd_initial_rate_is_refused_by_the_scenario_and_by_the_filter() -> None:
    with pytest.raises(cablelift.ModelError, match="estimation.cable.initial_rate"):
        cablelift.load_config("circle").with_overrides({"estimation.cable.initial_rate": 1e150})
    with pytest.raises(cablelift.InputError, match="initial_rate"):
        cablelift.estimation.CableEkf(0.25, 0.5, initial_rate=1e200)


def test_filters_refuse_what_would_make_them_non_finite() -> None:
    ekf = cablelift.estimation.CableEkf(0.25, 0.5)
    eye = np.eye(3)
    with pytest.raises(cablelift.InputError, match="sigma_rate"):
        ekf.reset(0.0, [0, 0, -1], [0, 0, 0], 0.1, 1e308)
    with pytest.raises(cablelift.InputError, match="within ±1e9 s"):
        ekf.predict(1e308, [0, 0, 5], [0, 0, 9.8], eye, [0, 0, 0])
    # A thrust whose square overflows: the step is refused and undone, nothing is left NaN.
    with pytest.raises(cablelift.SimulationError, match="diverged"):
        ekf.predict(0.004, [0, 0, 1e300], [0, 0, 9.8], eye, [0, 0, 0])
    assert ekf.time == 0.0 and np.isfinite(ekf.covariance).all()
    assert np.isfinite(ekf.nees([0, 0, -1], [0, 0, 0]))
    eskf = cablelift.estimation.PayloadEskf(0.0, [0, 0, 0], [1, 0, 0, 0], [0, 0, 0], [0, 0, 0])
    with pytest.raises(cablelift.SimulationError, match="payload ESKF diverged"):
        eskf.predict(0.01, angular_acceleration=[1e307, 0, 0])
    assert eskf.time == 0.0 and np.isfinite(eskf.covariance).all()
    with pytest.raises(cablelift.InputError):
        cablelift.estimation.PayloadEskf(0.0, [0, 0, 0], [1, 0, 0, 0], [0, 0, 0], [0, 0, 0],
                                         sigmas=(1e300, 0.1, 0.1, 0.1))


def test_a_pose_of_points_too_far_apart_is_an_error_not_nan() -> None:
    points = np.diag([1e160, 1e160, 1e160])
    rho = cablelift.Config.default().attach_points
    for method in ("svd", "kabsch"):
        with pytest.raises(cablelift.InputError, match="too far apart"):
            cablelift.estimation.payload_pose(points, rho, method)


# --- arguments --------------------------------------------------------------------------------

@pytest.mark.parametrize("k", [2**63, 2**64, -1, -(2**63), "1", 1.5, None])
def test_a_robot_index_out_of_range_or_of_another_type_is_an_input_error(k: Any) -> None:
    config = cablelift.Config.default()
    for call in (config.camera, config.camera_rotation, config.camera_position,
                 lambda k: cablelift.estimation.CableEkf.for_robot(config, k)):
        with pytest.raises(cablelift.InputError):
            call(k)


def test_arguments_of_the_wrong_type_are_input_errors() -> None:
    config = cablelift.Config.default()
    with pytest.raises(cablelift.InputError):
        cablelift.estimation.CableEkf("heavy", 0.5)  # type: ignore[arg-type]
    with pytest.raises(cablelift.InputError):
        cablelift.estimation.payload_pose("points", config.attach_points)  # type: ignore[arg-type]
    with pytest.raises(cablelift.InputError):
        config.with_overrides(["payload.mass"])  # type: ignore[arg-type]
    with pytest.raises(cablelift.InputError):
        cablelift.Simulator(config).step(np.zeros((3, 4)), steps=-1)


def test_a_flight_flown_by_two_threads_at_once_refuses_the_second() -> None:
    flight = cablelift._native.Flight(cablelift.load_config("circle"))
    errors: list[BaseException] = []

    def fly() -> None:
        try:
            flight.advance(20.0)
        except BaseException as e:  # noqa: BLE001 — collected for the assertion
            errors.append(e)

    thread = threading.Thread(target=fly)
    thread.start()
    refused = 0
    time.sleep(0.05)
    while thread.is_alive():
        try:
            flight.time  # noqa: B018 — the access is the test
        except cablelift.InputError as e:
            assert "another thread" in str(e)
            refused += 1
        time.sleep(0.0005)
    thread.join()
    assert refused > 0 and not errors
    assert flight.time >= 20.0 - 1e-9  # the first thread's flight went on undisturbed


def test_the_panic_barrier_prints_nothing_to_stderr() -> None:
    done = _child("""
        import cablelift
        try:
            cablelift._native._panic_barrier_selftest()
        except cablelift.InternalError as e:
            print("caught:", e)
    """)
    assert done.returncode == 0 and "caught: internal error" in done.stdout
    assert done.stderr == ""


# --- output folders that cannot be written -----------------------------------------------------

def _bad_folders(tmp: Path) -> dict[str, Path]:
    (tmp / "file").write_text("x")
    os.symlink(tmp / "nowhere", tmp / "dangling")
    os.symlink(tmp / "loop-b", tmp / "loop-a")
    os.symlink(tmp / "loop-a", tmp / "loop-b")
    return {
        "dangling symlink": tmp / "dangling",
        "under a file": tmp / "file" / "run",
        "symlink loop": tmp / "loop-a",
        "a file": tmp / "file",
        "in /proc": Path("/proc/nope"),
    }


@pytest.mark.parametrize("case", ["dangling symlink", "under a file", "symlink loop", "a file", "in /proc"])
def test_an_unwritable_out_folder_is_refused_before_flying(case: str, tmp_path: Path) -> None:
    out = _bad_folders(tmp_path)[case]
    for command in (["run", "circle"], ["sweep", "circle", "--seeds", "2"]):
        done, wall = _cli(*command, "--out", str(out))
        assert done.returncode == 2, (case, command, done.stderr)
        assert "Traceback" not in done.stderr
        assert str(out) in done.stderr
        assert "outcome" not in done.stdout and "runs completed" not in done.stdout  # nothing flew
        assert wall < 20.0


def test_a_read_only_folder_is_refused_before_flying(tmp_path: Path) -> None:
    out = tmp_path / "ro"
    out.mkdir()
    out.chmod(0o500)
    try:
        probe = out / "probe"
        try:
            probe.write_text("x")
            probe.unlink()
            pytest.skip("this user writes into read-only folders (root)")
        except PermissionError:
            pass
        done, _ = _cli("run", "circle", "--out", str(out / "run"))
        assert done.returncode == 2 and "Permission denied" in done.stderr
    finally:
        out.chmod(0o700)


@pytest.fixture
def immutable_folder(tmp_path: Path) -> Any:
    folder = tmp_path / "immutable"
    folder.mkdir()
    if subprocess.run(["chattr", "+i", str(folder)], capture_output=True).returncode != 0:
        pytest.skip("chattr +i is not available here")
    try:
        yield folder
    finally:
        subprocess.run(["chattr", "-i", str(folder)], capture_output=True)


def test_an_immutable_folder_is_refused_before_flying(immutable_folder: Path) -> None:
    for command in (["run", "circle"], ["sweep", "circle", "--seeds", "2"]):
        done, _ = _cli(*command, "--out", str(immutable_folder))
        assert done.returncode == 2 and "Operation not permitted" in done.stderr, done.stderr
        assert "outcome" not in done.stdout and "runs completed" not in done.stdout


@pytest.fixture
def small_disk(tmp_path: Path) -> Any:
    mount = tmp_path / "small"
    mount.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(mount)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a small tmpfs here")
    try:
        yield mount
    finally:
        subprocess.run(["umount", str(mount)], capture_output=True)


def test_a_real_disk_without_room_is_refused_before_flying(small_disk: Path) -> None:
    for command in (["run", "circle"], ["sweep", "circle", "--seeds", "50"]):
        done, _ = _cli(*command, "--out", str(small_disk / "out"))
        assert done.returncode == 2 and "MB free" in done.stderr, done.stderr
        assert "outcome" not in done.stdout and "runs completed" not in done.stdout
    assert list(small_disk.iterdir()) == []


def test_a_disk_without_room_is_refused_before_flying(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    class Usage:
        total, used, free = 10**9, 10**9 - 1000, 1000

    monkeypatch.setattr(experiment.shutil, "disk_usage", lambda _: Usage())
    with pytest.raises(RunFolderError, match="MB free"):
        experiment.check_run_folder(tmp_path / "run", needs_bytes=experiment.estimated_run_bytes(
            cablelift.Config.default()))
    assert not (tmp_path / "run").exists()  # the check leaves nothing behind


@pytest.fixture(scope="module")
def short_result() -> Result:
    return Experiment(cablelift.load_config("circle").with_overrides(SHORT)).run(progress=False)


def test_a_folder_that_cannot_be_listed_is_a_run_folder_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Root lists every folder; what a user without the right sees is made here.
    out = tmp_path / "run"
    out.mkdir()

    def denied(self: Path) -> Any:
        raise PermissionError(errno.EACCES, "Permission denied", str(self))

    monkeypatch.setattr(Path, "iterdir", denied)
    with pytest.raises(RunFolderError, match="cannot read the folder .*Permission denied"):
        experiment.check_run_folder(out)


def test_a_disk_that_fills_during_the_save_loses_no_file_and_names_it(short_result: Result, tmp_path: Path,
                                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    def full(*_: Any, **__: Any) -> None:
        raise OSError(errno.ENOSPC, "No space left on device", "report.md")

    out = tmp_path / "run"
    monkeypatch.setattr(Path, "write_text", full)
    with pytest.raises(RunFolderError, match="No space left"):
        short_result.save(out, plots=False, recording=False)
    assert sorted(p.name for p in out.iterdir()) == ["log.npz"]  # no part, no metrics.json


def test_a_run_folder_that_fails_after_the_flight_is_saved_elsewhere(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    original = Result.save
    out = tmp_path / "run"

    def failing(self: Result, directory: Any, **kwargs: Any) -> Path:
        if Path(directory) == out:
            raise RunFolderError(f"cannot write the run folder {out}: No space left on device")
        return original(self, directory, **kwargs)

    monkeypatch.setattr(Result, "save", failing)
    status = cli.main(["run", "circle", "--set", "trajectory.periods=0.3", "--out", str(out)])
    err = capsys.readouterr().err
    assert status == 2
    assert err.count("No space left on device") == 1, err  # said once
    saved = Path(err.split("saved to ")[1].split(" instead")[0])
    try:
        metrics = json.loads((saved / "metrics.json").read_text())
        assert metrics["outcome"]["status"] == "completed" and metrics["seed"] == 0
    finally:
        import shutil

        shutil.rmtree(saved, ignore_errors=True)


def test_summary_txt_is_written_atomically(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    config = cablelift.load_config("circle").with_overrides(SHORT)
    result = cablelift.sweep.run(config, 1, workers=1, progress=False)
    (tmp_path / "summary.txt").write_text("the previous summary\n")

    def full(_fd: int) -> None:  # the disk fills up as the new text reaches it
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(experiment.os, "fsync", full)
    with pytest.raises(OSError, match="No space left"):
        result.write(tmp_path)
    monkeypatch.undo()
    assert (tmp_path / "summary.txt").read_text() == "the previous summary\n"
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".part")]


def test_a_sweep_writes_each_run_as_it_finishes(tmp_path: Path) -> None:
    config = cablelift.load_config("circle").with_overrides(SHORT)
    cablelift.sweep.run(config, 2, workers=1, progress=False, out=tmp_path / "s")
    files = sorted((tmp_path / "s" / "runs").glob("seed-*.json"))
    assert [f.name for f in files] == ["seed-0.json", "seed-1.json"]
    run = json.loads(files[1].read_text())
    assert run["seed"] == 1 and run["ok"] and run["outcome"]["status"] == "completed"


# --- interrupts ------------------------------------------------------------------------------

def _wait_for_line(proc: subprocess.Popen[str], start: str, timeout: float = 60.0) -> None:
    assert proc.stdout is not None
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if line.startswith(start) or not line:
            return
    raise AssertionError(f"no line starting {start!r}")


def _children(pid: int) -> list[int]:
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True, text=True).stdout
    return [int(p) for p in out.split()]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # A zombie is dead: it only waits for its parent to read its status.
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


@pytest.mark.parametrize(("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_long_run_stops_within_a_second_of_a_signal(signum: int, status: int, tmp_path: Path) -> None:
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "cablelift", "run", "circle", "--set", "trajectory.periods=400",
                             "--out", str(tmp_path / "r")], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)
    _wait_for_line(proc, "circle:")
    time.sleep(1.0)  # well into the native flight
    sent = time.monotonic()
    proc.send_signal(signum)
    proc.wait(timeout=30)
    assert time.monotonic() - sent < 1.0
    assert proc.returncode == status
    assert not (tmp_path / "r" / "metrics.json").exists()


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL])
def test_no_sweep_worker_survives_its_parent(signum: int, tmp_path: Path) -> None:
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "cablelift", "sweep", "circle", "--seeds", "6", "--workers", "2",
                             "--set", "trajectory.periods=100", "--out", str(tmp_path / "s")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 60
    workers: list[int] = []
    while time.monotonic() < deadline and len(workers) < 2:
        time.sleep(0.2)
        workers = [c for c in _children(proc.pid) if "spawn_main" in Path(f"/proc/{c}/cmdline").read_text()]
    assert len(workers) == 2, "the workers did not start"
    workers = _children(proc.pid)  # and every other child (multiprocessing's resource tracker)
    time.sleep(1.5)  # flying
    sent = time.monotonic()
    proc.send_signal(signum)
    proc.wait(timeout=30)
    if signum != signal.SIGKILL:
        assert time.monotonic() - sent < 2.0
        assert proc.returncode == 128 + signum
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.1)
    assert not [w for w in workers if _alive(w)], "a worker outlived the sweep"
    proc.communicate()


def test_an_interrupt_swallowed_while_plotting_still_stops_the_run(tmp_path: Path,
                                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    from matplotlib.figure import Figure

    real = Figure.savefig

    def swallowing(self: Figure, *args: Any, **kwargs: Any) -> None:
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
        except KeyboardInterrupt:
            pass  # what a careless library does
        real(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", swallowing)
    out = tmp_path / "r"
    status = cli.main(["run", "circle", "--set", "trajectory.periods=0.3", "--out", str(out)])
    assert status == 130
    assert not (out / "metrics.json").exists()


# --- the recording ---------------------------------------------------------------------------

def test_the_recording_of_a_seed_is_the_same_every_time(short_result: Result, tmp_path: Path) -> None:
    rerun = Path(sys.executable).with_name("rerun")
    if not rerun.exists():
        pytest.skip("the rerun command is not beside this interpreter")
    second = Experiment(short_result.config).run(progress=False)
    viz.record(short_result, tmp_path / "a.rrd")
    viz.record(second, tmp_path / "b.rrd")
    # `rerun rrd compare` compares every chunk's data in order, ignoring only `log_time`, which
    # the recordings do not have; Rerun's chunk and row ids are unique by design and not data.
    done = subprocess.run([str(rerun), "rrd", "compare", str(tmp_path / "a.rrd"), str(tmp_path / "b.rrd")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
