"""Coordination features (PTG): what each kind's observation says about the other kind's travel, per action."""

from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")
torch.set_num_threads(1)

from resume_check import assert_resume_is_exact  # noqa: E402
from warehouse.compile import load_layout  # noqa: E402
from warehouse.envs.gtp.env import GtpEnv  # noqa: E402
from warehouse.envs.ptg.env import PTGEnv  # noqa: E402
from warehouse.envs.ptg.events import A_IDLE, A_RETIRED  # noqa: E402
from warehouse.errors import WarehouseError  # noqa: E402
from warehouse.learn.config import TrainConfig  # noqa: E402
from warehouse.learn.model import EnvSpec, Learner  # noqa: E402
from warehouse.learn.networks import DistanceActor, ManagerNet  # noqa: E402
from warehouse.learn.policy import load_policy  # noqa: E402

PTG_TINY = Path(__file__).resolve().parent / "data" / "layouts" / "valid" / "ptg_tiny.json"


def _random_play(env, steps, seed):
    """Yield the batch after each of ``steps`` steps of uniformly random valid actions."""
    rng = np.random.default_rng(seed)
    b = env.reset(seed=seed)
    for _ in range(steps):
        acts = {k: np.array([rng.choice(np.flatnonzero(row)) for row in np.asarray(b.mask[k])]) for k in env.kinds}
        b = env.step(acts)
        if b.done:
            return
        yield b


def _expected_from_the_simulator(env):
    """Both channels in metres / the table's scale, from the simulator's own state (not the observations)."""
    sim, V, P = env.sim, env.n_agents["agv"], env.n_agents["picker"]
    di = np.asarray(env.layout.location_dist_index)
    dist = np.asarray(env.layout.dist_m, np.float64)
    scale = dist[:, di].max()
    stand = np.where(sim.tgt >= 0, sim.tgt, sim.cur)
    nearest = dist[di[stand[V:]]][:, di].min(0) / scale                       # [L]
    agv = np.zeros((V, env.n_actions["agv"]))
    agv[:, 1:] = nearest
    picker = np.zeros((P, env.n_actions["picker"]))
    ratio = env.params.picker_speed / env.params.agv_speed
    for p in range(P):
        own = dist[di[sim.cur[V + p]], di]
        for loc in range(env.layout.n_locations):
            travel = [dist[di[sim.cur[v]], di[stand[v]]] * ratio for v in range(V)
                      if sim.agv_state[v] not in (A_IDLE, A_RETIRED) and di[stand[v]] == di[loc]]
            if travel:
                picker[p, 1 + loc] = max(min(travel) - own[loc], 0.0) / scale
    return np.clip(agv, 0, 1), np.clip(picker, 0, 1)


