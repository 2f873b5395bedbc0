"""Experiments: one flight of a scenario, its metrics, its log and its run folder.

    result = cablelift.Experiment(cablelift.load_config("circle")).run()
    result.metrics["tracking"]["x"]["rmse"]
    result.save("runs/circle")          # metrics.json, log.npz, report.md, plots/, recording.rrd

The flight runs in Rust (in ``pixels`` mode a simulated second per call, GIL released; in
``images`` mode Python renders and detects at the camera instants). The metrics come from the
logged arrays by :func:`cablelift.metrics.compute`, so ``log.npz`` alone gives them back.
"""

from __future__ import annotations

import contextlib
import dataclasses
import errno
import json
import math
import os
import shutil
import sys
import tempfile
import time
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from cablelift import interrupts
from cablelift import metrics as _metrics
from cablelift._native import Config, InputError
from cablelift.world import Outcome, drive

__all__ = ["Experiment", "Frame", "Result", "RunFolderError", "atomic_write_text", "check_run_folder",
           "estimated_run_bytes", "json_safe", "load_log", "nominal_duration"]

#: The files each plot is written as: PNG for reading, PDF for a paper.
PLOT_FORMATS = ("png", "pdf")

#: Robot 1's camera frames kept for the recording in ``images`` mode, per simulated second.
RECORDED_FRAMES_PER_S = 5.0


class RunFolderError(InputError):
    """The run folder cannot be written: it exists and is not empty, it is not a folder, it
    cannot be created or written, or the disk has no room for it."""


@dataclasses.dataclass(frozen=True)
class Frame:
    """One rendered camera image kept for the recording: robot index, exposure time (s), the
    image (or the window of it that was rendered) and its origin (u0, v0) in the full image."""

    robot: int
    time: float
    image: npt.NDArray[np.uint8]
    origin: tuple[int, int]


@dataclasses.dataclass(frozen=True)
class Result:
    """A flown experiment. ``metrics`` has the layout of ``metrics.json``, ``log`` the arrays
    of ``log.npz`` (one row per control step), ``frames`` the camera images kept for the
    recording (``images`` mode), ``summary`` the flight's safety margins (see
    :class:`cablelift.FlightSummary`)."""

    config: Config
    metrics: dict[str, Any]
    log: dict[str, Any]
    summary: dict[str, Any]
    frames: tuple[Frame, ...] = ()

    @property
    def outcome(self) -> Outcome:
        """How the flight ended (``metrics["outcome"]``)."""
        return Outcome.from_dict(self.metrics["outcome"])

    def save(self, directory: str | os.PathLike[str], *, force: bool = False,
             recording: bool = True, plots: bool = True) -> Path:
        """Writes the run folder: ``metrics.json``, ``log.npz``, ``report.md``, ``plots/*.png``
        and ``plots/*.pdf``, and ``recording.rrd``. A folder that exists and is not empty is refused unless
        ``force``; with ``plots`` or ``recording`` false, an earlier run's plots or recording in
        the folder are removed, and the report shows only the figures written. Every file is written beside its final name and renamed into place, and
        ``metrics.json`` last: an interrupted save leaves no half-written file and no
        ``metrics.json`` that does not match the rest. A folder that cannot be written (see
        :func:`check_run_folder`), or a write that fails on the way (the disk fills up), is a
        :class:`RunFolderError` naming the file and why; nothing half-written is left."""
        from cablelift import report, viz

        out = Path(directory)
        check_run_folder(out, force, needs_bytes=estimated_run_bytes(self.config))
        try:
            # The old metrics first: from here on the folder holds no finished run.
            (out / "metrics.json").unlink(missing_ok=True)
            out.mkdir(parents=True, exist_ok=True)
            # Typed loosely: numpy's stubs read the keyword arrays as its `allow_pickle` flag.
            arrays: dict[str, Any] = {name: np.asarray(v) for name, v in self.log.items()}
            with _atomic(out / "log.npz") as tmp, tmp.open("wb") as f:
                np.savez_compressed(f, **arrays)
            plot_dir = out / "plots"
            written: list[str] = []
            if plots:
                plot_dir.mkdir(exist_ok=True)
                for name, figure in viz.figures(self):
                    interrupts.check()
                    for fmt in PLOT_FORMATS:
                        with _atomic(plot_dir / f"{name}.{fmt}") as tmp:
                            figure.savefig(tmp, format=fmt, dpi=120)
                    viz.close(figure)
                    written.append(name)
            else:
                # An earlier run's plots would not be this run's: they go.
                for name, _ in report.FIGURES:
                    for fmt in PLOT_FORMATS:
                        (plot_dir / f"{name}.{fmt}").unlink(missing_ok=True)
                with contextlib.suppress(OSError):
                    plot_dir.rmdir()  # only when nothing else is in it
            interrupts.check()
            if recording:
                with _atomic(out / "recording.rrd") as tmp:
                    viz.record(self, tmp)
            else:
                (out / "recording.rrd").unlink(missing_ok=True)
            interrupts.check()
            with _atomic(out / "report.md") as tmp:
                tmp.write_text(report.markdown(self, figures=written), encoding="utf-8")
            interrupts.check()
            atomic_write_text(out / "metrics.json", json.dumps(json_safe(self.metrics), indent=2) + "\n")
        except OSError as error:
            raise RunFolderError(f"cannot write the run folder {out}: {_os_reason(error)}") from error
        return out


