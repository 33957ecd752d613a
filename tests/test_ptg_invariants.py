"""Incremental bookkeeping against first principles, at every step of random episodes."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from warehouse.envs.ptg.env import PTGEnv
from warehouse.envs.ptg.events import A_IDLE, A_PICKED, A_QUEUED, P_IDLE, P_PICK, P_WAIT
from warehouse.envs.ptg.testing import aisle_ascii, ptg_from_ascii


def expected_masks(env):
    sim = env.sim
    L, nd = sim.L, sim.n_delivery
    m_agv = np.zeros((sim.V, L + 1), np.int8)
    m_agv[:, 0] = 1
    for v in range(sim.V):
        if sim.agv_state[v] != A_IDLE:
            continue
        if sim.agv_remaining[v] > 0:
            m_agv[v, 1 + np.flatnonzero(sim.agv_need[v])] = 1
        else:
            m_agv[v, 1:1 + nd] = 1
    agv_targets = {int(t) for t in sim.agv_tgt if t >= nd}
    pk_targets = {int(t) for t in sim.pk_tgt if t >= 0}
    row = np.zeros(L + 1, np.int8)
    for loc in agv_targets - pk_targets:
        row[loc + 1] = 1
    m_pk = np.zeros((sim.P, L + 1), np.int8)
    m_pk[:, 0] = 1
    for p in range(sim.P):
        if sim.pk_state[p] == P_IDLE:
            m_pk[p, 1:] = row[1:]
    return m_agv, m_pk


def check(env, b):
    sim = env.sim
    m_agv, m_pk = expected_masks(env)
    assert np.array_equal(b.mask["agv"], m_agv)
    assert np.array_equal(b.mask["picker"], m_pk)
    assert np.array_equal(b.deciding["agv"], sim.agv_state == A_IDLE)
    assert np.all(sim.release_t[sim.agv_order[sim.agv_order >= 0]] <= sim.t)
    assert np.array_equal(b.deciding["picker"], (sim.pk_state == P_IDLE) & bool(m_pk[:, 1:].any()))
    # Queues: FIFO of AGVs at their target, at most one being picked, at the head.
    for loc, q in sim.queues.items():
        for k, v in enumerate(q):
            assert sim.agv_tgt[v] == loc and sim.agv_state[v] in (A_QUEUED, A_PICKED)
            assert k == 0 or sim.agv_state[v] == A_QUEUED
        assert sim.loc_queue_len[loc] == sum(sim.agv_state[v] == A_QUEUED for v in q)
    for p in range(sim.P):
        if sim.pk_state[p] == P_PICK:
            v = sim.pk_serving[p]
            assert sim.queues[int(sim.pk_tgt[p])][0] == v and sim.agv_state[v] == A_PICKED
        if sim.pk_state[p] == P_WAIT:
            q = sim.queues.get(int(sim.pk_tgt[p]))
            assert not q or sim.agv_state[q[0]] != A_QUEUED  # would have started picking
    # Picker targets are unique.
    t = sim.pk_tgt[sim.pk_tgt >= 0]
    assert len(set(t.tolist())) == t.size
    # Observation blocks agree with the state.
    cur = np.concatenate((sim.agv_loc, sim.pk_loc))
    tgt = np.concatenate((sim.agv_tgt, sim.pk_tgt))
    tgt = np.where(tgt < 0, cur, tgt)
    blk = b.obs["picker"][0, 6:6 + 6 * (sim.V + sim.P)].reshape(-1, 6)
    assert np.allclose(blk[:, 0:2], env._loc_feat[cur]) and np.allclose(blk[:, 2:4], env._loc_feat[tgt])
    for v in range(sim.V):
        own = b.obs["agv"][v, -env.obs_dim["agv"] + 6 + 6 * (sim.V + sim.P):]
        slots = own[3:].reshape(-1, 3)
        assert int(slots[:, 0].sum()) == sim.agv_remaining[v]
    assert sim.lines_done + sum(int(r) for r in sim.agv_remaining) <= sim.lines_total


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000), aisles=st.integers(1, 4), bays=st.integers(2, 6),
       agvs=st.integers(1, 5), pickers=st.integers(1, 3), p_noop=st.floats(0.0, 0.6),
       poisson=st.booleans(), replenish=st.booleans())
def test_random_episodes_keep_invariants(seed, aisles, bays, agvs, pickers, p_noop, poisson, replenish):
    lay = ptg_from_ascii(aisle_ascii(aisles, bays), n_agvs=agvs, n_pickers=pickers, levels=2,
                         episode_orders=6, lines_per_order={"distribution": "fixed", "value": 3})
    prof = dict(lay.orders)
    if poisson:
        prof["release"] = {"mode": "poisson", "rate_per_hour": 120.0, "initial": 2}
    if replenish:
        prof["replenishment"] = {"probability_per_pick": 0.3, "duration_s": 20.0}
    env = PTGEnv(lay, order_profile=prof)
    rng = np.random.default_rng(seed)
    b = env.reset(seed=seed)
    check(env, b)
    n = 0
    while not b.done:
        a = {}
        for k in env.kinds:
            out = np.zeros(env.n_agents[k], np.int64)
            for i in np.flatnonzero(b.deciding[k]):
                if rng.random() < p_noop:
                    continue
                idx = np.flatnonzero(b.mask[k][i])
                out[i] = idx[rng.integers(idx.size)]
            a[k] = out
        b = env.step(a)
        check(env, b)
        n += 1
        assert n < 20_000
    assert b.info["episode"]["orders"] == 6 or b.info["truncated"]
