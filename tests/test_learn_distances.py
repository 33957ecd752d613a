"""Distance features: the env's travel-distance table, positions read from observations, the actor that uses them."""

import csv
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")
torch.set_num_threads(1)

from toy_env import ToyEnv  # noqa: E402
from warehouse.compile import load_layout  # noqa: E402
from warehouse.envs.gtp.env import GtpEnv  # noqa: E402
from warehouse.envs.ptg.env import PTGEnv  # noqa: E402
from warehouse.errors import WarehouseError  # noqa: E402
from warehouse.learn.checkpoint import load_checkpoint  # noqa: E402
from warehouse.learn.config import TrainConfig  # noqa: E402
from warehouse.learn.model import EnvSpec, Learner  # noqa: E402
from warehouse.learn.networks import DistanceActor  # noqa: E402
from warehouse.learn.policy import load_policy  # noqa: E402
from warehouse.learn.trainer import train  # noqa: E402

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
    train(TrainConfig(episodes=4, **base), tmp_path / "full")
    train(TrainConfig(episodes=2, **base), tmp_path / "part")
    assert train(TrainConfig(episodes=4, **base), tmp_path / "part")["episodes"] == 4   # resumed from 2
    a, b = (load_checkpoint(tmp_path / run / "checkpoints" / "latest.pt")["model"] for run in ("full", "part"))
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    rates = [[r["pick_rate"] for r in csv.DictReader(open(tmp_path / run / "progress.csv", newline=""))]
             for run in ("full", "part")]
    assert len(rates[0]) == 4 and rates[0] == rates[1]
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
