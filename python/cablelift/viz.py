"""A run's plots (matplotlib) and its 3-D recording (Rerun).

:func:`figures` draws the paper's Fig. 5–7 for one flight — payload position and velocity
against the reference, the 3-D path, each cable's direction and rate against the truth — plus
the cable tensions, the rotor speeds and robot 1's payload estimation error with its ±3σ band.
:func:`record` writes a Rerun recording of the flight: payload, robots, cables, the reference
and flown paths, the estimate, and in ``images`` mode robot 1's camera frames.
"""

from __future__ import annotations

from collections.abc import Iterator
from datetime import timedelta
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
    if fly.any():
        return float(t[fly][0]), float(t[fly][-1])
    return (float(t[0]), float(t[-1])) if t.size else (0.0, 1.0)


def _shade(ax: Any, window: tuple[float, float]) -> None:
    ax.axvspan(*window, color="0.92", zorder=0, label="_trajectory window")


def _slack(ax: Any, t: F64, taut: npt.NDArray[np.bool_]) -> None:
    """Marks the stretches where a cable is slack (red, behind the curves)."""
    slack = ~np.asarray(taut, dtype=bool)
    if not slack.any() or t.size < 2:
        return
    edges = np.flatnonzero(np.diff(np.concatenate([[0], slack.astype(np.int8), [0]])))
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        ax.axvspan(t[a], t[min(b, t.size - 1)], color="C3", alpha=0.15, lw=0, zorder=0,
                   label="_slack")


def _robust_limits(values: F64, t: F64, after: float) -> tuple[float, float] | None:
    """Limits that show the flight, not a spike: the 0.5–99.5 % range of the values after
    ``after`` s (the take-off's jolt comes before), widened by a fifth."""
    v = np.asarray(values, dtype=np.float64)[t >= after]
    v = v[np.isfinite(v)]
    if v.size < 10:
        return None
    lo, hi = np.percentile(v, [0.5, 99.5])
    pad = 0.2 * max(hi - lo, 1e-9)
    return float(lo - pad), float(hi + pad)


def _rpy(q: F64) -> F64:
    from cablelift.metrics import euler_rpy

    return euler_rpy(q)


def _value_and_error_rows(fig: Figure, count: int) -> tuple[list[Any], list[Any]]:
    """``count`` value panels, each with a smaller error panel under it, sharing the time axis."""
    grid = fig.add_gridspec(2 * count, 1, height_ratios=[2.0, 1.0] * count, hspace=0.08)
    values, errors = [], []
    first = None
    for i in range(count):
        v = fig.add_subplot(grid[2 * i], sharex=first)
        first = first or v
        e = fig.add_subplot(grid[2 * i + 1], sharex=first)
        values.append(v)
        errors.append(e)
    for ax in values + errors[:-1]:
        ax.tick_params(labelbottom=False)
    return values, errors


