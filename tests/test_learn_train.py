"""Training end to end: every algorithm learns, checkpoints round-trip, resume is bit-exact."""

import csv
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")
torch.set_num_threads(1)

from toy_env import ToyEnv, random_valid_pick_rate  # noqa: E402
from warehouse.errors import WarehouseError  # noqa: E402
from warehouse.learn.checkpoint import load_checkpoint  # noqa: E402
from warehouse.learn.config import ALGOS, TrainConfig  # noqa: E402
from warehouse.learn.policy import load_policy  # noqa: E402
from warehouse.learn.trainer import Trainer, train  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
GTP_TINY = REPO / "tests" / "data" / "layouts" / "valid" / "gtp_tiny.json"


def toy_config(algo: str, **kw) -> TrainConfig:
    base = dict(layout="toy", algo=algo, episodes=8, seed=0, envs=2, update_every=20, lr=1e-2,
                progress=False, tensorboard=False, threads=1, final_window=20, checkpoint_every=1)
    return TrainConfig(**{**base, **kw})


def run_toy(cfg: TrainConfig, out: Path, **kw) -> dict:
    return train(cfg, out, env_factory=ToyEnv, **kw)


def params(path: Path) -> dict:
    return load_checkpoint(path)["model"]


def assert_same_params(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for k in a:
        assert torch.equal(a[k], b[k]), k


def pick_rates(out: Path) -> list[float]:
    with open(out / "progress.csv", newline="") as fh:
        return [float(r["pick_rate"]) for r in csv.DictReader(fh)]


@pytest.fixture(scope="module")
def random_rate() -> float:
    return random_valid_pick_rate(ToyEnv(), episodes=40, seed=0)


@pytest.mark.parametrize("algo", ALGOS)
def test_every_algorithm_beats_random_valid_actions(tmp_path, algo, random_rate):
    # Toy env (tests/toy_env.py), 60-step episodes: random valid actions make about 275 lines/h;
    # 80 episodes are enough for every algorithm to reach about 335-355 with seeds 0 and 1.
    res = run_toy(toy_config(algo, episodes=80, envs=4, update_every=80, checkpoint_every=1000), tmp_path)
    assert res["status"] == "done"
    assert res["pick_rate_final"] > 1.1 * random_rate, (res["pick_rate_final"], random_rate)


@pytest.mark.parametrize("manager", [dict(manager_credit="joint", manager_head_obs=False),
                                     dict(manager_head_obs=False)])
def test_other_manager_variants_beat_random_valid_actions(tmp_path, random_rate, manager):
    res = run_toy(toy_config("hiac", episodes=80, envs=4, update_every=80, checkpoint_every=1000, **manager),
                  tmp_path)
    assert res["pick_rate_final"] > 1.1 * random_rate, (res["pick_rate_final"], random_rate)


@pytest.mark.parametrize("head_obs", [False, True])
def test_worker_credit_goals_mirror_the_workers_macro_actions(tmp_path, head_obs):
    """Per-worker manager credit: one goal transition per worker choice, with that choice's reward and
    discount, so the goal rewards of an episode sum to the joint eq. 1 rewards."""
    cfg = toy_config("hiac", episodes=2, envs=2, update_every=10_000, checkpoint_every=1000,
                     manager_head_obs=head_obs)
    trainer = Trainer(cfg, tmp_path, env_factory=ToyEnv)
    taken = {"heads": [], "workers": []}

    def recording(buf, kind, into):
        take = buf.take

        def record():
            data = take()
            if data is not None:
                taken[into].append((kind, data))
            return data
        return record
    for k in trainer.spec.kinds:
        trainer.hbufs[k].take = recording(trainer.hbufs[k], k, "heads")
        trainer.bufs[k].take = recording(trainer.bufs[k], k, "workers")
    trainer.run()

    def rows(which):
        return sorted((k, int(s), int(q), round(float(r), 9), round(float(d), 9)) for k, data in taken[which]
                      for s, q, r, d in zip(data["stream"], data["seq"], data["reward"], data["discount"]))
    assert taken["heads"], "no goal transitions were stored"
    assert rows("heads") == rows("workers")
    assert any(r[3] != 0 for r in rows("heads"))
    mdim = trainer.spec.manager_obs_dim
    for k, h in taken["heads"]:
        assert h["mask"][np.arange(len(h["act"])), h["act"]].all()         # the given zone was allowed
        assert h["obs"].shape[1] == mdim + (trainer.spec.obs_dim[k] if head_obs else 0)


def test_worker_aware_heads_need_worker_credit():
    with pytest.raises(WarehouseError, match="manager_credit=worker"):
        TrainConfig(algo="hiac", manager_credit="joint", manager_head_obs=True)
    # unset, the heads follow the credit: worker-aware with worker credit, plain with joint credit
    assert TrainConfig(algo="hiac").manager_head_obs is True
    assert TrainConfig(algo="hiac", manager_credit="joint").manager_head_obs is False
    assert TrainConfig.from_dict(TrainConfig(manager_credit="joint").to_dict()).manager_head_obs is False


def test_checkpoint_from_before_manager_credit_loads_as_joint_credit(tmp_path):
    run_toy(toy_config("hiac", manager_credit="joint", manager_head_obs=False, episodes=2), tmp_path)
    path = tmp_path / "checkpoints" / "latest.pt"
    raw = torch.load(path, weights_only=True)
    for name in ("manager_credit", "manager_entropy_coef", "manager_head_obs"):
        del raw["config"][name]
    old = tmp_path / "old.pt"
    torch.save(raw, old)
    policy = load_policy(old)
    assert policy.config.manager_credit == "joint"
    assert policy.config.manager_entropy_coef == policy.config.entropy_coef
    assert_same_params(policy.model.state_dict(), raw["model"])


def test_run_folder_contract(tmp_path):
    res = run_toy(toy_config("hseac", episodes=6, tensorboard=True), tmp_path)
    final = json.loads((tmp_path / "final.json").read_text())
    assert final["status"] == "done" and final["episodes"] == 6
    rates = pick_rates(tmp_path)
    assert len(rates) == 6
    assert final["pick_rate_final"] == pytest.approx(np.mean(rates))
    assert res == final
    config = json.loads((tmp_path / "config.json").read_text())
    assert config["algo"] == "hseac" and config["seed"] == 0
    assert (tmp_path / "checkpoints" / "latest.pt").is_file()
    assert final["checkpoint"] == "checkpoints/latest.pt"   # relative to the run folder, wherever it is read
    assert any((tmp_path / "tb").iterdir())
    header = (tmp_path / "progress.csv").read_text().splitlines()[0].split(",")
    for col in ("episode", "env_steps", "pick_rate", "sps", "loss_policy", "loss_value", "entropy",
                "loss_manager_policy"):
        assert col in header
    # a finished run called again returns its final metrics without training
    assert run_toy(toy_config("hseac", episodes=6), tmp_path) == final


def test_checkpoint_round_trip_weights_only(tmp_path):
    run_toy(toy_config("seac", episodes=4), tmp_path)
    path = tmp_path / "checkpoints" / "latest.pt"
    raw = torch.load(path, weights_only=True)   # only tensors and primitive containers
    assert raw["format"] == "warehouse-learn-checkpoint"
    assert raw["counters"]["episodes"] == 4
    assert len(raw["pick_rates"]) == 4
    policy = load_policy(path)
    assert_same_params(policy.model.state_dict(), raw["model"])
    t = Trainer(toy_config("seac", episodes=4), tmp_path, env_factory=ToyEnv)
    assert_same_params(t.model.state_dict(), raw["model"])
    assert t.opt.state_dict()["state"].keys() == raw["optimizer"]["state"].keys()
    assert t.sampler.bit_generator.state == raw["rng"]["sampler"]


@pytest.mark.parametrize("algo, extra", [("seac", {}), ("hseac", {}), ("hiac", {"manager_head_obs": False})])
def test_resume_equals_uninterrupted_run(tmp_path, algo, extra):
    full, part = tmp_path / "full", tmp_path / "part"
    run_toy(toy_config(algo, episodes=8, **extra), full)
    first = run_toy(toy_config(algo, episodes=4, **extra), part)          # stops after 4 episodes ...
    assert first["episodes"] == 4
    second = run_toy(toy_config(algo, episodes=8, **extra), part)         # ... and resumes to 8
    assert second["episodes"] == 8
    assert_same_params(params(full / "checkpoints/latest.pt"), params(part / "checkpoints/latest.pt"))
    assert pick_rates(full) == pick_rates(part)
    a, b = load_checkpoint(full / "checkpoints/latest.pt"), load_checkpoint(part / "checkpoints/latest.pt")
    assert a["rng"]["sampler"] == b["rng"]["sampler"]
    assert a["counters"]["env_steps"] == b["counters"]["env_steps"]
    assert a["counters"]["updates"] == b["counters"]["updates"]


def test_sigterm_saves_a_checkpoint_and_resume_is_exact(tmp_path):
    full, part = tmp_path / "full", tmp_path / "part"
    run_toy(toy_config("hiac", episodes=8, checkpoint_every=1000), full)

    def kill_at_4(trainer):
        if trainer.episodes == 4:
            os.kill(os.getpid(), signal.SIGTERM)

    t = Trainer(toy_config("hiac", episodes=8, checkpoint_every=1000), part, env_factory=ToyEnv, on_episodes=kill_at_4)
    res = t.run()
    assert res["status"] == "interrupted" and res["episodes"] == 4 and res["signal"] == signal.SIGTERM
    assert not (part / "final.json").exists()
    assert load_checkpoint(part / "checkpoints/latest.pt")["counters"]["episodes"] == 4
    res = run_toy(toy_config("hiac", episodes=8, checkpoint_every=1000), part)
    assert res["status"] == "done"
    assert_same_params(params(full / "checkpoints/latest.pt"), params(part / "checkpoints/latest.pt"))
    assert pick_rates(full) == pick_rates(part)


def test_linear_schedules_fall_to_zero_over_the_run_and_resume_exactly(tmp_path, monkeypatch):
    import warehouse.learn.trainer as trainer_module

    sched = dict(entropy_schedule="linear", lr_schedule="linear", episodes=8, checkpoint_every=1000)
    cfg = toy_config("hseac", **sched)
    lrs, coefs = [], {"worker": [], "manager": []}   # lr after each block; entropy coefficients of every loss

    def spy(name, loss_fn, index):
        def wrapped(*args):
            coefs[name].append(args[index])
            return loss_fn(*args)
        return wrapped

    monkeypatch.setattr(trainer_module, "worker_loss", spy("worker", trainer_module.worker_loss, 9))
    monkeypatch.setattr(trainer_module, "manager_head_loss", spy("manager", trainer_module.manager_head_loss, 6))
    full = tmp_path / "full"
    Trainer(cfg, full, env_factory=ToyEnv, on_episodes=lambda t: lrs.append(t.opt.param_groups[0]["lr"])).run()
    # a block of 2 envs runs episodes n .. n+2 under the factor 1 - n/8
    assert lrs == [pytest.approx(cfg.lr * (1 - n / 8)) for n in range(0, 8, 2)]
    for name, start in (("worker", cfg.entropy_coef), ("manager", cfg.manager_entropy_coef)):
        assert coefs[name][0] == pytest.approx(start) and coefs[name][-1] == pytest.approx(start * 2 / 8)
        assert coefs[name] == sorted(coefs[name], reverse=True) and len(set(coefs[name])) == 4
    # stopped by SIGTERM after 4 episodes and resumed: the same run
    part = tmp_path / "part"

    def kill_at_4(trainer):
        if trainer.episodes == 4:
            os.kill(os.getpid(), signal.SIGTERM)

    Trainer(toy_config("hseac", **sched), part, env_factory=ToyEnv, on_episodes=kill_at_4).run()
    run_toy(toy_config("hseac", **sched), part)
    assert_same_params(params(full / "checkpoints/latest.pt"), params(part / "checkpoints/latest.pt"))
    assert pick_rates(full) == pick_rates(part)
    with pytest.raises(WarehouseError, match="lr_schedule must be one of"):
        toy_config("iac", lr_schedule="cosine")


def test_a_second_trainer_on_a_busy_folder_is_refused_until_the_first_is_gone(tmp_path):
    (tmp_path / "run").mkdir()   # an existing folder is locked before its checkpoint is read, a new one by run()
    first = Trainer(toy_config("iac", episodes=2), tmp_path / "run", env_factory=ToyEnv)
    with pytest.raises(WarehouseError, match="another trainer is running in this folder"):
        Trainer(toy_config("iac", episodes=2), tmp_path / "run", env_factory=ToyEnv).run()
    first.run()   # its lock outlived the refusal; run() frees it at the end
    assert run_toy(toy_config("iac", episodes=4), tmp_path / "run")["episodes"] == 4
    # a killed trainer frees the folder with its process (the lock is an flock on an open file)
    config = json.dumps(toy_config("iac", episodes=8).to_dict())
    code = ("import json, sys, time; sys.path.insert(0, 'tests'); from toy_env import ToyEnv; "
            "from warehouse.learn.config import TrainConfig; from warehouse.learn.trainer import Trainer; "
            f"t = Trainer(TrainConfig.from_dict(json.loads({config!r})), {str(tmp_path / 'run')!r}, "
            "env_factory=ToyEnv); print('locked', flush=True); time.sleep(60)")
    env = {**os.environ, "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    holder = subprocess.Popen([sys.executable, "-c", code], cwd=REPO, env=env, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(WarehouseError, match=rf"another trainer .* \(pid {holder.pid}\)"):
            Trainer(toy_config("iac", episodes=8), tmp_path / "run", env_factory=ToyEnv)
    finally:
        holder.kill()
        holder.wait()
    assert run_toy(toy_config("iac", episodes=6), tmp_path / "run")["episodes"] == 6


def test_cli_on_a_busy_folder_says_another_trainer_is_running_first(tmp_path, capsys):
    # before the first trainer's checkpoint, --resume without a layout said "LAYOUT is required"; after a
    # finished run's it said "nothing to train" too
    from warehouse import folder_lock
    out = tmp_path / "run"
    out.mkdir()
    with folder_lock.held(out, folder_lock.TRAINER_LOCK, folder_lock.TRAINER_BUSY):
        code, _, err = _cli(capsys, "train", "--out", str(out), "--resume")
    assert code == 1 and "another trainer is running in this folder" in err and "LAYOUT" not in err
    assert err.count("\n") == 1


@pytest.mark.parametrize("field, value, words", [
    ("lr", "abc", "lr must be a number, got 'abc' (str)"),
    ("episodes", 2.5, "episodes must be an integer"),
    ("episodes", True, "episodes must be an integer"),
    ("distance_features", 1, "distance_features must be true or false"),
    ("worker_hidden", "64", "worker_hidden must be a list of layer widths"),
    ("layout", 3, "layout must be a string"),
    ("seed", -1, "seed must be >= 0"),          # numpy's error, deep in the first reset, did not name --seed
    ("lr", -1, "lr must be > 0"),               # torch's "Invalid learning rate" at the optimiser
    ("worker_hidden", [0], "worker_hidden must list one or more layer widths >= 1"),   # built 0-wide layers
])
def test_config_fields_of_the_wrong_type_are_refused_by_name(field, value, words):
    # a sweep's --set KEY=VALUE and a hand-edited config.json arrive as JSON values, not argparse types
    with pytest.raises(WarehouseError) as err:
        TrainConfig.from_dict({"layout": "x", field: value})
    assert words in str(err.value)


def test_config_takes_integral_numbers_and_paths_as_their_fields_types(tmp_path):
    cfg = TrainConfig(layout=tmp_path / "x.json", episodes=3.0, lr=1, worker_hidden=[32, 32.0])
    assert (cfg.layout, cfg.episodes, cfg.lr, cfg.worker_hidden) == (str(tmp_path / "x.json"), 3, 1.0, (32, 32))
    assert type(cfg.episodes) is int and type(cfg.lr) is float


def test_progress_rows_after_the_checkpoint_are_replayed_not_duplicated(tmp_path):
    run_toy(toy_config("iac", episodes=4, checkpoint_every=1000), tmp_path)
    # simulate a crash after the checkpoint: extra rows exist that the checkpoint does not know
    ckpt = tmp_path / "checkpoints/latest.pt"
    data = torch.load(ckpt, weights_only=True)
    data["counters"]["episodes"] = 2  # pretend the checkpoint was taken after 2 episodes
    torch.save(data, ckpt)
    t = Trainer(toy_config("iac", episodes=4), tmp_path, env_factory=ToyEnv)
    assert t.episodes == 2
    fh, _ = t._open_progress()
    fh.close()
    assert len(pick_rates(tmp_path)) == 2


@pytest.mark.parametrize("tail", ["1", "2,0", "3", ",", "\x00\x00"])
def test_a_torn_or_damaged_progress_row_is_dropped_on_resume(tmp_path, tail):
    # "1" or "2,0" (the start of a row torn by a kill mid-flush) stayed as a bogus row, since their episode is
    # at or below the checkpoint's; "," or NUL bytes were a traceback on int("")
    run_toy(toy_config("iac", episodes=2), tmp_path)
    path = tmp_path / "progress.csv"
    path.write_text(path.read_text() + tail)
    t = Trainer(toy_config("iac", episodes=4), tmp_path, env_factory=ToyEnv)
    fh, _ = t._open_progress()
    fh.close()
    t.close()
    assert [int(r["episode"]) for r in csv.DictReader(path.open(newline=""))] == [1, 2]



def test_progress_rows_end_in_lf_like_the_sweeps_and_an_older_runs_crlf_is_rewritten_on_resume(tmp_path):
    run_toy(toy_config("iac", episodes=2), tmp_path)
    path = tmp_path / "progress.csv"
    assert b"\r" not in path.read_bytes() and path.read_bytes().count(b"\n") == 3
    path.write_bytes(path.read_bytes().replace(b"\n", b"\r\n"))   # as runs made before this change wrote it
    run_toy(toy_config("iac", episodes=4), tmp_path)
    assert b"\r" not in path.read_bytes() and [int(r["episode"]) for r in csv.DictReader(path.open(newline=""))] == [1, 2, 3, 4]

def test_a_resumed_run_killed_before_its_first_flush_keeps_its_progress_rows(tmp_path):
    run_toy(toy_config("iac", episodes=4, checkpoint_every=1000), tmp_path)
    before = (tmp_path / "progress.csv").read_text()
    t = Trainer(toy_config("iac", episodes=6), tmp_path, env_factory=ToyEnv)
    fh, _ = t._open_progress()
    # read from disk while the file is open and nothing has been flushed, as a SIGKILL would leave it
    assert (tmp_path / "progress.csv").read_text() == before and len(pick_rates(tmp_path)) == 4
    fh.close()


def test_determinism_same_seed_same_run(tmp_path):
    run_toy(toy_config("hsnac", episodes=4), tmp_path / "a")
    run_toy(toy_config("hsnac", episodes=4), tmp_path / "b")
    run_toy(toy_config("hsnac", episodes=4, seed=1), tmp_path / "c")
    assert_same_params(params(tmp_path / "a/checkpoints/latest.pt"), params(tmp_path / "b/checkpoints/latest.pt"))
    assert pick_rates(tmp_path / "a") == pick_rates(tmp_path / "b")
    pa, pc = params(tmp_path / "a/checkpoints/latest.pt"), params(tmp_path / "c/checkpoints/latest.pt")
    assert any(not torch.equal(pa[k], pc[k]) for k in pa)


def test_resume_refuses_a_different_algorithm_or_existing_run(tmp_path):
    run_toy(toy_config("iac", episodes=2), tmp_path)
    with pytest.raises(WarehouseError, match="algo"):
        run_toy(toy_config("seac", episodes=4), tmp_path)
    with pytest.raises(WarehouseError, match="already holds a run"):
        run_toy(toy_config("iac", episodes=4), tmp_path, resume=False)


def test_corrupt_or_foreign_checkpoints_raise_warehouse_error(tmp_path):
    run_toy(toy_config("iac", episodes=2), tmp_path / "run")
    good = (tmp_path / "run/checkpoints/latest.pt").read_bytes()
    cases = {
        "garbage.pt": b"this is not a checkpoint",
        "truncated.pt": good[: len(good) // 2],
        "empty.pt": b"",
    }
    for name, data in cases.items():
        (tmp_path / name).write_bytes(data)
    torch.save({"weights": torch.zeros(3)}, tmp_path / "foreign.pt")
    torch.save({"format": "warehouse-learn-checkpoint", "version": 99}, tmp_path / "future.pt")
    torch.save({"x": NotATensor()}, tmp_path / "pickle.pt")
    reasons = {"garbage.pt": "not a torch checkpoint", "truncated.pt": "truncated or corrupt", "empty.pt": "empty",
               "foreign.pt": "not a warehouse learner checkpoint", "future.pt": "version 99",
               "pickle.pt": "NotATensor", "missing.pt": "no such checkpoint file"}
    for name, reason in reasons.items():
        with pytest.raises(WarehouseError) as err:
            load_policy(tmp_path / name)
        assert name in str(err.value) and reason in str(err.value)
        assert "weights_only" not in str(err.value)  # torch's advice to unpickle code is not ours to give
    # a run folder for its checkpoint: it said "no such checkpoint file"
    with pytest.raises(WarehouseError, match=r"is a folder, not a checkpoint file; its run's checkpoint is .*latest\.pt"):
        load_policy(tmp_path / "run")


def test_trained_policy_acts_through_the_policy_interface(tmp_path):
    run_toy(toy_config("hseac", episodes=2), tmp_path)
    policy = load_policy(tmp_path / "checkpoints/latest.pt")
    env = ToyEnv()
    rates = []
    for seed in (0, 0, 1):
        b = env.reset(seed=seed)
        policy.reset(env, seed=seed)
        while not b.done:
            actions = policy.act(b.obs, b.mask)
            for k in env.kinds:
                assert actions[k].shape == (env.n_agents[k],)
                assert np.all(b.mask[k][np.arange(env.n_agents[k]), actions[k]] == 1)
            b = env.step(actions)
        rates.append(env.pick_rate())
    assert rates[0] == rates[1]  # seeded: the same episode twice
    with pytest.raises(WarehouseError, match="different env, toy "):   # names the layout it was trained on
        policy.reset(ToyEnv(n_agv=4), seed=0)


def test_act_batch_evaluates_only_deciding_agents(tmp_path):
    from warehouse.envs.api import policy_actions

    run_toy(toy_config("hseac", episodes=2), tmp_path)
    policy = load_policy(tmp_path / "checkpoints/latest.pt", greedy=True)
    twin = load_policy(tmp_path / "checkpoints/latest.pt", greedy=True)
    env = ToyEnv()
    b = env.reset(seed=3)
    policy.reset(env, seed=3)
    twin.reset(env, seed=3)
    busy_seen = compared = 0
    while not b.done:
        actions = policy_actions(policy, b)
        everyone = twin.act(b.obs, b.mask)       # greedy: the same choice for every deciding agent
        # unless every deciding agent's greedy choice is the no-op: the stall guard may then move one
        guarded = all(np.all(everyone[k][b.deciding[k]] == 0) for k in env.kinds)
        for k in env.kinds:
            busy = ~b.deciding[k]
            busy_seen += int(busy.sum())
            assert np.all(actions[k][busy] == 0)
            if not guarded:
                assert np.array_equal(actions[k][~busy], everyone[k][~busy])
        compared += not guarded
        b = env.step(actions)
    assert busy_seen > 0 and compared > 0


@pytest.mark.parametrize("layout", ["gtp_tiny.json", "ptg_tiny.json"])
def test_act_with_obs_and_mask_plays_the_episode_that_eval_plays(tmp_path, layout):
    """act(obs, mask) took every agent as deciding: the manager set busy agents' goals and the sampler drew
    for them, so a user's own loop played another episode than policy_actions / warehouse eval (greedy too)."""
    from warehouse.envs.api import policy_actions
    from warehouse.envs.registry import make_env

    path = REPO / "tests" / "data" / "layouts" / "valid" / layout
    train(TrainConfig(layout=str(path), algo="hseac", episodes=2, envs=2, progress=False, tensorboard=False),
          tmp_path / "run")
    for greedy in (False, True):
        played = []
        for by_batch in (True, False):
            env, policy = make_env(str(path)), load_policy(tmp_path / "run/checkpoints/latest.pt", greedy=greedy)
            b = env.reset(seed=4)
            policy.reset(env, seed=4)
            actions_seen = []
            while not b.done:
                a = policy_actions(policy, b) if by_batch else policy.act(b.obs, b.mask)
                actions_seen.append({k: a[k].copy() for k in a})
                b = env.step(a)
            played.append((actions_seen, env.pick_rate()))
        assert played[0][1] == played[1][1]
        assert all(np.array_equal(x[k], y[k]) for x, y in zip(played[0][0], played[1][0]) for k in x)
        assert len(played[0][0]) == len(played[1][0])


def test_act_reads_the_envs_deciding_flags_only_for_its_last_steps_mask(tmp_path):
    # a mask from another env (or an older step) got the reset env's flags: agents that should choose waited
    from warehouse.envs.api import policy_actions
    from warehouse.envs.registry import make_env
    from warehouse.heuristics import make_policy

    path = REPO / "tests" / "data" / "layouts" / "valid" / "gtp_tiny.json"
    train(TrainConfig(layout=str(path), algo="iac", episodes=2, envs=2, progress=False, tensorboard=False),
          tmp_path / "run")
    ckpt = tmp_path / "run/checkpoints/latest.pt"
    bound, other = make_env(str(path)), make_env(str(path))
    policy, twin, cta = load_policy(ckpt, greedy=True), load_policy(ckpt, greedy=True), make_policy("cta", paradigm="gtp")
    a, b = bound.reset(seed=1), other.reset(seed=2)
    policy.reset(bound, seed=0)
    twin.reset(bound, seed=0)
    cta.reset(bound, seed=1)
    differs = 0
    for _ in range(40):   # the bound env's agents kept busy by CTA, the other's idle on no-ops
        everyone = {k: np.ones(other.n_agents[k], bool) for k in other.kinds}
        got, want = policy.act(b.obs, b.mask), twin.act(b.obs, b.mask, everyone)
        assert all(np.array_equal(got[k], want[k]) for k in other.kinds)   # the other env's mask: no flags taken
        differs += any(not np.array_equal(bound.last_deciding[k], everyone[k]) for k in other.kinds)
        a = bound.step(policy_actions(cta, a))
        b = other.step({k: np.zeros(other.n_agents[k], np.int64) for k in other.kinds})
    assert differs > 0   # the bound env's flags did differ, so taking them would have shown


class NotATensor:  # a pickled object: refused by weights_only loading
    pass


def _cli(capsys, *args):
    from warehouse.cli import main

    capsys.readouterr()
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_joint_credit_implies_plain_heads(tmp_path, capsys):
    out = tmp_path / "run"
    code, _, err = _cli(capsys, "train", str(GTP_TINY), "--algo", "hiac", "--manager-credit", "joint",
                        "--episodes", "2", "--envs", "2", "--out", str(out), "--no-progress", "--no-tensorboard")
    assert code == 0, err
    config = json.loads((out / "config.json").read_text())
    assert (config["manager_credit"], config["manager_head_obs"]) == ("joint", False)


@pytest.mark.parametrize("algo, flags, named", [
    ("iac", ["--seac-lambda", "5"], "--seac-lambda is shared experience's"),
    ("iac", ["--no-goal-noop", "--manager-hidden", "8"], "--manager-hidden, --goal-noop are the zone manager's"),
    ("hiac", ["--seac-lambda", "5"], "--seac-lambda is shared experience's"),
    ("iac", ["--expert-passes", "3"], "--expert-passes is the expert's"),
    ("seac", ["--zone-slot-actor"], "--zone-slot-actor is the zone manager's"),
])
def test_cli_refuses_flags_the_learner_would_ignore(tmp_path, capsys, algo, flags, named):
    code, _, err = _cli(capsys, "train", str(GTP_TINY), "--algo", algo, "--episodes", "2", *flags,
                        "--out", str(tmp_path / "run"), "--no-progress", "--no-tensorboard")
    assert code == 1 and f"--algo {algo} would ignore flags" in err and named in err
    assert not (tmp_path / "run").exists()
    code, _, err = _cli(capsys, "train", str(GTP_TINY), "--algo", "iac", "--expert", "cta", "--episodes", "2",
                        "--out", str(tmp_path / "run"), "--no-progress", "--no-tensorboard")
    assert code == 1 and "plays no episode" in err


def test_cli_resume_names_the_changed_field_not_the_rule_it_breaks(tmp_path, capsys):
    out = tmp_path / "run"
    assert _cli(capsys, "train", str(GTP_TINY), "--algo", "hseac", "--episodes", "2", "--envs", "2", "--out",
                str(out), "--no-progress", "--no-tensorboard")[0] == 0
    code, _, err = _cli(capsys, "train", "--out", str(out), "--resume", "--manager-credit", "joint", "--episodes", "4")
    assert code == 1 and "cannot resume with a different manager_credit (run: 'worker', given: 'joint')" in err
    code, stdout, err = _cli(capsys, "train", "--out", str(out), "--resume", "--worker-hidden", "64", "64",
                             "--episodes", "4", "--no-progress")   # the run's own widths, given as a tuple
    assert code == 0 and json.loads(stdout)["episodes"] == 4, err


def test_cli_resume_of_a_run_saved_before_a_field_existed_takes_that_fields_default(tmp_path, capsys):
    # an option added after the run started read "(run: None, given: False)" and refused its own default
    out = tmp_path / "run"
    assert _cli(capsys, "train", str(GTP_TINY), "--algo", "iac", "--episodes", "2", "--envs", "2", "--out",
                str(out), "--no-progress", "--no-tensorboard")[0] == 0
    path = out / "checkpoints" / "latest.pt"
    raw = torch.load(path, weights_only=True)
    del raw["config"]["time_limit_bootstrap"]
    torch.save(raw, path)
    code, _, err = _cli(capsys, "train", "--out", str(out), "--resume", "--time-limit-bootstrap", "--episodes", "4")
    assert code == 1 and "different time_limit_bootstrap (run: False, given: True)" in err
    code, stdout, err = _cli(capsys, "train", "--out", str(out), "--resume", "--no-time-limit-bootstrap",
                             "--episodes", "4", "--no-progress")
    assert code == 0 and json.loads(stdout)["episodes"] == 4, err


def test_the_cli_and_the_trainer_read_a_resume_by_one_rule():
    from warehouse.learn.trainer import check_resumable

    saved = toy_config("hseac", lookahead_base_z=0.0).to_dict()
    saved.update(lookahead="rollout:candidates=2,certain=sure", distance_features=True)
    # the planner as typed, without the certain gains the run named when it started; widths as a tuple flag
    check_resumable(saved, {"lookahead": "rollout:candidates=2", "worker_hidden": (64, 64), "episodes": 99})
    with pytest.raises(WarehouseError, match=r"different lr \(run: 0.01, given: 0.02\)"):
        check_resumable(saved, {"lr": 0.02})


def test_an_extended_run_is_not_finished_until_it_finishes_again(tmp_path):
    # a finished run's final.json outlived its extension: stopped half way, the folder still read as finished
    out = tmp_path / "run"
    run_toy(toy_config("iac", episodes=4), out)
    old = json.loads((out / "final.json").read_text())

    def stop_at_6(trainer):
        if trainer.episodes == 6:
            trainer.stop_signal = signal.SIGINT

    res = Trainer(toy_config("iac", episodes=8), out, env_factory=ToyEnv, on_episodes=stop_at_6).run()
    assert res["status"] == "interrupted" and not (out / "final.json").exists()
    assert json.loads((out / "final.previous.json").read_text()) == old
    assert run_toy(toy_config("iac", episodes=8), out)["episodes"] == 8
    assert json.loads((out / "final.json").read_text())["episodes"] == 8


def test_a_damaged_final_json_is_written_anew_instead_of_a_traceback(tmp_path, capsys):
    out = tmp_path / "run"
    args = ("--algo", "iac", "--envs", "2", "--out", str(out), "--no-progress", "--no-tensorboard")
    assert _cli(capsys, "train", str(GTP_TINY), "--episodes", "2", *args)[0] == 0
    good = json.loads((out / "final.json").read_text())
    for damage in ("{bad", "[1, 2]"):
        (out / "final.json").write_text(damage)
        code, stdout, _ = _cli(capsys, "train", str(GTP_TINY), "--episodes", "2", "--resume", *args)
        assert code == 0 and json.loads(stdout)["pick_rate_final"] == good["pick_rate_final"]
        assert json.loads((out / "final.json").read_text())["pick_rate_final"] == good["pick_rate_final"]


def test_non_finite_settings_are_refused_by_name():
    # --lr inf trained to the end and wrote a "done" run of NaN losses
    for name in ("lr", "entropy_coef", "distance_prior", "lookahead_prior"):
        with pytest.raises(WarehouseError, match=rf"{name} must be a finite number, got (inf|nan)"):
            TrainConfig(layout="gtp/small", algo="iac", **{name: float("inf") if name == "lr" else float("nan")})


def test_cli_resume_of_a_finished_run_says_there_is_nothing_to_train(tmp_path, capsys):
    out = tmp_path / "run"
    args = ("--algo", "iac", "--envs", "2", "--out", str(out), "--no-progress", "--no-tensorboard")
    assert _cli(capsys, "train", str(GTP_TINY), "--episodes", "4", *args)[0] == 0
    code, stdout, err = _cli(capsys, "train", str(GTP_TINY), "--episodes", "2", "--resume", *args)
    assert code == 0 and json.loads(stdout)["episodes"] == 4
    assert "is finished (4 episodes); nothing to train (extend it with --episodes above 4)" in err


def test_resume_takes_the_same_layout_under_another_name(tmp_path, monkeypatch):
    monkeypatch.chdir(REPO)
    cfg = TrainConfig(layout="tests/data/layouts/valid/gtp_tiny.json", algo="iac", episodes=2, envs=2,
                      progress=False, tensorboard=False)
    train(cfg, tmp_path / "run")
    again = TrainConfig(**{**cfg.to_dict(), "layout": str(GTP_TINY), "episodes": 4})   # absolute path, same file
    assert train(again, tmp_path / "run")["episodes"] == 4
    with pytest.raises(WarehouseError, match="cannot resume with a different layout"):
        train(TrainConfig(**{**cfg.to_dict(), "layout": "ptg/small", "episodes": 6}), tmp_path / "run")


def test_resume_refuses_a_layout_file_edited_since_the_run_started(tmp_path):
    # a changed speed keeps every network size, so the run went on training on another warehouse
    layout = tmp_path / "wh.json"
    data = json.loads(GTP_TINY.read_text())
    layout.write_text(json.dumps(data))
    cfg = TrainConfig(layout=str(layout), algo="iac", episodes=2, envs=2, progress=False, tensorboard=False)
    train(cfg, tmp_path / "run")
    slower = json.loads(json.dumps(data))
    slower["workers"]["agv"]["speed_m_s"] = 0.5 * data["workers"]["agv"].get("speed_m_s", 1.0)
    layout.write_text(json.dumps(slower))
    with pytest.raises(WarehouseError, match="the layout .*wh.json changed since the run was made"):
        train(TrainConfig(**{**cfg.to_dict(), "episodes": 4}), tmp_path / "run")
    # renamed and redescribed only: the same warehouse, so the run goes on
    layout.write_text(json.dumps({**data, "name": "wh-renamed", "description": "reworded"}))
    assert train(TrainConfig(**{**cfg.to_dict(), "episodes": 4}), tmp_path / "run")["episodes"] == 4


def test_cli_resume_with_nothing_to_resume_says_it_starts_a_new_run(tmp_path, capsys):
    out = tmp_path / "typo"
    code, _, err = _cli(capsys, "train", str(GTP_TINY), "--algo", "iac", "--episodes", "2", "--envs", "2",
                        "--out", str(out), "--resume", "--no-progress", "--no-tensorboard")
    assert code == 0, err
    assert f"no checkpoint in {out}; starting a new run" in err
    assert json.loads((out / "final.json").read_text())["episodes"] == 2


def test_cli_train_without_tensorboard_says_how_to_get_it_before_writing_anything(tmp_path, capsys, monkeypatch):
    # `pip install .` brings no tensorboard, and TensorBoard logging is on by default: it was a traceback
    # after config.json and progress.csv were written
    monkeypatch.setitem(sys.modules, "torch.utils.tensorboard", None)   # makes the import raise
    out = tmp_path / "run"
    code, _, err = _cli(capsys, "train", str(GTP_TINY), "--algo", "iac", "--episodes", "2", "--envs", "2",
                        "--out", str(out), "--no-progress")
    assert code == 1
    assert "needs the tensorboard package: pip install tensorboard" in err and "--no-tensorboard" in err
    assert not (out / "config.json").exists() and not (out / "progress.csv").exists()
    code, _, err = _cli(capsys, "train", str(GTP_TINY), "--algo", "iac", "--episodes", "2", "--envs", "2",
                        "--out", str(out), "--no-progress", "--no-tensorboard")
    assert code == 0, err   # the lock was freed; the flag it names works


@pytest.mark.skipif(not GTP_TINY.exists(), reason="gtp_tiny layout not present")
def test_cli_train_resume_eval_on_gtp_tiny(tmp_path, capsys):
    out = tmp_path / "run"
    code, _, _ = _cli(capsys, "train", str(GTP_TINY), "--algo", "hiac", "--episodes", "4", "--envs", "2",
                      "--out", str(out), "--no-tensorboard")
    assert code == 0
    assert json.loads((out / "final.json").read_text())["episodes"] == 4
    code, _, err = _cli(capsys, "train", str(GTP_TINY), "--algo", "hiac", "--episodes", "6", "--out", str(out))
    assert code == 1 and "--resume" in err
    code, _, err = _cli(capsys, "train", "--out", str(out), "--resume", "--episodes", "6")
    assert code == 0, err
    assert "no checkpoint" not in err
    assert "steps/s" in err and "ETA" in err   # the progress bar
    assert json.loads((out / "final.json").read_text())["episodes"] == 6
    code, stdout, _ = _cli(capsys, "eval", str(out / "checkpoints/latest.pt"), "--episodes", "3")
    summary = json.loads(stdout)
    assert code == 0 and summary["episodes"] == 3 and summary["pick_rate_mean"] >= 0
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"nope")
    code, _, err = _cli(capsys, "eval", str(bad))
    assert code == 1 and "bad.pt" in err and "Traceback" not in err


@pytest.mark.skipif(not GTP_TINY.exists(), reason="gtp_tiny layout not present")
@pytest.mark.parametrize("algo", ALGOS)
def test_every_algorithm_runs_on_the_real_tiny_layout(tmp_path, algo):
    cfg = TrainConfig(layout=str(GTP_TINY), algo=algo, episodes=4, envs=2, progress=False, tensorboard=False)
    res = train(cfg, tmp_path)
    assert res["status"] == "done" and res["env_steps"] > 0 and res["updates"] >= 2
    row = next(csv.DictReader(open(tmp_path / "progress.csv")))
    assert np.isfinite(float(row["loss_value"]))


def test_env_and_heuristic_code_never_import_torch():
    code = ("import sys; import warehouse.envs.registry, warehouse.heuristics, warehouse.cli, "
            "warehouse.learn, warehouse.learn.config; warehouse.cli.build_parser(); "
            "assert 'torch' not in sys.modules, 'torch imported'")
    env = {**os.environ, "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    subprocess.run([sys.executable, "-c", code], check=True, env=env, cwd=REPO)


def test_env_worker_processes_give_the_same_run(tmp_path):
    run_toy(toy_config("hseac", episodes=4, envs=3), tmp_path / "inproc")
    run_toy(toy_config("hseac", episodes=4, envs=3, env_workers=2), tmp_path / "workers")
    assert_same_params(params(tmp_path / "inproc/checkpoints/latest.pt"), params(tmp_path / "workers/checkpoints/latest.pt"))
    assert pick_rates(tmp_path / "inproc") == pick_rates(tmp_path / "workers")


def test_resuming_a_finished_run_with_env_workers_leaves_no_worker_behind(tmp_path):
    import multiprocessing

    cfg = toy_config("iac", episodes=2, envs=2, env_workers=2)
    first = run_toy(cfg, tmp_path)
    again = run_toy(cfg, tmp_path)   # nothing left to train: it returns final.json
    assert again == first
    left = multiprocessing.active_children()
    for proc in left:   # so that a regression fails here instead of hanging pytest's exit
        proc.kill()
    assert left == []


def test_greedy_policy_that_prefers_waiting_still_finishes_ptg_episodes():
    # Every worker's no-op logit is raised far above the rest. Taken greedily on every step, the
    # waits repeat (nothing is pending, 5 s pass, the same state comes back) until the time cap;
    # the greedy policy retakes a repeated wait without the no-op, so the episode ends with every
    # order done.
    from warehouse.envs.api import policy_actions
    from warehouse.envs.registry import make_env
    from warehouse.learn.model import EnvSpec, Learner
    from warehouse.learn.policy import TrainedPolicy

    env = make_env(str(REPO / "tests" / "data" / "layouts" / "valid" / "ptg_tiny.json"), n_orders=6)
    cfg = TrainConfig(layout="ptg_tiny", algo="iac")
    model = Learner(cfg, EnvSpec.of(env))
    with torch.no_grad():
        for kind in env.kinds:
            model.workers[kind].actor.biases[-1][..., 0] += 50.0

    def episode(choose) -> tuple[list, dict]:
        b = env.reset(seed=4)
        trace = []
        while not b.done:
            actions = choose(b)
            trace.append(({k: actions[k].tolist() for k in env.kinds},
                          b"".join(b.obs[k].tobytes() for k in env.kinds)))
            b = env.step(actions)
        return trace, env.episode_summary()

    rng = np.random.default_rng(0)

    def always_greedy(b):
        step = model.act({k: b.obs[k][None] for k in env.kinds}, {k: b.mask[k][None] != 0 for k in env.kinds},
                         {k: b.deciding[k][None] for k in env.kinds}, lambda e: env.manager_obs(), rng, greedy=True)
        return {k: step.actions[k][0] for k in env.kinds}

    _, stalled = episode(always_greedy)
    assert stalled["truncated"] and stalled["orders"] == 0

    policy = TrainedPolicy(model, cfg, greedy=True)

    def guarded(b):
        return policy_actions(policy, b)

    policy.reset(env, seed=4)
    trace, finished = episode(guarded)
    assert not finished["truncated"] and finished["orders"] == 6
    waits = [all(a == 0 for k in env.kinds for a in acts[k]) for acts, _ in trace]
    assert any(waits) and not all(waits)
    # a wait that changed nothing (the same observations next step) is never repeated
    assert not any(w0 and w1 and s0[1] == s1[1] for w0, w1, s0, s1 in zip(waits, waits[1:], trace, trace[1:]))
    policy.reset(env, seed=4)
    assert episode(guarded) == (trace, finished)   # deterministic: the same episode again


def _ptg_tiny_config(**kw) -> TrainConfig:
    base = dict(layout=str(REPO / "tests" / "data" / "layouts" / "valid" / "ptg_tiny.json"), algo="iac",
                episodes=2, seed=0, envs=2, update_every=20, progress=False, tensorboard=False, threads=1,
                checkpoint_every=1)
    return TrainConfig(**{**base, **kw})


@pytest.mark.parametrize("dropped", [("coordination",), ("coordination", "distances")])
def test_checkpoint_from_before_newer_env_readouts_resumes_and_plays(tmp_path, dropped):
    """A checkpoint written before the env offered coordination (or distance) read-outs lacks them in
    its env spec; a model that does not use them must still resume and load."""
    from warehouse.envs.registry import make_env

    cfg = _ptg_tiny_config()
    train(cfg, tmp_path)
    path = tmp_path / "checkpoints" / "latest.pt"
    raw = torch.load(path, weights_only=True)
    for key in dropped:
        del raw["env_spec"][key]
    torch.save(raw, path)
    assert train(TrainConfig(**{**cfg.to_dict(), "episodes": 4}), tmp_path)["episodes"] == 4
    policy = load_policy(path)
    policy.reset(make_env(cfg.layout), seed=0)


def test_checkpoint_whose_coordination_read_out_differs_is_refused(tmp_path):
    cfg = _ptg_tiny_config(distance_features=True, coordination_features=True, worker_noop=False)
    train(cfg, tmp_path)
    path = tmp_path / "checkpoints" / "latest.pt"
    raw = torch.load(path, weights_only=True)
    raw["env_spec"]["coordination"]["picker_per_agv_m"] *= 2
    torch.save(raw, path)
    with pytest.raises(WarehouseError, match="different env"):
        train(TrainConfig(**{**cfg.to_dict(), "episodes": 4}), tmp_path)


def test_threads_change_how_fast_a_run_goes_not_what_it_computes(tmp_path):
    # the orthogonal init came out otherwise on two threads, though the sweep reuses runs across --threads
    one, two = tmp_path / "one", tmp_path / "two"
    run_toy(toy_config("hseac", episodes=4, threads=1), one)
    run_toy(toy_config("hseac", episodes=4, threads=2), two)
    assert_same_params(params(one / "checkpoints/latest.pt"), params(two / "checkpoints/latest.pt"))
    columns = ("episode", "env_steps", "pick_rate", "loss_policy", "loss_value", "entropy")
    rows = [[{k: r[k] for k in columns} for r in csv.DictReader(open(d / "progress.csv"))] for d in (one, two)]
    assert rows[0] == rows[1] and len(rows[0]) == 4
