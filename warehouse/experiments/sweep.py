"""Sweeps: algorithms x layouts x seeds, one run folder each, locally or on Ray.

``run_sweep(grid, out_dir)`` expands the grid into ``RunSpec``s and executes each
with its runner (``runners.py``) in ``out_dir/<layout>/<algo>/seed_<s>/``:

- finished runs (``final.json`` with ``status: done``) are skipped, unless made with other options or on a
  layout file edited since: then the sweep refuses before it writes anything (``_refuse_changed_options``);
- unfinished ones are called again and resume (runners continue from their
  checkpoint / partial progress.csv);
- a run that raises leaves ``error.txt`` (the traceback) in its folder and is
  reported at the end; the other runs go on;
- ``out_dir/sweep.json`` (the manifest) records the grid, the command and every
  invocation's outcome.

Backends: a local ``ProcessPoolExecutor`` (spawned workers; ``workers=1`` runs in
this process), or Ray (``backend="ray"``; an optional dependency, imported only
then). Ray tasks write their folders directly, so on a multi-node cluster
``out_dir`` must be on a filesystem every node mounts.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import datetime as _dt
import itertools
import multiprocessing
import os
import platform
import re
import signal
import socket
import subprocess
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from warehouse import folder_lock
from warehouse.errors import WarehouseError
from warehouse.learn.config import RESUMABLE_CHANGES
from warehouse.experiments.run_folder import is_finished, write_json_atomic
from warehouse.experiments.run_spec import LEARNERS, RunSpec, algo_folder, algo_name, known_algos, layout_key
from warehouse.experiments.runners import (
    BUILT_IN_RUNNERS,
    check_options,
    learner_config,
    make_env,
    options_read_by,
    resolve_runner,
)
from warehouse.experiments.synthetic_runner import SYNTHETIC_TEST_KNOBS
from warehouse.layout_record import layout_changed, made_on_another_layout, recorded_layout_hash
from warehouse.provenance import other_code_note
from warehouse.run_files import read_json, set_final_aside

MANIFEST = "sweep.json"
STATUSES = ("done", "skipped", "failed", "interrupted")
# Thread pools inside a run (BLAS, OpenMP, torch) default to one thread when several
# runs share the cores; a variable already set wins.
_THREAD_VARS = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")


# ---------------------------------------------------------------------------
# the grid

@dataclass(frozen=True)
class Grid:
    algos: tuple[str, ...]
    layouts: tuple[str, ...]
    seeds: tuple[int, ...]
    episodes: int
    options: dict[str, Any] = field(default_factory=dict)
    runner: str | None = None

    def __post_init__(self) -> None:
        if not self.algos or not self.layouts or not self.seeds:
            raise WarehouseError("a sweep needs at least one algo, one layout and one seed")
        if self.episodes < 1:
            raise WarehouseError(f"episodes must be >= 1, got {self.episodes}")
        if self.runner is None:
            known = known_algos()
            unknown = [a for a in self.algos if algo_name(a) not in known]
            if unknown:
                raise WarehouseError(f"unknown algo(s) {', '.join(unknown)}; expected {', '.join(known)}")
            _check_policy_options(self.algos)
        folders: dict[str, str] = {}
        for a in self.algos:
            if folders.setdefault(algo_folder(a), a) != a:
                raise WarehouseError(f"algos {folders[algo_folder(a)]!r} and {a!r} would share the run folder "
                                     f"{algo_folder(a)!r}; rename one")
        layout_folders: dict[str, str] = {}
        for lay in self.layouts:   # mywh/my3.json and other/my3.json: the second was "skipped" as the first's
            if layout_folders.setdefault(layout_key(lay), lay) != lay:
                raise WarehouseError(f"layouts {layout_folders[layout_key(lay)]!r} and {lay!r} would share the run "
                                     f"folder {layout_key(lay)!r} (named by the file): give a layout once, or "
                                     "rename one file")
        try:
            check_options(self.options, self.algos, self.runner)
        except ValueError as exc:
            raise WarehouseError(str(exc)) from None
        if self.runner in (None, "heuristic", "learner"):
            _check_cells(self)

    def specs(self) -> list[RunSpec]:
        """Runs in execution order: seed-major (every cell's first seed, then every cell's
        second, ...), so a sweep stopped early still has a few seeds of every cell."""
        return [RunSpec(algo=a, layout=lay, seed=s, episodes=self.episodes,
                        options=options_read_by(a, self.options, self.runner), runner=self.runner)
                for s in self.seeds for lay in self.layouts for a in self.algos]

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d.update(algos=list(self.algos), layouts=list(self.layouts), seeds=list(self.seeds))
        return d


def _check_policy_options(algos: tuple[str, ...]) -> None:
    """A learner's options are config fields (``--set KEY=VALUE``), never part of its name. (Options on a
    heuristic's name, ``rollout:candidates=2``, are checked by ``_check_cells``, which builds each policy.)"""
    for a in algos:
        if ":" in a and algo_name(a) in LEARNERS:
            raise WarehouseError(f"{a!r}: a learner takes its options as --set KEY=VALUE (config fields), "
                                 f"not on its name")


