"""Distance features: the env's travel-distance table, positions read from observations, the actor that uses them."""

from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")
torch.set_num_threads(1)

from resume_check import assert_resume_is_exact  # noqa: E402
from toy_env import ToyEnv  # noqa: E402
from warehouse.compile import load_layout  # noqa: E402
from warehouse.envs.gtp.env import GtpEnv  # noqa: E402
from warehouse.envs.ptg.env import PTGEnv  # noqa: E402
from warehouse.errors import WarehouseError  # noqa: E402
from warehouse.learn.config import TrainConfig  # noqa: E402
from warehouse.learn.manager import ZoneIndex, zone_distances  # noqa: E402
from warehouse.learn.model import EnvSpec, Learner  # noqa: E402
from warehouse.learn.networks import DistanceActor, ManagerNet  # noqa: E402
from warehouse.learn.policy import load_policy  # noqa: E402

GTP_TINY = Path(__file__).resolve().parents[1] / "tests" / "data" / "layouts" / "valid" / "gtp_tiny.json"


def _random_steps(env, steps, seed):
    rng = np.random.default_rng(seed)
    b = env.reset(seed=seed)
    for _ in range(steps):
        acts = {}
        for k in env.kinds:
            a = np.zeros(env.n_agents[k], np.int64)
            for i in range(env.n_agents[k]):
                valid = np.flatnonzero(b.mask[k][i])
                a[i] = rng.choice(valid) if b.deciding[k][i] else 0
            acts[k] = a
        b = env.step(acts)
        if b.done:
            break
    return b


def _assert_positions(env, dist, batch, expected):
    """expected: every agent's position, AGVs first."""
    na = env.n_agents["agv"]
    np.testing.assert_array_equal(dist.positions("agv", batch.obs["agv"]), expected[:na])
    np.testing.assert_array_equal(dist.positions("picker", batch.obs["picker"]), expected[na:])


def test_gtp_positions_are_the_agents_cells_and_the_table_counts_grid_steps():
    env = GtpEnv(load_layout("gtp/small"))
    dist = env.action_distances()
    _assert_positions(env, dist, _random_steps(env, 60, seed=3), np.asarray(env._kernel.pos))
    t = dist.table
    assert t.shape == (env.grid_shape[0] * env.grid_shape[1], env.n_actions["agv"])
    assert (t[:, 0] == 0).all() and (t >= 0).all() and (t <= 1).all() and t.max() == 1.0
    loc_cells = np.asarray(env._loc_cell)
    assert (t[loc_cells, 1 + np.arange(loc_cells.size)] == 0).all()      # standing on a location: distance 0
    step = t[t > 0].min()                                                  # one grid step
    R, C = env.grid_shape
    grid = t.reshape(R, C, -1)
    assert np.abs(np.diff(grid, axis=1)).max() <= step * (1 + 1e-6)       # neighbours differ by at most one step
    assert np.abs(np.diff(grid, axis=0)).max() <= step * (1 + 1e-6)


def test_ptg_positions_are_the_agents_aisle_points():
    env = PTGEnv(load_layout("ptg/medium"))
    dist = env.action_distances()
    b = _random_steps(env, 80, seed=5)
    di = np.asarray(env.layout.location_dist_index)
    _assert_positions(env, dist, b, di[env.sim.cur])
    # the table is the layout's travel metres, scaled by the largest
    d = np.asarray(env.layout.dist_m)
    np.testing.assert_allclose(dist.table[:, 1:] * d.max(), d[:, di], rtol=1e-5)


def test_distance_actor_adds_the_gated_distance_to_the_logits():
    table = np.array([[0.0, 0.2, 0.9], [0.0, 0.7, 0.1]], np.float32)
    actor = DistanceActor(members=2, obs_dim=4, n_actions=3, hidden=(8,), table_shape=table.shape)
    actor.set_table(table)
    with torch.no_grad():
        w, b = actor.head._layers[-1]
        w.zero_()
        b.zero_()
        b[:, :, 3] = -2.0          # gate on d: -2 for both members; plain logits 0
    x = torch.randn(2, 5, 5)
    x[..., -1] = torch.tensor([[0, 1, 1, 0, 1], [1, 1, 0, 0, 0]], dtype=torch.float32)
    logits = actor(x)
    expected = -2.0 * torch.from_numpy(table)[x[..., -1].long()]
    torch.testing.assert_close(logits, expected)


def test_training_with_distance_features_saves_the_table_and_resumes_exactly(tmp_path):
    base = dict(layout=str(GTP_TINY), algo="hiac", seed=0, envs=2, lr=1e-3, progress=False, tensorboard=False,
                threads=1, final_window=2, checkpoint_every=1, distance_features=True)
    assert_resume_is_exact(tmp_path, base)
    policy = load_policy(tmp_path / "full" / "checkpoints" / "latest.pt")
    env = GtpEnv(load_layout(str(GTP_TINY)))
    policy.reset(env, seed=0)                                    # the model rebuilt from the checkpoint alone
    want = torch.from_numpy(env.action_distances().table)
    for k in env.kinds:
        torch.testing.assert_close(policy.model.workers[k].actor.basis[..., 0], want)


def test_distance_features_need_an_env_that_has_distances():
    cfg = TrainConfig(layout="toy", algo="iac", distance_features=True)
    with pytest.raises(WarehouseError, match="action_distances"):
        Learner(cfg, EnvSpec.of(ToyEnv()))


# ---- zone distance features: the manager's zone heads -------------------------------------------------------

