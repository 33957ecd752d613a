"""The zone manager of HIAC / HSNAC / HSEAC: goal masks and reward aggregation.

Zones: item zones ``0..n_zones-1`` and the delivery zone ``n_zones`` (from
``env.action_zone[kind]``), so the manager chooses among ``n_zones + 1`` goals.
A deciding worker may be given a zone only if the zone holds at least one
location that the env's mask allows it; the worker then chooses a location
inside that zone: its mask = env mask AND zone, plus the no-op unless
``goal_noop`` is off (the paper's worker "selects a new target location within
the assigned zone"; keeping the no-op learnt faster in our probes). The zone
always holds a valid location, so the mask is never empty.

Manager reward (the paper's eq. 1): a manager decision at step t assigns goals
to the workers choosing at t; its reward is the sum, over those goals, of the
reward each worker earned over the goal's duration (the worker transition's
accumulated, discounted return). The decision's transition discounts by
gamma^(t' - t) to the manager's next decision at t' in the same env.
"""

from __future__ import annotations

import numpy as np


class ZoneIndex:
    """The locations of each zone as one run of a fixed order, so that a per-zone "any valid location" or
    "nearest valid location" over a mask [..., A] is one ``reduceat`` over A instead of a product with the
    [A, Z] one-hot table: that product cost 50 ms per step on PTG Disjoint (32 envs x 16 AGVs x 1,394
    locations x 26 zones) and made HSEAC run there at 35 env steps/s."""

    def __init__(self, action_zone: np.ndarray, n_choices: int):
        action_zone = np.asarray(action_zone, np.int64)
        located = np.flatnonzero(action_zone >= 0)                       # the no-op has zone -1
        self.order = located[np.argsort(action_zone[located], kind="stable")]
        zones = action_zone[self.order]
        self.starts = np.flatnonzero(np.r_[True, zones[1:] != zones[:-1]]) if zones.size else zones
        self.present = zones[self.starts]                               # the zones that hold a location
        self.n_choices = n_choices

    def _spread(self, per_present: np.ndarray, fill, dtype) -> np.ndarray:
        out = np.full((*per_present.shape[:-1], self.n_choices), fill, dtype)
        out[..., self.present] = per_present
        return out

    def any(self, mask: np.ndarray) -> np.ndarray:
        """bool [..., Z]: the zones holding at least one True location of ``mask`` [..., A]."""
        if not self.order.size:
            return np.zeros((*mask.shape[:-1], self.n_choices), bool)
        return self._spread(np.logical_or.reduceat(mask[..., self.order], self.starts, axis=-1), False, bool)

    def min(self, values: np.ndarray, mask: np.ndarray, fill: float) -> np.ndarray:
        """float32 [..., Z]: per zone, the least of ``values`` [..., A] over its True locations; ``fill`` where none."""
        if not self.order.size:
            return np.full((*mask.shape[:-1], self.n_choices), fill, np.float32)
        held = np.where(mask, values, np.float32(fill)).astype(np.float32)[..., self.order]
        return self._spread(np.minimum.reduceat(held, self.starts, axis=-1), fill, np.float32)


def zone_mask(mask: np.ndarray, zones: ZoneIndex) -> np.ndarray:
    """Zones holding at least one valid (non-no-op) location: mask [..., A] -> bool [..., Z]."""
    return zones.any(mask)


def zone_distances(dist: np.ndarray, mask: np.ndarray, zones: ZoneIndex) -> np.ndarray:
    """Distance from each worker to the nearest location of each zone that its mask allows.

    dist [N, A] (the worker's row of the env's distance table, in [0, 1]), mask bool [N, A] -> float32
    [N, Z]; a zone with no valid location gets 1 (the farthest; the zone mask keeps the manager from
    choosing it anyway).
    """
    return zones.min(dist, mask, 1.0)


def zone_best(gain: np.ndarray, mask: np.ndarray, zones: ZoneIndex) -> np.ndarray:
    """The largest gain over each zone's locations that the mask allows, and at least 0 (the gain of a move
    not tried, as most of a zone's are): gain [N, A], mask bool [N, A] -> float32 [N, Z]; a zone with no
    valid location gets 0 (the zone mask keeps the manager from it)."""
    return -zones.min(-np.asarray(gain, np.float32), mask, 0.0)