def _check_cells(grid: Grid) -> None:
    """What would fail every seed of a cell fails before the sweep starts: a layout that is missing or
    invalid, a heuristic for the other paradigm, a learner option of the wrong type or out of range."""
    from warehouse.compile.cache import load_layout
    from warehouse.heuristics import make_policy

    for key in ("env_kwargs", "policy_kwargs"):   # a shell-quoting slip makes them strings
        if key in grid.options and not isinstance(grid.options[key], dict):
            example = '{"n_agvs": 6}' if key == "env_kwargs" else '{"routing": "sshape"}'
            raise WarehouseError(f"{key} must be a JSON object, e.g. --set '{key}={example}', "
                                 f"got {grid.options[key]!r}")
    for layout in grid.layouts:
        try:
            paradigm = load_layout(layout).paradigm   # compiled once into the cache, which local runs then read
        except WarehouseError as exc:
            raise WarehouseError(f"--layouts {layout}: {exc}") from None
        if grid.options.get("env_kwargs") and any(algo_name(a) not in LEARNERS for a in grid.algos):
            try:   # an unknown or bad parameter failed every seed of every heuristic
                make_env(layout, **grid.options["env_kwargs"])
            except (WarehouseError, ValueError, TypeError) as exc:
                raise WarehouseError(f"env_kwargs on {layout}: {exc}") from None
        for algo in grid.algos:
            spec = RunSpec(algo=algo, layout=layout, seed=grid.seeds[0], episodes=grid.episodes,
                           options=dict(grid.options), runner=grid.runner)
            try:
                if algo_name(algo) in LEARNERS:
                    learner_config(spec)
                else:
                    make_policy(algo, paradigm=paradigm, **grid.options.get("policy_kwargs", {}))
            except (WarehouseError, ValueError, TypeError) as exc:
                raise WarehouseError(f"{algo} on {layout}: {exc}") from None


def parse_seeds(text: str) -> tuple[int, ...]:
    """``"0-4"`` -> (0, 1, 2, 3, 4); ``"0,3,7-8"`` -> (0, 3, 7, 8)."""
    seeds: list[int] = []
    for part in text.replace(" ", "").split(","):
        m = re.fullmatch(r"(\d+)(?:-(\d+))?", part)
        if not m or (m.group(2) is not None and int(m.group(2)) < int(m.group(1))):
            raise WarehouseError(f"bad seed list {text!r}; expected e.g. 0-4 or 0,2,5-7")
        lo = int(m.group(1))
        seeds.extend(range(lo, int(m.group(2) or lo) + 1))
    return tuple(dict.fromkeys(seeds))


# ---------------------------------------------------------------------------
# one run (executed in a worker: must be a picklable top-level function)

@dataclass
class Outcome:
    key: str
    status: str                     # done | skipped | failed | interrupted (stopped by a signal; resumes)
    wall_s: float = 0.0
    pick_rate_final: float | None = None
    error: str | None = None        # last line of the traceback
    error_file: str | None = None

    def line(self) -> str:
        if self.status == "failed":
            return f"FAILED  {self.key}: {self.error}  (see {self.error_file})"
        if self.status == "interrupted":
            return f"interrupted {self.key}: stopped by a signal; rerun to resume"
        rate = "" if self.pick_rate_final is None else f"  pick_rate_final={self.pick_rate_final:.2f}"
        return f"{self.status:7s} {self.key}{rate}  ({self.wall_s:.1f} s)"


