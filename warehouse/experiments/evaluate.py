"""Run N seeded episodes of a policy on a layout; per-episode results and mean ± 95% CI.

Episode ``i`` uses seed ``seed + i`` for both the env and the policy, so any single
episode can be replayed. The CI is the Student-t interval of the mean over
episodes (half-width ``t_{0.975, n-1} * sd / sqrt(n)``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from warehouse.envs.api import policy_actions

SUMMARY_METRICS = ("pick_rate", "deliveries", "clashes", "stucks",
                   # PTG (warehouse.envs.ptg): summarised when the episode stats carry them
                   "picker_utilisation", "agv_wait_s_per_line", "picker_distance_m", "agv_distance_m",
                   "duration_s")


def t_critical(df: int, ci: float = 0.95) -> float:
    """Two-sided Student-t critical value (scipy when present, else a Cornish-Fisher series)."""
    if df < 1:
        return float("nan")
    try:
        from scipy.stats import t
        return float(t.ppf(0.5 + ci / 2, df))
    except ImportError:  # pragma: no cover - scipy is a test extra
        pass
    p = 0.5 + ci / 2
    # normal quantile (Acklam-style rational approximation is overkill here: bisection on erf)
    lo, hi = 0.0, 10.0
    for _ in range(80):
        mid = (lo + hi) / 2
        if 0.5 * (1 + math.erf(mid / math.sqrt(2))) < p:
            lo = mid
        else:
            hi = mid
    z = lo
    g1 = (z ** 3 + z) / 4
    g2 = (5 * z ** 5 + 16 * z ** 3 + 3 * z) / 96
    g3 = (3 * z ** 7 + 19 * z ** 5 + 17 * z ** 3 - 15 * z) / 384
    g4 = (79 * z ** 9 + 776 * z ** 7 + 1482 * z ** 5 - 1920 * z ** 3 - 945 * z) / 92160
    return z + g1 / df + g2 / df ** 2 + g3 / df ** 3 + g4 / df ** 4


class MeanCI(NamedTuple):
    """A sample's mean with the half-width of its t confidence interval (mean ± half_width) and its sd."""

    mean: float
    half_width: float
    sd: float


def mean_ci(values, ci: float = 0.95) -> MeanCI:
    """(mean, CI half-width, sample sd), named: not (mean, low, high)."""
    x = np.asarray(values, dtype=np.float64)
    n = x.size
    if n == 0:
        return MeanCI(float("nan"), float("nan"), float("nan"))
    mean = float(x.mean())
    if n == 1:
        return MeanCI(mean, float("nan"), float("nan"))
    sd = float(x.std(ddof=1))
    return MeanCI(mean, t_critical(n - 1, ci) * sd / math.sqrt(n), sd)


@dataclass
class EvalResult:
    layout: str
    policy: str
    seed: int
    episodes: list[dict[str, Any]] = field(default_factory=list)
    wall_seconds: float = 0.0

    @property
    def steps(self) -> int:
        return int(sum(e["steps"] for e in self.episodes))

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = {"layout": self.layout, "policy": self.policy, "seed": self.seed,
                               "episodes": len(self.episodes), "steps": self.steps,
                               "wall_seconds": round(self.wall_seconds, 3),
                               "steps_per_second": round(self.steps / self.wall_seconds, 1) if self.wall_seconds else None}
        if any("truncated" in e for e in self.episodes):   # PTG: an episode cut by its time or step cap
            out["truncated_episodes"] = sum(bool(e.get("truncated")) for e in self.episodes)
        for m in SUMMARY_METRICS:
            vals = [e[m] for e in self.episodes if m in e]
            if vals:
                mean, hw, sd = mean_ci(vals)
                # one episode has no spread: null, not NaN, which strict JSON parsers refuse
                out[f"{m}_mean"], out[f"{m}_ci95"], out[f"{m}_std"] = (
                    v if math.isfinite(v) else None for v in (mean, hw, sd))
        return out


def run_episode(env, policy, seed: int) -> dict[str, Any]:
    t0 = time.perf_counter()
    batch = env.reset(seed=seed)
    policy.reset(env, seed=seed)
    while not batch.done:
        batch = env.step(policy_actions(policy, batch))
    stats = dict(batch.info.get("episode") or env.episode_stats())
    stats.setdefault("pick_rate", env.pick_rate())
    stats["seed"] = seed
    stats["wall_seconds"] = time.perf_counter() - t0
    return stats


def evaluate(layout, policy, *, episodes: int, seed: int = 0, env_kwargs: dict | None = None,
             progress: Callable[[int, int, dict], None] | None = None) -> EvalResult:
    """``layout``: anything ``make_env`` takes, or a ready env; ``policy``: a name or a Policy."""
    from warehouse.envs.registry import make_env
    from warehouse.heuristics import make_policy

    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    env = layout if hasattr(layout, "step") and hasattr(layout, "reset") else make_env(layout, **(env_kwargs or {}))
    name = policy if isinstance(policy, str) else type(policy).__name__
    if isinstance(policy, str):
        policy = make_policy(policy, paradigm=getattr(env, "paradigm", None))
    result = EvalResult(layout=getattr(getattr(env, "layout", None), "name", str(layout)), policy=name, seed=seed)
    t0 = time.perf_counter()
    for i in range(episodes):
        stats = run_episode(env, policy, seed + i)
        stats["episode"] = i
        result.episodes.append(stats)
        if progress is not None:
            progress(i + 1, episodes, stats)
    result.wall_seconds = time.perf_counter() - t0
    return result
