"""Time-limit bootstrapping (``time_limit_bootstrap``): an episode cut by its cap closes its open
transitions on the critics' values of the last observation; one that ends by itself stays terminal."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
torch.set_num_threads(1)

from test_learn_train import GTP_TINY, assert_same_params, params, pick_rates, run_toy, toy_config  # noqa: E402
from toy_env import ToyEnv  # noqa: E402
from warehouse.envs.api import StepBatch, episode_truncated  # noqa: E402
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
    """Wrap every buffer's take(): (buffer, kind, transitions, the pool's observations at the take)."""
    taken = []

    def wrap(buf, which, kind):
        take = buf.take

        def record():
            data = take()
            if data is not None:
                last = {k: trainer.pool.a[f"obs/{k}"].copy() for k in trainer.spec.kinds}
                taken.append((which, kind, data, last))
            return data
        buf.take = record
    for k in trainer.spec.kinds:
        wrap(trainer.bufs[k], "workers", k)
        if trainer.hbufs is not None:
            wrap(trainer.hbufs[k], "goals", k)
    return taken


def gtp_config(algo: str, **kw) -> TrainConfig:
    base = dict(layout=str(GTP_TINY), algo=algo, episodes=2, seed=0, envs=2, update_every=1_000_000,
                progress=False, tensorboard=False, threads=1, checkpoint_every=1000)
    return TrainConfig(**{**base, **kw})


def test_episode_truncated_reads_the_episode_summary_and_takes_a_gtp_end_as_a_cut():
    def batch(done, info):
        return StepBatch(obs={}, mask={}, reward={}, deciding={}, done=done, info=info)
    assert episode_truncated(batch(True, {}))                                   # GTP: no flag, fixed length
    assert episode_truncated(batch(True, {"episode": {"truncated": True}}))     # PTG stopped by its clock
    assert not episode_truncated(batch(True, {"episode": {"truncated": False}}))  # PTG: last order picked
    assert not episode_truncated(batch(False, {}))


@pytest.mark.parametrize("algo, extra", [("seac", {}), ("hseac", {}),
                                         ("hseac", dict(distance_features=True, zone_distance_features=True))])
def test_a_cut_episode_closes_on_the_last_observation_not_as_terminal(tmp_path, algo, extra):
    """One update at the end of the run takes every transition: without the flag the ones open at the cut have
    discount 0; with it none has, and theirs read the env's last observation (the h* goal one-hot kept,
    a distance row's position read again from it)."""
    zero_discounts = {}
    for flag in (False, True):
        trainer = Trainer(gtp_config(algo, time_limit_bootstrap=flag, **extra), tmp_path / str(flag))
        taken = record_takes(trainer)
        trainer.run()
        workers = [t for t in taken if t[0] == "workers"]
        assert len(workers) == len(trainer.spec.kinds)   # one lockstep block, one update at its end
        zero_discounts[flag] = sum(int((d["discount"] == 0).sum()) for _, _, d, _ in taken)
        if not flag:
            continue
        model = trainer.model
        for which, k, data, last in taken:
            stream = data["stream"]
            env, agent = stream // trainer.spec.n_agents[k], stream % trainer.spec.n_agents[k]
            # the last transition of each stream is the one the cut closed
            final = np.array([j == np.flatnonzero(stream == s)[np.argmax(data["seq"][stream == s])]
                              for j, s in enumerate(stream)])
            d = trainer.spec.obs_dim[k]
            if which == "workers":
                assert (data["discount"][final] > 0).all()
                nxt = data["next_obs"][final]
                np.testing.assert_array_equal(nxt[:, :d], last[k][env[final], agent[final]])
                if model.hierarchical:   # the open goal's one-hot rides on
                    np.testing.assert_array_equal(nxt[:, d:d + model.n_choices],
                                                  data["obs"][final][:, d:d + model.n_choices])
                if model.worker_distances:
                    np.testing.assert_array_equal(nxt[:, -1], model.distances.positions(k, nxt[:, :d]))
            else:   # a goal's row: the manager's last view, then the worker's own last observation
                m = trainer.spec.manager_obs_dim
                assert (data["discount"][final] > 0).all()
                np.testing.assert_array_equal(data["next_obs"][final][:, m:m + d], last[k][env[final], agent[final]])
    assert zero_discounts[False] > 0, "no transition was open at the cut: the test shows nothing"
    assert zero_discounts[True] == 0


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