class Experiment:
    """One flight of ``config``'s scenario (``config.get("measurement")``: ``pixels`` or
    ``images``; ``state``: ``estimated`` or ``truth``)."""

    def __init__(self, config: Config) -> None:
        if not isinstance(config, Config):
            raise InputError(f"Experiment needs a cablelift.Config, got {type(config).__name__}")
        self.config = config

    def run(self, progress: bool | None = None) -> Result:
        """Flies the whole flight. ``progress``: a progress bar on stderr (``None``: only when
        stderr is a terminal)."""
        show = sys.stderr.isatty() if progress is None else bool(progress)
        for warning in self.config.warnings:
            warnings.warn(warning, UserWarning, stacklevel=2)
        frames: list[Frame] = []
        last_kept = [-math.inf]

        def keep(robot: int, t: float, image: npt.NDArray[np.uint8], origin: tuple[int, int]) -> None:
            if robot == 0 and t - last_kept[0] >= 1.0 / RECORDED_FRAMES_PER_S - 1e-9:
                last_kept[0] = t
                frames.append(Frame(robot, t, image.copy(), origin))

        start = time.perf_counter()
        with _progress_bar(show, nominal_duration(self.config), self.config.name) as update:
            flight, summary = drive(self.config, progress=update, on_frame=keep)
        wall = time.perf_counter() - start
        log = flight.log()
        log["phase"] = np.asarray(log["phase"], dtype=np.str_)
        m = _metrics.compute(log)
        if "detection" in summary["metrics"]:
            m["detection"] = summary["metrics"]["detection"]
        simulated = float(log["t"][-1]) if len(log["t"]) else 0.0
        m["timing"] = {
            "wall_s": wall,
            "simulated_s": simulated,
            "realtime_factor": simulated / wall if wall > 0 else math.inf,
        }
        m["scenario"] = self.config.name
        m["seed"] = int(self.config.get("seed"))
        m["robots"] = int(self.config.robots)
        m["measurement"] = str(self.config.get("measurement"))
        m["state"] = str(self.config.get("state"))
        m["outcome"] = dict(summary["outcome"])
        m["faults"] = dict(summary["faults"])
        return Result(self.config, m, log, summary, tuple(frames))


def _os_reason(error: OSError) -> str:
    """An OS error in words, with the file it names."""
    what = error.strerror or str(error)
    return f"{error.filename}: {what}" if error.filename else what


def check_run_folder(directory: str | os.PathLike[str], force: bool = False, *,
                     needs_bytes: int = 0) -> None:
    """Refuses ``directory`` for a run folder, before anything is flown, with a
    :class:`RunFolderError` saying why: it is not a folder (a file, a symbolic link to
    nothing, a loop of links, a path through a file); it holds files and ``force`` is not
    given; it cannot be created or written (read-only, immutable, no permission), found by
    writing a probe file into it; or its disk has less than ``needs_bytes`` free. A missing
    folder is fine when it can be created (it is not left behind by the check)."""
    out = Path(directory)
    try:
        st = os.stat(out)
    except FileNotFoundError:
        if os.path.islink(out):
            raise RunFolderError(
                f"{out} is a symbolic link to {os.readlink(out)}, which does not exist") from None
        st = None
    except OSError as error:
        if error.errno == errno.ELOOP:
            raise RunFolderError(f"{out} is a loop of symbolic links") from error
        if error.errno == errno.ENOTDIR:
            raise RunFolderError(f"{out} goes through a file, not a folder: {_first_file(out)}") from error
        raise RunFolderError(f"cannot use {out} as a run folder: {_os_reason(error)}") from error
    if st is not None:
        if not out.is_dir():
            raise RunFolderError(f"{out} exists and is not a folder")
        try:
            occupied = any(out.iterdir())
        except OSError as error:
            raise RunFolderError(f"cannot read the folder {out}: {_os_reason(error)}") from error
        if occupied and not force:
            raise RunFolderError(
                f"{out} exists and is not empty; choose another folder or pass force=True "
                "(--force on the command line) to overwrite it"
            )
    _probe(out, needs_bytes)


