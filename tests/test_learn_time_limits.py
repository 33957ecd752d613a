"""Time-limit bootstrapping (``time_limit_bootstrap``): an episode cut by its cap closes its open
transitions on the critics' values of the last observation; one that ends by itself stays terminal."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
torch.set_num_threads(1)

from test_learn_train import GTP_TINY, assert_same_params, params, pick_rates, run_toy, toy_config  # noqa: E402
from toy_env import ToyEnv  # noqa: E402
from warehouse.envs.api import StepBatch, episode_truncated  # noqa: E402
from warehouse.envs.registry import make_env  # noqa: E402
from warehouse.learn.buffers import KindBuffer  # noqa: E402
from warehouse.learn.gae import link_chains  # noqa: E402
from warehouse.errors import WarehouseError  # noqa: E402
from warehouse.learn.config import TrainConfig  # noqa: E402
from warehouse.learn.trainer import Trainer  # noqa: E402


class FinishingToyEnv(ToyEnv):
    """The toy env, but its episodes end by themselves (as a PTG episode that picks its last order)."""

    def step(self, actions):
        batch = super().step(actions)
        if batch.done:
            batch.info["episode"] = {"truncated": False}
        return batch


def record_takes(trainer: Trainer) -> list[tuple[str, str, dict, dict]]:
    """Wrap every buffer's take(): (buffer, kind, transitions, the pool's arrays at the take and, for a manager,
    ``env_manager_obs``: what each env's manager_obs() gives then)."""
    taken = []

    def wrap(buf, which, kind):
        take = buf.take

        def record():
            data = take()
            if data is not None:
                arrays = {name: x.copy() for name, x in trainer.pool.a.items()}
                if trainer.hbufs is not None:   # what the envs themselves show the manager now
                    arrays["env_manager_obs"] = np.stack([env.manager_obs() for env in trainer.pool.local_envs()])
                taken.append((which, kind, data, arrays))
            return data
        buf.take = record
    for k in trainer.spec.kinds:
        wrap(trainer.bufs[k], "workers", k)
        if trainer.hbufs is not None:
            wrap(trainer.hbufs[k], "goals", k)
    return taken


PTG_TINY = GTP_TINY.parent / "ptg_tiny.json"
PTG_FEATURES = dict(distance_features=True, coordination_features=True, zone_distance_features=True,
                    zone_coordination_features=True)


def run_config(layout, algo: str, **kw) -> TrainConfig:
    base = dict(layout=str(layout), algo=algo, episodes=2, seed=0, envs=2, update_every=1_000_000,
                progress=False, tensorboard=False, threads=1, checkpoint_every=1000)
    return TrainConfig(**{**base, **kw})


def test_episode_truncated_reads_the_episode_summary_and_takes_a_gtp_end_as_a_cut():
    def batch(done, info):
        return StepBatch(obs={}, mask={}, reward={}, deciding={}, done=done, info=info)
    assert episode_truncated(batch(True, {}))                                   # GTP: no flag, fixed length
    assert episode_truncated(batch(True, {"episode": {"truncated": True}}))     # PTG stopped by its clock
    assert not episode_truncated(batch(True, {"episode": {"truncated": False}}))  # PTG: last order picked
    assert not episode_truncated(batch(False, {}))