def test_zone_distances_take_the_nearest_valid_location_of_each_zone():
    dist = np.array([[0.0, 0.5, 0.2, 0.9, 0.4]], np.float32)          # no-op, then four locations
    action_zone = np.array([-1, 0, 0, 1, 2])
    zones = ZoneIndex(action_zone, 4)                                  # zones 0-2 and the delivery zone 3
    mask = np.array([[True, True, False, True, False]])               # location 2 (0.2) is not allowed
    np.testing.assert_array_equal(zone_distances(dist, mask, zones), np.float32([[0.5, 0.9, 1.0, 1.0]]))


def test_zone_logits_add_the_gated_zone_distances():
    net = ManagerNet(6, 2, 3, (8,), per_worker_values=True, worker_obs={"agv": (2, 4)}, zone_distances=True)
    out = torch.zeros(5, 3 + ManagerNet.BASIS)
    out[:, 0] = 1.0                                                    # plain logit of zone 0
    out[:, 3], out[:, 5] = -2.0, 4.0                                   # gates on d and d^2
    d = torch.rand(5, 3)
    expected = -2.0 * d + 4.0 * d * d
    expected[:, 0] += 1.0
    torch.testing.assert_close(net.zone_logits(out, d), expected)
    torch.testing.assert_close(torch.from_numpy(net.zone_logits(out.numpy(), d.numpy())), expected)


def test_acting_gives_zone_heads_the_distances_of_the_agents_own_cells():
    env = GtpEnv(load_layout(str(GTP_TINY)))
    model = Learner(TrainConfig(algo="hseac", zone_distance_features=True), EnvSpec.of(env))
    table, rng, checked = env.action_distances().table, np.random.default_rng(0), 0
    b = env.reset(seed=1)
    for _ in range(60):
        obs = {k: b.obs[k][None] for k in env.kinds}
        mask = {k: (b.mask[k] != 0)[None] for k in env.kinds}
        step = model.act(obs, mask, {k: b.deciding[k][None] for k in env.kinds}, lambda e: env.manager_obs(), rng)
        cells = np.asarray(env._kernel.pos)
        offset = {"agv": 0, "picker": env.n_agents["agv"]}
        for k in env.kinds:
            zones = np.asarray(env.action_zone[k])
            for row, i in enumerate(step.rows[k][1].tolist()):   # brute force, one zone at a time
                d = table[cells[offset[k] + i]]   # position ids are the kernel's cells (test above)
                for z in range(env.n_zones + 1):
                    valid = mask[k][0, i] & (zones == z)
                    want = d[valid].min() if valid.any() else 1.0
                    assert step.zone_dist[k][row, z] == pytest.approx(want)
                    checked += 1
        b = env.step({k: step.actions[k][0] for k in env.kinds})
    assert checked > 50


def test_training_with_zone_distances_resumes_exactly_and_the_checkpoint_carries_the_table(tmp_path):
    base = dict(layout=str(GTP_TINY), algo="hseac", seed=0, envs=2, lr=1e-3, progress=False, tensorboard=False,
                threads=1, final_window=2, checkpoint_every=1, zone_distance_features=True)
    assert_resume_is_exact(tmp_path, base)
    env = GtpEnv(load_layout(str(GTP_TINY)))
    policy = load_policy(tmp_path / "full" / "checkpoints" / "latest.pt")   # rebuilt from the checkpoint alone
    policy.reset(env, seed=0)
    assert policy.model.zone_distances and not policy.model.worker_distances
    torch.testing.assert_close(policy.model.zone_distance_table, torch.from_numpy(env.action_distances().table))


def test_zone_distances_need_the_worker_aware_heads():
    with pytest.raises(WarehouseError, match="worker-aware zone heads"):
        TrainConfig(algo="hiac", zone_distance_features=True, manager_head_obs=False)


def test_distance_prior_starts_the_policy_near_the_nearest_location():
    env = PTGEnv(load_layout("ptg/medium"))
    b = _random_steps(env, 40, seed=2)
    dist = env.action_distances()

    def first_policy(prior):
        model = Learner(TrainConfig(algo="iac", distance_features=True, distance_prior=prior), EnvSpec.of(env))
        obs = b.obs["agv"]
        rows = np.concatenate([obs, dist.positions("agv", obs).astype(np.float32)[:, None]], -1)
        with torch.no_grad():
            logits = model.workers["agv"].actor(torch.from_numpy(rows).unsqueeze(1))   # [agent, 1 row, A]
        return model, logits[:, 0].numpy(), dist.table[dist.positions("agv", obs)]

    _, flat, d = first_policy(0.0)
    assert np.ptp(flat[:, 1:], axis=1).max() < 0.5           # the plain start: near uniform
    model, logits, d = first_policy(50.0)
    gap = logits[:, 1:] - flat[:, 1:]                         # the prior's part: -50 d, up to the tiny init noise
    np.testing.assert_allclose(gap, -50.0 * d[:, 1:], atol=0.5)
    hmodel = Learner(TrainConfig(algo="hseac", distance_features=True, zone_distance_features=True,
                                 distance_prior=50.0), EnvSpec.of(env))
    for k in env.kinds:
        assert torch.all(hmodel.manager.kind_heads[k].biases[-1][..., hmodel.n_choices] == -50.0)
        assert torch.all(hmodel.workers[k].actor.head.biases[-1][..., env.n_actions[k]] == -50.0)
    with pytest.raises(WarehouseError, match="distance_features"):
        TrainConfig(algo="iac", distance_prior=50.0)