def _first_file(path: Path) -> Path:
    """The first component of ``path`` that exists and is not a folder."""
    for part in reversed([path, *path.parents]):
        if part.exists() and not part.is_dir():
            return part
    return path


def _probe(out: Path, needs_bytes: int) -> None:
    """Creates ``out`` if missing, writes and removes a probe file in it, checks the free
    space, and removes what it created."""
    created: list[Path] = []
    for part in reversed([out, *out.parents]):
        if not os.path.lexists(part):
            created.append(part)
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=".cablelift-probe-", dir=out)
        try:
            os.write(fd, b"\0" * 4096)
            os.fsync(fd)
        finally:
            os.close(fd)
            os.unlink(name)
        free = shutil.disk_usage(out).free
        if free < needs_bytes:
            raise RunFolderError(
                f"{out} has {free / 1e6:.1f} MB free; the files need about {needs_bytes / 1e6:.1f} MB")
    except OSError as error:
        if error.errno == errno.ENOTDIR:
            raise RunFolderError(f"{out} goes through a file, not a folder: {_first_file(out)}") from error
        raise RunFolderError(f"cannot write into {out}: {_os_reason(error)}") from error
    finally:
        for part in reversed(created):
            with contextlib.suppress(OSError):
                part.rmdir()


def estimated_run_bytes(config: Config) -> int:
    """An upper estimate of a run folder's size, bytes: the log uncompressed (one row per
    control step over :func:`nominal_duration`: 50 numbers for the payload, its reference and
    estimate, 22 for each robot, and the phase), the recording (a tenth of the rows, every
    point), the plots and a margin of a half."""
    rows = nominal_duration(config) * float(config.get("rates.control"))
    per_row = 8 * (50 + 22 * int(config.robots)) + 48
    images = 2.0e6 if config.get("measurement") == "images" else 0.0
    return int(1.5 * (rows * per_row * 1.1 + 3.0e6 + images))


def nominal_duration(config: Config) -> float:
    """The flight's length as planned, s (:attr:`cablelift.Config.planned_duration`: the
    take-off ends when the cables come taut, so this is an estimate)."""
    return float(config.planned_duration)


@contextlib.contextmanager
def _progress_bar(show: bool, total: float, name: str) -> Iterator[Callable[[float], None] | None]:
    if not show:
        yield None
        return
    from tqdm import tqdm

    bar = tqdm(total=round(total, 1), desc=f"{name}", unit="sim s", file=sys.stderr,
               bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} sim s "
                          "[{elapsed}<{remaining}]")
    done = [0.0]

    def update(t: float) -> None:
        step = min(t, total) - done[0]
        if step > 0:
            bar.update(step)
            done[0] += step

    try:
        yield update
    finally:
        bar.close()


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Writes ``text`` (UTF-8) to ``path`` beside it first and renames it into place: an
    interrupted or failed write (a full disk) leaves the old file or none, never a part."""
    with _atomic(Path(path)) as tmp:
        with tmp.open("w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())


@contextlib.contextmanager
def _atomic(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path``, renamed to it when the block succeeds and removed
    when it does not."""
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    os.close(fd)
    tmp = Path(name)
    # mkstemp makes the file private; a run folder's files get the usual permissions.
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def json_safe(value: Any) -> Any:
    """``value`` with NaN and infinities as ``None`` (JSON has no such numbers)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    return value


def load_log(directory: str | os.PathLike[str]) -> dict[str, Any]:
    """The arrays of a run folder's ``log.npz``."""
    with np.load(Path(directory) / "log.npz") as data:
        return {name: data[name] for name in data.files}
