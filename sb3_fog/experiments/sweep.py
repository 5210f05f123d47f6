"""Sweeps: a grid of settings x methods x seeds over a base config, run in a local process pool or on Ray.

A sweep file::

    name: halfcheetah_noflip
    base: ../halfcheetah_noflip.yaml     # relative to this file
    profile: cpu                         # the base's profile (``--profile`` overrides it)
    seeds: [0, 1, 2]
    methods: [fog, metra]                # or a mapping: method -> overrides (dotted keys)
    settings:                            # grid point name -> overrides (dotted keys)
      alpha0: {score.kwargs.alpha: 0.0}
      alpha0.5: {score.kwargs.alpha: 0.5}
    overrides: {}                        # applied to every run, before the settings
    exclude:                             # grid points not to run (any of setting, method, seed)
      - {setting: alpha0.5, method: metra}   # METRA ignores alpha: one METRA run per seed is enough

Each run is ``base + profile + overrides + setting + method overrides + --set``, with ``method``,
``seed`` and ``setting`` set by the grid, and trains into ``OUT/<setting>-<method>-seed<seed>/``.
Every run's config is validated before any run starts. A run whose ``metrics.json`` exists is
skipped and a run with a checkpoint is resumed, so an interrupted sweep, started again, redoes
only what did not finish.

A run folder is locked while a process trains in it (:mod:`sb3_fog.experiments.locking`): a run
that another process trains fails with a message naming the folder (and writes no ``error.txt``).
Local workers die with the driver (``PR_SET_PDEATHSIG`` on Linux; killed on Ctrl-C elsewhere).

Executors: ``local`` (``concurrent.futures.ProcessPoolExecutor``, spawn context) or ``ray``
(``ray.remote`` tasks on a local Ray instance or a cluster at ``--ray-address``; the output folder
must then be on a file system every node sees, and sb3_fog installed on every node).
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import time
import traceback
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sb3_fog.experiments.checkpoints import has_checkpoint_files, latest_checkpoint
from sb3_fog.experiments.config import (
    DEFAULT_SETTING,
    ConfigError,
    ExperimentConfig,
    apply_overrides,
    load_yaml,
    parse_assignment,
    plain,
    read_dataclass,
    resolve_profile,
    shortened,
)
from sb3_fog.experiments.loading import config_from_dict
from sb3_fog.experiments.locking import RunLockedError, is_locked
from sb3_fog.experiments.validation import check_folder_name
from sb3_fog.extras import require

EXECUTORS = ("local", "ray")
_PR_SET_PDEATHSIG = 1  # from <linux/prctl.h>


@dataclass
class SweepConfig:
    """A sweep file (see the module docstring).

    :param name: the sweep's name (default output folder).
    :param base: the base experiment config, relative to the sweep file.
    :param profile: the base's profile; ``None``: its base values.
    :param seeds: the seeds of every grid point.
    :param methods: methods (a list, or a mapping to per-method overrides); ``None``: the base's.
    :param settings: grid point name -> overrides.
    :param overrides: overrides for every run.
    :param exclude: grid points left out: each a mapping of ``setting``, ``method`` and/or ``seed``.
    :param description: free text.
    """

    name: str
    base: str
    profile: str | None = None
    seeds: list[int] = field(default_factory=lambda: [0])
    methods: list[str] | dict[str, dict[str, Any]] | None = None
    settings: dict[str, dict[str, Any]] = field(default_factory=lambda: {DEFAULT_SETTING: {}})
    overrides: dict[str, Any] = field(default_factory=dict)
    exclude: list[dict[str, Any]] = field(default_factory=list)
    description: str = ""


@dataclass
class RunSpec:
    """One grid point: its folder name and validated config, and where its config came from."""

    name: str
    config: ExperimentConfig
    provenance: dict[str, Any]


@dataclass
class RunOutcome:
    """What became of a run: ``trained``, ``skipped`` (finished before) or ``failed`` (with the error)."""

    name: str
    status: str
    seconds: float = 0.0
    error: str | None = None


def is_sweep_file(data: Mapping[str, Any]) -> bool:
    """Sweep files have a ``base``; experiment configs do not."""
    return "base" in data


def _part_of(grid: dict[Any, Any], chosen: Sequence[Any] | None, key: str, path: Path) -> dict[Any, Any]:
    """The entries of ``grid`` (a sweep's methods or settings, by name) that ``chosen`` names, in the
    grid's order; all of them for ``None``. Names compare as text (a YAML setting may be a number).

    :raises ConfigError: ``chosen`` names one the grid does not have.
    """
    if chosen is None:
        return grid
    wanted = set(map(str, chosen))
    unknown = sorted(wanted - set(map(str, grid)))
    if unknown:
        raise ConfigError(key, f"{unknown} are not {key} of sweep {path} (it has {sorted(map(str, grid))})")
    return {name: extra for name, extra in grid.items() if str(name) in wanted}


def expand_sweep(
    path: str | Path,
    profile: str | None = None,
    overrides: Iterable[str] = (),
    seeds: Sequence[int] | None = None,
    methods: Sequence[str] | None = None,
    settings: Sequence[str] | None = None,
) -> list[RunSpec]:
    """Read a sweep file and validate the config of every run of its grid (nothing is built).

    :param path: the sweep file.
    :param profile: the base config's profile (replaces the sweep's ``profile``).
    :param overrides: ``key=value`` overrides applied to every run (after the grid's).
    :param seeds: run these seeds instead of the file's (``None``: the file's).
    :param methods: run only these of the file's methods (``None``: all of them); run folders keep
        their names, so a part of a grid run first is skipped when the whole grid runs later.
    :param settings: run only these of the file's settings (``None``: all of them), likewise.
    :raises ConfigError: naming the key (and the run) at fault.
    """
    path = Path(path)
    sweep: SweepConfig = read_dataclass(SweepConfig, load_yaml(path))
    if seeds is not None:
        sweep.seeds = list(seeds)
    check_folder_name("name", sweep.name)
    for setting in sweep.settings:
        check_folder_name(f"settings.{shortened(str(setting))}", str(setting))
    if not sweep.seeds:
        raise ConfigError("seeds", "is empty")
    for index, rule in enumerate(sweep.exclude):
        if not isinstance(rule, dict) or not rule or set(rule) - {"setting", "method", "seed"}:
            raise ConfigError(f"exclude.{index}", f"must map some of setting, method, seed to a value, got {rule!r}")
    base_path = (path.parent / sweep.base).resolve()
    profile = profile or sweep.profile
    base = resolve_profile(load_yaml(base_path), profile, source=f" in {base_path}")
    base = apply_overrides(base, sweep.overrides, source=f" (overrides of sweep {path})")
    cli = [parse_assignment(text) for text in overrides]
    grid_methods = sweep.methods if sweep.methods is not None else [base.get("method")]
    method_overrides = grid_methods if isinstance(grid_methods, dict) else {method: {} for method in grid_methods}
    method_overrides = _part_of(method_overrides, methods, "methods", path)
    grid_settings = _part_of(sweep.settings, settings, "settings", path)
    runs = []
    for setting, setting_overrides in grid_settings.items():
        # Seeds outermost within a setting: a sweep stopped halfway leaves whole seeds of every method.
        for seed in sweep.seeds:
            for method, extra in method_overrides.items():
                point = {"setting": setting, "method": method, "seed": seed}
                if any(all(point[key] == value for key, value in rule.items()) for rule in sweep.exclude):
                    continue
                name = f"{setting}-{method}-seed{seed}"
                data = apply_overrides(base, setting_overrides or {}, source=f" (setting {setting!r})")
                data = apply_overrides(data, extra or {}, source=f" (method {method!r})")
                data = apply_overrides(data, cli, source=" (--set)")
                data = apply_overrides(data, {"method": method, "seed": seed, "setting": str(setting)})
                try:
                    config = config_from_dict(data)
                except ConfigError as error:
                    raise ConfigError(error.key, f"{error.message} (sweep {path}, run {name})") from error
                provenance = {"config_file": str(base_path), "sweep_file": str(path.resolve()), "profile": profile}
                runs.append(RunSpec(name, config, provenance))
    return runs


def run_status(out_dir: str | Path) -> str:
    """``finished`` (metrics.json), ``running`` (another process holds the folder's lock), ``partial``
    (an intact checkpoint to resume), ``damaged`` (checkpoint files, none intact) or ``new``."""
    from sb3_fog.experiments.runner import is_finished

    checkpoints = Path(out_dir) / "checkpoints"
    if is_finished(out_dir):
        return "finished"
    if is_locked(out_dir):
        return "running"
    if latest_checkpoint(checkpoints) is not None:
        return "partial"
    return "damaged" if has_checkpoint_files(checkpoints) else "new"


def run_one(config: dict[str, Any], out_dir: str, provenance: dict[str, Any], cwd: str) -> dict[str, Any]:
    """Train one sweep run (in a worker process): skip it if finished, resume it if checkpointed.

    Module-level and with plain arguments so that both executors can ship it to a worker. A failure
    writes ``error.txt`` with the traceback into the run folder and raises a ``RuntimeError``
    holding it (any exception type pickles back that way).

    :param config: the run's config as a dict.
    :param out_dir: the run folder (absolute).
    :param provenance: where the config came from.
    :param cwd: the driver's working directory, where relative paths in configs (``llm_file``) start.
    """
    from sb3_fog.experiments.runner import train  # imported in the worker

    os.chdir(cwd)
    start = time.perf_counter()
    try:
        result = train(config_from_dict(config), out_dir, resume=True, provenance=provenance)
    except RunLockedError as error:
        # The folder is another process's: its error.txt is not ours to write, or to delete.
        raise RuntimeError(f"{type(error).__name__}: {error}") from None
    except Exception as error:
        text = traceback.format_exc()
        Path(out_dir).mkdir(parents=True, exist_ok=True)
        (Path(out_dir) / "error.txt").write_text(text, encoding="utf-8")
        raise RuntimeError(f"{type(error).__name__}: {error}\n{text}") from None
    (Path(out_dir) / "error.txt").unlink(missing_ok=True)
    return {"status": "trained" if result.trained else "skipped", "seconds": time.perf_counter() - start}


def run_sweep(
    runs: list[RunSpec],
    out_dir: str | Path,
    executor: str = "local",
    workers: int | None = None,
    ray_address: str | None = None,
    log: Callable[[str], None] = print,
) -> list[RunOutcome]:
    """Run every unfinished run of ``runs`` into ``out_dir/<run name>/``.

    :param runs: from :func:`expand_sweep`.
    :param out_dir: the sweep folder.
    :param executor: ``local`` or ``ray``.
    :param workers: runs at a time (local default: the CPU count; Ray default: as many as Ray schedules).
    :param ray_address: a Ray cluster's address; ``None`` starts a local Ray instance.
    :param log: where progress lines go.
    :return: one outcome per run, in the order of ``runs``.
    """
    if executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {EXECUTORS}, got {executor!r}")
    if workers is not None and workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    out = Path(out_dir).resolve()
    outcomes: dict[str, RunOutcome] = {}
    pending = []
    for run in runs:
        if run_status(out / run.name) == "finished":
            outcomes[run.name] = RunOutcome(run.name, "skipped")
        else:
            pending.append(run)
    log(f"sweep: {len(runs)} runs, {len(runs) - len(pending)} finished before, {len(pending)} to run ({executor})")
    jobs = [
        # Sweeps run many runs at once: their progress bars would garble the terminal.
        (run.name, plain({**run.config.to_dict(), "progress_bar": False}), str(out / run.name), run.provenance, os.getcwd())
        for run in pending
    ]
    runner = _run_local if executor == "local" else _run_ray
    for name, outcome in runner(jobs, workers, ray_address):
        outcomes[name] = outcome
        done = sum(1 for item in outcomes.values() if item.status != "skipped")
        detail = (
            f"in {outcome.seconds:.1f} s" if outcome.status != "failed" else f"FAILED: {(outcome.error or '').splitlines()[0]}"
        )
        log(f"[{done}/{len(pending)}] {name} {outcome.status} {detail}")
    return [outcomes[run.name] for run in runs]


Job = tuple[str, dict[str, Any], str, dict[str, Any], str]


def _outcome(name: str, get: Callable[[], dict[str, Any]]) -> RunOutcome:
    try:
        result = get()
    except Exception as error:  # a failed run must not stop the others
        return RunOutcome(name, "failed", error=str(error))
    return RunOutcome(name, result["status"], result["seconds"])


def die_with_driver(driver_pid: int) -> None:
    """Pool initializer: end this worker when the sweep driver dies, however it dies.

    On Linux the kernel sends SIGKILL to the worker when its parent exits (``PR_SET_PDEATHSIG``):
    a killed driver must not leave a worker training on, which a rerun of the sweep would then
    train beside in the same folder. A driver that died before this ran is noticed by the parent id.

    :param driver_pid: the driver's process id (the worker's parent).
    """
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) != 0:
            errno = ctypes.get_errno()
            warnings.warn(f"prctl(PR_SET_PDEATHSIG) failed (errno {errno}): this worker may outlive the driver", stacklevel=2)
    if os.getppid() != driver_pid:
        os._exit(1)


def _kill_workers(older: set[multiprocessing.process.BaseProcess]) -> None:
    """Kill this process's multiprocessing children that are not in ``older``: the pool's workers."""
    for process in set(multiprocessing.active_children()) - older:
        process.kill()
        process.join(timeout=10)


def _run_local(jobs: list[Job], workers: int | None, ray_address: str | None) -> Iterable[tuple[str, RunOutcome]]:
    if not jobs:
        return
    # spawn: a fresh interpreter per worker (fork would copy torch's threads and locks)
    context = multiprocessing.get_context("spawn")
    older = set(multiprocessing.active_children())
    pool = ProcessPoolExecutor(
        max_workers=min(workers or os.cpu_count() or 1, len(jobs)),
        mp_context=context,
        initializer=die_with_driver,
        initargs=(os.getpid(),),
    )
    try:
        futures: dict[Future, str] = {pool.submit(run_one, *job[1:]): job[0] for job in jobs}
        for future in as_completed(futures):
            yield futures[future], _outcome(futures[future], future.result)
    except BaseException:
        # Ctrl-C, SystemExit, or the consumer gave up: shutting the pool down would wait for every
        # running run to finish training; the workers are stopped instead (checkpoints survive it).
        pool.shutdown(wait=False, cancel_futures=True)
        _kill_workers(older)
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _run_ray(jobs: list[Job], workers: int | None, ray_address: str | None) -> Iterable[tuple[str, RunOutcome]]:
    ray = require("ray", "Ray sweeps (--executor ray)")
    if not jobs:
        return
    started_here = not ray.is_initialized()
    if started_here:
        if ray_address:
            ray.init(address=ray_address)
        else:
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    try:
        threads = max(int(job[1].get("torch_threads", 1)) for job in jobs)
        task = ray.remote(num_cpus=threads)(run_one)
        limit = workers or len(jobs)
        queue = list(jobs)
        in_flight: dict[Any, str] = {}
        while queue or in_flight:
            while queue and len(in_flight) < limit:
                job = queue.pop(0)
                in_flight[task.remote(*job[1:])] = job[0]
            [ready], _ = ray.wait(list(in_flight), num_returns=1)
            name = in_flight.pop(ready)
            yield name, _outcome(name, lambda ref=ready: ray.get(ref))
    finally:
        if started_here:
            ray.shutdown()