def execute_run(spec_dict: dict[str, Any], run_dir: str) -> dict[str, Any]:
    """Run (or skip, or resume) one spec in ``run_dir``; never raises for a failing run."""
    spec = RunSpec.from_dict(spec_dict)
    folder = Path(run_dir)
    t0 = time.perf_counter()
    if is_finished(folder, spec.episodes):
        final = read_json(folder / "final.json") or {}
        return asdict(Outcome(spec.key, "skipped", 0.0, final.get("pick_rate_final")))
    folder.mkdir(parents=True, exist_ok=True)
    error_file = folder / "error.txt"
    if error_file.exists():
        error_file.replace(folder / "error.previous.txt")
    write_json_atomic(folder / "spec.json", spec.to_dict())
    try:
        with _redirect_output(folder / "log.txt"):
            runner = resolve_runner(spec)
            if runner not in BUILT_IN_RUNNERS:   # the built-in ones set it aside after their own checks
                set_final_aside(folder)
            result = runner(spec, folder)
        if not is_finished(folder, spec.episodes):
            if not isinstance(result, dict):
                raise RuntimeError(f"runner for {spec.key} wrote no final.json and returned {type(result).__name__}")
            if result.get("status") == "interrupted":
                return asdict(Outcome(spec.key, "interrupted", time.perf_counter() - t0))
            if result.get("status", "done") != "done":
                raise RuntimeError(f"run ended with status {result.get('status')!r} and no final.json")
            write_json_atomic(folder / "final.json", {**result, "status": "done"})
    except Exception as exc:  # noqa: BLE001 -- a failed run must not stop the sweep
        error_file.write_text(traceback.format_exc())
        msg = f"{type(exc).__name__}: {exc}".splitlines()[0][:300]
        return asdict(Outcome(spec.key, "failed", time.perf_counter() - t0, error=msg, error_file=str(error_file)))
    final = read_json(folder / "final.json") or {}
    return asdict(Outcome(spec.key, "done", time.perf_counter() - t0, final.get("pick_rate_final")))


