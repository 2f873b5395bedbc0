"""`cablelift stress` and `[[faults]]` from Python: faults as configuration, checked by key, and
the study's lines derived from its flights."""

from __future__ import annotations

import json
import math
import statistics

import pytest

import cablelift
from cablelift import stress
from cablelift.cli import main


def _short(name: str) -> cablelift.Config:
    return cablelift.load_config(name).with_overrides({"trajectory.periods": 0.5})


def test_a_fault_that_cannot_be_is_refused_naming_its_key() -> None:
    config = cablelift.load_config("circle")
    with pytest.raises(cablelift.ModelError, match=r"faults\[0\]\.rate"):
        config.with_overrides({"faults": [{"kind": "false_detections", "robots": [0], "start": 1.0,
                                           "rate": 1.5, "pattern": "random"}]})
    with pytest.raises(cablelift.ModelError, match=r"faults\[0\]\.robots.*no robot 3"):
        config.with_overrides({"faults": [{"kind": "camera_blind", "robots": [3], "start": 1.0}]})
    with pytest.raises(cablelift.ModelError, match=r"faults\[1\]\.duration"):
        config.with_overrides({"faults": [{"kind": "vio_reset", "robots": [0], "start": 1.0},
                                          {"kind": "gust", "start": 1.0, "speed": 2.0,
                                           "direction": [1, 0, 0]}]})
    with pytest.raises(cablelift.ModelError, match="faults"):
        config.with_overrides({"faults": [{"kind": "robot_lost", "robots": [1], "start": 1.0}]})


def test_a_fault_travels_with_the_configuration_and_flies_the_same() -> None:
    faults = [{"kind": "gust", "start": [0.5, 1.5], "duration": 1.0, "speed": 2.0,
               "direction": [0.0, 1.0, 0.0]}]
    config = _short("circle").with_overrides({"faults": faults, "seed": 3})
    again = cablelift.Config.from_toml(config.to_toml(), origin=config.origin)
    a, b = cablelift.fly(config), cablelift.fly(again)
    assert a.rmse == b.rmse
    assert a.outcome.completed
    # The gust moves the payload: more error than the same seed without it.
    calm = cablelift.fly(_short("circle").with_overrides({"seed": 3}))
    assert a.peak_error > calm.peak_error


def test_every_case_is_a_valid_configuration_and_a_robot_is_lost_only_in_teams_of_four() -> None:
    for name, robots in (("circle", 3), ("square4", 4), ("hexagon6", 6)):
        config = cablelift.load_config(name)
        cases = stress.cases(config)
        names = [c.name for c in cases]
        assert len(set(names)) == len(names)
        assert ("robot lost" in names) == (robots >= 4)
        for case in cases:
            if case.overrides:
                config.with_overrides(case.overrides)  # refused if not valid
        # Every fault kind the world knows appears in some case.
        kinds = {f["kind"] for c in cases for f in c.overrides.get("faults", [])}
        expected = {"gust", "false_detections", "link", "camera_blind", "detection_latency",
                    "vio_jump", "vio_drift", "vio_reset", "rotor", "payload_mass"}
        assert expected | ({"robot_lost"} if robots >= 4 else set()) == kinds


def test_each_line_is_derived_from_its_flights() -> None:
    config = _short("circle")
    result = stress.run(config, seeds=2, workers=1, progress=False,
                        only=["none", "camera blind 2 s"])
    assert [line.case.name for line in result.lines] == ["none", "camera blind 2 s"]
    for line in result.lines:
        runs = result.runs[line.case.name]
        assert line.flights == len(runs) == 2
        done = [r for r in runs if r["ok"]]
        assert line.completed == len(done)
        if done:
            peaks = [r["margins"]["peak_error"] for r in done]
            assert line.peak_error == pytest.approx(statistics.fmean(peaks), rel=1e-12)
            rms = [math.sqrt(sum(r["metrics"]["tracking"][a]["rmse"] ** 2 for a in "xyz")) for r in done]
            assert line.rms_error == pytest.approx(statistics.fmean(rms), rel=1e-12)
        else:
            assert line.peak_error is None
        closest = min(r["margins"]["min_robot_distance"] for r in runs)
        assert line.closest == pytest.approx(closest, rel=1e-12)
        assert sum(line.failures.values()) == line.flights - line.completed - line.landed_safely
        # The notices: a blind camera is noticed by its own robot, counted from the fault's
        # start on the plant's clock; the scenario as it is has nothing to notice.
        reports = [f for r in runs for f in r["metrics"]["faults"]["faults"]]
        delays = [f["time_to_detect"] for f in reports if f["time_to_detect"] is not None]
        assert line.detectable == len(reports) and line.detected == len(delays)
        assert line.false_alarms == sum(len(r["metrics"]["faults"]["false_alarms"]) for r in runs)
        if line.case.name == "none":
            assert not reports and line.time_to_detect is None
        else:
            assert line.detected == 2
            assert all(f["detector"] == "own_tag" and f["detected_by"] == 3 for f in reports)
            for f in reports:
                assert f["time_to_detect"] == pytest.approx(f["detected"] - f["started"], abs=1e-12)
            # Noticed after the frames the tag-loss fallback waits for, and no later than that
            # and one more frame (and a control step).
            frame = 1.0 / float(config.get("team.airframe.camera.rate"))
            assert all(0.0 < d < 4.0 * frame + 0.02 for d in delays)
            assert line.time_to_detect == pytest.approx(statistics.median(delays), rel=1e-12)
    assert "| none | 2/2 | 0 |" in result.table()
    with pytest.raises(cablelift.InputError, match="no stress case 'meteor'"):
        stress.run(config, seeds=1, only=["meteor"])


def test_the_command_writes_its_table_json_and_plot(tmp_path, capsys) -> None:
    out = tmp_path / "stress"
    status = main(["stress", "circle", "--seeds", "1", "--case", "none", "--workers", "1",
                   "--set", "trajectory.periods=0.5", "--out", str(out)])
    assert status == 0
    printed = capsys.readouterr().out
    assert "| none | 1/1 |" in printed
    data = json.loads((out / "stress.json").read_text())
    assert data["cases"][0]["name"] == "none" and data["cases"][0]["completed"] == 1
    assert (out / "stress.md").read_text().startswith("## circle")
    assert (out / "stress.png").stat().st_size > 1000
    assert main(["stress", "circle", "--seeds", "1", "--case", "meteor"]) == 2
