"""A run's plots (matplotlib) and its 3-D recording (Rerun).

:func:`figures` draws the paper's Fig. 5–7 for one flight — payload position and velocity
against the reference, the 3-D path, each cable's direction and rate against the truth — plus
the cable tensions, the rotor speeds and robot 1's payload estimation error with its ±3σ band.
:func:`record` writes a Rerun recording of the flight: payload, robots, cables, the reference
and flown paths, the estimate, and in ``images`` mode robot 1's camera frames.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
from matplotlib.figure import Figure

from cablelift.sim import _rotate as rotate

if TYPE_CHECKING:
    from cablelift.experiment import Result

__all__ = ["close", "figures", "record"]

F64 = npt.NDArray[np.float64]

#: The recording's rate of 3-D frames, Hz (the log has one row per 4 ms control step).
RECORDING_RATE = 25.0


def _window(log: dict[str, Any]) -> tuple[float, float]:
    t = np.asarray(log["t"])
    fly = np.asarray(log["phase"]) == "fly"
    return (float(t[fly][0]), float(t[fly][-1])) if fly.any() else (float(t[0]), float(t[-1]))


def _shade(ax: Any, window: tuple[float, float]) -> None:
    ax.axvspan(*window, color="0.92", zorder=0, label="_trajectory window")


def figures(result: Result) -> Iterator[tuple[str, Figure]]:
    """``(name, figure)`` of every plot of the run folder, in order."""
    log = result.log
    t = np.asarray(log["t"])
    window = _window(log)
    n = int(result.config.robots)
    axes_names = ("x", "y", "z")

    # Fig. 5: payload position and velocity against the reference, with robot 1's estimate.
    for name, truth, des, est, unit in (
        ("fig5_position", "payload_position", "payload_position_des", "est_payload_position", "m"),
        ("fig5_velocity", "payload_velocity", "payload_velocity_des", "est_payload_velocity", "m/s"),
    ):
        fig = Figure(figsize=(9, 7), layout="constrained")
        axs = fig.subplots(3, 1, sharex=True)
        for i, ax in enumerate(axs):
            _shade(ax, window)
            ax.plot(t, log[des][:, i], "k--", lw=1.0, label="desired")
            ax.plot(t, log[truth][:, i], "C0", lw=1.2, label="true")
            ax.plot(t, log[est][:, i], "C1", lw=0.9, alpha=0.8, label="estimated (robot 1)")
            ax.set_ylabel(f"{axes_names[i]} ({unit})")
            ax.grid(alpha=0.3)
        axs[0].legend(loc="upper left", ncols=3, fontsize=8)
        axs[-1].set_xlabel("time (s)")
        what = "position" if unit == "m" else "velocity"
        fig.suptitle(f"Payload {what}; the trajectory window is shaded")
        yield name, fig

    # Fig. 6: the 3-D path over the window.
    fly = np.asarray(log["phase"]) == "fly"
    fig = Figure(figsize=(7, 6), layout="constrained")
    ax3 = fig.add_subplot(projection="3d")
    p, d, e = log["payload_position"][fly], log["payload_position_des"][fly], log["est_payload_position"][fly]
    ax3.plot(d[:, 0], d[:, 1], d[:, 2], "k--", lw=1.0, label="desired")
    ax3.plot(p[:, 0], p[:, 1], p[:, 2], "C0", lw=1.2, label="true")
    ax3.plot(e[:, 0], e[:, 1], e[:, 2], "C1", lw=0.9, label="estimated (robot 1)")
    ax3.set_xlabel("x (m)")
    ax3.set_ylabel("y (m)")
    ax3.set_zlabel("z (m)")
    ax3.legend(fontsize=8)
    ax3.set_title("Payload path over the trajectory window")
    yield "fig6_path3d", fig

    # Fig. 7: each cable's direction and rate against the truth.
    fig = Figure(figsize=(11, 2.6 * n + 1), layout="constrained")
    axs = fig.subplots(n, 2, sharex=True, squeeze=False)
    for k in range(n):
        for j, (truth, est, symbol, unit, components) in enumerate(
            (("cable_direction", "est_cable_direction", "ξ", "", 2),
             ("cable_rate", "est_cable_rate", "ξ̇", " (1/s)", 3))
        ):
            ax = axs[k, j]
            _shade(ax, window)
            for i in range(components):
                c = "xyz"[i]
                ax.plot(t, log[truth][:, k, i], f"C{i}", lw=1.1, label=f"{symbol}_{c} true")
                ax.plot(t, log[est][:, k, i], f"C{i}", lw=0.8, ls="--", label=f"{symbol}_{c} estimated")
            ax.set_ylabel(f"robot {k + 1}: {symbol}{unit}")
            ax.grid(alpha=0.3)
            if k == 0:
                ax.legend(ncols=components, fontsize=7, loc="lower left")
    axs[-1, 0].set_xlabel("time (s)")
    axs[-1, 1].set_xlabel("time (s)")
    fig.suptitle("Cable directions, horizontal components (left; ξ_z ≈ −1), and rates (right): "
                 "true solid, estimated dashed")
    yield "fig7_cables", fig

    fig = Figure(figsize=(9, 4), layout="constrained")
    ax = fig.subplots()
    _shade(ax, window)
    for k in range(n):
        ax.plot(t, log["cable_tension"][:, k], lw=1.0, label=f"robot {k + 1}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("cable tension (N)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Cable tensions (0 when slack)")
    yield "tensions", fig

    fig = Figure(figsize=(9, 2.2 * n + 1), layout="constrained")
    axs = fig.subplots(n, 1, sharex=True, squeeze=False)
    for k in range(n):
        a = axs[k, 0]
        _shade(a, window)
        for r in range(4):
            a.plot(t, log["rotor_speed"][:, k, r], lw=0.8, label=f"rotor {r + 1}")
        a.set_ylabel(f"robot {k + 1} (rad/s)")
        a.grid(alpha=0.3)
    axs[0, 0].legend(ncols=4, fontsize=7)
    axs[-1, 0].set_xlabel("time (s)")
    fig.suptitle("Rotor speeds")
    yield "rotor_speeds", fig

    # Robot 1's payload estimation error with the filter's ±3σ.
    std = np.asarray(log["est_payload_std"])
    fig = Figure(figsize=(10, 6), layout="constrained")
    axs = fig.subplots(2, 3, sharex=True)
    for row, (truth, est, col0, unit) in enumerate(
        (("payload_position", "est_payload_position", 0, "m"), ("payload_velocity", "est_payload_velocity", 6, "m/s"))
    ):
        err = log[truth] - log[est]
        for i in range(3):
            a = axs[row, i]
            s = 3.0 * std[:, col0 + i]
            a.fill_between(t, -s, s, color="C1", alpha=0.25, lw=0, label="±3σ")
            a.plot(t, err[:, i], "C0", lw=0.8, label="error")
            a.set_xlim(*window)
            a.set_title(f"{'position' if row == 0 else 'velocity'} {'xyz'[i]} ({unit})", fontsize=9)
            a.grid(alpha=0.3)
    axs[0, 0].legend(fontsize=8)
    for a in axs[-1]:
        a.set_xlabel("time (s)")
    fig.suptitle("Robot 1's payload estimate: true minus estimated, with the ESKF's ±3σ")
    yield "estimation_error", fig


def close(figure: Figure) -> None:
    """Frees a figure of :func:`figures` (they are not registered with pyplot)."""
    figure.clear()


def _to_xyzw(q_wxyz: F64) -> F64:
    out: F64 = np.asarray(q_wxyz)[..., [1, 2, 3, 0]]
    return out


def record(result: Result, path: str | Path) -> None:
    """Writes the flight as a Rerun recording at ``path`` (no viewer is started): the
    ``time`` timeline at :data:`RECORDING_RATE`, entities ``world/payload`` (its attach
    polygon, moved by its pose), ``world/robots``, ``world/cables``, ``world/estimate``
    (robot 1's payload estimate), the static ``world/reference`` and ``world/path``, scalar
    series ``tension/robot_k``, and ``camera/robot_1`` in ``images`` mode. Its data are those
    of the log alone: the same flight gives the same recording."""
    import rerun as rr

    log = result.log
    config = result.config
    rec = rr.RecordingStream("cablelift", recording_id=f"{config.name}-seed{config.seed}")
    # Only the flight's own clock: Rerun's automatic `log_time` (the wall clock of this save)
    # would make two recordings of one flight differ. What is logged then depends on the log
    # alone (`rerun rrd compare` finds two saves equal); the file's bytes still differ by the
    # ids Rerun gives its chunks and rows, which are unique by design.
    rec.set_log_time_enabled(False)
    rec.save(str(path))
    rho = np.asarray(config.attach_points)
    n = len(rho)
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log("world/payload/attach_points", rr.LineStrips3D([np.vstack([rho, rho[:1]])], colors=[(200, 120, 40)]),
            static=True)
    fly = np.asarray(log["phase"]) == "fly"
    rec.log("world/reference", rr.LineStrips3D([log["payload_position_des"][fly]], colors=[(90, 90, 90)]),
            static=True)
    rec.log("world/path", rr.LineStrips3D([log["payload_position"]], colors=[(40, 110, 200)], radii=0.002),
            static=True)
    t = np.asarray(log["t"])
    step = max(1, int(round(1.0 / (RECORDING_RATE * float(np.median(np.diff(t)))))) if len(t) > 1 else 1)
    # The attach points in the world at every row: x_L + R_L ρ_k.
    q_all = np.asarray(log["payload_quaternion_wxyz"])
    attach_all = log["payload_position"][:, None, :] + rotate(q_all[:, None, :], rho[None, :, :])
    for i in range(0, len(t), step):
        rec.set_time("time", duration=float(t[i]))
        x, q = log["payload_position"][i], q_all[i]
        rec.log("world/payload", rr.Transform3D(translation=x, quaternion=rr.Quaternion(xyzw=_to_xyzw(q))))
        robots = log["robot_position"][i]
        attach = attach_all[i]
        rec.log("world/robots", rr.Points3D(robots, radii=0.05, colors=[(30, 30, 30)]))
        taut = np.asarray(log["cable_taut"][i], dtype=bool)
        colors = [(30, 160, 60) if taut[k] else (220, 60, 60) for k in range(n)]
        rec.log("world/cables", rr.LineStrips3D([[robots[k], attach[k]] for k in range(n)], colors=colors))
        est = log["est_payload_position"][i]
        if np.isfinite(est).all():
            rec.log("world/estimate", rr.Points3D([est], radii=0.02, colors=[(240, 140, 0)]))
        for k in range(n):
            rec.log(f"tension/robot_{k + 1}", rr.Scalars(float(log["cable_tension"][i, k])))
    for frame in result.frames:
        rec.set_time("time", duration=frame.time)
        rec.log(f"camera/robot_{frame.robot + 1}", rr.Image(frame.image))
    rec.flush()
    rec.disconnect()
