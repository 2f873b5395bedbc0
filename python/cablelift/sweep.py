"""Monte-Carlo sweeps: one scenario flown on many seeds, in parallel, summarised.

    result = cablelift.sweep.run(config, seeds=20, workers=2)
    result.summary["tracking.x.rmse"]      # {"mean": …, "std": …, "n": 20}
    print(result.table())

Runs go to local worker processes (``executor="local"``, the default: ``workers`` processes,
one per core by default) or to an existing Ray cluster (``executor="ray"``, ``address`` as
for ``ray.init``; ``pip install "cablelift[ray]"``). A run is fully determined by its
configuration and seed, so both give the same numbers for the same seeds. A run that fails is
counted and its error kept, never dropped silently; so is a flight that did not complete (its
outcome says why), and the tables are over the completed flights only.

With ``out``, each run's result is written to ``out/runs/seed-N.json`` as soon as it finishes,
so that a sweep stopped late (Ctrl-C, a full disk, a lost cluster) keeps every finished run.
Local workers die with the sweep: an interrupt or SIGTERM stops them, and on Linux they are
killed by the kernel when the sweep's process dies, however it dies.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import dataclasses
import json
import math
import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cablelift._native import Config, InputError
from cablelift.metrics import AXES, VELOCITY_AXES

__all__ = ["MAX_SEEDS", "SweepResult", "entries", "estimated_sweep_bytes", "run"]

#: The most seeds one sweep flies (about three days of flights at four a second); a count
#: beyond it is a typing error more often than a plan, and its list alone would fill memory.
MAX_SEEDS = 1_000_000

#: A run's JSON in a sweep folder is a few kilobytes; the estimate of a sweep folder's size
#: counts each run twice (its own file and its entry in sweep.json) at this size.
RUN_JSON_BYTES = 40_000


#: The safety margins of a flight kept with each run (see :class:`cablelift.FlightSummary`).
MARGINS = ("peak_error", "min_robot_distance", "min_gear_clearance", "max_cable_angle")


def estimated_sweep_bytes(seeds: int) -> int:
    """An upper estimate of a sweep folder's size, bytes."""
    return 2 * RUN_JSON_BYTES * max(seeds, 1) + 1_000_000


def entries(metrics: dict[str, Any]) -> dict[str, float]:
    """Every table entry of one run's metrics as ``{"tracking.x.rmse": value, …}``: Tables
    II, IV and V ``{mean, rmse, std, max}`` per axis, Table III per robot, and the filters'
    NEES. An entry the run has no number for (``null`` in metrics.json) is NaN."""
    out: dict[str, float] = {}
    for table, axes in (("tracking", AXES), ("pose_estimation", AXES), ("velocity_estimation", VELOCITY_AXES)):
        for a in axes:
            for stat, value in metrics[table][a].items():
                out[f"{table}.{a}.{stat}"] = _number(value)
    for cable in metrics["cable"]:
        k = cable["robot"]
        for quantity in ("angle", "rate"):
            for stat, value in cable[quantity].items():
                out[f"cable.{k}.{quantity}.{stat}"] = _number(value)
        out[f"cable.{k}.nees"] = _number(cable["nees"])
    out["payload_nees"] = _number(metrics["payload_nees"])
    return out


def _number(value: Any) -> float:
    return math.nan if value is None else float(value)


