"""Runners: a run spec -> a function that fills a run folder.

A runner is any callable ``runner(spec: RunSpec, run_dir: Path) -> dict`` that
writes the run-folder contract (docs/CONTRACTS.md): ``config.json``,
``progress.csv`` (one row per finished episode), and, last and atomically,
``final.json`` with ``status: done``. It must resume: when called on a folder
that holds partial results (no ``final.json``) it continues from them instead of
starting over; asked for more episodes than a finished folder holds, it extends it,
calling ``run_files.set_final_aside`` once its own checks pass. The sweep engine
(``sweep.py``) only calls runners; it never knows what is inside.

Built in:
- ``heuristic``: any of ``heuristic_names()`` (cta, fm, pdm, nearest, coordinated, rollout, random, and policy
  plugins), evaluated over ``spec.episodes`` seeded
  episodes; episode ``e`` uses ``episode_seed(spec.seed, e)``. Resumes from the
  episodes already in progress.csv.
- ``learner``: iac | snac | seac | hiac | hsnac | hseac through
  ``warehouse.learn.trainer.train(config, run_dir, resume=True)``.
- ``synthetic``: a deterministic pure-Python stand-in (no env, no torch) with a
  learning-curve shape, for tests and dry runs of the sweep machinery (``synthetic_runner.py``).

What a run is (``RunSpec``, algo names, folder names) is ``run_spec.py``; the files a runner writes
(``write_json_atomic``, ``ProgressLog``, ``final_summary``) are ``run_folder.py``.

A spec can name any other runner as ``"package.module:function"``.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from warehouse.atomic import atomic_write_text
from warehouse.episode_seeds import episode_seed
from warehouse.experiments.run_folder import ProgressLog, final_summary, json_default, write_json_atomic
from warehouse.provenance import code_record
from warehouse.experiments.run_spec import LEARNERS, RunSpec, is_heuristic, known_algos
from warehouse.experiments.synthetic_runner import SYNTHETIC_OPTIONS, synthetic_runner
from warehouse.layout_record import layout_changed, layout_hashes, made_on_another_layout, recorded_layout_hash
from warehouse.run_files import read_json, set_final_aside

Runner = Callable[[RunSpec, Path], dict]

HEURISTIC_OPTIONS = ("policy_kwargs", "env_kwargs")


def make_env(layout: str, **env_kwargs: Any):
    """The array env for a layout name or path (the env registry dispatches on the paradigm)."""
    from warehouse.envs.registry import make_env as registry_make_env
    return registry_make_env(layout, **env_kwargs)


PROGRESS_FIELDS = ["episode", "env_steps", "pick_rate", "episode_seed", "episode_steps", "order_lines", "wall_s"]


def heuristic_runner(spec: RunSpec, run_dir: Path) -> dict:
    """``spec.episodes`` evaluation episodes of a heuristic; episode e is seeded ``episode_seed(seed, e)``.

    Each episode is ``warehouse.experiments.evaluate.run_episode`` (env and policy
    seeded alike). progress.csv gets one row per episode (flushed as written, so a
    killed run loses at most the episode in flight and resumes after the rows it
    has); episodes.jsonl keeps every episode's full stats. Options: ``policy_kwargs``,
    ``env_kwargs`` (dicts passed to the constructors).
    """
    from warehouse.experiments.evaluate import run_episode
    from warehouse.heuristics import make_policy

    run_dir = Path(run_dir)
    env = make_env(spec.layout, **spec.options.get("env_kwargs", {}))
    layout = getattr(env, "layout", None)
    paradigm = getattr(layout, "paradigm", None) or getattr(env, "paradigm", None)
    policy = make_policy(spec.algo, paradigm=paradigm, **spec.options.get("policy_kwargs", {}))
    config = {
        "runner": "heuristic", "algo": spec.algo, "policy": spec.algo, "layout": spec.layout,
        "layout_key": spec.layout_key, "layout_name": getattr(layout, "name", None), "paradigm": paradigm,
        **layout_hashes(layout), "seed": spec.seed, "episodes": spec.episodes,
        "episode_seeds": "numpy SeedSequence([seed, episode]).generate_state(1, uint32)[0], episode 0-based",
        "options": spec.options,
    }
    # the layout is compared by what the simulator reads: a renamed one is the same warehouse
    recorded = read_json(run_dir / "config.json")
    if made_on_another_layout(recorded, layout) and (run_dir / "progress.csv").exists():
        raise ValueError(f"{run_dir}: {layout_changed(spec.layout)}; use another --out or remove the folder")
    # the file as spelt (ptg/small or layouts/ptg/small.json) when the hashes compared what it holds; a folder
    # from before options_read_by also recorded a mixed grid's learner options: not this run's
    spelling = ("layout",) if recorded_layout_hash(recorded) else ()
    _check_same_run(run_dir, config, ignore=("episodes", "layout_name", *layout_hashes(layout), *spelling),
                    normalise=lambda old: {**old, "options": options_read_by(spec.algo, old.get("options") or {}, None)})
    set_final_aside(run_dir)
    write_json_atomic(run_dir / "config.json", config)
    with ProgressLog(run_dir / "progress.csv", PROGRESS_FIELDS, max_rows=spec.episodes) as log:
        rates = [float(r["pick_rate"]) for r in log.rows]
        env_steps = int(log.rows[-1]["env_steps"]) if log.rows else 0
        stats_path = run_dir / "episodes.jsonl"
        kept = _read_jsonl(stats_path)[:len(log.rows)]
        atomic_write_text(stats_path, "".join(json.dumps(r, default=json_default) + "\n" for r in kept))
        with open(stats_path, "a") as stats_fh:
            for e in range(len(log.rows), spec.episodes):
                seed = episode_seed(spec.seed, e)
                stats = run_episode(env, policy, seed)
                steps = int(stats.get("steps", 0))
                env_steps += steps
                rate = float(stats["pick_rate"])
                stats_fh.write(json.dumps({"episode": e + 1, **stats}, default=json_default) + "\n")
                stats_fh.flush()
                log.append({"episode": e + 1, "env_steps": env_steps, "pick_rate": rate, "episode_seed": seed,
                            "episode_steps": steps, "order_lines": stats.get("deliveries", stats.get("lines", "")),
                            "wall_s": round(float(stats.get("wall_seconds", 0.0)), 4)})
                rates.append(rate)
    # the code that finished the run, for a later sweep that reports it instead of rerunning it (provenance)
    final = final_summary(rates, algo=spec.algo, layout=spec.layout_key, seed=spec.seed, env_steps=env_steps,
                          pick_rate_std=float(np.std(rates)), code=code_record())
    write_json_atomic(run_dir / "final.json", final)
    return final


def _check_same_run(run_dir: Path, config: dict, ignore: tuple[str, ...],
                    normalise: Callable[[dict], dict] = lambda old: old) -> None:
    """Refuse to resume a folder whose partial results came from a different config (``normalise`` brings an
    older folder's config.json to today's form first)."""
    old = read_json(run_dir / "config.json")
    if not old or not (run_dir / "progress.csv").exists():
        return
    old = normalise(old)
    changed = sorted(k for k in set(old) | set(config) if k not in ignore and old.get(k) != config.get(k))
    if changed:
        raise ValueError(f"{run_dir} holds results of a different config ({', '.join(changed)} changed); "
                         "use another --out or remove the folder")


def _read_jsonl(path: Path) -> list[dict]:
    out = []
    if path.is_file():
        for line in path.read_text().splitlines(keepends=True):
            if not line.endswith("\n"):
                break
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                break
    return out


def learner_options() -> tuple[str, ...]:
    from warehouse.learn.config import TrainConfig
    return tuple(f.name for f in dataclasses.fields(TrainConfig) if f.name not in ("layout", "algo", "episodes", "seed"))


# Defaults for learners inside a sweep: one torch thread per run (runs share the cores),
# no progress bar (it would only fill log.txt).
LEARNER_SWEEP_DEFAULTS = {"threads": 1, "progress": False}


def learner_runner(spec: RunSpec, run_dir: Path) -> dict:
    """``warehouse.learn.trainer.train`` on the spec; options are TrainConfig fields.

    The trainer resumes from ``checkpoints/latest.pt`` itself; on SIGINT/SIGTERM it
    checkpoints and returns ``status: interrupted`` without final.json.
    """
    from warehouse.learn.trainer import train

    return train(learner_config(spec), Path(run_dir), resume=True)


def learner_config(spec: RunSpec):
    """The TrainConfig a learner run trains with (a WarehouseError names a bad option value)."""
    from warehouse.learn.config import TrainConfig

    known = set(learner_options())
    config = {**LEARNER_SWEEP_DEFAULTS, **{k: v for k, v in spec.options.items() if k in known},
              "layout": spec.layout, "algo": spec.algo, "episodes": spec.episodes, "seed": spec.seed}
    return TrainConfig.from_dict(config)


def options_read_by(algo: str, options: dict[str, Any], runner: str | None) -> dict[str, Any]:
    """The grid's options a run's runner reads, which its folder records and a rerun compares: under the default
    dispatch a heuristic reads only its own (``HEURISTIC_OPTIONS``) and a learner the others (a mixed grid's
    ``--set envs=2`` recorded in a heuristic's run made a heuristics-only rerun refuse it both with and without
    the option); a named runner reads them all."""
    if runner is not None:
        return dict(options)
    if is_heuristic(algo):
        return {k: v for k, v in options.items() if k in HEURISTIC_OPTIONS}
    return {k: v for k, v in options.items() if k not in HEURISTIC_OPTIONS}


def check_options(options: dict[str, Any], algos: tuple[str, ...], runner: str | None) -> None:
    """Every option must mean something to some runner of the grid (typos fail before the sweep)."""
    known: set[str] = set()
    if runner == "synthetic":
        known.update(SYNTHETIC_OPTIONS)
    elif runner is None:
        if any(is_heuristic(a) for a in algos):
            known.update(HEURISTIC_OPTIONS)
        if any(a in LEARNERS for a in algos):
            known.update(learner_options())
    else:
        return  # a custom runner: its options are its own business
    unknown = sorted(set(options) - known)
    if unknown:
        raise ValueError(f"unknown option(s) {', '.join(unknown)} for this grid; known: {', '.join(sorted(known))}")
    if runner is None and "env_kwargs" in options and any(a in LEARNERS for a in algos):
        # the heuristics would play the changed env and the learners the layout's: one table, two warehouses
        raise ValueError("env_kwargs changes the env of the heuristics' runs only, and this grid has learners, which "
                         "train on the layout as written: put the settings in a layout file, or sweep the heuristics "
                         "alone")


RUNNERS: dict[str, Runner] = {
    "synthetic": synthetic_runner,
    "heuristic": heuristic_runner,
    "learner": learner_runner,
}
# They call run_files.set_final_aside themselves, once their checks pass; for any other runner the sweep does it
# before the call (a custom runner's failed extension was otherwise reported finished at its shorter score).
BUILT_IN_RUNNERS = frozenset(RUNNERS.values())


def resolve_runner(spec: RunSpec) -> Runner:
    """The runner a spec names, or the default for its algo."""
    name = spec.runner
    if name is None:
        if is_heuristic(spec.algo):
            return heuristic_runner
        if spec.algo in LEARNERS:
            return learner_runner
        raise ValueError(f"unknown algo {spec.algo!r}; expected one of {', '.join(known_algos())} (or name a runner)")
    if name in RUNNERS:
        return RUNNERS[name]
    if ":" in name:
        module, _, attr = name.partition(":")
        return getattr(importlib.import_module(module), attr)
    raise ValueError(f"unknown runner {name!r}; expected one of {', '.join(RUNNERS)} or 'module:function'")
