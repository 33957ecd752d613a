"""One typed config for every learner. Defaults are the paper's (appendix A).

Field docs (``metadata["help"]``) become ``warehouse train --help``; the resolved
config is saved as ``config.json`` in the run folder and inside every checkpoint.
No torch here: the CLI builds its parser from this module without loading torch.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
from dataclasses import dataclass, field
from typing import Any

from warehouse.errors import WarehouseError
from warehouse.option_values import as_declared

MANAGER_CREDIT = ("worker", "joint")
SCHEDULES = ("constant", "linear")
ALGOS = ("iac", "snac", "seac", "hiac", "hsnac", "hseac")
# Config fields that may change when a run resumes (they do not change what is learnt).
RESUMABLE_CHANGES = ("episodes", "progress", "tensorboard", "checkpoint_every", "threads", "final_window", "env_workers")

# How workers of one kind share: "independent" (a network per agent),
# "shared" (one network per kind), "seac" (a network per agent + shared-experience loss).
SHARING = {"iac": "independent", "snac": "shared", "seac": "seac"}


def _f(default: Any, help: str) -> Any:
    return field(default=default, metadata={"help": help})


_SCALARS = {"str": str, "int": int, "float": float, "bool": bool}


def _typed(name: str, kind: str, value: Any) -> Any:
    """``value`` as the field's annotated type (``option_values.as_declared``; a path is a str, the layer widths
    a tuple of ints), or a WarehouseError naming the field."""
    try:
        if kind == "str" and isinstance(value, os.PathLike):
            return os.fspath(value)
        if kind == "bool | None" and value is None:
            return None
        if kind == "tuple[int, ...]":
            if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
                raise ValueError(f"{name} must be a list of layer widths, got {value!r} ({type(value).__name__})")
            return tuple(as_declared(name, int, v) for v in value)
        return as_declared(name, _SCALARS[kind.removesuffix(" | None")], value)
    except ValueError as exc:
        raise WarehouseError(str(exc)) from None


@dataclass
class TrainConfig:
    layout: str = _f("", "layout JSON (or compiled .npz) to train on")
    algo: str = _f("hseac", "iac | snac | seac | hiac | hsnac | hseac (h* = with the zone manager)")
    episodes: int = _f(10_000, "training episodes (the paper: 10,000)")
    seed: int = _f(0, "master seed: network init, action sampling and every episode's env seed")
    envs: int = _f(32, "environments stepped in lockstep; every forward pass batches all of them")
    env_workers: int = _f(0, "worker processes that step the envs (0 = in this process); results are identical")
    update_every: int = _f(0, "env steps between updates, summed over the lockstep envs (an update every update_every/envs steps of each env); 0 = the paper's 250 on GTP, 100 on PTG")
    gamma: float = _f(0.99, "discount per env step; a k-step macro action is discounted by gamma^k")
    gae_lambda: float = _f(0.96, "GAE lambda, applied once per decision (semi-MDP GAE)")
    lr: float = _f(3e-4, "Adam learning rate (workers and manager)")
    adam_eps: float = _f(1e-3, "Adam epsilon")
    entropy_coef: float = _f(0.01, "entropy bonus coefficient")
    value_coef: float = _f(0.5, "value loss coefficient")
    max_grad_norm: float = _f(0.5, "gradient-norm clip, per agent network (and for the manager)")
    seac_lambda: float = _f(1.0, "SEAC shared-experience loss weight (seac/hseac only)")
    goal_noop: bool = _f(True, "h*: a worker given a zone may also choose the no-op (the paper: only a location in the "
                               "zone; keeping the no-op learnt faster, see benchmarks/results/train_probes_gtp_small.txt)")
    worker_noop: bool = _f(True, "flat learners (iac, snac, seac): a deciding worker may also choose the no-op, waiting "
                                 "for the next event; off: it must pick a location (h*: --no-goal-noop)")
    manager_credit: str = _f("worker", "h*: 'joint' = the paper's eq. 1 as one reward for the manager's joint action, one "
                                       "value; 'worker' = the same reward split by goal: each head is credited with its "
                                       "own worker's goal returns against its own value head (less variance; sums to eq. 1)")
    manager_head_obs: bool | None = field(default=None, metadata={
        "flag": bool, "shown": "on with manager_credit=worker, off with joint",
        "help": "h*: each worker's zone head also reads that worker's own observation (needs manager_credit=worker: "
                "its values are per worker; the paper's heads read the manager's only: --no-manager-head-obs)"})
    zone_slot_actor: bool = _f(False, "h*: each worker's actor has one output per place within a zone (the k-th location "
                                      "of the assigned zone, the same unit for every zone, plus the no-op) instead of one "
                                      "per location, as the paper bounds the worker's action space by max_y |y|; the "
                                      "goal one-hot tells it which zone (an option: the default keeps the per-location "
                                      "outputs Table I was trained with)")
    manager_entropy_coef: float = _f(0.01, "h*: entropy bonus of the manager's zone heads")
    entropy_schedule: str = _f("constant", "constant | linear: the worker and manager entropy bonuses fall linearly "
                                           "to 0 at the last episode (of --episodes: resuming with more stretches the rest)")
    lr_schedule: str = _f("constant", "constant | linear: the learning rate falls linearly to 0 at the last episode")
    time_limit_bootstrap: bool = _f(False, "an episode stopped by its time or step cap (every GTP episode; a PTG one that "
                                           "has not picked its last order) closes its open transitions on the critics' "
                                           "values of the last observation instead of as terminal, as the SEAC reference's "
                                           "use_proper_time_limits bootstraps there (beyond the paper's text, see docs/learners.md)")
    gae_successors: int = _f(0, "each trained decision's GAE sum reaches at least this many of its agent's later "
                                "decisions (or its episode's end): a decision closed near an update waits for them in "
                                "the next updates instead of bootstrapping at once (0 = cut the sum at every update, "
                                "as Table I was trained; beyond the paper's text, see docs/learners.md)")
    distance_features: bool = _f(False, "workers' actors also score each location by its travel distance from the "
                                        "agent (the env's action_distances(); beyond the paper, see docs/learners.md)")
    distance_prior: float = _f(0.0, "with distance features: the gates of the distance terms start at -this (logits per unit "
                                    "of normalised distance) instead of 0, so the first policy already prefers near locations "
                                    "(and near zones): 0 = the plain start; about 50 starts close to the NL heuristic on PTG "
                                    "(beyond the paper, see docs/learners.md)")
    coordination_features: bool = _f(False, "PTG, with distance features: the workers' actors also score each location by the "
                                            "other kind's travel: an AGV by the walk of the nearest picker to it, a picker by "
                                            "how long it would wait there for the AGV headed to it (beyond the paper, see "
                                            "docs/learners.md)")
    coordination_prior: float = _f(0.0, "with coordination features: the gate of the coordination term starts at -this "
                                        "(as distance_prior does for the own-distance term); 0 = the plain start. The no-op "
                                        "scores 0 on both terms, so either prior favours waiting: use them with "
                                        "--no-goal-noop (h*) or --no-worker-noop")
    zone_distance_features: bool = _f(False, "h*: the manager's worker-aware zone heads also score each zone by the "
                                             "distance from the worker to its nearest valid location in that zone "
                                             "(beyond the paper, see docs/learners.md)")
    zone_coordination_features: bool = _f(False, "h*, with zone distance and coordination features: each zone head also "
                                                 "reads, per zone, the best (own distance + coordination quantity) / 2 over "
                                                 "the zone's valid locations, as input and as gated terms (beyond the paper)")
    lookahead: str = _f("", "PTG, with distance features: a rollout planner (e.g. rollout:candidates=5,horizon_s=150,"
                            "future_orders=resampled,future_samples=16) whose tries score each deciding worker's best "
                            "few locations (RolloutCN.candidate_gains: the paired gain in lines over CN's move, in "
                            "standard errors over the draws of the future orders; its positive part / 8); the actors read it as one more "
                            "gated per-location term and, with zone distance features, the zone heads its best per "
                            "zone. Every decision then costs the planner's tries, in training and in play. Zero in an "
                            "--expert's blocks, which do not read it (beyond the paper, see docs/learners.md)")
    lookahead_prior: float = _f(0.0, "with lookahead: the gates of the lookahead term start at +this (logits per unit "
                                     "of the term: a gain of 8 standard errors) instead of 0, so the first policy already "
                                     "takes the moves the tries favour; 0 = the plain start")
    lookahead_base_z: float = _f(0.0, "with lookahead: the lookahead term at each deciding worker's CN move, in "
                                      "standard errors (the term there is this / 8; the tried moves' is their gain): "
                                      "the gates then weigh each gain against this bar, as the planner's depart_z "
                                      "does, and the learner starts from CN's own moves, not from an imitation of "
                                      "them; 0 = CN's move scores 0, as any untried move")
    expert: str = _f("", "a heuristic (e.g. coordinated, rollout, or with options rollout:candidates=2,horizon_s=300; "
                         "`warehouse run --help` lists them) that plays the first "
                         "--expert-episodes episodes: the actors and zone heads learn to imitate its moves (cross-entropy "
                         "in place of the policy gradient), the critics learn its returns; then the learners play and "
                         "training goes on as usual (beyond the paper, see docs/learners.md)")
    expert_episodes: int = _f(0, "episodes the --expert plays, counted in whole lockstep blocks: a block of --envs "
                                 "episodes is the expert's when it starts before this many episodes")
    expert_passes: int = _f(1, "gradient steps on each update batch in the expert's blocks: more than 1 reuses the "
                               "moves of a costly expert (the rollout planner takes minutes per PTG episode)")
    init_from: str = _f("", "a checkpoint (another run's checkpoints/latest.pt) whose networks and observation "
                            "statistics this run starts from; the optimiser, counters and random streams start fresh. "
                            "It must have the same algo, network sizes and feature options (beyond the paper)")
    worker_hidden: tuple[int, ...] = _f((64, 64), "hidden layers of each worker actor and critic")
    manager_hidden: tuple[int, ...] = _f((128, 128, 128), "hidden layers of the manager trunk")
    obs_norm: bool = _f(True, "normalise observations with running mean/std (saved with the model)")
    threads: int = _f(1, "torch intra-op threads (torch.set_num_threads); 1 is fastest for these tiny networks")
    checkpoint_every: int = _f(100, "updates between checkpoints (written at the next episode boundary)")
    final_window: int = _f(50, "pick_rate_final = mean pick rate of the last this-many episodes")
    tensorboard: bool = _f(True, "write TensorBoard event files into OUT/tb")
    progress: bool = _f(True, "progress bar on stderr")

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):   # sweeps' --set and hand-edited config.json reach here unchecked
            setattr(self, f.name, _typed(f.name, f.type, getattr(self, f.name)))
        if self.algo not in ALGOS:
            raise WarehouseError(f"unknown algo {self.algo!r}; choose one of {', '.join(ALGOS)}")
        for name in ("episodes", "envs", "threads", "checkpoint_every", "final_window"):
            if getattr(self, name) < 1:
                raise WarehouseError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.seed < 0:
            raise WarehouseError(f"seed must be >= 0 (numpy's seeds are non-negative), got {self.seed}")
        for f in dataclasses.fields(self):   # --lr inf trained a "done" run of NaN losses
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                raise WarehouseError(f"{f.name} must be a finite number, got {value}")
        for name in ("lr", "adam_eps", "max_grad_norm"):
            if not getattr(self, name) > 0:
                raise WarehouseError(f"{name} must be > 0, got {getattr(self, name)}")
        for name in ("entropy_coef", "value_coef", "seac_lambda", "manager_entropy_coef"):
            if not getattr(self, name) >= 0:
                raise WarehouseError(f"{name} must be >= 0, got {getattr(self, name)}")
        for name in ("worker_hidden", "manager_hidden"):
            if not getattr(self, name) or min(getattr(self, name)) < 1:
                raise WarehouseError(f"{name} must list one or more layer widths >= 1, got {list(getattr(self, name))}")
        if self.env_workers < 0:
            raise WarehouseError(f"env_workers must be >= 0, got {self.env_workers}")
        if self.expert_episodes < 0:
            raise WarehouseError(f"expert_episodes must be >= 0, got {self.expert_episodes}")
        if self.expert_passes < 1:
            raise WarehouseError(f"expert_passes must be >= 1, got {self.expert_passes}")
        if self.expert_episodes and not self.expert:
            raise WarehouseError("expert_episodes needs an expert to play them: --expert NAME (a heuristic)")
        if self.expert and self.env_workers:
            raise WarehouseError("an expert reads the envs' state, so they must step in this process: "
                                 "use --env-workers 0 with --expert")
        if self.update_every < 0:
            raise WarehouseError(f"update_every must be >= 0, got {self.update_every}")
        if self.manager_credit not in MANAGER_CREDIT:
            raise WarehouseError(f"manager_credit must be one of {', '.join(MANAGER_CREDIT)}, got {self.manager_credit!r}")
        for name in ("entropy_schedule", "lr_schedule"):
            if getattr(self, name) not in SCHEDULES:
                raise WarehouseError(f"{name} must be one of {', '.join(SCHEDULES)}, got {getattr(self, name)!r}")
        if self.manager_head_obs is None:   # unset: worker-aware heads go with the per-worker credit they need
            self.manager_head_obs = self.manager_credit == "worker"
        if self.manager_head_obs and self.manager_credit != "worker":
            raise WarehouseError("manager_head_obs needs manager_credit=worker (its values are per worker); "
                                 "with manager_credit=joint leave manager_head_obs unset or false")
        if self.zone_distance_features and self.hierarchical and not self.manager_head_obs:
            raise WarehouseError("zone_distance_features needs the worker-aware zone heads (manager_head_obs, "
                                 "the default with manager_credit=worker): the paper's plain heads have no worker row")
        if self.gae_successors < 0:
            raise WarehouseError(f"gae_successors must be >= 0 (0 = off), got {self.gae_successors}")
        if self.gae_successors and self.hierarchical and self.manager_credit != "worker":
            raise WarehouseError("gae_successors holds decisions back along each worker's chain of goals: it needs "
                                 "manager_credit=worker (the default), not joint")
        if self.time_limit_bootstrap and self.lookahead:
            raise WarehouseError("time_limit_bootstrap has no planner's gains for the rows it reads at the cut: "
                                 "leave --lookahead off with it")
        if self.time_limit_bootstrap and self.hierarchical and self.manager_credit != "worker":
            raise WarehouseError("time_limit_bootstrap bootstraps each goal on its own head's value: it needs "
                                 "manager_credit=worker (the default), not joint")
        if self.distance_prior and not self.distance_features:
            raise WarehouseError("distance_prior sets the start of the distance features' gates: "
                                 "turn on distance_features (--distance-features) or leave it at 0")
        if self.coordination_features and not self.distance_features:
            raise WarehouseError("coordination_features extends the distance features' scoring: turn on "
                                 "distance_features (--distance-features) too")
        if self.coordination_prior and not self.coordination_features:
            raise WarehouseError("coordination_prior sets the start of the coordination term's gate: "
                                 "turn on coordination_features (--coordination-features) or leave it at 0")
        if self.zone_coordination_features and not (self.coordination_features and self.zone_distance_features):
            raise WarehouseError("zone_coordination_features extends the zone distance features with the coordination "
                                 "ones: turn on coordination_features and zone_distance_features too")
        if self.lookahead:
            if not self.distance_features:
                raise WarehouseError("lookahead adds a gated term to the distance features' scoring: turn on "
                                     "distance_features (--distance-features) too")
            if self.env_workers:
                raise WarehouseError("lookahead's planner reads the envs' state, so they must step in this process: "
                                     "use --env-workers 0 with --lookahead")
            if self.lookahead.split(":")[0] != "rollout":
                raise WarehouseError(f"lookahead must be a rollout planner (rollout:KEY=VALUE,...), got {self.lookahead!r}")
        if self.lookahead_base_z and not self.lookahead:
            raise WarehouseError("lookahead_base_z sets the lookahead term at CN's move: "
                                 "give a planner with --lookahead or leave it at 0")
        if not 0.0 <= self.lookahead_base_z <= 8.0:
            raise WarehouseError(f"lookahead_base_z is in standard errors, where the gains are clipped at 8: "
                                 f"give a value in [0, 8], got {self.lookahead_base_z}")
        if self.lookahead_prior and not self.lookahead:
            raise WarehouseError("lookahead_prior sets the start of the lookahead term's gate: "
                                 "give a planner with --lookahead or leave it at 0")
        if not self.worker_noop and self.hierarchical:
            raise WarehouseError("worker_noop is for the flat learners; an h* worker's no-op is goal_noop "
                                 "(--no-goal-noop)")
        if not 0.0 <= self.gamma <= 1.0 or not 0.0 <= self.gae_lambda <= 1.0:
            raise WarehouseError("gamma and gae_lambda must lie in [0, 1]")

    @property
    def hierarchical(self) -> bool:
        return self.algo.startswith("h")

    @property
    def sharing(self) -> str:
        return SHARING[self.algo.removeprefix("h")]

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["worker_hidden"] = list(self.worker_hidden)
        d["manager_hidden"] = list(self.manager_hidden)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "TrainConfig":
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise WarehouseError(f"unknown config field(s): {', '.join(unknown)}")
        return cls(**d)


def add_config_arguments(parser: argparse.ArgumentParser, skip: tuple[str, ...] = ()) -> None:
    """One ``--flag`` per config field, help text from the field docs.

    Defaults are left as None so that an explicit flag can be told apart from
    "not given" (needed when resuming: only explicitly given flags override).
    """
    for f in dataclasses.fields(TrainConfig):
        if f.name in skip:
            continue
        flag = "--" + f.name.replace("_", "-")
        default = f.default
        help_ = f"{f.metadata['help']} (default: {f.metadata.get('shown', default)})"
        if isinstance(default, bool) or f.metadata.get("flag") is bool:
            parser.add_argument(flag, dest=f.name, action=argparse.BooleanOptionalAction, default=None, help=help_)
        elif isinstance(default, tuple):
            parser.add_argument(flag, dest=f.name, type=int, nargs="+", default=None, help=help_)
        else:
            parser.add_argument(flag, dest=f.name, type=type(default), default=None, help=help_)


def overrides_from_args(args: argparse.Namespace) -> dict[str, Any]:
    """The config fields the user gave explicitly on the command line."""
    out = {}
    for f in dataclasses.fields(TrainConfig):
        value = getattr(args, f.name, None)
        if value is not None:
            out[f.name] = tuple(value) if isinstance(f.default, tuple) else value
    return out