@dataclasses.dataclass(frozen=True)
class SweepResult:
    """The runs of a sweep: ``runs`` one dict per seed (``seed``, ``ok``, and ``metrics`` and
    ``outcome`` or ``error``; ``ok`` only when the flight completed), ``summary`` the mean and
    sample std of every table entry over the completed runs (``n`` of them)."""

    scenario: str
    runs: tuple[dict[str, Any], ...]
    summary: dict[str, dict[str, float]]

    @property
    def failures(self) -> list[dict[str, Any]]:
        return [r for r in self.runs if not r["ok"]]

    def table(self) -> str:
        """The summary as text: one line per entry, ``mean ± std``."""
        ok = len(self.runs) - len(self.failures)
        lines = [f"{self.scenario}: {ok} of {len(self.runs)} runs completed, {len(self.failures)} did not "
                 f"({100.0 * len(self.failures) / max(len(self.runs), 1):.0f} %)"]
        for r in self.failures:
            lines.append(f"  seed {r['seed']}: {r['error']}")
        if not self.summary:
            lines.append("no run completed: no statistic exists")
            return "\n".join(lines)
        width = max(len(k) for k in self.summary)
        lines.append(f"{'entry':<{width}}  mean ± std (over {ok} seeds, or the n given)")
        for name, s in self.summary.items():
            fewer = f"  (n = {int(s['n'])})" if int(s["n"]) != ok else ""
            lines.append(f"{name:<{width}}  {s['mean']:.5f} ± {s['std']:.5f}{fewer}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        return {"scenario": self.scenario, "runs": list(self.runs), "summary": self.summary,
                "failures": len(self.failures)}

    def write(self, directory: str | os.PathLike[str]) -> Path:
        """Writes ``summary.txt`` and ``sweep.json`` into ``directory``, each beside its name
        and renamed into place (an interrupted or failed write leaves no part of a file)."""
        from cablelift.experiment import atomic_write_text, json_safe

        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "summary.txt", self.table() + "\n")
        atomic_write_text(out / "sweep.json", json.dumps(json_safe(self.to_dict()), indent=1) + "\n")
        return out


def _fly_one(toml: str, origin: str, seed: int) -> dict[str, Any]:
    """One run of a sweep, in a worker: the configuration travels as TOML."""
    from cablelift.experiment import Experiment

    try:
        config = Config.from_toml(toml, origin=origin).with_overrides({"seed": seed})
        result = Experiment(config).run(progress=False)
    except Exception as error:  # every failure is reported with its seed, none stops the sweep
        return {"seed": seed, "ok": False, "error": f"{type(error).__name__}: {error}"}
    outcome = result.outcome
    run = {"seed": seed, "ok": outcome.completed, "outcome": result.metrics["outcome"],
           "metrics": result.metrics,
           "margins": {key: _number(result.summary[key]) for key in MARGINS if key in result.summary}}
    if not outcome.completed:
        run["error"] = f"did not complete: {outcome.message}"
    return run


