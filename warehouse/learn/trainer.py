"""Training loop for IAC, SNAC, SEAC, HIAC, HSNAC, HSEAC (CleanRL-style, top to bottom).

    train(config, out_dir, resume=True) -> final metrics (the run-folder contract)

One pass of the loop runs ``config.envs`` episodes in lockstep (episode e of
the run uses env seed ``episode_seed(config.seed, e)``):

1. Every step, agents that are deciding and have a valid action besides the
   no-op *choose*; all other agents are busy (or forced to no-op) and are not
   evaluated. In the hierarchical variants the manager first gives every
   choosing worker a zone (one call for all envs), then each kind's workers
   choose locations in one stacked call (``Learner.act``).
2. A choice closes the agent's previous macro action (a transition whose
   reward was accumulated, discounted, over its duration: ``buffers.py``) and
   opens a new one. The manager's decision is credited with the returns of the
   goals it set (the paper's eq. 1, ``manager.py``).
3. Every ``update_every`` env steps (counted over all envs), and at the end of the episodes,
   the closed transitions are turned into advantages (semi-MDP GAE,
   ``gae.py``) and one gradient step is taken on every network
   (``losses.py``); critic values are computed then, in one batch.
4. At episode boundaries: progress.csv / TensorBoard rows, and every
   ``checkpoint_every`` updates a checkpoint. SIGINT/SIGTERM finish the
   episodes in flight, save a checkpoint and return.

Checkpoints are only taken at episode boundaries, where no macro action is in
flight and the buffers are empty; with seeds derived from the episode index,
a resumed run repeats the uninterrupted one bit for bit.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np
import torch

from warehouse import folder_lock
from warehouse.atomic import atomic_write_json, atomic_write_text
from warehouse.errors import WarehouseError
from warehouse.episode_seeds import episode_seed
from warehouse.layout_record import layout_changed, layout_hashes, made_on_another_layout
from warehouse.provenance import UNRECORDED, code_changes, code_record, extend_history
from warehouse.run_files import read_json, read_progress, set_final_aside
from warehouse.learn.buffers import KindBuffer
from warehouse.learn.checkpoint import load_checkpoint, save_checkpoint
from warehouse.learn.config import RESUMABLE_CHANGES, TrainConfig
from warehouse.learn.envpool import EnvPool
from warehouse.learn.gae import gae, link_chains, ready_rows
from warehouse.learn.losses import manager_head_loss, manager_loss, worker_loss
from warehouse.learn.manager import ManagerBuffer
from warehouse.learn.model import EnvSpec, Learner, choosing_agents
from warehouse.learn.lookahead import NEW_RUN_CERTAIN, LookaheadFeatures, naming_certain
from warehouse.learn.networks import RowGroups, clip_per_member

# Options that never change the networks' shapes: left out of the "options that differ" of a failed warm start.
WARM_START_FREE = RESUMABLE_CHANGES + (
    "layout", "seed", "envs", "update_every", "gamma", "gae_lambda", "lr", "adam_eps", "entropy_coef",
    "manager_entropy_coef", "value_coef", "max_grad_norm", "seac_lambda", "entropy_schedule", "lr_schedule", "expert",
    "expert_episodes", "expert_passes", "init_from", "gae_successors", "distance_prior", "coordination_prior",
    "lookahead_prior", "lookahead_base_z")

CSV_FIELDS = ("episode", "env_steps", "pick_rate", "episode_steps", "updates", "sps", "wall_s",
              "loss_policy", "loss_value", "entropy", "loss_seac_policy", "loss_seac_value",
              "seac_importance_weight", "loss_manager_policy", "loss_manager_value", "manager_entropy")

DEFAULT_UPDATE_EVERY = {"gtp": 250, "ptg": 100}
SAMPLER_STREAM = 0x5A4D  # keeps the action sampler's stream apart from the episode seeds


def make_env_from_layout(layout: str):
    """The real env for a layout name or path (GTP or PTG), through the env registry."""
    from warehouse.envs.registry import make_env
    return make_env(layout)


def _absolute_layout_path(layout: str) -> str | None:
    """The layout file a run trains on, as an absolute path: ``layout`` is recorded as typed, relative to the
    folder training started in, and ``warehouse eval`` run from elsewhere falls back to this."""
    from warehouse.compile.cache import resolve_layout_path
    path = resolve_layout_path(layout)
    return str(path.resolve()) if path.is_file() else None


def train(config: TrainConfig | dict, out_dir: str | Path, resume: bool = True,
          env_factory: Callable[[], Any] | None = None) -> dict:
    """Train (or resume) into ``out_dir``; returns the final metrics (final.json's content).

    Resumes when ``out_dir`` holds ``checkpoints/latest.pt`` and ``resume`` is
    True; with ``resume=False`` such a folder is an error. When the run is
    interrupted by SIGINT/SIGTERM the returned dict has ``status: interrupted``.
    ``env_factory`` builds one env (default: the registry's env for
    ``config.layout``).
    """
    cfg = TrainConfig.from_dict(config) if isinstance(config, dict) else config
    trainer = Trainer(cfg, out_dir, resume=resume, env_factory=env_factory)
    return trainer.run()


def check_resumable(saved: dict[str, Any], given: dict[str, Any]) -> None:
    """Refuse (WarehouseError) the fields of ``given`` (a whole config, or only the flags a user typed) that a
    resume of the run saved with config ``saved`` cannot take, naming each with both values."""
    given = dict(given)
    if "layout" in given and (given["layout"] in ("", None) or _same_layout_file(saved["layout"], given["layout"])):
        given["layout"] = saved["layout"]   # gtp/small, gtp_small and layouts/gtp/small.json name one file
    if given.get("lookahead") and naming_certain(given["lookahead"], NEW_RUN_CERTAIN) == saved.get("lookahead"):
        given["lookahead"] = saved["lookahead"]   # the run named the certain gains when it started (``__init__``)

    def plain(value: Any) -> Any:   # a tuple flag (--worker-hidden 64 64) against the list a checkpoint stores
        return list(value) if isinstance(value, tuple) else value

    # a field the run's config lacks came after it was saved: the run ran with its default (as from_dict reads it)
    saved = {**{f.name: f.default for f in dataclasses.fields(TrainConfig)}, **saved}
    differ = [f"{k} (run: {saved.get(k)!r}, given: {v!r})" for k, v in given.items()
              if k not in RESUMABLE_CHANGES and plain(v) != plain(saved.get(k))]
    if differ:
        raise WarehouseError("cannot resume with a different " + ", ".join(differ))


def _same_layout_file(a: str, b: str) -> bool:
    from warehouse.compile.cache import resolve_layout_path
    try:
        return resolve_layout_path(a).resolve() == resolve_layout_path(b).resolve()
    except OSError:
        return False


class Trainer:
    def __init__(self, cfg: TrainConfig, out_dir: str | Path, *, resume: bool = True,
                 env_factory: Callable[[], Any] | None = None,
                 on_episodes: Callable[["Trainer"], None] | None = None):
        self.out = Path(out_dir)
        self.ckpt_path = self.out / "checkpoints" / "latest.pt"
        self._lock = None
        if self.out.is_dir():   # before its checkpoint is read; a new folder is locked once run() makes it
            self._lock_folder()
        try:
            self._build(cfg, resume, env_factory, on_episodes)
        except BaseException:
            self.close()
            raise

    def _lock_folder(self) -> None:
        # two trainers on one folder would interleave progress.csv rows and overwrite each other's checkpoints
        self._lock = folder_lock.acquire(self.out, folder_lock.TRAINER_LOCK, folder_lock.TRAINER_BUSY)

    def _build(self, cfg: TrainConfig, resume: bool, env_factory: Callable[[], Any] | None,
               on_episodes: Callable[["Trainer"], None] | None) -> None:
        ckpt = None
        if self.ckpt_path.exists():
            if not resume:
                raise WarehouseError(f"{self.out} already holds a run (checkpoints/latest.pt); "
                                     "resume it or choose another output folder")
            ckpt = load_checkpoint(self.ckpt_path)
            cfg = self._merge_resumed_config(TrainConfig.from_dict(dict(ckpt["config"])), cfg)
        elif cfg.lookahead:   # a new run stores which gains it reads where the future is certain (lookahead.py)
            cfg = dataclasses.replace(cfg, lookahead=naming_certain(cfg.lookahead, NEW_RUN_CERTAIN))
        self.cfg = cfg
        self.on_episodes = on_episodes
        # the networks' orthogonal init comes out otherwise on two threads than on one, so --threads would
        # change what a run computes (the sweep reuses runs across it): built on one, trained on cfg.threads
        torch.set_num_threads(1)
        factory = env_factory or (lambda: make_env_from_layout(cfg.layout))
        self.pool = EnvPool(factory, cfg.envs, EnvSpec.of, workers=cfg.env_workers, manager_obs=cfg.hierarchical)
        self.spec = self.pool.spec
        paradigm = getattr(self.pool.first_env, "paradigm", None)
        # The paper's "update every 250 (GTP) / 100 (PTG) steps" counts env steps; with K envs in
        # lockstep an update comes every update_every / K lockstep steps, so that every update sees
        # about update_every env steps, as with one env.
        self.update_every = cfg.update_every or DEFAULT_UPDATE_EVERY.get(paradigm, 100)
        self.rollout_len = max(1, round(self.update_every / cfg.envs))

        torch.manual_seed(cfg.seed)
        self.model = Learner(cfg, self.spec)
        torch.set_num_threads(cfg.threads)
        # fused: the whole Adam step in one kernel per tensor, about 3x cheaper than foreach (itself about
        # 7x cheaper than the default loop) on CPU; it matters once the worker-aware heads double the parameters
        self.opt = torch.optim.Adam(self.model.parameters(), lr=cfg.lr, eps=cfg.adam_eps, fused=True)
        self.sampler = np.random.default_rng([cfg.seed, SAMPLER_STREAM])   # action sampling (Gumbel-max)
        self.episodes = 0
        self.env_steps = 0
        self.updates = 0
        self.wall_s = 0.0
        self.last_ckpt_update = 0
        self.pick_rates: list[float] = []
        if ckpt is not None:
            self._restore(ckpt)
        elif cfg.init_from:
            self._start_from(cfg.init_from)
        self.bufs = {k: KindBuffer(cfg.envs, self.spec.n_agents[k], self.model.worker_row_dim(k),
                                   self.spec.n_actions[k]) for k in self.spec.kinds}
        # The manager's transitions: per decision (joint credit, eq. 1 as one reward) or per goal
        # (worker credit: a goal's transition mirrors its worker's macro action, in manager observations).
        joint = cfg.hierarchical and cfg.manager_credit == "joint"
        self.mbuf = ManagerBuffer(cfg.gamma) if joint else None
        # Worker credit: one goal buffer per kind; a goal's observation is the manager's (plus, for
        # worker-aware heads, the worker's own), its mask the zone mask, its action the zone.
        # Zone distance features ride at the end of a goal's observation.
        self.hbufs = ({k: KindBuffer(cfg.envs, self.spec.n_agents[k], self.spec.manager_obs_dim
                                     + (self.spec.obs_dim[k] if cfg.manager_head_obs else 0)
                                     + self.model.n_choices * self.model.manager.zone_channels,
                                     self.model.n_choices)
                       for k in self.spec.kinds} if cfg.hierarchical and not joint else None)
        self.head_offset = dict(zip(self.spec.kinds, np.cumsum([0] + [self.spec.n_agents[k] for k in self.spec.kinds])))
        self.experts = self._make_experts(paradigm) if cfg.expert else None
        self.imitating = False   # this lockstep block is the expert's: updates imitate its moves
        if cfg.lookahead and paradigm != "ptg":
            raise WarehouseError(f"--lookahead plays the PTG rollout planner; {cfg.layout} is a {paradigm} layout")
        self.lookahead = LookaheadFeatures(cfg.lookahead, cfg.envs, cfg.lookahead_base_z) if cfg.lookahead else None
        self.rollout_steps = 0
        # gae_successors: closed transitions held back from the last update until their GAE sums reach far
        # enough, per buffer (a kind's workers, or "goal/KIND" for its goals). Empty at every episode boundary.
        self.held: dict[str, dict[str, np.ndarray]] = {}
        self.stop_signal: int | None = None
        self._stats: dict[str, list[float]] = {}

    # ---- the loop -----------------------------------------------------------------------
    def run(self) -> dict:
        cfg = self.cfg
        final_path = self.out / "final.json"
        finished = read_json(final_path)   # None when damaged too: the summary is then written anew below
        if self.episodes >= cfg.episodes and finished is not None:
            self.close()   # nothing to train: the env workers started by __init__ must not outlive the call
            return finished
        self.out.mkdir(parents=True, exist_ok=True)
        try:
            if self._lock is None:
                self._lock_folder()
            tb = self._open_tensorboard()   # before any file: a missing package must not leave a started run
        except BaseException:
            self.close()
            raise
        set_final_aside(self.out)   # a finished run extended (its resume checks passed in __init__)
        atomic_write_json(self.out / "config.json", self._config_record_with_code(), default=str)
        csv_file, writer = self._open_progress()
        bar = ProgressBar(cfg.episodes, enabled=cfg.progress)
        old_handlers = self._install_signal_handlers()
        start, start_steps = time.perf_counter(), self.env_steps
        wall_before = self.wall_s
        status = "done"
        try:
            while self.episodes < cfg.episodes:
                n_run = min(cfg.envs, cfg.episodes - self.episodes)
                rates, lengths = self._run_episodes(n_run)
                self.wall_s = wall_before + time.perf_counter() - start
                sps = (self.env_steps - start_steps) / max(time.perf_counter() - start, 1e-9)
                stats = {k: float(np.mean(v)) for k, v in self._stats.items()}
                self._stats = {}
                for e in range(n_run):
                    self.episodes += 1
                    self.pick_rates.append(float(rates[e]))
                    row = {"episode": self.episodes, "env_steps": self.env_steps, "pick_rate": rates[e],
                           "episode_steps": int(lengths[e]), "updates": self.updates, "sps": round(sps, 1),
                           "wall_s": round(self.wall_s, 2), **_csv_stats(stats, self.spec.kinds)}
                    writer.writerow(row)
                    if tb is not None:
                        tb.add_scalar("charts/pick_rate", rates[e], self.env_steps)
                        tb.add_scalar("charts/episode_steps", lengths[e], self.env_steps)
                csv_file.flush()
                if tb is not None:
                    tb.add_scalar("charts/SPS", sps, self.env_steps)
                    tb.add_scalar("charts/episodes", self.episodes, self.env_steps)
                    for key, value in stats.items():
                        tb.add_scalar(key, value, self.env_steps)
                bar.update(self.episodes, float(np.mean(self.pick_rates[-cfg.final_window:])), sps)
                if self.on_episodes is not None:
                    self.on_episodes(self)
                if self.stop_signal is not None:
                    status = "interrupted"
                    break
                if self.updates - self.last_ckpt_update >= cfg.checkpoint_every:
                    self.save()
            self.save()
            summary = self._summary(status, sps=(self.env_steps - start_steps) / max(time.perf_counter() - start, 1e-9))
            if status == "done":   # while the folder is still locked
                atomic_write_json(final_path, summary, default=str)
        finally:
            self._restore_signal_handlers(old_handlers)
            self.close()
            bar.close()
            csv_file.close()
            if tb is not None:
                tb.close()
        return summary

    def _run_episodes(self, n_run: int) -> tuple[np.ndarray, np.ndarray]:
        """Run episodes ``self.episodes .. + n_run`` in lockstep, learning as they go."""
        cfg, kinds, a = self.cfg, self.spec.kinds, self.pool.a
        K = cfg.envs
        seeds = {e: episode_seed(cfg.seed, self.episodes + e) for e in range(n_run)}
        self.pool.reset(seeds)
        self.imitating = self.experts is not None and self.episodes < cfg.expert_episodes
        if self.imitating:
            envs = self.pool.local_envs()
            for e, seed in seeds.items():
                self.experts[e].reset(envs[e], seed)
        looking = self.lookahead is not None and not self.imitating   # an expert's blocks do not read it
        if looking:
            envs = self.pool.local_envs()
            for e, seed in seeds.items():
                self.lookahead.reset(e, envs[e], seed)
        active = np.arange(K) < n_run
        rates, lengths = np.zeros(K), np.zeros(K, np.int64)
        obs = {k: a[f"obs/{k}"] for k in kinds}      # views of the pool's arrays, refreshed by every step
        mask = {k: a[f"mask/{k}"] for k in kinds}
        t = 0
        while active.any():
            deciding = {k: a[f"deciding/{k}"] & active[:, None] for k in kinds}
            forced = self._expert_moves(active, obs, mask) if self.imitating else None
            gains = None
            if self.lookahead is not None:
                choosing = np.any([c.any(1) for c in choosing_agents(deciding, mask).values()], 0)   # [K]
                gains = self.lookahead.batch(np.flatnonzero(active & choosing) if looking else [], obs, mask)
            step = self.model.act(obs, mask, deciding, lambda e: a["manager_obs"][e], self.sampler, forced=forced,
                                  lookahead=gains)
            goal_of = self._manager_decisions(step, t)
            for k in kinds:
                e, i = step.rows[k]
                ids, rets = self.bufs[k].close_rows(e, i, step.obs_rows[k])
                if self.mbuf is not None:
                    self.mbuf.add_rewards(ids, rets)
                self.bufs[k].open_rows(e, i, step.obs_rows[k], step.mask_rows[k], step.actions[k][e, i],
                                       goal_of[k][e, i] if k in goal_of else None)
            self.pool.step(step.actions, active)
            for k in kinds:
                self.bufs[k].accumulate(a[f"reward/{k}"], cfg.gamma, active)
                if self.hbufs is not None:   # a goal earns what its worker's macro action earns
                    self.hbufs[k].accumulate(a[f"reward/{k}"], cfg.gamma, active)
            lengths[active] += 1
            self.env_steps += int(active.sum())
            t += 1
            for e in np.flatnonzero(active & a["done"]).tolist():
                active[e] = False
                rates[e] = float(a["pick_rate"][e])
                self._end_episode(e)
            self.rollout_steps += 1
            if self.rollout_steps >= self.rollout_len and active.any():
                self._update()
        self._update(block_end=True)
        return rates[:n_run], lengths[:n_run]

    def _make_experts(self, paradigm: str | None) -> list:
        from warehouse.heuristics import make_policy
        try:
            return [make_policy(self.cfg.expert, paradigm=paradigm) for _ in range(self.cfg.envs)]
        except ValueError as err:   # unknown name, or a heuristic of the other paradigm
            raise WarehouseError(f"--expert {self.cfg.expert}: {err}") from None

    def _expert_moves(self, active: np.ndarray, obs, mask) -> dict[str, np.ndarray]:
        """The experts' actions [K, n] per kind in the active envs (0 elsewhere)."""
        kinds = self.spec.kinds
        moves = {k: np.zeros(mask[k].shape[:2], np.int64) for k in kinds}
        for e in np.flatnonzero(active).tolist():
            acts = self.experts[e].act({k: obs[k][e] for k in kinds}, {k: mask[k][e] for k in kinds})
            for k in kinds:
                moves[k][e] = acts[k]
        return moves

    def _manager_decisions(self, step, t: int) -> dict[str, np.ndarray]:
        """Record the manager's decisions; returns, per kind, the record id that set each new goal."""
        if self.hbufs is not None:   # worker credit: each new goal closes that worker's previous one
            by_env = {e: (mobs, zmask) for e, mobs, _, zmask in step.decisions}
            for k in self.spec.kinds:
                e, i = step.rows[k]
                if e.size == 0:
                    continue
                heads = self.head_offset[k] + i
                zmask = np.stack([by_env[env][1][h] for env, h in zip(e.tolist(), heads.tolist())])
                x = self._goal_rows(np.stack([by_env[env][0] for env in e.tolist()]),
                                    step.obs_rows[k][:, :self.spec.obs_dim[k]], step.zone_dist.get(k))
                self.hbufs[k].close_rows(e, i, x)
                self.hbufs[k].open_rows(e, i, x, zmask, step.zones[k][e, i])
            return {}
        if self.mbuf is None:
            return {}
        goal_of = {k: np.full(step.choosers[k].shape, -1, np.int64) for k in self.spec.kinds}
        for e, mobs, zones, zmask in step.decisions:
            rid = self.mbuf.decide(e, t, mobs, zones, zmask)
            offset = 0
            for k in self.spec.kinds:
                n = self.spec.n_agents[k]
                goal_of[k][e, zones[offset:offset + n] >= 0] = rid
                offset += n
        return goal_of

    def _goal_rows(self, manager_obs: np.ndarray, worker_obs: np.ndarray, zone_dist: np.ndarray | None) -> np.ndarray:
        """A goal's observation (worker credit) per row: the manager's [N, m], the worker's own raw [N, d] with
        worker-aware heads, its zone distance features [N, Z*] with those."""
        parts = [manager_obs]
        if self.cfg.manager_head_obs:
            parts.append(worker_obs)
        if self.model.zone_distances:
            parts.append(zone_dist)
        return np.concatenate(parts, -1) if len(parts) > 1 else manager_obs

    def _end_episode(self, e: int) -> None:
        if self.cfg.time_limit_bootstrap and bool(self.pool.a["truncated"][e]):
            self._close_at_cut(e)
            return
        for k in self.spec.kinds:
            ids, rets = self.bufs[k].close_env(e)
            if self.mbuf is not None:
                self.mbuf.add_rewards(ids, rets)
        if self.mbuf is not None:
            self.mbuf.end_episode(e)
        if self.hbufs is not None:
            for k in self.spec.kinds:
                self.hbufs[k].close_env(e)

    def _close_at_cut(self, e: int) -> None:
        """Env ``e``'s episode was cut by its cap: close its open transitions (workers', and goals' with worker
        credit; joint credit is refused by the config) on their next observation = the last one, not as terminal."""
        a = self.pool.a
        for k in self.spec.kinds:
            self.bufs[k].close_at_cut(e, lambda i: self.model.cut_rows(k, self.bufs[k].obs[e, i], a[f"obs/{k}"][e, i]))
            if self.hbufs is not None:
                self.hbufs[k].close_at_cut(e, lambda i: self._goal_rows_at_cut(k, e, i))

    def _goal_rows_at_cut(self, kind: str, e: int, i: np.ndarray) -> np.ndarray:
        """The goal rows of env ``e``'s workers ``i`` of ``kind`` at its cut: the manager's last view, their last
        observations, their zone distances over the last mask (over every location where it allows none)."""
        a = self.pool.a
        obs = a[f"obs/{kind}"][e, i]
        zone_dist = None
        if self.model.zone_distances:
            mask = a[f"mask/{kind}"][e, i].copy()
            mask[~mask[:, 1:].any(1), 1:] = True
            coord = self.model.coordination.channel(kind, obs) if self.model.zone_coordination else None
            zone_dist = self.model.zone_distance_rows(kind, obs, mask, coord)
        return self._goal_rows(np.repeat(a["manager_obs"][e][None], i.size, 0), obs, zone_dist)

    # ---- learning -----------------------------------------------------------------------
    def schedule_factor(self, schedule: str) -> float:
        """Multiplier of a scheduled coefficient: 1 throughout for constant, 1 -> 0 over the run for linear
        (by episodes finished before the lockstep block, so a resumed run follows the same schedule)."""
        if schedule == "constant":
            return 1.0
        return max(0.0, 1.0 - self.episodes / self.cfg.episodes)

    def _update(self, block_end: bool = False) -> None:
        """One gradient step on the closed transitions (at ``block_end`` every episode of the lockstep block has
        ended, so every chain has too: nothing is held back past it)."""
        self.rollout_steps = 0
        cfg = self.cfg
        ent_scale = self.schedule_factor(cfg.entropy_schedule)
        entropy_coef, manager_entropy_coef = cfg.entropy_coef * ent_scale, cfg.manager_entropy_coef * ent_scale
        lr = cfg.lr * self.schedule_factor(cfg.lr_schedule)
        for group in self.opt.param_groups:
            group["lr"] = lr
        batch = {k: self.bufs[k].take() for k in self.spec.kinds}
        batch["__manager__"] = self.mbuf.take() if self.mbuf is not None else None
        heads = {k: self.hbufs[k].take() for k in self.spec.kinds} if self.hbufs is not None else {}
        if cfg.gae_successors:
            batch.update({k: self._with_held(k, batch[k], block_end) for k in self.spec.kinds})
            heads = {k: self._with_held(f"goal/{k}", data, block_end) for k, data in heads.items()}
        # An expert's moves can cost far more than the update (the rollout planner): its blocks may take
        # several gradient steps on each batch.
        for _ in range(cfg.expert_passes if self.imitating else 1):
            losses, stats, seen_obs = self._losses(batch, heads, entropy_coef, manager_entropy_coef)
            if not losses:
                return
            self.opt.zero_grad(set_to_none=True)
            torch.stack(losses).sum().backward()
            for k in self.spec.kinds:
                nets = self.model.workers[k]
                clip_per_member([nets.actor, nets.critic], cfg.max_grad_norm)
            if self.model.manager is not None:
                torch.nn.utils.clip_grad_norm_(self.model.manager.parameters(), cfg.max_grad_norm)
            self.opt.step()
        self.updates += 1
        self.model.update_normalisers(seen_obs)
        stats.update({"charts/lr": lr, "charts/entropy_coef": entropy_coef, "charts/imitation": float(self.imitating)})
        for key, val in stats.items():
            self._stats.setdefault(key, []).append(val)

    def _with_held(self, key: str, data: dict[str, np.ndarray] | None, block_end: bool):
        """gae_successors: the transitions held back last time followed by the new ones, with ``train`` marking
        those ready now (all at a block's end); the others are held for the next update."""
        held = self.held.pop(key, None)
        if held is not None:
            data = held if data is None else {f: np.concatenate([held[f], data[f]]) for f in data}
        if data is None:
            return None
        if block_end:
            train = np.ones(len(data["act"]), bool)
        else:
            train = ready_rows(link_chains(data["stream"], data["seq"]), data["ends"], self.cfg.gae_successors)
            if not train.all():
                self.held[key] = {f: v[~train] for f, v in data.items()}
        return {**data, "train": train}

    def _losses(self, batch: dict, heads: dict, entropy_coef: float, manager_entropy_coef: float):
        """The loss terms of one update batch (workers per kind, the manager), their stats, the observations seen."""
        cfg = self.cfg
        losses = []
        stats: dict[str, float] = {}
        # SEAC's importance weights assume the other agents' own policies chose, which an expert's moves break.
        seac_lambda = 0.0 if self.imitating else cfg.seac_lambda
        seen_obs = {}
        for k in self.spec.kinds:
            data = batch[k]
            if data is None or ("train" in data and not data["train"].any()):
                continue
            n = len(data["act"])
            both = torch.from_numpy(self.model.normalise_worker(k, np.concatenate([data["obs"], data["next_obs"]])))
            obs = both[:n]
            agent = torch.from_numpy(data["agent"])
            with torch.no_grad():   # V(o) and V(o_next) in one batched pass
                values = self.model.own_values(k, both, torch.cat([agent, agent])).double().numpy()
            v, nv = values[:n], values[n:]
            adv, ret = self._advantages(data, v, nv)
            act, mask, raw_obs = data["act"], data["mask"], data["obs"]
            if "train" in data:   # gae_successors: the sums reached into held-back rows; train on the ready ones
                sel = data["train"]
                obs, agent = obs[torch.from_numpy(sel)], agent[torch.from_numpy(sel)]
                adv, ret, act, mask, raw_obs = adv[sel], ret[sel], act[sel], mask[sel], raw_obs[sel]
            seen_obs[k] = raw_obs
            loss, st = worker_loss(self.model.workers[k], obs, torch.from_numpy(act),
                                   torch.from_numpy(mask), torch.from_numpy(adv).float(),
                                   torch.from_numpy(ret).float(), agent, cfg.sharing, seac_lambda,
                                   entropy_coef, cfg.value_coef)
            losses.append(loss)
            stats.update({key.replace("losses/", f"losses/{k}_"): val for key, val in st.items()})
            stats[f"charts/{k}_transitions"] = float(len(agent))
        data = batch["__manager__"]
        if data is not None:
            mobs = torch.from_numpy(self.model.normalise_manager(data["obs"]))
            logits, value = self.model.manager(mobs)
            with torch.no_grad():
                _, nv = self.model.manager(torch.from_numpy(self.model.normalise_manager(data["next_obs"])))
            adv, ret = self._advantages(data, value.detach().double().numpy(), nv.double().numpy())
            loss, st = manager_loss(logits, value, torch.from_numpy(data["zones"]),
                                    torch.from_numpy(data["zmask"]), torch.from_numpy(adv).float(),
                                    torch.from_numpy(ret).float(), manager_entropy_coef, cfg.value_coef)
            losses.append(loss)
            stats.update(st)
            seen_obs["__manager__"] = data["obs"]
        seen, head_stats = [], []
        for k, data in heads.items():
            if data is None or ("train" in data and not data["train"].any()):
                continue
            loss, st = self._manager_head_loss(k, data, manager_entropy_coef)
            losses.append(loss)
            head_stats.append(st)
            seen.append(data["obs"][data["train"] if "train" in data else slice(None), :self.spec.manager_obs_dim])
        if seen:
            stats.update({key: float(np.mean([st[key] for st in head_stats])) for key in head_stats[0]})
            seen_obs["__manager__"] = np.concatenate(seen)
        return losses, stats, seen_obs

    def _advantages(self, data: dict[str, np.ndarray], value: np.ndarray, next_value: np.ndarray):
        """GAE advantages and returns of a batch along its chains of decisions. In the expert's blocks every
        advantage is 1, which turns the policy-gradient term into the cross-entropy -log pi(expert's move);
        the returns still train the critics."""
        adv, ret = gae(data["reward"], data["discount"], value, next_value, link_chains(data["stream"], data["seq"]),
                       self.cfg.gae_lambda)
        return (np.ones_like(adv) if self.imitating else adv), ret

    def _manager_heads(self, kind: str, obs: np.ndarray, agent: torch.Tensor,
                       logits: bool = True) -> tuple[torch.Tensor | None, torch.Tensor]:
        """Zone logits [N, Z] (None unless ``logits``) and values [N] of the heads of kind's workers ``agent``
        on goal observations."""
        manager, mdim = self.model.manager, self.spec.manager_obs_dim
        mobs = torch.from_numpy(self.model.normalise_manager(obs[:, :mdim]))
        if not manager.worker_aware:
            logits, values = manager(mobs)
            rows, head = torch.arange(len(agent)), agent + int(self.head_offset[kind])
            return logits[rows, head], values[rows, head]
        wend = mdim + self.spec.obs_dim[kind]
        parts = [manager.trunk(mobs), torch.from_numpy(self.model.normalise_worker(kind, obs[:, mdim:wend]))]
        zone_dist = None
        if manager.zone_distances:
            zone_dist = torch.from_numpy(np.ascontiguousarray(obs[:, wend:], np.float32))
            parts.append(zone_dist)
        groups = RowGroups(agent, self.spec.n_agents[kind])
        padded = groups.pack(torch.cat(parts, -1))   # the zone head and the value read the same rows
        return (manager.zone_logits(groups.unpack(manager.kind_heads[kind](padded)), zone_dist) if logits else None,
                groups.unpack(manager.kind_values[kind](padded)).squeeze(-1))

    def _manager_head_loss(self, kind: str, data: dict[str, np.ndarray], entropy_coef: float):
        """Worker credit: GAE along each worker's chain of goals, against that worker's value head."""
        cfg = self.cfg
        agent = torch.from_numpy(data["agent"])
        logits, value = self._manager_heads(kind, data["obs"], agent)
        with torch.no_grad():   # a separate pass: no backward through the successors' heads
            _, next_value = self._manager_heads(kind, data["next_obs"], agent, logits=False)
        adv, ret = self._advantages(data, value.detach().double().numpy(), next_value.double().numpy())
        act, mask = data["act"], data["mask"]
        if "train" in data:   # gae_successors: train on the ready rows
            sel = data["train"]
            logits, value = logits[torch.from_numpy(sel)], value[torch.from_numpy(sel)]
            adv, ret, act, mask = adv[sel], ret[sel], act[sel], mask[sel]
        return manager_head_loss(logits, value, torch.from_numpy(act), torch.from_numpy(mask),
                                 torch.from_numpy(adv).float(), torch.from_numpy(ret).float(),
                                 entropy_coef, cfg.value_coef)

    def close(self) -> None:
        """Stop env worker processes (if any) and free the run folder."""
        if getattr(self, "pool", None) is not None:   # None when __init__ failed before making it
            self.pool.close()
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    # ---- checkpoints, resume ---------------------------------------------------------------
    def state(self) -> dict[str, Any]:
        return {
            "config": self.cfg.to_dict(),
            "env_spec": self.spec.to_dict(),
            "model": self.model.state_dict(),
            "optimizer": self.opt.state_dict(),
            "rng": {"torch": torch.get_rng_state(), "sampler": self.sampler.bit_generator.state},
            "counters": {"episodes": self.episodes, "env_steps": self.env_steps, "updates": self.updates,
                         "wall_s": self.wall_s, "update_every": self.update_every},
            "pick_rates": list(self.pick_rates),
        }

    def save(self) -> None:
        save_checkpoint(self.ckpt_path, self.state())
        self.last_ckpt_update = self.updates

    def _same_env(self, ckpt: dict[str, Any]) -> bool:
        """Whether the checkpoint's networks were trained on this run's env (the read-outs this model uses)."""
        return self.spec.same_env_for(EnvSpec.from_dict(ckpt["env_spec"]), distances=self.cfg.distance_features,
                                      coordination=self.cfg.coordination_features)

    def _restore(self, ckpt: dict[str, Any]) -> None:
        if not self._same_env(ckpt):
            raise WarehouseError(f"{self.ckpt_path}: the checkpoint was trained on a different env "
                                 "(agents, observation or action sizes differ)")
        # A layout edited since (a speed, a pick time) keeps every size, and the run would go on training on
        # another warehouse than its first episodes; config.json holds the layout's hash from the start.
        started = read_json(self.out / "config.json")   # None without one (a run from before it) or damaged
        if made_on_another_layout(started, getattr(self.pool.first_env, "layout", None)):
            raise WarehouseError(f"{self.out}: {layout_changed(self.cfg.layout)}: resume on the layout as it was, "
                                 "or start a new run in another --out")
        self.model.load_state_dict(ckpt["model"])
        self.opt.load_state_dict(ckpt["optimizer"])
        torch.set_rng_state(ckpt["rng"]["torch"])
        self.sampler.bit_generator.state = dict(ckpt["rng"]["sampler"])
        c = ckpt["counters"]
        self.episodes, self.env_steps, self.updates = int(c["episodes"]), int(c["env_steps"]), int(c["updates"])
        self.wall_s = float(c["wall_s"])
        self.last_ckpt_update = self.updates
        self.pick_rates = [float(r) for r in ckpt["pick_rates"]]

    def _start_from(self, path: str) -> None:
        """Take the networks of another run's checkpoint: a warm start, not a resume (nothing else is taken)."""
        src = load_checkpoint(path)
        theirs = TrainConfig.from_dict(dict(src["config"])).to_dict()
        ours = self.cfg.to_dict()
        if not self._same_env(src):
            raise WarehouseError(f"--init-from {path}: that run was trained on a different env "
                                 "(agents, observation or action sizes differ)")
        if theirs["algo"] != ours["algo"] or not self._load_networks(src["model"]):
            differ = [f"{k} (there: {theirs[k]!r}, here: {ours[k]!r})" for k in ours
                      if k not in WARM_START_FREE and theirs.get(k) != ours[k]]
            raise WarehouseError(f"--init-from {path}: its networks do not fit this run's; options that differ: "
                                 + (", ".join(differ) or "none (a network of another version?)"))

    def _load_networks(self, state: dict[str, Any]) -> bool:
        """Load ``state`` into the model; False when its tensors do not fit (missing, extra or other shapes)."""
        try:
            self.model.load_state_dict(state)
        except (RuntimeError, KeyError, ValueError):
            return False
        return True

    @staticmethod
    def _merge_resumed_config(saved: TrainConfig, given: TrainConfig) -> TrainConfig:
        a, b = saved.to_dict(), given.to_dict()
        check_resumable(a, b)
        return TrainConfig.from_dict({**a, **{k: b[k] for k in RESUMABLE_CHANGES}})

    # ---- run-folder files -------------------------------------------------------------------
    def _config_record(self) -> dict[str, Any]:
        env = self.pool.first_env
        layout = getattr(env, "layout", None)
        return {**self.cfg.to_dict(), "update_every_resolved": self.update_every,
                "rollout_len": self.rollout_len,
                "paradigm": getattr(env, "paradigm", None),
                "layout_name": getattr(layout, "name", None),
                "layout_path": _absolute_layout_path(self.cfg.layout),
                **{f"layout_{k}": v for k, v in layout_hashes(layout).items()},
                "env_spec": {k: v for k, v in self.spec.to_dict().items() if k != "action_zone"},
                "env_workers_resolved": self.pool.workers,
                "torch": torch.__version__}

    def _config_record_with_code(self) -> dict[str, Any]:
        """The config record with the code that made each stretch of the run (``provenance``): a resume on
        other code adds a segment, and says so, since only the pair of versions replays the run after it."""
        before = read_json(self.out / "config.json") if self.episodes else None
        history = (before or {}).get("code_history")
        code = code_record()
        extended = extend_history(history, code, self.episodes)
        if self.episodes and extended[-1]["from_episode"] == self.episodes:
            before_code = extended[-2]
            if before_code == UNRECORDED:
                said = ("the code of its episodes before it is not recorded (a run from before the record, or "
                        "its config.json was missing or damaged)")
            else:
                said = f"it was trained before it by other code ({code_changes(before_code, code)})"
            print(f"note: {self.out} resumes at episode {self.episodes} and {said}; config.json's code_history "
                  "keeps each stretch's code", file=sys.stderr, flush=True)
        return {**self._config_record(), "code_history": extended}

    def _open_progress(self):
        path = self.out / "progress.csv"
        rows: list[dict[str, str]] = []
        if path.exists() and self.episodes > 0:
            # as the sweep reads them: a torn last line (a kill mid-flush) or a damaged row is dropped, not kept
            # as a bogus row ("3,,") or a traceback on int("")
            rows = [r for r in read_progress(path) if r["episode"].isdigit() and int(r["episode"]) <= self.episodes]
        # The rows up to the checkpoint are rewritten atomically (the rows after it, if any, are replayed by
        # the resumed run): a run killed before its next flush keeps every row it had.
        kept = io.StringIO(newline="")
        # LF as the sweep's heuristic runs write theirs (csv's default CRLF made a sweep's folders differ by kind);
        # an older run's CRLF rows are rewritten here on resume
        writer = csv.DictWriter(kept, fieldnames=CSV_FIELDS, extrasaction="ignore", lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
        atomic_write_text(path, kept.getvalue())
        fh = open(path, "a", newline="")
        return fh, csv.DictWriter(fh, fieldnames=CSV_FIELDS, extrasaction="ignore", lineterminator="\n")

    def _open_tensorboard(self):
        if not self.cfg.tensorboard:
            return None
        try:
            from torch.utils.tensorboard import SummaryWriter
        except ImportError:   # torch's module is there; the tensorboard package it needs is an extra
            raise WarehouseError("TensorBoard logging (on by default) needs the tensorboard package: "
                                 "pip install tensorboard (or the package's [learn] extra), or train with "
                                 "--no-tensorboard (progress.csv has the same figures)") from None

        return SummaryWriter(str(self.out / "tb"), purge_step=self.env_steps if self.env_steps else None)

    def _summary(self, status: str, sps: float) -> dict[str, Any]:
        w = self.cfg.final_window
        last = self.pick_rates[-w:]
        return {"status": status, "pick_rate_final": float(np.mean(last)) if last else math.nan,
                "pick_rate_final_window": len(last), "pick_rate_mean": float(np.mean(self.pick_rates)) if self.pick_rates else math.nan,
                "episodes": self.episodes, "env_steps": self.env_steps, "updates": self.updates,
                "wall_s": round(self.wall_s, 2), "sps": round(sps, 1), "algo": self.cfg.algo,
                "layout": self.cfg.layout, "seed": self.cfg.seed,
                # relative to the run folder, so the record stays true when the folder is moved or read
                # from another working directory
                "checkpoint": self.ckpt_path.relative_to(self.out).as_posix(),
                **({"signal": int(self.stop_signal)} if status == "interrupted" else {})}

    # ---- signals ------------------------------------------------------------------------------
    def _install_signal_handlers(self):
        if threading.current_thread() is not threading.main_thread():
            return None

        def handler(signum, frame):
            if self.stop_signal is not None:  # second signal: stop now, keep the last checkpoint
                raise KeyboardInterrupt
            self.stop_signal = signum
            print(f"\nsignal {signum}: finishing the episodes in flight, then saving a checkpoint",
                  file=sys.stderr, flush=True)

        return {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}

    @staticmethod
    def _restore_signal_handlers(old) -> None:
        if old:
            for s, h in old.items():
                signal.signal(s, h)


def _csv_stats(stats: dict[str, float], kinds: tuple[str, ...]) -> dict[str, Any]:
    """progress.csv columns: worker losses averaged over kinds, the manager's as they are."""
    def over_kinds(name: str):
        vals = [stats[f"losses/{k}_{name}"] for k in kinds if f"losses/{k}_{name}" in stats]
        return round(float(np.mean(vals)), 6) if vals else ""

    def get(key: str):
        return round(stats[key], 6) if key in stats else ""

    return {"loss_policy": over_kinds("policy"), "loss_value": over_kinds("value"),
            "entropy": over_kinds("entropy"), "loss_seac_policy": over_kinds("seac_policy"),
            "loss_seac_value": over_kinds("seac_value"),
            "seac_importance_weight": over_kinds("seac_importance_weight"),
            "loss_manager_policy": get("losses/manager_policy"),
            "loss_manager_value": get("losses/manager_value"),
            "manager_entropy": get("losses/manager_entropy")}


class ProgressBar:
    """Episodes, pick rate, steps/s and ETA on one stderr line (no dependency). Into a file or pipe (a log of a
    run under nohup) it writes a line at a time, every ``LOG_INTERVAL_S`` at most: carriage returns made the
    whole log one line."""

    LOG_INTERVAL_S = 30.0

    def __init__(self, total: int, enabled: bool = True, min_interval_s: float = 0.5):
        self.total, self.enabled, self.min_interval = total, enabled and sys.stderr is not None, min_interval_s
        self.terminal = self.enabled and sys.stderr.isatty()
        if self.enabled and not self.terminal:
            self.min_interval = max(min_interval_s, self.LOG_INTERVAL_S)
        self.t0 = time.perf_counter()
        self.start_done: int | None = None
        self.last = 0.0

    def update(self, done: int, pick_rate: float, sps: float) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if self.start_done is None:
            self.start_done = done - 1
        if now - self.last < self.min_interval and done < self.total:
            return
        self.last = now
        rate = (done - self.start_done) / max(now - self.t0, 1e-9)
        eta = (self.total - done) / rate if rate > 0 else float("inf")
        width = 24
        fill = int(width * done / max(self.total, 1))
        eta_s = time.strftime("%H:%M:%S", time.gmtime(eta)) if math.isfinite(eta) else "--:--:--"
        line = (f"[{'#' * fill}{'.' * (width - fill)}] {done}/{self.total} ep | "
                f"pick rate {pick_rate:7.1f} | {sps:7.0f} steps/s | ETA {eta_s} ")
        sys.stderr.write(f"\r{line}" if self.terminal else f"{line.rstrip()}\n")
        sys.stderr.flush()

    def close(self) -> None:
        if self.terminal and self.start_done is not None:
            sys.stderr.write("\n")
            sys.stderr.flush()