def figures(result: Result) -> Iterator[tuple[str, Figure]]:
    """``(name, figure)`` of every plot of the run folder, in order: the paper's Fig. 5 for the
    payload's position, velocity, attitude and angular velocity (each panel over its error
    row), Fig. 6 (the 3-D path on equal axes, with snapshots of the team), Fig. 7 (each cable's
    direction and rate against the truth, its angle error with the filter's ±3σ, slack
    stretches marked), the tensions (with each cable's share m_L g / n of the payload at rest),
    the rotor speeds (with their limits), robot 1's payload estimation error with its ±3σ, and
    every filter's NEES over time with its χ² band."""
    from cablelift.estimation import chi_square_quantile

    log = result.log
    config = result.config
    t = np.asarray(log["t"], dtype=np.float64)
    window = _window(log)
    n = int(config.robots)
    fly = np.asarray(log["phase"]) == "fly"
    lifted = float(t[np.asarray(log["phase"]) == "lift"][0]) if (np.asarray(log["phase"]) == "lift").any() else 0.0
    est_label = "estimated (robot 1)"

    # Fig. 5: the payload against its reference and robot 1's estimate; each panel has the
    # errors under it (millimetres are invisible on an axis of metres).
    rpy, rpy_des, rpy_est = (_rpy(np.asarray(log[k])) for k in (
        "payload_quaternion_wxyz", "payload_quaternion_wxyz_des", "est_payload_quaternion_wxyz"))

    def wrap(a: F64) -> F64:
        return np.asarray((a + np.pi) % (2 * np.pi) - np.pi, dtype=np.float64)

    panels = (
        ("fig5_position", "position", np.asarray(log["payload_position"]), np.asarray(log["payload_position_des"]),
         np.asarray(log["est_payload_position"]), ("x", "y", "z"), "m", 1000.0, "mm"),
        ("fig5_velocity", "velocity", np.asarray(log["payload_velocity"]), np.asarray(log["payload_velocity_des"]),
         np.asarray(log["est_payload_velocity"]), ("vx", "vy", "vz"), "m/s", 1000.0, "mm/s"),
        ("fig5_attitude", "attitude", rpy, rpy_des, rpy_est, ("roll", "pitch", "yaw"), "rad", 1000.0, "mrad"),
        ("fig5_angular_velocity", "angular velocity (payload frame)",
         np.asarray(log["payload_angular_velocity"]), None, np.asarray(log["est_payload_angular_velocity"]),
         ("ωx", "ωy", "ωz"), "rad/s", 1000.0, "mrad/s"),
    )
    for name, what, truth, des, est, labels, unit, scale, small in panels:
        fig = Figure(figsize=(9, 10), layout="constrained")
        values, errors = _value_and_error_rows(fig, 3)
        for i in range(3):
            ax, ex = values[i], errors[i]
            for a in (ax, ex):
                _shade(a, window)
                a.grid(alpha=0.3)
            if des is not None:
                ax.plot(t, des[:, i], "k--", lw=1.0, label="desired")
            ax.plot(t, truth[:, i], "C0", lw=1.2, label="true")
            ax.plot(t, est[:, i], "C1", lw=0.9, alpha=0.8, label=est_label)
            ax.set_ylabel(f"{labels[i]} ({unit})")
            diff = (lambda a, b: wrap(a - b)) if unit == "rad" else (lambda a, b: a - b)
            if des is not None:
                ex.plot(t, scale * diff(truth[:, i], des[:, i]), "C0", lw=0.9, label="true − desired")
            ex.plot(t, scale * diff(est[:, i], truth[:, i]), "C1", lw=0.8, label="estimated − true")
            ex.axhline(0.0, color="0.5", lw=0.6)
            ex.set_ylabel(f"error ({small})", fontsize=8)
            shown_errors = [scale * diff(est[:, i], truth[:, i])]
            if des is not None:
                shown_errors.append(scale * diff(truth[:, i], des[:, i]))
            limits = _robust_limits(np.concatenate(shown_errors), np.tile(t, len(shown_errors)), lifted)
            if limits is not None:
                ex.set_ylim(*limits)
        values[0].legend(loc="upper left", ncols=3, fontsize=8)
        errors[0].legend(loc="upper left", ncols=2, fontsize=7)
        errors[-1].set_xlabel("time (s)")
        fig.suptitle(f"Payload {what}, with its errors under each panel; the trajectory window is shaded")
        yield name, fig

    # Fig. 6: the 3-D path over the window on equal axes, with the team at a few instants.
    fig = Figure(figsize=(8, 7), layout="constrained")
    ax3 = fig.add_subplot(projection="3d")
    rows = fly if fly.any() else np.ones_like(fly, dtype=bool)
    p, d, e = (np.asarray(log[k])[rows] for k in ("payload_position", "payload_position_des", "est_payload_position"))
    ax3.plot(d[:, 0], d[:, 1], d[:, 2], "k--", lw=1.0, label="desired")
    ax3.plot(p[:, 0], p[:, 1], p[:, 2], "C0", lw=1.2, label="true")
    ax3.plot(e[:, 0], e[:, 1], e[:, 2], "C1", lw=0.9, label=est_label)
    rho = np.asarray(config.attach_points)
    index = np.flatnonzero(rows)
    robots_all = np.asarray(log["robot_position"])
    q_all = np.asarray(log["payload_quaternion_wxyz"])
    shown = [p]
    # Four instants over the first half of the window (a closed path returns to its start).
    instants = index[np.linspace(0, index.size / 2, 4, endpoint=False).astype(int)] if index.size else index
    for j, i in enumerate(instants):
        attach = np.asarray(log["payload_position"])[i] + rotate(np.broadcast_to(q_all[i], (n, 4)), rho)
        ring = np.vstack([attach, attach[:1]])
        ax3.plot(ring[:, 0], ring[:, 1], ring[:, 2], color="C2", lw=1.0, alpha=0.8,
                 label="payload and cables at four instants" if j == 0 else "_")
        for k in range(n):
            seg = np.vstack([robots_all[i, k], attach[k]])
            ax3.plot(seg[:, 0], seg[:, 1], seg[:, 2], color="0.4", lw=0.7)
        ax3.scatter(robots_all[i, :, 0], robots_all[i, :, 1], robots_all[i, :, 2], color="k", s=12)
        shown += [attach, robots_all[i]]
    points = np.vstack(shown) if shown else np.zeros((1, 3))
    points = points[np.isfinite(points).all(axis=1)]
    if points.size:
        centre = 0.5 * (points.max(axis=0) + points.min(axis=0))
        half = 0.5 * float((points.max(axis=0) - points.min(axis=0)).max()) + 0.05
        ax3.set_xlim(centre[0] - half, centre[0] + half)
        ax3.set_ylim(centre[1] - half, centre[1] + half)
        ax3.set_zlim(centre[2] - half, centre[2] + half)
        ax3.set_box_aspect((1.0, 1.0, 1.0))
    ax3.set_xlabel("x (m)")
    ax3.set_ylabel("y (m)")
    ax3.set_zlabel("z (m)")
    ax3.legend(fontsize=8)
    ax3.set_title("Payload path over the trajectory window (equal axes)")
    yield "fig6_path3d", fig

    # Fig. 7: each cable's direction and rate against the truth, and its angle error with the
    # filter's ±3σ; slack stretches in red.
    from cablelift.metrics import cable_angles

    taut = np.asarray(log["cable_taut"], dtype=bool)
    std = np.asarray(log["est_cable_std"]) if "est_cable_std" in log else np.full((t.size, n, 2), np.nan)
    fig = Figure(figsize=(14, 2.6 * n + 1), layout="constrained")
    axs = fig.subplots(n, 3, sharex=True, squeeze=False)
    xi, xi_est = np.asarray(log["cable_direction"]), np.asarray(log["est_cable_direction"])
    gx, gy = cable_angles(xi)
    vx, vy = cable_angles(xi_est)
    angle_error = 0.5 * (np.abs(gx - vx) + np.abs(gy - vy))
    for k in range(n):
        for j, (true_key, est_key, symbol, unit, components) in enumerate(
            (("cable_direction", "est_cable_direction", "ξ", "", 2),
             ("cable_rate", "est_cable_rate", "ξ̇", " (1/s)", 3))
        ):
            ax = axs[k, 2 * j]
            _shade(ax, window)
            _slack(ax, t, taut[:, k])
            for i in range(components):
                c = "xyz"[i]
                ax.plot(t, log[true_key][:, k, i], f"C{i}", lw=1.1, label=f"{symbol}_{c} true")
                ax.plot(t, log[est_key][:, k, i], f"C{i}", lw=0.8, ls="--", label=f"{symbol}_{c} estimated")
            ax.set_ylabel(f"robot {k + 1}: {symbol}{unit}")
            ax.grid(alpha=0.3)
            if k == 0:
                ax.legend(ncols=components, fontsize=7, loc="lower left")
        ax = axs[k, 1]
        _shade(ax, window)
        _slack(ax, t, taut[:, k])
        ax.fill_between(t, 0.0, 3.0 * np.degrees(std[:, k, 0]), color="C1", alpha=0.25, lw=0, label="3σ of the filter")
        ax.plot(t, np.degrees(angle_error[:, k]), "C0", lw=0.8, label="e_angle (33)")
        limits = _robust_limits(np.degrees(np.concatenate([angle_error[:, k], 3.0 * std[:, k, 0]])),
                                np.concatenate([t, t]), lifted)
        if limits is not None:
            ax.set_ylim(0.0, limits[1])
        ax.set_ylabel("angle error (°)")
        ax.grid(alpha=0.3)
        if k == 0:
            ax.legend(fontsize=7, loc="upper right")
    for a in axs[-1]:
        a.set_xlabel("time (s)")
    fig.suptitle("Cables: direction (left; ξ_z ≈ −1 not shown), angle error with the filter's 3σ "
                 "(middle), rate (right); slack stretches in red")
    yield "fig7_cables", fig

    # Tensions, with each cable's share of the payload at rest; the scale is the flight's,
    # not the take-off's jolt.
    share = float(config.payload_mass) * float(config.get("physics.gravity")) / n
    fig = Figure(figsize=(9, 4), layout="constrained")
    ax = fig.subplots()
    _shade(ax, window)
    tension = np.asarray(log["cable_tension"])
    for k in range(n):
        ax.plot(t, tension[:, k], lw=1.0, label=f"robot {k + 1}")
    ax.axhline(share, color="k", ls="--", lw=0.9, label=f"m_L g / n = {share:.2f} N")
    limits = _robust_limits(tension.ravel(), np.repeat(t, n), lifted)
    if limits is not None:
        ax.set_ylim(min(0.0, limits[0]), max(limits[1], 1.3 * share))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("cable tension (N)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncols=min(n + 1, 4))
    ax.set_title("Cable tensions (0 when slack)")
    yield "tensions", fig

    # Rotor speeds with their limits, one panel per robot.
    limits_rotor = np.asarray(config.rotor_speed_limits)
    fig = Figure(figsize=(9, 2.2 * n + 1), layout="constrained")
    axs = fig.subplots(n, 1, sharex=True, squeeze=False)
    for k in range(n):
        a = axs[k, 0]
        _shade(a, window)
        for r in range(4):
            a.plot(t, log["rotor_speed"][:, k, r], lw=0.8, label=f"rotor {r + 1}")
        for value, what in zip(limits_rotor[k], ("minimum", "maximum"), strict=True):
            a.axhline(value, color="C3", ls=":", lw=1.0, label=f"{what} speed")
        a.set_ylabel(f"robot {k + 1} (rad/s)")
        a.grid(alpha=0.3)
    axs[0, 0].legend(ncols=6, fontsize=7)
    axs[-1, 0].set_xlabel("time (s)")
    fig.suptitle("Rotor speeds and their limits")
    yield "rotor_speeds", fig

    # Robot 1's payload estimation error with the filter's ±3σ.
    pstd = np.asarray(log["est_payload_std"])
    fig = Figure(figsize=(10, 6), layout="constrained")
    axs = fig.subplots(2, 3, sharex=True)
    for row, (true_key, est_key, col0, unit) in enumerate(
        (("payload_position", "est_payload_position", 0, "m"), ("payload_velocity", "est_payload_velocity", 6, "m/s"))
    ):
        err = log[true_key] - log[est_key]
        for i in range(3):
            a = axs[row, i]
            sig = 3.0 * pstd[:, col0 + i]
            a.fill_between(t, -sig, sig, color="C1", alpha=0.25, lw=0, label="±3σ")
            a.plot(t, err[:, i], "C0", lw=0.8, label="error")
            a.set_xlim(*window)
            a.set_title(f"{'position' if row == 0 else 'velocity'} {'xyz'[i]} ({unit})", fontsize=9)
            a.grid(alpha=0.3)
    axs[0, 0].legend(fontsize=8)
    for a in axs[-1]:
        a.set_xlabel("time (s)")
    fig.suptitle("Robot 1's payload estimate: true minus estimated, with the ESKF's ±3σ")
    yield "estimation_error", fig

    # Every filter's NEES over time with the two-sided 95 % band of one run's χ².
    fig = Figure(figsize=(10, 2.0 * (n + 1) + 1), layout="constrained")
    axs = fig.subplots(n + 1, 1, sharex=True, squeeze=False)
    series: list[tuple[str, F64, int]] = [("robot 1's payload ESKF", np.asarray(log["est_payload_nees"]), 12)]
    series += [(f"robot {k + 1}'s cable EKF", np.asarray(log["est_cable_nees"])[:, k], 4) for k in range(n)]
    for a, (what, nees_values, dof) in zip(axs[:, 0], series, strict=True):
        _shade(a, window)
        lo, hi = chi_square_quantile(dof, 0.025), chi_square_quantile(dof, 0.975)
        a.axhspan(lo, hi, color="C2", alpha=0.15, lw=0, label=f"95 % band of χ²({dof})")
        a.axhline(dof, color="C2", lw=0.8)
        shown_values = np.where(np.isfinite(nees_values) & (nees_values > 0), nees_values, np.nan)
        a.plot(t, shown_values, "C0", lw=0.6, label="NEES")
        if np.isfinite(shown_values).any():
            a.set_yscale("log")
            # The flight's range, not the slack cables' before the take-off.
            flown = shown_values[(t >= lifted) & np.isfinite(shown_values)]
            top = max(5.0 * hi, 1.5 * float(np.percentile(flown, 99.5))) if flown.size else 5.0 * hi
            a.set_ylim(lo / 20.0, top)
        a.set_ylabel(what, fontsize=8)
        a.grid(alpha=0.3, which="both")
        a.legend(fontsize=7, loc="upper right")
    axs[-1, 0].set_xlabel("time (s)")
    fig.suptitle("Filter consistency: NEES against the truth, with the 95 % band of one run")
    yield "nees", fig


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
    # Rerun groups rows into chunks on a size threshold and on a periodic clock tick; the tick
    # makes the chunking depend on how fast this machine logs. With the tick pushed out of
    # reach, chunks close on size alone, which the data fix.
    try:
        rec = rr.RecordingStream("cablelift", recording_id=f"{config.name}-seed{config.seed}",
                                 batcher_config=rr.ChunkBatcherConfig(flush_tick=timedelta(days=1)))
    except (AttributeError, TypeError):  # a Rerun without batcher configuration: chunks may fall
        # differently from one save to the next; their data do not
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
