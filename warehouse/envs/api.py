"""The array interface every environment implements (GTP and PTG alike).

Learners, heuristics, the vector env and the PettingZoo face all talk to an env
through this protocol only. Agents are grouped by kind ("agv", "picker"); every
per-agent array is indexed [agent_of_that_kind]. Actions: 0 = no-op (always
legal), action a >= 1 targets location a - 1 of the CompiledLayout (delivery
locations first, then items). Pickers act over the same index space; their
masks simply never allow delivery locations.

Decision points: an agent "decides" when it is not busy. Actions given to busy
agents are ignored (a no-op), so a learner stores a transition only where
``deciding`` was True when it acted, with the reward accumulated in between.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

KINDS: tuple[str, ...] = ("agv", "picker")


@dataclass
class StepBatch:
    """What reset() and step() return. Arrays are owned by the caller (copies)."""

    obs: dict[str, np.ndarray]        # kind -> float32 [n_kind, obs_dim_kind]
    mask: dict[str, np.ndarray]       # kind -> int8 [n_kind, n_actions_kind]; column 0 always 1
    reward: dict[str, np.ndarray]     # kind -> float32 [n_kind]; reward since the previous step
    deciding: dict[str, np.ndarray]   # kind -> bool [n_kind]; True = will take a new target now
    done: bool                        # episode over (terminated or truncated)
    elapsed_s: float = 0.0            # simulated seconds covered by this step
    info: dict[str, Any] = field(default_factory=dict)


def episode_truncated(batch: StepBatch) -> bool:
    """Whether ``batch`` ends its episode by a cap: a PTG episode that picks its last order terminates; one
    stopped by its clock or step cap, and every (fixed-length) GTP episode, which reports no "truncated",
    is truncated. A learner that bootstraps at time limits does it only there."""
    return bool(batch.done) and bool(batch.info.get("episode", {}).get("truncated", True))


class ArrayEnv(Protocol):
    kinds: tuple[str, ...]
    n_agents: dict[str, int]
    obs_dim: dict[str, int]
    n_actions: dict[str, int]
    n_zones: int                          # item zones; delivery locations get zone id n_zones
    action_zone: dict[str, np.ndarray]    # kind -> int32 [n_actions]; -1 for the no-op
    manager_obs_dim: int

    def reset(self, seed: int | None = None) -> StepBatch: ...

    def step(self, actions: dict[str, np.ndarray]) -> StepBatch: ...

    def manager_obs(self) -> np.ndarray: ...   # float32 [manager_obs_dim]

    def state(self) -> np.ndarray: ...         # float32 global state vector

    def pick_rate(self) -> float: ...          # order-lines per simulated hour so far


class Policy(Protocol):
    """Heuristics and trained checkpoints act alike.

    A policy that needs more of the step than observations and masks (a trained
    policy evaluates only the deciding agents, as in training) also defines
    ``act_batch(batch: StepBatch)``; callers go through ``policy_actions``.
    """

    def reset(self, env: ArrayEnv, seed: int | None = None) -> None: ...

    def act(self, obs: dict[str, np.ndarray], mask: dict[str, np.ndarray]) -> dict[str, np.ndarray]: ...


def policy_actions(policy: Policy, batch: StepBatch) -> dict[str, np.ndarray]:
    """The policy's actions for the step that produced ``batch``."""
    act_batch = getattr(policy, "act_batch", None)
    if act_batch is not None:
        return act_batch(batch)
    return policy.act(batch.obs, batch.mask)


def check_action_kinds(actions: Any, kinds: Sequence[str]) -> None:
    """What both array envs refuse before reading an action: not a dict (an array was an IndexError on PTG), or
    a kind it does not have (a misspelt kind would leave its agents' actions unread without a word)."""
    if not isinstance(actions, dict):
        raise ValueError(f"actions must be a dict kind -> int array, got {type(actions).__name__}")  # noqa: TRY004
    unknown = sorted(set(actions) - set(kinds), key=str)
    if unknown:
        raise ValueError(f"actions name unknown kind(s) {unknown}; the kinds are {list(kinds)}")


def out_of_range(kind: str, agent: int, action: Any, n_actions: int) -> ValueError:
    """The refusal of an action outside 0..n_actions-1, in one wording for both envs (``action`` as given:
    a float shows as one, a uint64 past int64 as its value)."""
    shown = f"{action:g}" if isinstance(action, (float, np.floating)) else int(action)
    return ValueError(f"{kind}_{agent}: action {shown} out of range; valid actions are 0..{n_actions - 1}")


RENDER_MODES = ("rgb_array", "ansi")


def checked_render_mode(render_mode: str | None) -> str | None:
    """An array env's ``render_mode`` (what ``render()`` draws by default), refused when the env is made rather
    than at the first ``render()``."""
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(f"render_mode must be 'rgb_array', 'ansi' or None, got {render_mode!r}")
    return render_mode


def require_episode(env: Any) -> None:
    """For the read-outs of an array env (state, pick rate, render, ...): refuse them before the first reset,
    where they would fail on arrays that do not exist yet, with the call that fixes it."""
    if getattr(env, "_rng", None) is None:
        raise RuntimeError(f"{type(env).__name__}: no episode yet; call reset() first")
