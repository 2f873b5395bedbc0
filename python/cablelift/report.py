"""``report.md``: a run's Tables II–V laid out like the paper's, beside the paper's numbers.

Each table gives this run's value and the paper's for the same trajectory (the real flights'
Vicon-measured errors); the smaller of the two is in bold. Scenarios the paper did not fly get
this run's column alone.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from cablelift import paper
from cablelift.metrics import AXES, VELOCITY_AXES

if TYPE_CHECKING:
    from cablelift.experiment import Result

__all__ = ["markdown", "number", "tables"]

_UNITS = {"x": "m", "y": "m", "z": "m", "roll": "rad", "pitch": "rad", "yaw": "rad",
          "vx": "m/s", "vy": "m/s", "vz": "m/s", "wx": "rad/s", "wy": "rad/s", "wz": "rad/s"}


def number(value: float, spec: str = ".4f") -> str:
    """``value`` formatted, or ``—`` when it does not exist (NaN: a statistic over an empty
    window)."""
    return format(value, spec) if math.isfinite(value) else "—"


def _pair(mine: float, theirs: float | None) -> tuple[str, str]:
    """This run's and the paper's value as cells, the smaller in bold; a statistic that does not
    exist (—) is never better."""
    if not math.isfinite(mine):
        return "—", "–" if theirs is None else f"{theirs:.4f}"
    a = f"{mine:.4f}"
    if theirs is None:
        return a, "–"
    b = f"{theirs:.4f}"
    if mine < theirs:
        a = f"**{a}**"
    elif theirs < mine:
        b = f"**{b}**"
    return a, b


def _row(cells: list[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def tables(metrics: dict[str, Any], trajectory: str, *, paper_flew: bool = True) -> str:
    """Tables II–V of ``metrics`` (the layout of ``metrics.json``) as Markdown, beside the
    paper's figures for ``trajectory`` (its kind: ``circle``, ``lissajous``, …) when
    ``paper_flew`` (see :func:`cablelift.paper.flew`): only the paper's own team and
    trajectory are put beside its figures."""
    ref = paper.entries(trajectory) if paper_flew else {}
    lines: list[str] = []
    if ref:
        note = "the paper's figures are its real flights (Vicon); the smaller of each pair is in bold"
    elif paper.entries(trajectory):
        note = (f"the paper flew its {trajectory} with its own team and plan, not this one: this run's "
                "figures alone")
    else:
        note = f"the paper did not fly a {trajectory} trajectory: this run's figures alone"
    lines += [f"_{note}._", ""]

    lines += ["### Table II — payload tracking error", "",
              _row(["axis", "mean (run)", "mean (paper)", "RMSE (run)", "RMSE (paper)"]),
              _row(["---"] * 5)]
    for a in AXES:
        t = metrics["tracking"][a]
        cells = [*_pair(t["mean"], ref.get(f"tracking.{a}.mean")), *_pair(t["rmse"], ref.get(f"tracking.{a}.rmse"))]
        lines.append(_row([f"{a} ({_UNITS[a]})", *cells]))

    lines += ["", "### Table III — cable estimation error (e_angle (33), e_ξ̇ (34))", "",
              _row(["robot", "e_angle mean (rad)", "paper", "e_angle std", "paper",
                    "e_ξ̇ mean (1/s)", "paper", "e_ξ̇ std", "paper"]),
              _row(["---"] * 9)]
    for c in metrics["cable"]:
        cells = [str(c["robot"])]
        for q, stat in (("angle", "mean"), ("angle", "std"), ("rate", "mean"), ("rate", "std")):
            cells += list(_pair(c[q][stat], ref.get(f"cable.{c['robot']}.{q}.{stat}")))
        lines.append(_row(cells))

    lines += ["", "### Table IV — payload pose estimation RMSE", "",
              _row(["axis", "run", "paper"]), _row(["---"] * 3)]
    for a in AXES:
        value = metrics["pose_estimation"][a]["rmse"]
        lines.append(_row([f"{a} ({_UNITS[a]})", *_pair(value, ref.get(f"pose_estimation.{a}.rmse"))]))

    lines += ["", "### Table V — payload velocity estimation RMSE", "",
              _row(["axis", "run", "paper"]), _row(["---"] * 3)]
    for a in VELOCITY_AXES:
        value = metrics["velocity_estimation"][a]["rmse"]
        lines.append(_row([f"{a} ({_UNITS[a]})", *_pair(value, ref.get(f"velocity_estimation.{a}.rmse"))]))
    if ref and "velocity_estimation.vx.rmse" not in ref:
        lines += ["", "_The paper gives Table V for the circle only._"]
    return "\n".join(lines)


def _parameters(result: Result) -> list[str]:
    c = result.config
    t = c.get("trajectory")
    shape = ", ".join(f"{k} {v}" for k, v in t.items() if k not in ("kind", "attitude"))
    lengths = ", ".join(f"{v:.2f}" for v in c.cable_lengths)
    return [
        _row(["parameter", "value"]), _row(["---", "---"]),
        _row(["scenario", f"{c.name} ({c.origin})"]),
        *([_row(["set on top of it", ", ".join(f"`{k}`" for k in c.overrides)])] if c.overrides else []),
        _row(["robots", f"{c.robots}, {', '.join(f'{m:.3f}' for m in c.robot_masses)} kg"]),
        _row(["payload", f"{c.payload_mass:.3f} kg"]),
        _row(["cable lengths", f"{lengths} m"]),
        _row(["trajectory", f"{t['kind']}: {shape}"]),
        _row(["state / measurement", f"{c.get('state')} / {c.get('measurement')}"]),
        _row(["seed", str(c.seed)]),
        _row(["rates", f"physics {c.get('rates.physics'):g} Hz, control {c.get('rates.control'):g} Hz, "
                       f"IMU {c.get('rates.imu'):g} Hz, camera {c.get('team.airframe.camera.rate'):g} Hz "
                       "(the airframe's; a robot's own table may set another)"]),
        _row(["tag pixel noise", f"{c.get('noise.pixel')} px (pixels mode)"]),
        _row(["VIO drift", f"{100 * c.get('noise.vio_drift_per_distance'):.2f} % of distance"]),
        _row(["network", f"latency {c.get('network.latency')} s, loss {c.get('network.loss')}"]),
    ]


#: The run folder's plots, in the report's order, with their captions.
FIGURES = (
    ("fig5_position", "Fig. 5: payload position against the reference and robot 1's estimate, errors under each axis"),
    ("fig5_velocity", "Fig. 5: payload velocity"),
    ("fig5_attitude", "Payload attitude (roll, pitch, yaw)"),
    ("fig5_angular_velocity", "Payload angular velocity"),
    ("fig6_path3d", "Fig. 6: the 3-D path on equal axes, with the team at four instants"),
    ("fig7_cables", "Fig. 7: cable directions and rates, angle errors with the filters' 3σ, slack marked"),
    ("tensions", "Cable tensions and each cable's share of the payload at rest"),
    ("rotor_speeds", "Rotor speeds and their limits"),
    ("estimation_error", "Robot 1's payload estimation error with the ESKF's ±3σ"),
    ("nees", "Every filter's NEES over time with the 95 % χ² band"),
)


def _figures(names: Sequence[str] | None) -> list[str]:
    lines: list[str] = []
    for name, caption in FIGURES:
        if names is None or name in names:
            lines += [f"![{caption}](plots/{name}.png)", "", f"_{caption} ([PDF](plots/{name}.pdf))._", ""]
    return lines or ["No figures were written with this run.", ""]


def markdown(result: Result, figures: Sequence[str] | None = None) -> str:
    """The whole ``report.md`` of a run; ``figures``: the names of the plots written beside it
    (see :data:`FIGURES`; ``None``: all of them)."""
    m = result.metrics
    c = result.config
    trajectory = str(c.get("trajectory.kind"))
    timing = m["timing"]
    window = m["window"]
    outcome = result.outcome
    verdict = ("**Outcome: completed.**" if outcome.completed else
               f"**Outcome: {outcome.status.upper()}** — {outcome.message}. The figures below "
               "cover only what was flown before the flight ended.")
    if m["samples"]:
        over = (f"Errors over the trajectory window {window['start_s']:.2f}–{window['end_s']:.2f} s "
                f"({m['samples']} control steps); estimates are robot 1's.")
    else:
        over = "The trajectory was never reached: no error statistic exists (— below)."
    title = c.name if not c.overrides else f"{c.name}, modified ({', '.join(c.overrides)})"
    lines = [
        f"# {title}: {c.description}",
        "",
        verdict,
        "",
        f"{c.robots} robots, {trajectory} trajectory, state `{c.get('state')}`, measurement "
        f"`{c.get('measurement')}`, seed {c.seed}. {over}",
        "",
        "## Tables II–V",
        "",
        tables(m, trajectory, paper_flew=paper.flew(c)),
        "",
        "## Consistency",
        "",
        f"Payload ESKF NEES {number(m['payload_nees'], '.2f')} (12 dof); cable EKFs "
        + ", ".join(number(x["nees"], ".2f") for x in m["cable"]) + " (4 dof).",
    ]
    if "detection" in m:
        d = m["detection"]
        lines += ["", f"Tag detection: {d['detected']} of {d['frames']} camera frames, centre "
                      f"error against the true projection RMS {d['error_rms_px']:.3f} px, "
                      f"largest {d['error_max_px']:.3f} px."]
    s = result.summary
    lines += [
        "",
        "## Flight",
        "",
        f"Robot 1 ended in phase `{s['last_phase']}`; {100 * outcome.trajectory_flown:.0f} % of "
        f"the trajectory flown; cables taut throughout the window: "
        f"{'yes' if s['all_taut'] else 'no'}; largest cable angle {number(s['max_cable_angle'], '.3f')} "
        f"rad; rotors at their limit {number(100 * s['saturated_fraction'], '.2f')} % of the window; "
        f"closest robots {s['min_robot_distance']:.3f} m; lowest landing gear "
        f"{s['min_gear_clearance']:.3f} m.",
        "",
        "## Figures",
        "",
        *_figures(figures),
        "## Parameters",
        "",
        *_parameters(result),
        "",
        "## Timing",
        "",
        f"Simulated {timing['simulated_s']:.1f} s in {timing['wall_s']:.2f} s of wall time: "
        f"{timing['realtime_factor']:.1f}× real time.",
        "",
    ]
    return "\n".join(lines)
