"""Monte-Carlo sweeps: one scenario flown on many seeds, in parallel, summarised.

    result = cablelift.sweep.run(config, seeds=20, workers=2)
    result.summary["tracking.x.rmse"]      # {"mean": …, "std": …, "n": 20}
    print(result.table())

Runs go to local worker processes (``executor="local"``, the default: ``workers`` processes,
one per core by default) or to an existing Ray cluster (``executor="ray"``, ``address`` as
for ``ray.init``; ``pip install "cablelift[ray]"``). A run is fully determined by its
configuration and seed, so both give the same numbers for the same seeds. A run that fails is
counted and its error kept, never dropped silently.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import multiprocessing
import os
import sys
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np

from cablelift._native import Config, InputError
from cablelift.metrics import AXES, VELOCITY_AXES

__all__ = ["SweepResult", "entries", "run"]


def entries(metrics: dict[str, Any]) -> dict[str, float]:
    """Every table entry of one run's metrics as ``{"tracking.x.rmse": value, …}``: Tables
    II, IV and V ``{mean, rmse, std, max}`` per axis, Table III per robot, and the filters'
    NEES."""
    out: dict[str, float] = {}
    for table, axes in (("tracking", AXES), ("pose_estimation", AXES), ("velocity_estimation", VELOCITY_AXES)):
        for a in axes:
            for stat, value in metrics[table][a].items():
                out[f"{table}.{a}.{stat}"] = float(value)
    for cable in metrics["cable"]:
        k = cable["robot"]
        for quantity in ("angle", "rate"):
            for stat, value in cable[quantity].items():
                out[f"cable.{k}.{quantity}.{stat}"] = float(value)
        out[f"cable.{k}.nees"] = float(cable["nees"])
    out["payload_nees"] = float(metrics["payload_nees"])
    return out


@dataclasses.dataclass(frozen=True)
class SweepResult:
    """The runs of a sweep: ``runs`` one dict per seed (``seed``, ``ok``, and ``metrics`` or
    ``error``), ``summary`` the mean and sample std of every table entry over the runs that
    succeeded (``n`` of them)."""

    scenario: str
    runs: tuple[dict[str, Any], ...]
    summary: dict[str, dict[str, float]]

    @property
    def failures(self) -> list[dict[str, Any]]:
        return [r for r in self.runs if not r["ok"]]

    def table(self) -> str:
        """The summary as text: one line per entry, ``mean ± std``."""
        ok = len(self.runs) - len(self.failures)
        lines = [f"{self.scenario}: {ok} of {len(self.runs)} runs succeeded, {len(self.failures)} failed"]
        for r in self.failures:
            lines.append(f"  seed {r['seed']} failed: {r['error']}")
        if not self.summary:
            return "\n".join(lines)
        width = max(len(k) for k in self.summary)
        lines.append(f"{'entry':<{width}}  mean ± std (over {ok} seeds)")
        for name, s in self.summary.items():
            lines.append(f"{name:<{width}}  {s['mean']:.5f} ± {s['std']:.5f}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        return {"scenario": self.scenario, "runs": list(self.runs), "summary": self.summary,
                "failures": len(self.failures)}


def _fly_one(toml: str, origin: str, seed: int) -> dict[str, Any]:
    """One run of a sweep, in a worker: the configuration travels as TOML."""
    from cablelift.experiment import Experiment

    try:
        config = Config.from_toml(toml, origin=origin).with_overrides({"seed": seed})
        result = Experiment(config).run(progress=False)
        return {"seed": seed, "ok": True, "metrics": result.metrics}
    except Exception as error:  # every failure is reported with its seed, none stops the sweep
        return {"seed": seed, "ok": False, "error": f"{type(error).__name__}: {error}"}


def _summarise(runs: Sequence[dict[str, Any]]) -> dict[str, dict[str, float]]:
    good = [entries(r["metrics"]) for r in runs if r["ok"]]
    if not good:
        return {}
    out: dict[str, dict[str, float]] = {}
    for name in good[0]:
        values = np.array([g[name] for g in good if name in g], dtype=np.float64)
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
) -> SweepResult:
    """Flies ``config`` once per seed (``seeds``: a count, seeds 0…N−1, or the seeds
    themselves) and summarises the runs. ``workers``: local processes (default: the cores);
    ``executor``: ``"local"`` or ``"ray"`` (``address`` passed to ``ray.init``)."""
    seed_list = list(range(seeds)) if isinstance(seeds, int) else [int(s) for s in seeds]
    if not seed_list:
        raise InputError("a sweep needs at least one seed")
    toml, origin = config.to_toml(), config.origin
    show = sys.stderr.isatty() if progress is None else bool(progress)
    if executor == "local":
        runs = _run_local(toml, origin, seed_list, workers, show)
    elif executor == "ray":
        runs = _run_ray(toml, origin, seed_list, address, show)
    else:
        raise InputError(f"executor must be 'local' or 'ray', got {executor!r}")
    runs.sort(key=lambda r: seed_list.index(r["seed"]))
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


def _run_local(toml: str, origin: str, seeds: list[int], workers: int | None, show: bool) -> list[dict[str, Any]]:
    count = workers if workers is not None else (os.cpu_count() or 1)
    if count < 1:
        raise InputError(f"workers must be at least 1, got {count}")
    tick = _bar(show, len(seeds))
    if count == 1:
        out = []
        for s in seeds:
            out.append(_fly_one(toml, origin, s))
            tick()
        return out
    # Fresh interpreters: a forked child would inherit the parent's threads' locks.
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=min(count, len(seeds)), mp_context=context) as pool:
        futures = [pool.submit(_fly_one, toml, origin, s) for s in seeds]
        out = []
        for f in concurrent.futures.as_completed(futures):
            out.append(f.result())
            tick()
    return out


def _run_ray(toml: str, origin: str, seeds: list[int], address: str | None, show: bool) -> list[dict[str, Any]]:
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
        out.extend(ray.get(done))
        tick()
    return out