@pytest.mark.parametrize("layout, algo, extra, env_kw", [
    (GTP_TINY, "seac", {}, {}),
    (GTP_TINY, "hseac", {}, {}),
    (GTP_TINY, "hseac", dict(distance_features=True, zone_distance_features=True), {}),
    (GTP_TINY, "hiac", dict(distance_features=True, zone_distance_features=True), dict(backend="python")),
    (PTG_TINY, "hseac", PTG_FEATURES, dict(max_steps=40)),      # stepped in Python; cut by its step cap
    (PTG_TINY, "iac", dict(distance_features=True, coordination_features=True), dict(max_steps=40)),
])
def test_a_cut_episode_closes_on_the_last_observation_not_as_terminal(tmp_path, layout, algo, extra, env_kw):
    """One update at the end of the run takes every transition: without the flag the ones open at the cut have
    discount 0; with it none has, theirs is gamma^k for the k >= 1 steps they ran, and they read the env's last
    observation: a worker's (the h* goal one-hot kept, the distance row's position and coordination channel read
    again from it), a goal's (the manager's last view, the worker's last observation, its zone read-outs)."""
    zero_discounts = {}
    for flag in (False, True):
        cfg = run_config(layout, algo, time_limit_bootstrap=flag, **extra)
        trainer = Trainer(cfg, tmp_path / str(flag), env_factory=lambda: make_env(layout, **env_kw))
        taken = record_takes(trainer)
        trainer.run()
        assert len([t for t in taken if t[0] == "workers"]) == len(trainer.spec.kinds)   # one block, one update
        assert all(a["truncated"][:2].all() for *_, a in taken), "the episodes were not cut: the test shows nothing"
        zero_discounts[flag] = sum(int((d["discount"] == 0).sum()) for _, _, d, _ in taken)
        if not flag:
            continue
        model = trainer.model
        for which, k, data, a in taken:
            stream = data["stream"]
            env, agent = stream // trainer.spec.n_agents[k], stream % trainer.spec.n_agents[k]
            # the last transition of each stream is the one the cut closed
            final = np.array([j == np.flatnonzero(stream == s)[np.argmax(data["seq"][stream == s])]
                              for j, s in enumerate(stream)])
            steps = np.log(data["discount"][final]) / np.log(cfg.gamma)
            np.testing.assert_allclose(steps, np.round(steps), atol=1e-6)
            assert (np.round(steps) >= 1).all()
            nxt, last = data["next_obs"][final], a[f"obs/{k}"][env[final], agent[final]]
            d = trainer.spec.obs_dim[k]
            if which == "workers":
                np.testing.assert_array_equal(nxt[:, :d], last)
                if model.hierarchical:   # the open goal's one-hot rides on
                    np.testing.assert_array_equal(nxt[:, d:d + model.n_choices],
                                                  data["obs"][final][:, d:d + model.n_choices])
                if model.coordination is not None:
                    start = d + (model.n_choices if model.hierarchical else 0)
                    np.testing.assert_array_equal(nxt[:, start:start + trainer.spec.n_actions[k]],
                                                  model.coordination.channel(k, last))
                if model.worker_distances:
                    np.testing.assert_array_equal(nxt[:, -1], model.distances.positions(k, last))
            else:   # a goal's row: the manager's last view, the worker's own last observation, its zone read-outs
                m = trainer.spec.manager_obs_dim
                np.testing.assert_array_equal(nxt[:, :m], a["env_manager_obs"][env[final]])
                np.testing.assert_array_equal(nxt[:, m:m + d], last)
                if model.zone_distances:
                    mask = a[f"mask/{k}"][env[final], agent[final]].copy()
                    mask[~mask[:, 1:].any(1), 1:] = True
                    coord = model.coordination.channel(k, last) if model.zone_coordination else None
                    np.testing.assert_array_equal(nxt[:, m + d:], model.zone_distance_rows(k, last, mask, coord))
    assert zero_discounts[False] > 0, "no transition was open at the cut: the test shows nothing"
    assert zero_discounts[True] == 0


def test_a_cut_ends_the_agents_chains_so_gae_never_runs_into_the_next_episode():
    buf = KindBuffer(n_envs=1, n_agents=1, obs_dim=2, n_actions=3)
    one = np.ones((1, 1), bool)
    buf.open_new(one, np.zeros((1, 1, 2), np.float32), np.ones((1, 1, 3), bool), np.ones((1, 1), np.int64))
    buf.accumulate(np.ones((1, 1)), 0.9, np.ones(1, bool))
    buf.close_at_cut(0, lambda i: np.full((i.size, 2), 7, np.float32))
    buf.open_new(one, np.zeros((1, 1, 2), np.float32), np.ones((1, 1, 3), bool), np.ones((1, 1), np.int64))
    buf.close_env(0)
    data = buf.take()
    assert data["discount"].tolist() == pytest.approx([0.9, 0.0])
    assert data["next_obs"][0].tolist() == [7, 7]
    assert link_chains(data["stream"], data["seq"]).tolist() == [-1, -1]


def test_an_episode_that_ends_by_itself_stays_terminal(tmp_path):
    cfg = toy_config("hseac", episodes=2, envs=2, update_every=1_000_000, checkpoint_every=1000,
                     time_limit_bootstrap=True)
    trainer = Trainer(cfg, tmp_path, env_factory=FinishingToyEnv)
    taken = record_takes(trainer)
    trainer.run()
    assert sum(int((d["discount"] == 0).sum()) for _, _, d, _ in taken) > 0


def test_bootstrapping_at_the_cut_changes_what_is_learnt_and_resumes_exactly(tmp_path):
    run_toy(toy_config("hseac", episodes=8), tmp_path / "plain")
    full, part = tmp_path / "full", tmp_path / "part"
    run_toy(toy_config("hseac", episodes=8, time_limit_bootstrap=True), full)
    assert any(not torch.equal(a, b) for a, b in zip(params(full / "checkpoints/latest.pt").values(),
                                                     params(tmp_path / "plain/checkpoints/latest.pt").values()))
    run_toy(toy_config("hseac", episodes=4, time_limit_bootstrap=True), part)
    run_toy(toy_config("hseac", episodes=8, time_limit_bootstrap=True), part)
    assert_same_params(params(full / "checkpoints/latest.pt"), params(part / "checkpoints/latest.pt"))
    assert pick_rates(full) == pick_rates(part)


@pytest.mark.parametrize("kw, named", [(dict(algo="hiac", manager_credit="joint"), "manager_credit=worker"),
                                       (dict(algo="iac", distance_features=True, lookahead="rollout"), "lookahead")])
def test_time_limit_bootstrap_refuses_what_it_cannot_value_at_the_cut(kw, named):
    with pytest.raises(WarehouseError, match=named):
        TrainConfig(time_limit_bootstrap=True, **kw)