@contextlib.contextmanager
def _redirect_output(path: Path) -> Iterator[None]:
    """Send this process's stdout/stderr (Python and native) to ``path`` for the duration."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    py_saved = sys.stdout, sys.stderr
    with open(path, "a", buffering=1) as log:
        log.write(f"--- {_now()} pid {os.getpid()} on {socket.gethostname()}\n")
        log.flush()
        os.dup2(log.fileno(), 1)
        os.dup2(log.fileno(), 2)
        sys.stdout = sys.stderr = log
        try:
            yield
        finally:
            log.flush()
            sys.stdout, sys.stderr = py_saved
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])


def _worker_init() -> None:
    for var in _THREAD_VARS:
        os.environ.setdefault(var, "1")
    # Own process group: a signal to the sweep's group (Ctrl-C, `timeout`) reaches only the
    # sweep, which then sends each worker exactly one SIGINT (a second signal would make a
    # learner stop without its checkpoint). And die with the sweep if it is killed outright.
    with contextlib.suppress(OSError):
        os.setpgid(0, 0)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            import ctypes
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    # The sweep stops its workers with SIGINT, which ends a heuristic's run (KeyboardInterrupt) but not its
    # worker: stopped with SIGTERM, a heuristic's worker died, the pool broke and sent every other worker a
    # second SIGTERM, and the learners stopped without their checkpoint. A learner's trainer puts its own
    # handler over this one while it trains. Set explicitly: a worker started from a background job inherits
    # SIGINT ignored. SIGTERM stays deadly: the pool's own terminate() of a broken pool must end its workers.
    signal.signal(signal.SIGINT, signal.default_int_handler)


# ---------------------------------------------------------------------------
# backends: each yields outcome dicts as runs finish

Job = tuple[RunSpec, Path]


class SweepStopped(KeyboardInterrupt):
    """A stop (Ctrl-C, SIGTERM) from inside a backend, with the outcomes of the runs that ended while it waited
    for them (learners that checkpointed, runs that finished): the summary said "0 of N runs reported" and
    counted no interrupted run."""

    def __init__(self, ended: list[dict]):
        super().__init__()
        self.ended = ended


def _run_serial(jobs: list[Job]) -> Iterator[dict]:
    for spec, folder in jobs:
        yield execute_run(spec.to_dict(), str(folder))


def _run_pool(jobs: list[Job], workers: int) -> Iterator[dict]:
    """A process pool. If a worker dies (segfault, OOM kill) the whole pool breaks, taking
    down the runs it held; those are retried, each alone in its own one-process pool, so
    the crashing run fails by itself and the others finish."""
    ctx = multiprocessing.get_context("spawn")
    suspects: list[Job] = []
    # Every job is unfinished when submitted (run_sweep reports the finished ones itself): one found finished after
    # the pool broke did finish in this sweep (only its result was lost with the pool), so it is reported done,
    # not retried and reported skipped.
    with cf.ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=ctx,
                                initializer=_worker_init) as pool:
        futures = {pool.submit(execute_run, spec.to_dict(), str(folder)): (spec, folder) for spec, folder in jobs}
        reported: set[cf.Future] = set()
        try:
            for fut in cf.as_completed(futures):
                reported.add(fut)
                try:
                    yield fut.result()
                except cf.process.BrokenProcessPool:
                    spec, folder = futures[fut]
                    if is_finished(folder, spec.episodes):
                        final = read_json(folder / "final.json") or {}
                        yield asdict(Outcome(spec.key, "done", 0.0, final.get("pick_rate_final")))
                    else:
                        suspects.append((spec, folder))
        except BaseException as stop:
            _stop_pool(pool)
            if isinstance(stop, KeyboardInterrupt):
                raise SweepStopped(_ended([f for f in futures if f not in reported])) from None
            raise
    if suspects:
        yield from _run_isolated(sorted(suspects, key=lambda j: jobs.index(j)), workers, ctx)


def _run_isolated(jobs: list[Job], workers: int, ctx) -> Iterator[dict]:
    pending = list(jobs)
    running: dict[cf.Future, tuple[RunSpec, Path, cf.ProcessPoolExecutor]] = {}
    try:
        while pending or running:
            while pending and len(running) < workers:
                spec, folder = pending.pop(0)
                pool = cf.ProcessPoolExecutor(max_workers=1, mp_context=ctx, initializer=_worker_init)
                running[pool.submit(execute_run, spec.to_dict(), str(folder))] = (spec, folder, pool)
            done, _ = cf.wait(running, return_when=cf.FIRST_COMPLETED)
            for fut in done:
                spec, folder, pool = running.pop(fut)
                pool.shutdown(wait=True)
                try:
                    yield fut.result()
                except cf.process.BrokenProcessPool:
                    yield _lost(spec, folder, "the worker process died (also when retried alone): "
                                              "a crash in native code or an out-of-memory kill?")
    except BaseException as stop:
        for _, _, pool in running.values():
            _stop_pool(pool)
        if isinstance(stop, KeyboardInterrupt):
            raise SweepStopped(_ended(running)) from None
        raise


def _ended(futures: Iterable[cf.Future]) -> list[dict]:
    """The outcomes of the runs among ``futures`` that ended while the sweep stopped them (a learner that
    checkpointed, a run that finished); not those dropped from the queue or whose worker died or was stopped."""
    return [f.result() for f in futures if f.done() and not f.cancelled() and f.exception() is None]


def _stop_pool(pool: cf.ProcessPoolExecutor) -> None:
    """Stopping (signal, Ctrl-C): queued runs are dropped; running ones get one SIGINT (learners then
    checkpoint, heuristics end their run and their worker lives on: ``_worker_init``) and are waited for."""
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        with contextlib.suppress(OSError):
            os.kill(proc.pid, signal.SIGINT)
    pool.shutdown(wait=True, cancel_futures=True)


# How long a stopped Ray sweep waits for its running tasks: learners finish the episodes in flight and checkpoint
# (as on the process pool) before the driver's disconnect would kill them.
RAY_STOP_GRACE_S = 300.0
RAY_CONNECT_TIMEOUT_S = 5.0
# passed to Ray's workers, which a cluster started elsewhere gives another environment
_PASSED_ENV_VARS = ("WAREHOUSE_CACHE_DIR", "XDG_CACHE_HOME")


def execute_run_from(cwd: str, spec_dict: dict[str, Any], run_dir: str) -> dict[str, Any]:
    """``execute_run`` in the driver's working directory: a Ray worker starts in the folder ``ray start`` ran
    in, so a relative ``--out`` or layout path went there (or was not found) instead of beside the driver."""
    if os.path.isdir(cwd):
        os.chdir(cwd)
    return execute_run(spec_dict, run_dir)


def _connect_ray(ray: Any, address: str | None) -> None:
    hint = "start one with `ray start --head`, or run one for this sweep alone with --ray-address local"
    host, colon, port = (address or "").rpartition(":")
    if colon and port.isdigit() and "://" not in address:   # ray.init retries an unreachable GCS for minutes
        try:   # an IPv6 host is written [::1]:6379
            socket.create_connection((host.strip("[]"), int(port)), timeout=RAY_CONNECT_TIMEOUT_S).close()
        except OSError as exc:
            raise WarehouseError(f"--ray-address {address}: cannot reach a Ray cluster there "
                                 f"({exc.strerror or exc}); {hint}") from None
    extra = {"include_dashboard": False} if address in (None, "local") else {}
    # ray.init puts its own SIGTERM handler over the sweep's, which dumped a stack and killed the driver
    # before the manifest was written or the running tasks were told to stop
    on_terminate = signal.getsignal(signal.SIGTERM)
    try:
        ray.init(address=address, log_to_driver=False, **extra)
    except (ConnectionError, ValueError) as exc:   # no cluster running (auto), a malformed address
        raise WarehouseError(f"--ray-address {address}: {str(exc).splitlines()[0]} ({hint})") from None
    finally:
        if callable(on_terminate) and threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGTERM, on_terminate)


def _run_ray(jobs: list[Job], address: str | None) -> Iterator[dict]:
    try:
        import ray
    except ImportError:
        raise WarehouseError("the Ray backend needs ray: pip install 'warehouse-picking[distributed]' "
                             "(from a source checkout: pip install '.[distributed]')") from None
    started_here = False
    if not ray.is_initialized():
        _connect_ray(ray, address)
        started_here = True
    try:
        # Workers started from a source checkout must find the package too.
        src = str(Path(__file__).resolve().parents[2])
        pythonpath = os.pathsep.join(p for p in (src, os.environ.get("PYTHONPATH", "")) if p)
        env = {"PYTHONPATH": pythonpath, **{v: os.environ.get(v, "1") for v in _THREAD_VARS},
               **{v: os.environ[v] for v in _PASSED_ENV_VARS if v in os.environ}}
        remote = ray.remote(num_cpus=1, max_retries=0, runtime_env={"env_vars": env})(execute_run_from)
        cwd = os.getcwd()
        refs = {remote.remote(cwd, spec.to_dict(), str(folder)): (spec, folder) for spec, folder in jobs}
        waiting = list(refs)
        try:
            while waiting:
                ready, waiting = ray.wait(waiting, num_returns=1)
                spec, folder = refs[ready[0]]
                try:
                    yield ray.get(ready[0])
                except Exception as exc:  # noqa: BLE001 -- worker crash, node loss
                    yield _lost(spec, folder, f"ray task failed: {type(exc).__name__}: {exc}")
        except BaseException as stop:
            # queued tasks are dropped; running ones get a SIGINT (learners then checkpoint) and are waited for
            for ref in waiting:
                with contextlib.suppress(Exception):
                    ray.cancel(ref)
            ended: list[dict] = []
            with contextlib.suppress(Exception):
                done, _ = ray.wait(waiting, num_returns=len(waiting), timeout=RAY_STOP_GRACE_S)
                for ref in done:
                    with contextlib.suppress(Exception):   # a cancelled task's get raises
                        ended.append(ray.get(ref))
            if isinstance(stop, KeyboardInterrupt):
                raise SweepStopped(ended) from None
            raise
    finally:
        if started_here:
            ray.shutdown()


def _lost(spec: RunSpec, folder: Path, why: str) -> dict:
    folder.mkdir(parents=True, exist_ok=True)
    error_file = folder / "error.txt"
    error_file.write_text(why + "\n")
    return asdict(Outcome(spec.key, "failed", error=why.splitlines()[0][:300], error_file=str(error_file)))


# ---------------------------------------------------------------------------
# the sweep

@dataclass
class SweepResult:
    out_dir: Path
    outcomes: list[Outcome]

    def count(self, status: str) -> int:
        return sum(o.status == status for o in self.outcomes)

    @property
    def failed(self) -> list[Outcome]:
        return [o for o in self.outcomes if o.status == "failed"]

    @property
    def ok(self) -> bool:
        return not self.failed and not self.count("interrupted")

    def summary(self) -> dict[str, int]:
        return {s: self.count(s) for s in STATUSES}

    def summary_text(self) -> str:
        s = self.summary()
        lines = [f"sweep {self.out_dir}: {len(self.outcomes)} runs: {s['done']} done, "
                 f"{s['skipped']} skipped (already finished), {s['failed']} failed"
                 + (f", {s['interrupted']} interrupted" if s["interrupted"] else "")]
        lines += ["  " + o.line() for o in self.failed]
        return "\n".join(lines)


def run_sweep(grid: Grid, out_dir: str | os.PathLike, *, backend: str = "local", workers: int | None = None,
              ray_address: str | None = None, command: list[str] | None = None,
              echo: Callable[[str], None] | None = print) -> SweepResult:
    """Execute every run of ``grid`` under ``out_dir``; see the module docstring."""
    if backend not in ("local", "ray"):
        raise WarehouseError(f"unknown backend {backend!r}; expected local or ray")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    specs = grid.specs()
    jobs = [(spec, out / spec.key) for spec in specs]
    workers = workers or max(1, min(len(jobs), os.cpu_count() or 1))
    with folder_lock.held(out, ".sweep.lock", "another sweep is running on this folder"):
        _refuse_changed_options(jobs)   # before the manifest or any spec.json is rewritten
        invocation = {
            "command": command if command is not None else list(sys.argv),
            "cwd": os.getcwd(), "host": socket.gethostname(), "started": _now(), "backend": backend,
            "workers": workers if backend == "local" else None, "ray_address": ray_address,
            "grid": grid.to_dict(),
        }
        manifest = _update_manifest(out, grid, invocation)
        # Finished runs are reported here, not sent to the backend: on Ray each was a task that only read its
        # final.json (about 18 s for a small rerun against 3 s locally), and a rerun with nothing left to do
        # needs no pool or cluster at all.
        finished = [(spec, folder) for spec, folder in jobs if is_finished(folder, spec.episodes)]
        finished_folders = {folder for _, folder in finished}
        todo = [(spec, folder) for spec, folder in jobs if folder not in finished_folders]
        if echo:
            echo(f"sweep {out}: {len(jobs)} runs ({len(finished)} already finished), "
                 + ("nothing left to run" if not todo else f"backend {backend}"
                    + (f", {min(workers, len(todo))} worker(s)" if backend == "local" else "")))
            # the built-in runners record their code; a custom runner's runs are its own business
            note = other_code_note([folder for spec, folder in finished
                                    if spec.runner in (None, "heuristic", "learner")])
            if note:
                echo(note)
        if not todo:
            stream: Iterable[dict] = iter(())
        elif backend == "ray":
            stream = _run_ray(todo, ray_address)
        elif workers <= 1:
            stream = _run_serial(todo)
        else:
            stream = _run_pool(todo, workers)
        stream = itertools.chain((execute_run(spec.to_dict(), str(folder)) for spec, folder in finished), stream)
        by_key: dict[str, Outcome] = {}
        try:
            with _terminate_as_interrupt():
                for i, raw in enumerate(stream, 1):
                    outcome = Outcome(**raw)
                    by_key[outcome.key] = outcome
                    if echo:
                        echo(f"[{i}/{len(jobs)}] {outcome.line()}")
        except KeyboardInterrupt as stop:
            for raw in getattr(stop, "ended", ()):   # runs that ended while the backend stopped
                outcome = Outcome(**raw)
                by_key[outcome.key] = outcome
                if echo:
                    echo(f"[{len(by_key)}/{len(jobs)}] {outcome.line()}")
            result = SweepResult(out, list(by_key.values()))
            invocation.update(stopped=_now(), summary=result.summary(), interrupted=True)
            manifest["invocations"][-1] = invocation
            write_json_atomic(out / MANIFEST, manifest)
            if echo:
                echo(f"sweep stopped; {len(by_key)} of {len(jobs)} runs reported; rerun the same command to resume")
            raise
        outcomes = [by_key[spec.key] for spec in specs]
        result = SweepResult(out, outcomes)
        invocation.update(finished=_now(), summary=result.summary(),
                          failed={o.key: o.error for o in result.failed})
        manifest["invocations"][-1] = invocation
        write_json_atomic(out / MANIFEST, manifest)
    if echo:
        echo(result.summary_text())
    return result


# Options that change how a run goes, not what it computes: a finished run made with others is still this grid's.
# A learner's are those it may resume with, but for the episode count (a longer run extends it) and the final
# window (it changes the reported final); the synthetic runner's are its test knobs.
RESULT_FREE_OPTIONS = (frozenset(RESUMABLE_CHANGES) - {"episodes", "final_window"}) | set(SYNTHETIC_TEST_KNOBS)


def _refuse_changed_options(jobs: list[Job]) -> None:
    """A finished run folder made with other options (``--set``, ``--runner``) or on a layout file edited since is
    not this grid's run: it would be skipped and its old numbers reported as the new options' or layout's. Say so before anything is rewritten. (An unfinished
    one is refused by its runner, which compares the configs when it resumes.)"""
    changed = []
    layouts: dict[str, Any] = {}
    for spec, folder in jobs:
        old = read_json(folder / "spec.json")
        if old is None or not (folder / "final.json").exists():
            continue
        # the layout file edited since (a fleet resized): its old figures would pass for the new. Only runs that
        # record a layout hash load theirs: a synthetic or custom runner's "layout" need be no file at all
        config = read_json(folder / "config.json")
        if recorded_layout_hash(config):
            if spec.layout not in layouts:
                from warehouse.compile.cache import load_layout
                layouts[spec.layout] = load_layout(spec.layout)
            if made_on_another_layout(config, layouts[spec.layout]):
                changed.append(f"{spec.key} ({layout_changed(spec.layout)})")
                continue
        # as its runner reads them: folders from before options_read_by hold a mixed grid's learner options too
        before = {**options_read_by(spec.algo, old.get("options", {}), old.get("runner")), "(runner)": old.get("runner")}
        now = {**spec.options, "(runner)": spec.runner}
        differ = [f"{k}: {before.get(k)!r} -> {now.get(k)!r}" for k in sorted(set(before) | set(now))
                  if before.get(k) != now.get(k) and k not in RESULT_FREE_OPTIONS]
        if differ:
            changed.append(f"{spec.key} ({', '.join(differ)})")
    if changed:
        raise WarehouseError(f"{len(changed)} run folder(s) were made with other options or another layout: "
                             f"{'; '.join(changed[:3])}{' ...' if len(changed) > 3 else ''}. Rerun with what they "
                             "were made with, or give another --out (a changed layout file under a new name "
                             "makes its own runs)")


def _update_manifest(out: Path, grid: Grid, invocation: dict) -> dict:
    path = out / MANIFEST
    manifest = read_json(path)
    if manifest is None and path.exists():   # damaged: kept aside, not replaced with its invocations' history
        path.replace(out / f"{MANIFEST}.damaged-{time.strftime('%Y%m%dT%H%M%S')}")
    manifest = manifest or {
        "format": 1, "created": _now(), "invocations": [],
        "python": platform.python_version(), "git_commit": _git_commit(),
    }
    runs = dict.fromkeys(manifest.get("runs", []))
    runs.update(dict.fromkeys(spec.key for spec in grid.specs()))
    manifest.update(grid=grid.to_dict(), command=invocation["command"], runs=list(runs))
    manifest["invocations"].append(invocation)
    write_json_atomic(out / MANIFEST, manifest)
    return manifest


@contextlib.contextmanager
def _terminate_as_interrupt() -> Iterator[None]:
    """SIGTERM (e.g. from ``timeout``) stops the sweep like Ctrl-C: cleanly, manifest written."""
    import threading
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def _git_commit() -> str | None:
    try:
        root = Path(__file__).resolve().parents[2]
        return subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True,
                              timeout=5, check=False).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
