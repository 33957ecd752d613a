"""Generalised advantage estimation over macro-action (semi-MDP) transitions.

A transition j is one decision: reward ``R_j`` already accumulated and
discounted over its k_j steps, ``discount_j = gamma^k_j`` (0 when the episode
ended during it), and the value of the observation at the next decision.

    delta_j = R_j + discount_j * V(next_obs_j) - V(obs_j)
    A_j     = delta_j + discount_j * lambda * A_{next(j)}

``next(j)`` is the agent's following transition when it is in the same batch;
otherwise the sum stops at delta_j (bootstrapping on V(next_obs_j)). Lambda is
applied once per decision, gamma once per env step.
"""

from __future__ import annotations

import numpy as np


def link_chains(stream: np.ndarray, seq: np.ndarray) -> np.ndarray:
    """next[j] = index of the transition with the same stream and seq + 1, else -1."""
    n = len(stream)
    nxt = np.full(n, -1, dtype=np.int64)
    if n == 0:
        return nxt
    order = np.lexsort((seq, stream))
    s, q = stream[order], seq[order]
    follows = (s[1:] == s[:-1]) & (q[1:] == q[:-1] + 1)
    nxt[order[:-1][follows]] = order[1:][follows]
    return nxt


def ready_rows(next_index: np.ndarray, ends: np.ndarray, min_successors: int) -> np.ndarray:
    """Which transitions of a batch can be trained on when each must see at least ``min_successors`` later
    decisions of its chain in its GAE sum: those with that many linked successors, and those whose chain
    reaches its episode's end (a transition marked ``ends``) within the batch. The rest wait for more."""
    nxt = np.where(ends, -1, next_index)
    depth = _chain_depth(nxt)
    last = np.arange(len(nxt))
    cur, active = nxt.copy(), nxt >= 0
    while active.any():   # follow every chain to its last transition in the batch
        last[active] = cur[active]
        cur[active] = nxt[cur[active]]
        active = cur >= 0
    return (depth >= min_successors) | ends[last]


def gae(
    rewards: np.ndarray,
    discounts: np.ndarray,
    values: np.ndarray,
    next_values: np.ndarray,
    next_index: np.ndarray,
    lam: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Advantages and returns (A + V) for a batch of linked transitions (float64)."""
    rewards = np.asarray(rewards, np.float64)
    discounts = np.asarray(discounts, np.float64)
    values = np.asarray(values, np.float64)
    deltas = rewards + discounts * np.asarray(next_values, np.float64) - values
    n = len(rewards)
    adv = np.zeros(n, np.float64)
    # Process each chain from its end backwards: a topological order on "next".
    depth = _chain_depth(next_index)
    carry = (discounts * lam).tolist()
    d = deltas.tolist()
    nxt = next_index.tolist()
    a = [0.0] * n
    for j in np.argsort(depth, kind="stable").tolist():
        k = nxt[j]
        a[j] = d[j] + (carry[j] * a[k] if k >= 0 else 0.0)
    adv[:] = a
    return adv, adv + values


def _chain_depth(next_index: np.ndarray) -> np.ndarray:
    """Number of links from each transition to the end of its chain (0 = last)."""
    n = len(next_index)
    depth = np.zeros(n, np.int64)
    cur = next_index.copy()
    active = cur >= 0
    while active.any():
        depth[active] += 1
        cur[active] = next_index[cur[active]]
        active = cur >= 0
    return depth