def zone_slots(action_zone: np.ndarray) -> tuple[np.ndarray, int]:
    """The worker's output unit of each action when its outputs are places within a zone (``zone_slot_actor``).

    Location a of zone z is slot ``u + rank of a among zone z's locations`` (in action order, so the k-th
    rack of every block of one shape is one slot); each action outside the zones (the no-op) has a slot of
    its own before them, ``u`` of them. Returns (slot of each action [A] int64, slot count ``u + max_z |z|``).
    Inside its assigned zone a worker's mask keeps one action per slot, so the softmax over the zone's
    actions is a softmax over slots: the paper's worker policy over at most ``max_y |y|`` locations.
    """
    action_zone = np.asarray(action_zone, np.int64)
    slots = np.empty(action_zone.shape, np.int64)
    unzoned = np.flatnonzero(action_zone < 0)
    slots[unzoned] = np.arange(unzoned.size)
    widest = 0
    for z in np.unique(action_zone[action_zone >= 0]):
        members = np.flatnonzero(action_zone == z)
        slots[members] = unzoned.size + np.arange(members.size)
        widest = max(widest, members.size)
    return slots, int(unzoned.size + widest)


def restrict_to_zone(mask: np.ndarray, action_zone: np.ndarray, zone: np.ndarray,
                     keep_noop: bool = False) -> np.ndarray:
    """Worker mask inside its goal: env mask AND (action in zone); the no-op (zone -1) only if kept."""
    inside = action_zone == zone[..., None]
    if keep_noop:
        inside[..., 0] = True
    return mask & inside


def one_hot(zone: np.ndarray, n_choices: int) -> np.ndarray:
    """[..., n_choices] float32; rows for zone -1 (no goal) are zero."""
    out = np.zeros((*zone.shape, n_choices), np.float32)
    idx = np.nonzero(zone >= 0)
    out[(*idx, zone[idx])] = 1.0
    return out


class ManagerBuffer:
    """Manager decisions whose reward is still being earned by their goals."""

    def __init__(self, gamma: float):
        self.gamma = gamma
        self.records: dict[int, dict] = {}
        self.last: dict[int, int] = {}   # env -> its latest decision, waiting for the next one
        self.next_id = 0
        self.seq: dict[int, int] = {}

    def decide(self, env: int, t: int, obs: np.ndarray, zones: np.ndarray, zmask: np.ndarray) -> int:
        """Record a decision at step t of env; zones [W] (-1 = no goal), zmask [W, Z]."""
        prev = self.last.get(env)
        if prev is not None:
            rec = self.records[prev]
            rec["next_obs"] = obs
            rec["discount"] = self.gamma ** (t - rec["t"])
        rid = self.next_id
        self.next_id += 1
        self.seq[env] = self.seq.get(env, 0) + 1
        self.records[rid] = {"env": env, "t": t, "seq": self.seq[env], "obs": obs, "zones": zones,
                             "zmask": zmask, "reward": 0.0, "pending": int((zones >= 0).sum()),
                             "discount": None, "next_obs": None}
        self.last[env] = rid
        return rid

    def add_rewards(self, ids: np.ndarray, rewards: np.ndarray) -> None:
        """Goals finished: credit each worker's macro-action return to the decision that set it."""
        for rid, r in zip(ids.tolist(), rewards.tolist()):
            if rid < 0:
                continue
            rec = self.records[rid]
            rec["reward"] += r
            rec["pending"] -= 1

    def end_episode(self, env: int) -> None:
        prev = self.last.pop(env, None)
        if prev is not None:
            rec = self.records[prev]
            rec["discount"] = 0.0
            rec["next_obs"] = np.zeros_like(rec["obs"])

    def __len__(self) -> int:
        return len(self.records)

    def take(self) -> dict[str, np.ndarray] | None:
        """Complete decisions (all goals over, next decision known), oldest first."""
        done = [rid for rid, r in self.records.items() if r["pending"] == 0 and r["discount"] is not None]
        if not done:
            return None
        recs = [self.records.pop(rid) for rid in done]
        return {
            "obs": np.stack([r["obs"] for r in recs]),
            "next_obs": np.stack([r["next_obs"] for r in recs]),
            "zones": np.stack([r["zones"] for r in recs]),
            "zmask": np.stack([r["zmask"] for r in recs]),
            "reward": np.array([r["reward"] for r in recs]),
            "discount": np.array([r["discount"] for r in recs]),
            "stream": np.array([r["env"] for r in recs], np.int64),
            "seq": np.array([r["seq"] for r in recs], np.int64),
        }
