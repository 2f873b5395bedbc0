"""A fuzz test of every way input reaches cablelift: scenario text, ``--set`` assignments,
dict configurations and overrides (deep and cyclic values among them), every array and number
a binding takes, and command lines.

Each case is generated from ``(seed, index)`` alone, so a failure names the case that
reproduces it: ``python tests/integration/test_fuzz.py INDEX`` runs and describes one. A case
passes when its call returns or raises a :class:`cablelift.CableliftError` (the command line
may also exit, as argparse does, with status 0 or 2). Any other exception is a failure. The
cases run in two child processes (this file run as a script) watched by the test: a child that dies (a crash in native
code) or a case that runs longer than :data:`CASE_LIMIT_S` fails the test with the case's
index.

``CABLELIFT_FUZZ_CASES`` (default 20 000) and ``CABLELIFT_FUZZ_SEED`` (default 0) choose the
cases; a longer campaign is the same test with more cases or other seeds.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import queue
import random
import re
import sys
import time
import traceback
from collections.abc import Callable
from typing import Any

import numpy as np

CASES = int(os.environ.get("CABLELIFT_FUZZ_CASES", "20000"))
SEED = int(os.environ.get("CABLELIFT_FUZZ_SEED", "0"))
#: The longest one case may take, s (the slowest legitimate case flies 0.3 simulated seconds).
CASE_LIMIT_S = 10.0
WORKERS = 2

Case = tuple[str, str, Callable[[], object]]

# --- pools of hostile values ------------------------------------------------------------------

NUMBER_TEXT = ["nan", "inf", "-inf", "+inf", "0", "-0.0", "1e308", "-1e308", "1e-320", "5e-324",
               "9223372036854775807", "-9223372036854775808", "99999999999999999999", "-1", "0.5",
               "1e150", "2.5", "1_000", "0x10", "1e", ".", "-", "true", '"x"', "'y'", "[]", "{}",
               "[1, [2, [3]]]", "[nan, 1]", "{a = 1}", '""', "[[1, 2, 3], [4, 5, 6], [7, 8, 9]]",
               "[0, 0, 0]", "[1e300, 1e300, 1e300]", "1979-05-27T07:32:00Z", "lissajous", "hover"]

SCALARS: list[Any] = [0, 0.0, -0.0, 1, -1, 2, 3, 1e-300, 5e-324, 1e300, -1e300, 1e308, math.nan, math.inf,
                      -math.inf, 2**63, 2**64, -(2**63), 10**30, 0.004, 0.25, 0.5, 1.5, 250.0, True, False,
                      None, "a", "", "svd", "kabsch", "pinhole", "fisheye", b"x", [1.0], (0.1, 0.2),
                      {"a": 1}, np.float64(0.3), np.int64(7), np.float32(np.nan), 1 + 2j, object()]


def _scalar(rng: random.Random) -> Any:
    if rng.random() < 0.3:
        return rng.uniform(-10.0, 10.0)
    return rng.choice(SCALARS)


def _array(rng: random.Random, nrng: np.random.Generator, shape: tuple[int, ...] | None = None) -> Any:
    """An array-like: usually of a plausible shape, with hostile values or dtypes now and then."""
    r = rng.random()
    if r < 0.08:
        return _scalar(rng)
    if r < 0.12:
        return rng.choice([[1, "a", 3], [[1, 2], [3]], "123", {"x": 1}, [None, None, None], []])
    if shape is None or rng.random() < 0.25:
        shape = rng.choice([(), (0,), (1,), (2,), (3,), (4,), (6,), (3, 3), (6, 6), (3, 4), (2, 3),
                            (4, 3), (0, 3), (3, 3, 1), (1, 3), (5, 3)])
    values = nrng.normal(0.0, rng.choice([1e-3, 1.0, 10.0, 1e6]), size=shape)
    if values.size and rng.random() < 0.3:
        flat = values.reshape(-1)
        flat[nrng.integers(0, flat.size)] = rng.choice([math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324])
    d = rng.random()
    if d < 0.05:
        return values.astype(np.complex128)
    if d < 0.08:
        return values.astype(object)
    if d < 0.10:
        return values.astype(str)
    if d < 0.15:
        return values.astype(np.int64) if np.isfinite(values).all() and np.abs(values).max(initial=0) < 1e18 else values
    if d < 0.18:
        return values.astype(bool)
    if d < 0.22:
        return values.tolist()
    return values


def _rotation(rng: random.Random, nrng: np.random.Generator) -> Any:
    if rng.random() < 0.6:
        q, _ = np.linalg.qr(nrng.normal(size=(3, 3)))
        return q * np.sign(np.linalg.det(q))
    return _array(rng, nrng, (3, 3))


def _deep(rng: random.Random) -> Any:
    """A value nested deeply, or one that contains itself."""
    kind = rng.randrange(4)
    depth = rng.choice([5, 31, 32, 33, 100, 3000])
    if kind == 0:
        v: Any = 1.0
        for _ in range(depth):
            v = [v]
        return v
    if kind == 1:
        root: dict[str, Any] = {}
        node = root
        for _ in range(depth):
            node["a"] = {}
            node = node["a"]
        return root
    if kind == 2:
        cyclic: list[Any] = [1.0]
        cyclic.append(cyclic)
        return cyclic
    cyclic_dict: dict[str, Any] = {"x": 1.0}
    cyclic_dict["self"] = {"again": cyclic_dict}
    return cyclic_dict


def _py_value(rng: random.Random, nrng: np.random.Generator) -> Any:
    r = rng.random()
    if r < 0.1:
        return _deep(rng)
    if r < 0.3:
        return _array(rng, nrng)
    if r < 0.4:
        return {rng.choice(["mass", "x", 1, None, ""]): _scalar(rng)}
    if r < 0.45:
        return {1, 2}
    return _scalar(rng)


# --- key paths --------------------------------------------------------------------------------

def _flatten(value: Any, prefix: str, out: list[str]) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _flatten(v, f"{prefix}.{k}" if prefix else k, out)
    elif isinstance(value, list) and value and isinstance(value[0], dict | list):
        for i, v in enumerate(value):
            _flatten(v, f"{prefix}[{i}]", out)
        out.append(prefix)
    else:
        out.append(prefix)


_KEYS: dict[str, list[str]] = {}


def _keys(cablelift: Any, name: str) -> list[str]:
    if name not in _KEYS:
        out: list[str] = []
        _flatten(cablelift.load_config(name).to_dict(), "", out)
        _KEYS[name] = out
    return _KEYS[name]


def _key(rng: random.Random, keys: list[str]) -> str:
    key = rng.choice(keys)
    r = rng.random()
    if r < 0.1:
        key = re.sub(r"\[\d+\]", rng.choice(["[*]", "[99]", "[-1]", "[99999999999999999999]", "[]", "[x]"]), key)
    elif r < 0.2:
        key += rng.choice([".extra", "[0]", ".", "..", "[*]", " ", "é"])
    elif r < 0.25:
        key = ".".join(["a"] * rng.choice([2, 31, 32, 33, 500, 20000]))
    elif r < 0.3:
        key = rng.choice(["", " ", "[0]", "a b", "a[1", "ü", "a=b", "team.robots[2].camera.distortion[0]"])
    return key


# --- the cases --------------------------------------------------------------------------------

def _toml_case(rng: random.Random, cablelift: Any) -> Case:
    name = rng.choice(cablelift.builtin_scenarios())
    text = cablelift.builtin_scenario_text(name)
    lines = text.splitlines()
    ops = []
    for _ in range(rng.randint(1, 4)):
        op = rng.randrange(9)
        if op <= 2:
            numbers = [i for i, line in enumerate(lines) if re.search(r"=\s*[-\d\[]", line)]
            if numbers:
                i = rng.choice(numbers)
                left = lines[i].split("=", 1)[0]
                lines[i] = f"{left}= {rng.choice(NUMBER_TEXT)}"
                ops.append(f"set line {i}")
        elif op == 3 and lines:
            del lines[rng.randrange(len(lines))]
            ops.append("delete a line")
        elif op == 4 and lines:
            i = rng.randrange(len(lines))
            lines.insert(i, lines[i])
            ops.append("duplicate a line")
        elif op == 5:
            lines.append("x = " + "[" * (d := rng.choice([10, 33, 300, 5000])) + "]" * d)
            ops.append("deep array")
        elif op == 6:
            lines.insert(0, ".".join(["k"] * rng.choice([33, 1000, 20000])) + " = 1")
            ops.append("long dotted key")
        elif op == 7 and lines:
            i = rng.randrange(len(lines))
            j = rng.randrange(len(lines[i]) + 1)
            lines[i] = lines[i][:j] + rng.choice(["\x00", "[", "]", "{", '"', "=", "é", "\\", "\t", "#"]) + lines[i][j:]
            ops.append("insert a character")
        else:
            cut = rng.randrange(len(text) + 1)
            lines = text[:cut].splitlines()
            ops.append(f"truncate at {cut}")
    doc = "\n".join(lines)
    return "toml", f"{name}: {', '.join(ops)}", lambda: cablelift.Config.from_toml(doc, origin="fuzz.toml")


#: Keys a built-in does not set, with the values that make them tables or kinds.
STRUCTURED = [
    ("payload.shape", ["{ kind = 'box', size = [0.5, 0.5, 0.02] }", "{ kind = 'box', size = [0.0, 1.0, 1.0] }",
                       "{ kind = 'cylinder', radius = 0.3, height = -1.0 }",
                       "{ kind = 'plate', corners = [[0.0, 0.0], [1.0, 0.0]], thickness = 0.01 }",
                       "{ kind = 'plate', corners = [[0.0, 0.0], [0.5, 0.0], [0.0, 0.5]], thickness = 0.01 }",
                       "{ kind = 'sphere', radius = 1.0 }", "{ kind = 'box' }"]),
    ("payload.center_of_mass", ["[0.0, 0.0, 0.0]", "[0.1, -0.1, 0.0]", "[1e300, 0.0, 0.0]", "[0.0]"]),
    ("trajectory", ["{ kind = 'waypoints', points = [[0.0, 0.0, 1.0], [0.5, 0.0, 1.0]], speed = 0.3 }",
                    "{ kind = 'waypoints', points = [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]], speed = 0.3 }",
                    "{ kind = 'waypoints', points = [[0.0, 0.0, 1.0], [0.5, 0.0, 1.0]], durations = [0.0] }",
                    "{ kind = 'waypoints', points = [], speed = 1.0 }",
                    "{ kind = 'waypoints', points = [[0.0, 0.0, 1.0], [9.0, 0.0, 1.0]], durations = [0.1] }"]),
    ("safety.max_thrust_fraction", ["0.5", "1.0", "1.5", "0.0", "-1"]),
    ("safety.warn_thrust_fraction", ["0.99", "0.1", "2"]),
    ("safety.min_robot_distance", ["0.0", "0.6", "-0.1", "1e300"]),
    ("estimation.cable.process_noise", ["'auto'", "'manual'", "0.05", "0", "1e9"]),
    ("estimation.payload.correlation", ["'auto'", "0.5", "3.0"]),
    ("team.robots[0].rotor", ["{ speed_max = 1500.0 }", "{ speed_max = -1.0 }", "{ spead_max = 1.0 }"]),
    ("team.robots[1].camera", ["{ rate = 30.0 }", "{ rate = 25.0 }", "{ fx = -1.0 }"]),
]


def _set_case(rng: random.Random, cablelift: Any) -> Case:
    name = rng.choice(cablelift.builtin_scenarios())
    keys = _keys(cablelift, name)
    assignments = []
    if rng.random() < 0.25:
        key, values = rng.choice(STRUCTURED)
        assignments.append(f"{key}={rng.choice(values)}")
    for _ in range(rng.randint(0 if assignments else 1, 3)):
        value = rng.choice(NUMBER_TEXT) if rng.random() < 0.8 else rng.choice(["", "=", "a=b", " ", "[", "{a="])
        assignments.append(f"{_key(rng, keys)}={value}" if rng.random() < 0.95 else _key(rng, keys))
    config = cablelift.load_config(name)
    shown = [a if len(a) < 120 else a[:120] + "…" for a in assignments]
    return "set", f"{name}: {shown}", lambda: config.with_assignments(assignments)


def _dict_case(rng: random.Random, nrng: np.random.Generator, cablelift: Any) -> Case:
    name = rng.choice(cablelift.builtin_scenarios())
    config = cablelift.load_config(name)
    keys = _keys(cablelift, name)
    if rng.random() < 0.5:
        overrides = {_key(rng, keys): _py_value(rng, nrng) for _ in range(rng.randint(1, 3))}
        if rng.random() < 0.05:
            overrides = {rng.choice([1, None, 2.5]): 1}  # type: ignore[dict-item]
        return "overrides", f"{name}: keys {list(overrides)[:3]}", lambda: config.with_overrides(overrides)
    data = config.to_dict()
    for _ in range(rng.randint(1, 3)):
        node: Any = data
        path = rng.choice(keys).replace("]", "").replace("[", ".").split(".")
        for part in path[:-1]:
            if isinstance(node, list):
                node = node[int(part) % len(node)] if node and part.isdigit() else None
            elif isinstance(node, dict):
                node = node.get(part)
            else:
                break  # an earlier mutation put a scalar here
        last = path[-1]
        value = _py_value(rng, nrng)
        if isinstance(node, list):
            if node and last.isdigit():
                node[int(last) % len(node)] = value
        elif isinstance(node, dict):
            if rng.random() < 0.2:
                node.pop(last, None)
            else:
                node[last] = value
    return "from_dict", f"{name}: a mutated dict", lambda: cablelift.Config.from_dict(data, origin="fuzz")


def _binding_case(rng: random.Random, nrng: np.random.Generator, cablelift: Any) -> Case:
    est = cablelift.estimation
    config = cablelift.load_config(rng.choice(["circle", "square4"]))
    n = int(config.robots)
    a = lambda shape=None: _array(rng, nrng, shape)  # noqa: E731
    s = lambda: _scalar(rng)  # noqa: E731
    choice = rng.randrange(16)

    def ekf() -> Any:
        f = est.CableEkf(0.25, 0.5)
        for t in (0.004, 0.008):
            f.predict(t, [0, 0, 3.0], [0, 0, 9.81], np.eye(3), [0, 0, 0])
        return f

    def eskf() -> Any:
        return est.PayloadEskf(0.0, [0, 0, 1], [1, 0, 0, 0], [0, 0, 0], [0, 0, 0])

    if choice == 0:
        kw = {k: s() for k in rng.sample(["imu_dt", "process_noise", "initial_direction", "initial_rate", "gate",
                                          "history"], rng.randint(0, 3))}
        args = (s(), s())
        return "CableEkf", f"{args} {kw}", lambda: est.CableEkf(*args, **kw)
    if choice == 1:
        args = (s(), a((3,)), a((3,)), s(), s())
        return "CableEkf.reset", repr(args)[:200], lambda: ekf().reset(*args)
    if choice == 2:
        args = (rng.choice([s(), 0.012, 1.0]), a((3,)), a((3,)), _rotation(rng, nrng), a((3,)))
        return "CableEkf.predict", repr(args)[:200], lambda: ekf().predict(*args)
    if choice == 3:
        kw: dict[str, Any] = {}
        if rng.random() < 0.5:
            kw = {"rate": a((3,)), "rate_cov": a((3, 3)), **({"cross_cov": a((3, 3))} if rng.random() < 0.5 else {})}
        args = (rng.choice([s(), 0.006, 0.008]), a((3,)), a((3, 3)))
        return "CableEkf.update", repr(args)[:200], lambda: ekf().update(*args, **kw)
    if choice == 4:
        args = (a((3,)), a((3,)))
        return "CableEkf.nees", repr(args)[:200], lambda: ekf().nees(*args)
    if choice == 5:
        args = (s(), a((3,)), a((4,)), a((3,)), a((3,)))
        kw = {"sigmas": rng.choice([(0.1, 0.1, 0.1, 0.1), (s(), s(), s(), s()), s()])} if rng.random() < 0.5 else {}
        return "PayloadEskf", repr(args)[:200], lambda: est.PayloadEskf(*args, **kw)
    if choice == 6:
        args = (rng.choice([s(), 0.01, 1.0]), a((3,)), a((3,)), a((6, 6)))
        return "PayloadEskf.predict", repr(args)[:200], lambda: eskf().predict(*args)
    if choice == 7:
        args = (a((3,)), a((4,)), a((6, 6)))
        call = rng.choice(["update", "update_velocity_like"])
        if call == "update":
            return "PayloadEskf.update", repr(args)[:200], lambda: eskf().update(*args)
        args2 = (a((3,)), a((3,)), a((6, 6)))
        return "PayloadEskf.update_velocity", repr(args2)[:200], lambda: eskf().update_velocity(*args2)
    if choice == 8:
        args = (a((3,)), a((4,)), a((3,)), a((3,)))
        return "PayloadEskf.nees", repr(args)[:200], lambda: eskf().nees(*args)
    if choice == 9:
        m = rng.choice([n, 3, 2, 5])
        args = (a((m, 3)), rng.choice([config.attach_points, a((m, 3))]), rng.choice(["svd", "kabsch", s()]))
        return "payload_pose", repr(args)[:200], lambda: est.payload_pose(*args)
    if choice == 10:
        kw = {"lens": rng.choice(["pinhole", "fisheye", s()]),
              "distortion": rng.choice([None, (0.1, 0.0, 0.0, 0.0), (s(), s(), s(), s()), s()]),
              "R_body_camera": rng.choice([None, _rotation(rng, nrng)]),
              "p_body_camera": rng.choice([None, a((3,))])}
        args = (s(), s(), s(), s())
        return "Camera", f"{args} {kw}"[:200], lambda: cablelift.Camera(*args, **kw)
    if choice == 11:
        camera = config.camera(0)
        pixel = rng.choice([(s(), s()), a((2,)), (320.0, 240.0)])
        kw = {"range": rng.choice([None, s(), 0.5])} | ({"range_gate": s()} if rng.random() < 0.3 else {})
        length = rng.choice([s(), 0.5])
        if rng.random() < 0.5:
            return "Camera.bearing", repr(pixel), lambda: camera.bearing(pixel)
        return "attach_point_from_pixel", f"{pixel} {length} {kw}", lambda: est.attach_point_from_pixel(
            pixel, camera, length, **kw)
    if choice == 12:
        args = (rng.choice([config.attach_points, a((n, 3))]), _rotation(rng, nrng), a((3,)), a((3,)))
        return "distribute_wrench", repr(args)[:200], lambda: cablelift.control.distribute_wrench(*args)
    if choice == 13:
        args = (_rotation(rng, nrng), a((3,)), a((n, 3)), a((n, 3)), a((n, 3)))
        return "taut_accelerations", repr(args)[:200], lambda: cablelift.dynamics.taut_accelerations(config, *args)
    if choice == 14:
        sim = cablelift.Simulator(config)
        what = rng.randrange(3)
        if what == 0:
            cmd = rng.choice([a((n, 4)), np.full((n, 4), rng.choice([0.0, 500.0, 1e9, -1e9, math.nan]))])
            steps = rng.choice([0, 1, 10, s()])
            if isinstance(steps, int) and steps > 1000:
                steps = 1000  # one simulated second at most
            return "Simulator.step", f"{steps}", lambda: sim.step(cmd, steps)
        if what == 1:
            state = sim.state
            field = rng.choice([f.name for f in __import__("dataclasses").fields(state)])
            value = rng.choice([a(np.shape(getattr(state, field))), s(), a()])
            return "Simulator.set_state", field, lambda: sim.set_state(state.replace(**{field: value}))
        h = s()
        return "Simulator.hover_state", repr(h), lambda: sim.hover_state(h)
    flight = cablelift._native.Flight(config)
    if rng.random() < 0.5:
        args = (rng.choice([s(), 0, n - 1, n]), s(), rng.choice([None, (s(), s()), a((2,))]),
                rng.choice([None, s()]))
        return "Flight.deliver", repr(args)[:200], lambda: flight.deliver(*args)
    until = rng.choice([s(), 0.3, -1.0])
    if isinstance(until, float) and math.isfinite(until) and until > 0.3:
        until = 0.3  # a fuzz case flies a few tenths of a second at most
    key = _key(rng, _keys(cablelift, "circle"))
    k = s()

    def probe() -> object:
        with contextlib.suppress(cablelift.CableliftError):
            config.get(key)
        with contextlib.suppress(cablelift.CableliftError):
            config.camera(k)
        return flight.advance(until)

    return "Flight.advance/get/camera", f"{until} {key[:80]!r} {k!r}", probe


def _cli_case(rng: random.Random, cablelift: Any) -> Case:
    from cablelift import cli

    keys = _keys(cablelift, "circle")
    command = rng.choice(["show", "scenarios", "run", "sweep", "--help", "--version", "", "fly"])
    argv = [command] if command else []
    if command in ("show", "run", "sweep"):
        argv.append(rng.choice(["circle", "square4", "circel", "", "/nonexistent.toml", "-", "/proc", "é"]))
    if command in ("run", "sweep"):
        # Only command lines that are refused before flying: a flight is not a fuzz case.
        argv += rng.choice([["--set", f"{_key(rng, keys)}=-1e400"], ["--set", "payload.mas=1"], ["--seed", "x"],
                            ["--seeds", rng.choice(["0", "-3", "x", "99999999999999999999999"])],
                            ["--state", "oracle"], ["--measurement", "video"], ["--workers", "-1"],
                            ["--bogus"], ["--out"]])
    for _ in range(rng.randint(0, 2)):
        argv += rng.choice([["--set", f"{_key(rng, keys)}={rng.choice(NUMBER_TEXT)}"], ["--set"], ["-h"], ["--force"]])
    if command == "run" and "--set" in argv and "-h" not in argv:
        argv += ["--set", "payload.mass=-1"]  # make sure it is refused before flying

    def call() -> object:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            try:
                status = cli.main(argv)
            except SystemExit as e:  # argparse's own exits: help, version, usage errors
                if e.code not in (0, 2):
                    raise AssertionError(f"argparse exited with {e.code}") from e
                return e.code
        if status not in (0, 1, 2, 3):
            raise AssertionError(f"exit status {status}")
        return status

    shown = [x if len(x) < 100 else x[:100] + "…" for x in argv]
    return "cli", repr(shown), call


def make_case(index: int, seed: int = SEED) -> Case:
    import cablelift

    rng = random.Random(f"{seed}:{index}")
    nrng = np.random.default_rng([seed, index])
    r = rng.random()
    if r < 0.22:
        return _toml_case(rng, cablelift)
    if r < 0.42:
        return _set_case(rng, cablelift)
    if r < 0.57:
        return _dict_case(rng, nrng, cablelift)
    if r < 0.95:
        return _binding_case(rng, nrng, cablelift)
    return _cli_case(rng, cablelift)


def run_case(index: int, seed: int = SEED) -> str | None:
    """Runs one case; ``None`` when it passes, else what went wrong."""
    import cablelift

    try:
        category, description, call = make_case(index, seed)
    except cablelift.CableliftError:
        return None  # building the case's fixtures was refused: nothing to test
    except Exception as error:
        return f"case {index}: the generator itself failed: {type(error).__name__}: {error}"
    try:
        call()
    except cablelift.CableliftError:
        pass
    except Exception as error:  # anything else is the failure this test looks for
        return (f"case {index} ({category}: {description}) raised {type(error).__name__}: {error}\n"
                + "".join(traceback.format_exception(error)[-3:]))
    return None


def _worker(first: int, step: int, seed: int) -> None:
    """A child's loop: announces each case on stdout before it runs it (``start INDEX``), and
    prints a failure as ``fail`` and its text as one JSON string."""
    import json
    import warnings

    warnings.simplefilter("ignore")
    out = sys.__stdout__
    assert out is not None
    for i in range(first, CASES, step):
        out.write(f"start {i}\n")
        out.flush()
        problem = run_case(i, seed)
        if problem is not None:
            out.write("fail " + json.dumps(problem) + "\n")
            out.flush()
    out.write("done\n")
    out.flush()


def test_fuzz_finds_only_cablelift_errors_or_completed_calls() -> None:
    import json
    import subprocess
    import threading

    lines: queue.Queue[tuple[int, str]] = queue.Queue()
    procs = [subprocess.Popen([sys.executable, __file__, "--worker", str(w), str(WORKERS), str(SEED)],
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                              env=dict(os.environ, CABLELIFT_FUZZ_CASES=str(CASES)))
             for w in range(WORKERS)]

    def read(w: int, stream: Any) -> None:
        for line in stream:
            lines.put((w, line.rstrip("\n")))

    for w, p in enumerate(procs):
        threading.Thread(target=read, args=(w, p.stdout), daemon=True).start()
    current = [-1] * WORKERS
    started = [time.monotonic()] * WORKERS
    finished = [False] * WORKERS
    found: list[str] = []
    start = time.monotonic()
    try:
        while not all(finished):
            try:
                w, line = lines.get(timeout=0.05)
                if line.startswith("start "):
                    current[w], started[w] = int(line.split()[1]), time.monotonic()
                elif line.startswith("fail "):
                    found.append(json.loads(line[5:]))
                elif line == "done":
                    finished[w] = True
                continue
            except queue.Empty:
                pass
            for w, p in enumerate(procs):
                if not finished[w] and p.poll() is not None and lines.empty():
                    raise AssertionError(f"a worker died (exit {p.returncode}) in case {current[w]}: "
                                         f"python {__file__} {current[w]}")
                if not finished[w] and time.monotonic() - started[w] > CASE_LIMIT_S:
                    raise AssertionError(f"case {current[w]} ran longer than {CASE_LIMIT_S} s: "
                                         f"python {__file__} {current[w]}")
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
            p.wait()
    elapsed = time.monotonic() - start
    assert not found, f"{len(found)} of {CASES} cases failed; the first:\n" + "\n".join(found[:5])
    print(f"{CASES} fuzz cases in {elapsed:.1f} s")


if __name__ == "__main__":
    if sys.argv[1:2] == ["--worker"]:
        _worker(int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]))
        sys.exit(0)
    for arg in sys.argv[1:]:
        case = make_case(int(arg))
        print(f"case {arg}: {case[0]}: {case[1]}")
        print(run_case(int(arg)) or "passes")