def _worker_start(parent: int) -> None:
    """A local worker's first act: die with the sweep's process, leave Ctrl-C to it."""
    # Ctrl-C at a terminal reaches every process of the group: the sweep stops its workers
    # itself, so that none dies half-way through writing its answer.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        import ctypes

        # prctl(PR_SET_PDEATHSIG, SIGKILL): the kernel kills this process when its parent dies
        # (no library wraps it; it is one system call).
        pr_set_pdeathsig = 1
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(pr_set_pdeathsig, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent:  # the parent died before the line above
        os._exit(1)


def _write_run(out: Path | None, run: dict[str, Any]) -> str | None:
    """Writes one run's result to ``out/runs/seed-N.json``; the error in words if it fails."""
    if out is None:
        return None
    from cablelift.experiment import atomic_write_text, json_safe

    try:
        folder = out / "runs"
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write_text(folder / f"seed-{run['seed']}.json", json.dumps(json_safe(run), indent=1) + "\n")
    except OSError as error:
        return f"{error.filename or out}: {error.strerror or error}"
    return None


def _summarise(runs: Sequence[dict[str, Any]]) -> dict[str, dict[str, float]]:
    good = [entries(r["metrics"]) for r in runs if r["ok"]]
    if not good:
        return {}
    out: dict[str, dict[str, float]] = {}
    names = dict.fromkeys(name for g in good for name in g)
    for name in names:
        # A statistic is made of the runs that have the entry as a number, and says how many.
        values = np.array([g[name] for g in good if name in g], dtype=np.float64)
        values = values[np.isfinite(values)]
        if len(values) == 0:
            continue
        out[name] = {
            "mean": float(values.mean()),
            "std": float(values.std(ddof=1)) if len(values) > 1 else 0.0,
            "n": float(len(values)),
        }
    return out


def run(
    config: Config,
    seeds: int | Iterable[int],
    *,
    workers: int | None = None,
    executor: str = "local",
    address: str | None = None,
    progress: bool | None = None,
    out: str | os.PathLike[str] | None = None,
    force: bool = False,
) -> SweepResult:
    """Flies ``config`` once per seed (``seeds``: a count, seeds 0…N−1, or the seeds
    themselves) and summarises the runs. ``workers``: local processes (default: the cores);
    ``executor``: ``"local"`` or ``"ray"`` (``address`` passed to ``ray.init``). With ``out``
    (checked before any flight, refused when it holds files unless ``force``), each run's
    result is written to ``out/runs/seed-N.json`` as it finishes; :meth:`SweepResult.write`
    adds the summary."""
    if isinstance(seeds, int):
        if seeds > MAX_SEEDS:
            raise InputError(f"a sweep flies at most {MAX_SEEDS} seeds, got {seeds}")
        seed_list = list(range(seeds))
    else:
        try:
            seed_list = [int(s) for s in seeds]
        except (TypeError, ValueError, OverflowError) as error:
            raise InputError(f"seeds must be a count or integers, got {seeds!r}") from error
        if len(seed_list) > MAX_SEEDS:
            raise InputError(f"a sweep flies at most {MAX_SEEDS} seeds, got {len(seed_list)}")
    if not seed_list:
        raise InputError("a sweep needs at least one seed")
    if any(s < 0 or s >= 2**64 for s in seed_list):
        raise InputError("seeds are integers in [0, 2^64)")
    folder = Path(out) if out is not None else None
    if folder is not None:
        from cablelift.experiment import check_run_folder

        check_run_folder(folder, force, needs_bytes=estimated_sweep_bytes(len(seed_list)))
        # A sweep folder written again holds no earlier sweep's results.
        for old in [folder / "sweep.json", folder / "summary.txt", *(folder / "runs").glob("seed-*.json")]:
            old.unlink(missing_ok=True)
    toml, origin = config.to_toml(), config.origin
    show = sys.stderr.isatty() if progress is None else bool(progress)
    warned: list[str] = []

    def finished(run: dict[str, Any]) -> None:
        problem = _write_run(folder, run)
        if problem is not None and not warned:
            warned.append(problem)
            print(f"cablelift: cannot write a run's result ({problem}); the sweep goes on and "
                  "keeps the results in memory", file=sys.stderr)

    if executor == "local":
        runs = _run_local(toml, origin, seed_list, workers, show, finished)
    elif executor == "ray":
        runs = _run_ray(toml, origin, seed_list, address, show, finished)
    else:
        raise InputError(f"executor must be 'local' or 'ray', got {executor!r}")
    first: dict[int, int] = {}
    for i, s in enumerate(seed_list):
        first.setdefault(s, i)
    runs.sort(key=lambda r: first[r["seed"]])  # stable: a repeated seed keeps its runs' order
    return SweepResult(config.name, tuple(runs), _summarise(runs))


def _bar(show: bool, total: int) -> Callable[[], None]:
    if not show:
        return lambda: None
    from tqdm import tqdm

    bar = tqdm(total=total, unit="run", file=sys.stderr)

    def tick() -> None:
        bar.update(1)
        if bar.n >= total:
            bar.close()

    return tick


def _run_local(toml: str, origin: str, seeds: list[int], workers: int | None, show: bool,
               finished: Callable[[dict[str, Any]], None]) -> list[dict[str, Any]]:
    count = workers if workers is not None else (os.cpu_count() or 1)
    if not isinstance(count, int) or count < 1:
        raise InputError(f"workers must be an integer of at least 1, got {count!r}")
    tick = _bar(show, len(seeds))
    out: list[dict[str, Any]] = []
    if count == 1:
        for s in seeds:
            out.append(_fly_one(toml, origin, s))
            finished(out[-1])
            tick()
        return out
    # Fresh interpreters: a forked child would inherit the parent's threads' locks.
    context = multiprocessing.get_context("spawn")
    pool = concurrent.futures.ProcessPoolExecutor(
        max_workers=min(count, len(seeds)), mp_context=context,
        initializer=_worker_start, initargs=(os.getpid(),))
    try:
        with _caller_hidden():
            futures = {pool.submit(_fly_one, toml, origin, s): s for s in seeds}
        for f in concurrent.futures.as_completed(futures):
            try:
                run = f.result()
            except concurrent.futures.process.BrokenProcessPool as error:
                # A worker died (killed, or a crash in native code): its run and those queued
                # behind it are failures, each named, and the others keep their results.
                run = {"seed": futures[f], "ok": False, "error": f"the worker process died: {error}"}
            out.append(run)
            finished(run)
            tick()
    except BaseException:
        _stop_workers(pool)
        raise
    pool.shutdown(wait=True)
    return out


@contextlib.contextmanager
def _caller_hidden() -> Iterator[None]:
    """While the workers start: a spawned process runs the parent's ``__main__`` again (a
    script, or ``python -m``) before its first task, so a script that calls :func:`run` at its
    top level, without an ``if __name__ == "__main__":`` guard, would start a sweep in every
    worker. The workers need only cablelift; with the main module's ``__file__`` and
    ``__spec__`` hidden from multiprocessing for the moment they start, they do not import it."""
    main = sys.modules.get("__main__")
    if main is None:
        yield
        return
    saved = {name: getattr(main, name) for name in ("__file__", "__spec__") if hasattr(main, name)}
    try:
        if "__file__" in saved:
            del main.__file__
        main.__spec__ = None
        yield
    finally:
        for name, value in saved.items():
            setattr(main, name, value)
        if "__spec__" not in saved:
            with contextlib.suppress(AttributeError):
                del main.__spec__


def _stop_workers(pool: concurrent.futures.ProcessPoolExecutor) -> None:
    """Ends every worker of ``pool`` now (an interrupt, an error): none outlives the sweep.
    Only the pool's own processes: other children of the caller are left alone. The executor
    has no public list of its workers; ``_processes`` (pid → process) has held them since
    Python 3.2, and without it nothing is terminated here and the shutdown below still
    cancels what has not started."""
    processes = getattr(pool, "_processes", None) or {}
    children = [p for p in list(processes.values()) if isinstance(p, multiprocessing.process.BaseProcess)]
    for child in children:
        child.terminate()
    for child in children:
        child.join(timeout=2.0)
        if child.is_alive():
            child.kill()
    with contextlib.suppress(Exception):
        pool.shutdown(wait=False, cancel_futures=True)


def _run_ray(toml: str, origin: str, seeds: list[int], address: str | None, show: bool,
             finished: Callable[[dict[str, Any]], None]) -> list[dict[str, Any]]:
    try:
        import ray  # type: ignore[import-not-found, unused-ignore]
    except ImportError as error:
        raise InputError('executor "ray" needs Ray: pip install "cablelift[ray]"') from error
    if not ray.is_initialized():
        try:
            ray.init(address=address)
        except (ConnectionError, RuntimeError, ValueError) as error:
            where = address if address is not None else "a new local instance"
            raise InputError(f"cannot start or reach the Ray cluster at {where}: {error}") from error
    remote = ray.remote(_fly_one)
    pending = [remote.remote(toml, origin, s) for s in seeds]
    tick = _bar(show, len(seeds))
    out: list[dict[str, Any]] = []
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        for run in ray.get(done):
            out.append(run)
            finished(run)
        tick()
    return out