def test_channels_match_the_simulator_state_over_an_episode():
    env = PTGEnv(load_layout("ptg/medium"))
    coordination = env.coordination()
    waits_seen = 0
    for t, b in enumerate(_random_play(env, 240, seed=4)):
        if t % 20:
            continue
        want_agv, want_picker = _expected_from_the_simulator(env)
        np.testing.assert_allclose(coordination.channel("agv", b.obs["agv"]), want_agv, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(coordination.channel("picker", b.obs["picker"]), want_picker, rtol=1e-5, atol=1e-6)
        waits_seen += int((want_picker > 0).sum())
    assert waits_seen > 0          # the picker channel was exercised, not only its zeros


def test_distance_actor_adds_the_gated_coordination_term():
    table = np.array([[0.0, 0.2, 0.9], [0.0, 0.7, 0.1]], np.float32)
    actor = DistanceActor(members=1, obs_dim=4, n_actions=3, hidden=(8,), table_shape=table.shape, coordination=True)
    actor.set_table(table)
    with torch.no_grad():
        w, b = actor.head._layers[-1]
        w.zero_()
        b.zero_()
        b[:, :, 3] = -2.0          # the own-distance gate on d
        b[:, :, 6] = -5.0          # the coordination gate on c
        b[:, :, 8] = 1.0           # ... and on c^2
    c = torch.rand(1, 4, 3)
    position = torch.tensor([[0, 1, 1, 0]], dtype=torch.float32)
    x = torch.cat([torch.randn(1, 4, 4), c, position.unsqueeze(-1)], -1)
    expected = -2.0 * torch.from_numpy(table)[position.long()] - 5.0 * c + c * c
    torch.testing.assert_close(actor(x), expected)


def test_coordination_prior_starts_the_gate_and_needs_its_features():
    env = PTGEnv(load_layout("ptg/medium"))
    model = Learner(TrainConfig(algo="hseac", distance_features=True, coordination_features=True,
                                zone_distance_features=True, zone_coordination_features=True,
                                distance_prior=50.0, coordination_prior=100.0), EnvSpec.of(env))
    for k in env.kinds:
        for bias in (model.workers[k].actor.head.biases[-1][..., env.n_actions[k]:],
                     model.manager.kind_heads[k].biases[-1][..., model.n_choices:]):   # actor, zone head
            assert torch.all(bias[..., 0] == -50.0) and torch.all(bias[..., 3] == -100.0)
            assert torch.all(bias[..., [1, 2, 4, 5]] == 0.0)
    with pytest.raises(WarehouseError, match="distance_features"):
        TrainConfig(algo="iac", coordination_features=True)
    with pytest.raises(WarehouseError, match="coordination_features"):
        TrainConfig(algo="iac", distance_features=True, coordination_prior=10.0)
    with pytest.raises(WarehouseError, match="coordination"):
        Learner(TrainConfig(algo="iac", distance_features=True, coordination_features=True),
                EnvSpec.of(GtpEnv(load_layout("gtp/small"))))


def test_zone_heads_read_the_best_combined_cost_of_each_zone():
    env = PTGEnv(load_layout("ptg/medium"))
    b = None
    for b in _random_play(env, 120, seed=6):
        pass
    cfg = TrainConfig(algo="hseac", distance_features=True, coordination_features=True, zone_distance_features=True,
                      zone_coordination_features=True)
    model = Learner(cfg, EnvSpec.of(env))
    coordination, dist = env.coordination(), env.action_distances()
    for k in env.kinds:
        obs, mask = b.obs[k], np.asarray(b.mask[k]) != 0
        rows = model.zone_distance_rows(k, obs, mask, coordination.channel(k, obs))
        Z = model.n_choices
        assert rows.shape == (len(obs), 2 * Z)
        combined = 0.5 * (dist.table[dist.positions(k, obs)] + coordination.channel(k, obs))
        zone = np.asarray(env.action_zone[k])
        for n in range(len(obs)):
            for z in range(Z):
                inside = mask[n] & (zone == z)
                assert rows[n, z] == pytest.approx(dist.table[dist.positions(k, obs)][n][inside].min() if inside.any()
                                                   else 1.0)
                assert rows[n, Z + z] == pytest.approx(combined[n][inside].min() if inside.any() else 1.0)
    with pytest.raises(WarehouseError, match="zone_distance_features"):
        TrainConfig(algo="hseac", distance_features=True, coordination_features=True, zone_coordination_features=True)


def test_zone_logits_add_both_gated_channels():
    net = ManagerNet(obs_dim=3, n_workers=2, n_choices=2, hidden=(4,), per_worker_values=True,
                     worker_obs={"agv": (2, 3)}, zone_distances=True, zone_channels=2)
    out = torch.tensor([[0.5, -0.5, -2.0, 0.0, 1.0, -3.0, 0.0, 0.0]])   # logits, 3 distance gates, 3 coordination gates
    zone = torch.tensor([[0.25, 0.64, 0.5, 0.09]])                        # distances, then the combined costs
    d, c = zone[:, :2], zone[:, 2:]
    want = out[:, :2] - 2.0 * d + d * d - 3.0 * c
    torch.testing.assert_close(net.zone_logits(out, zone), want)


@pytest.mark.parametrize("algo", ["iac", "hseac", "hseac+zonecoord"])
def test_training_with_coordination_resumes_exactly_and_the_policy_rebuilds(tmp_path, algo):
    def factory():
        return PTGEnv(load_layout(str(PTG_TINY)), n_orders=6)

    algo, _, zone_coordination = algo.partition("+")
    base = dict(layout=str(PTG_TINY), algo=algo, seed=0, zone_coordination_features=bool(zone_coordination), envs=2, lr=1e-3, progress=False, tensorboard=False,
                threads=1, final_window=2, checkpoint_every=1, distance_features=True, coordination_features=True,
                coordination_prior=20.0, zone_distance_features=algo.startswith("h"))
    # the no-op scores 0 on both terms, so a prior favours it: the prior goes with moving workers
    base["goal_noop" if algo.startswith("h") else "worker_noop"] = False
    assert_resume_is_exact(tmp_path, base, env_factory=factory)
    policy = load_policy(tmp_path / "full" / "checkpoints" / "latest.pt")
    env = factory()
    b = env.reset(seed=1)
    policy.reset(env, seed=1)                       # rebuilt from the checkpoint; its spec matches the env's
    for k in env.kinds:   # the policy's channel reads the checkpoint's distances, not zeros
        np.testing.assert_array_equal(policy.model.coordination.channel(k, b.obs[k]), env.coordination().channel(k, b.obs[k]))
    assert any(env.coordination().channel(k, b.obs[k]).any() for k in env.kinds)
    while not b.done:
        b = env.step(policy.act(b.obs, b.mask))
    summary = env.episode_summary()
    assert not summary["truncated"] and summary["lines"] == env.sim.lines_total
