"""Lookahead features: a rollout planner's per-location gains over CN's move, read by the learners' actors."""

from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")
torch.set_num_threads(1)

from ptg_play import play  # noqa: E402
from resume_check import assert_resume_is_exact  # noqa: E402
from warehouse.compile import load_layout  # noqa: E402
from warehouse.envs.ptg.env import PTGEnv  # noqa: E402
from warehouse.errors import WarehouseError  # noqa: E402
from warehouse.heuristics.coordinated_nearest import CoordinatedNearest  # noqa: E402
from warehouse.heuristics.rollout import RolloutCN, paired_gain, with_move  # noqa: E402
from warehouse.learn.config import TrainConfig  # noqa: E402
from warehouse.learn.lookahead import LookaheadFeatures  # noqa: E402
from warehouse.learn.model import EnvSpec, Learner  # noqa: E402
from warehouse.learn.networks import DistanceActor  # noqa: E402
from warehouse.learn.policy import load_policy  # noqa: E402
from warehouse.learn.trainer import Trainer  # noqa: E402

PTG_TINY = Path(__file__).resolve().parent / "data" / "layouts" / "valid" / "ptg_tiny.json"
PLANNER = "rollout:candidates=3,horizon_s=60,future_orders=resampled,future_samples=3"


def tiny_env():   # 20 orders: enough work for the tries to find a few gains over CN
    return PTGEnv(load_layout(str(PTG_TINY)), n_orders=20)


def test_paired_gain_is_the_mean_gain_in_standard_errors_of_the_paired_draws():
    best = np.array([[10.0, -300.0]] * 4)
    gains = np.array([3.0, -1.0, 2.0, 0.0])                    # mean 1, sd sqrt(10/3), se sqrt(10/3) / 2
    trial = best + np.c_[gains, np.zeros(4)]
    assert paired_gain(trial, best) == pytest.approx(1.0 / (np.sqrt(10 / 3) / 2))
    assert paired_gain(best - np.c_[gains, np.zeros(4)], best) == pytest.approx(-1.0 / (np.sqrt(10 / 3) / 2))
    assert paired_gain(best + [[2.0, 0.0]], best) == 8.0       # the same gain in every draw: as sure as it gets
    assert paired_gain(best, best) == 0.0                      # a move that changes nothing
    assert paired_gain(best[:1] + [[3.0, 0.0]], best[:1]) == 3.0   # one draw: the gain in lines
    huge = best + np.c_[[100.0, 101.0, 100.0, 101.0], np.zeros(4)]
    assert paired_gain(huge, best) == 8.0                      # clipped where one more draw moves nothing


def test_candidate_gains_score_each_tried_move_against_cns_joint_move_and_leave_the_env_alone():
    env = tiny_env()
    planner = RolloutCN(candidates=3, horizon_s=60.0, future_orders="resampled", future_samples=3)
    cn = CoordinatedNearest()
    replayed = departures = 0
    for seed in range(3):
        b = env.reset(seed=seed)
        planner.reset(env, seed)
        cn.reset(env, seed)
        while not b.done:
            before = (env.sim.t, env.sim.lines_done, env.sim.cur.tolist(), env._rng.bit_generator.state["state"]["state"])
            gains = planner.candidate_gains(b.obs, b.mask)
            assert (env.sim.t, env.sim.lines_done, env.sim.cur.tolist(),
                    env._rng.bit_generator.state["state"]["state"]) == before
            actions = planner.base.act(b.obs, b.mask)
            for kind, i, score in planner._choices(b.mask):
                tried = planner._tried(kind, i, score, actions)
                row = gains[kind][i]
                assert row[actions[kind][i]] == 0.0                                 # CN's own move
                assert set(np.flatnonzero(row)) <= set(tried)                       # only the tried moves score
                for a in tried:   # replayed on this decision's own draws, every other agent on CN's move
                    trial = {k: v.copy() for k, v in actions.items()}
                    trial[kind][i] = a
                    assert row[a] == pytest.approx(planner.move_gain(planner._value(trial), planner._value(actions)))
                    replayed += 1
                departures += int((row > 0).any())
            b = env.step(cn.act(b.obs, b.mask))
    assert replayed > 20 and departures > 0


def test_lookahead_features_repeat_for_a_seed_and_lie_in_zero_one():
    def episode(seed):
        env, feats, cn = tiny_env(), LookaheadFeatures(PLANNER, 1), CoordinatedNearest()
        b = env.reset(seed=seed)
        feats.reset(0, env, seed)
        cn.reset(env, seed)
        seen = []
        while not b.done:
            f = feats.batch([0], {k: o[None] for k, o in b.obs.items()}, {k: m[None] for k, m in b.mask.items()})
            seen.append({k: v.copy() for k, v in f.items()})
            b = env.step(cn.act(b.obs, b.mask))
        return seen

    one, again = episode(0), episode(0)
    assert len(one) == len(again) and all(np.array_equal(a[k], b[k]) for a, b in zip(one, again) for k in a)
    values = np.concatenate([f[k].ravel() for f in one for k in f])
    assert values.min() >= 0.0 and values.max() <= 1.0 and (values > 0).any()


def test_distance_actor_scores_each_channel_with_its_own_gates():
    table = np.array([[0.0, 0.2, 0.9], [0.0, 0.7, 0.1]], np.float32)
    actor = DistanceActor(members=1, obs_dim=4, n_actions=3, hidden=(8,), table_shape=table.shape, channels=2)
    actor.set_table(table)
    with torch.no_grad():
        w, b = actor.head._layers[-1]
        w.zero_()
        b.zero_()
        b[:, :, 3] = -2.0          # the own-distance gate on d
        b[:, :, 6] = -5.0          # channel 1 (coordination) on c
        b[:, :, 11] = 3.0          # channel 2 (lookahead) on g^2
        b[:, :, 10] = 0.5          # ... and on sqrt(g)
    c, g = torch.rand(1, 4, 3), torch.rand(1, 4, 3)
    position = torch.tensor([[0, 1, 1, 0]], dtype=torch.float32)
    x = torch.cat([torch.randn(1, 4, 4), c, g, position.unsqueeze(-1)], -1)
    expected = -2.0 * torch.from_numpy(table)[position.long()] - 5.0 * c + 0.5 * g.sqrt() + 3.0 * g * g
    torch.testing.assert_close(actor(x), expected)


@pytest.mark.parametrize("coordination", [False, True])
def test_lookahead_prior_starts_its_gates_after_the_other_channels(coordination):
    env = tiny_env()
    model = Learner(TrainConfig(algo="hseac", distance_features=True, coordination_features=coordination,
                                zone_distance_features=True, zone_coordination_features=coordination,
                                lookahead=PLANNER, lookahead_prior=30.0), EnvSpec.of(env))
    at = 3 * (1 + int(coordination))
    for k in env.kinds:
        for bias in (model.workers[k].actor.head.biases[-1][..., env.n_actions[k]:],
                     model.manager.kind_heads[k].biases[-1][..., model.n_choices:]):   # actor, zone head
            assert torch.all(bias[..., at] == 30.0)
            assert torch.all(bias[..., [j for j in range(bias.shape[-1]) if j != at]] == 0.0)


def test_a_model_with_a_strong_lookahead_prior_takes_the_move_the_tries_favour():
    env = tiny_env()
    b = env.reset(seed=0)
    model = Learner(TrainConfig(algo="hseac", distance_features=True, zone_distance_features=True, goal_noop=False,
                                lookahead=PLANNER, lookahead_prior=500.0), EnvSpec.of(env))
    obs = {k: np.asarray(b.obs[k], np.float32)[None] for k in env.kinds}
    mask = {k: (np.asarray(b.mask[k]) != 0)[None] for k in env.kinds}
    deciding = {k: np.ones(mask[k].shape[:2], bool) for k in env.kinds}
    rng = np.random.default_rng(0)
    favoured, gains = {}, {}
    for k in env.kinds:   # one valid location per agent, the last of its mask, scored as a sure gain
        gains[k] = np.zeros(mask[k].shape, np.float32)
        for i in range(mask[k].shape[1]):
            valid = np.flatnonzero(mask[k][0, i, 1:]) + 1
            if valid.size:
                favoured[(k, i)] = int(valid[-1])
                gains[k][0, i, valid[-1]] = 1.0
    assert favoured
    step = model.act(obs, mask, deciding, lambda e: env.manager_obs(), rng, greedy=True, lookahead=gains)
    for (k, i), a in favoured.items():
        assert step.actions[k][0, i] == a   # the zone heads chose its zone, the actor the location
    with pytest.raises(ValueError, match="lookahead"):
        model.act(obs, mask, deciding, lambda e: env.manager_obs(), rng, greedy=True)


def _config(**kw):
    base = dict(layout=str(PTG_TINY), algo="hseac", seed=0, envs=2, lr=1e-3, progress=False, tensorboard=False,
                threads=1, final_window=2, checkpoint_every=1, distance_features=True, zone_distance_features=True,
                goal_noop=False, lookahead=PLANNER, lookahead_prior=20.0)
    return {**base, **kw}


def test_training_with_lookahead_resumes_exactly_and_the_policy_plays_with_its_planner(tmp_path):
    assert_resume_is_exact(tmp_path, _config(), env_factory=tiny_env)
    policy = load_policy(tmp_path / "full" / "checkpoints" / "latest.pt")
    env = tiny_env()
    b = env.reset(seed=1)
    policy.reset(env, seed=1)
    while not b.done:
        b = env.step(policy.act(b.obs, b.mask))
    summary = env.episode_summary()
    assert not summary["truncated"] and summary["lines"] == env.sim.lines_total
    assert policy._lookahead.planners[0].tries > 0   # it played the planner's tries, as in training


def test_an_experts_blocks_leave_the_lookahead_unplayed(tmp_path):
    expert = Trainer(TrainConfig(episodes=2, expert="coordinated", expert_episodes=2, **_config()), tmp_path / "expert",
                     env_factory=tiny_env)
    expert.run()
    assert all(p.tries == 0 for p in expert.lookahead.planners)
    learner = Trainer(TrainConfig(episodes=2, **_config()), tmp_path / "learner", env_factory=tiny_env)
    learner.run()
    assert all(p.tries > 0 for p in learner.lookahead.planners)


@pytest.mark.parametrize("change, message", [
    ({"distance_features": False, "zone_distance_features": False}, "distance_features"),
    ({"env_workers": 2}, "env-workers 0"),
    ({"lookahead": "coordinated"}, "rollout planner"),
    ({"lookahead": "", "lookahead_prior": 5.0}, "lookahead_prior"),
])
def test_lookahead_options_that_cannot_work_are_refused(change, message):
    with pytest.raises(WarehouseError, match=message):
        TrainConfig(**_config(**change))


def test_a_lookahead_planner_with_bad_options_or_a_gtp_layout_is_refused_before_training(tmp_path):
    with pytest.raises(WarehouseError, match="no option"):
        Trainer(TrainConfig(episodes=2, **_config(lookahead="rollout:candidatez=3")), tmp_path, env_factory=tiny_env)
    gtp = _config(layout="gtp/small", algo="iac", zone_distance_features=False, goal_noop=True)
    with pytest.raises(WarehouseError, match="gtp layout"):
        Trainer(TrainConfig(episodes=2, **gtp), tmp_path / "gtp")
    assert not (tmp_path / "gtp").exists()


def test_the_side_by_side_planner_departs_where_the_gains_clear_its_bar_and_repeats():
    env = tiny_env()

    def episode(planner, seed, check=None):
        return play(env, planner, seed, check)

    options = dict(candidates=3, horizon_s=60.0, future_orders="resampled", future_samples=3)
    departures, seen = [], []
    for seed in range(3):
        planner = RolloutCN(side_by_side=True, **options)
        gains_of = planner._gains

        def recorded(obs, mask, gains_of=gains_of):   # keeps what act saw: CN's moves (a copy) and the gains
            actions, gains = gains_of(obs, mask)
            seen.append(({k: v.copy() for k, v in actions.items()}, gains))
            return actions, gains

        planner._gains = recorded

        def check(env, b, actions):   # a departure is the agent's best tried gain, and above the bar
            cn, gains = seen[-1]
            for k in actions:
                for i in np.flatnonzero(actions[k] != cn[k]):
                    assert gains[k][i, actions[k][i]] == gains[k][i].max() > 0.0
                    departures.append((k, i))
                assert np.asarray(b.mask[k])[np.arange(len(actions[k])), actions[k]].all()   # legal

        summary, moves = episode(planner, seed, check)
        again, again_moves = episode(RolloutCN(side_by_side=True, **options), seed)      # the same again
        assert again == summary and len(again_moves) == len(moves)
        assert all(np.array_equal(x[k], y[k]) for x, y in zip(moves, again_moves) for k in x)
    assert departures
    cn_summary, _ = episode(CoordinatedNearest(), 0)
    assert episode(RolloutCN(side_by_side=True, candidates=1), 0)[0] == cn_summary   # one candidate: CN
    certain = 0
    for seed in range(3):   # a bar no uncertain gain clears (they are clipped at 8 standard errors): it departs
        planner = RolloutCN(side_by_side=True, depart_z=8.0, **options)   # only where the future is certain
        gains_of = planner._gains

        def cn_and_certainty(obs, mask, gains_of=gains_of, planner=planner):
            actions, gains = gains_of(obs, mask)
            seen.append(({k: v.copy() for k, v in actions.items()}, planner.future_is_certain))
            return actions, gains

        planner._gains = cn_and_certainty

        def only_when_certain(env, b, actions):
            cn, sure = seen[-1]
            departs = any((actions[k] != cn[k]).any() for k in actions)
            assert sure or not departs
            nonlocal certain
            certain += int(departs)

        episode(planner, seed, only_when_certain)
    assert certain > 0   # where every order is taken the one copy is the real future: a gain there is sure


@pytest.mark.parametrize("certain", ["sure", "lines"])
def test_sequential_gains_are_the_sequential_planners_tries_and_leave_its_moves_alone(certain):
    env = tiny_env()
    options = dict(candidates=3, horizon_s=60.0, future_orders="resampled", future_samples=3, depart_z=1.0)
    replayed = departures = certain_departures = 0
    for seed in range(3):
        reader, planner = RolloutCN(gains="sequential", certain=certain, **options), RolloutCN(**options)
        b = env.reset(seed=seed)
        reader.reset(env, seed)
        planner.reset(env, seed)
        while not b.done:
            reader.trace = []
            cn, gains = reader.lookahead(b.obs, b.mask)
            moves = planner.act(b.obs, b.mask)          # the same draws: both streams start alike
            kept = {k: v.copy() for k, v in cn.items()}
            for kind, i, cn_move, tried, _, move in reader.trace:   # in the order the planner tried them
                assert gains[kind][i, cn_move] == 0.0 and set(np.flatnonzero(gains[kind][i])) <= set(tried)
                reference = reader._value(kept)            # the agents before on their kept moves
                sure = reader.future_is_certain   # every order taken: the one copy plays the real future
                for a in tried:
                    trial = with_move(kept, kind, i, a)
                    value = reader._value(trial)
                    expected = paired_gain(value, reference)   # certain="lines": in lines where the future is sure
                    if sure and certain == "sure":   # a sure gain or loss, by lines then time, as the planner departs
                        expected = 8.0 * np.sign(np.sign(value[0, 0] - reference[0, 0]) * 2
                                                 + np.sign(value[0, 1] - reference[0, 1]))
                    assert gains[kind][i, a] == pytest.approx(expected)
                    replayed += 1
                kept[kind][i] = move
                departures += int(move != cn_move)
                if sure and move != cn_move:
                    assert certain == "lines" or gains[kind][i, move] == 8.0   # above any bar: a learner follows it
                    certain_departures += 1
            assert all(np.array_equal(kept[k], moves[k]) for k in moves)   # the planner's own moves
            b = env.step(moves)
    assert replayed > 20 and departures > certain_departures > 0


@pytest.mark.parametrize("options, message", [
    ({"certain": "maybe"}, "certain"),
    ({"gains": "joint"}, "gains"),
    ({"gains": "sequential", "side_by_side": True}, "side_by_side"),
])
def test_a_planner_with_gains_that_cannot_work_is_refused(options, message):
    with pytest.raises(ValueError, match=message):
        RolloutCN(**options)


def test_the_base_bar_marks_each_deciding_workers_cn_move_and_keeps_the_gains():
    env = tiny_env()
    plain, barred = LookaheadFeatures(PLANNER, 1), LookaheadFeatures(PLANNER, 1, base_z=2.0)
    b = env.reset(seed=0)
    plain.reset(0, env, 0)
    barred.reset(0, env, 0)
    cn = CoordinatedNearest()
    cn.reset(env, 0)
    marked = 0
    while not b.done:
        o, m = {k: v[None] for k, v in b.obs.items()}, {k: v[None] for k, v in b.mask.items()}
        f, g = plain.batch([0], o, m), barred.batch([0], o, m)
        moves = cn.act(b.obs, b.mask)
        for k in f:
            for i in range(len(moves[k])):
                choosing = (np.asarray(b.mask[k])[i, 1:] != 0).any()
                expected = f[k][0, i].copy()
                if choosing and moves[k][i] > 0:
                    expected[moves[k][i]] = 2.0 / 8.0
                    marked += 1
                np.testing.assert_array_equal(g[k][0, i], expected)
        b = env.step(moves)
    assert marked > 0


def test_with_a_base_bar_a_strong_prior_keeps_cns_move_unless_a_gain_clears_the_bar():
    env = tiny_env()
    b = env.reset(seed=0)
    model = Learner(TrainConfig(algo="hseac", distance_features=True, zone_distance_features=True, goal_noop=False,
                                lookahead=PLANNER, lookahead_prior=500.0, lookahead_base_z=3.0), EnvSpec.of(env))
    obs = {k: np.asarray(b.obs[k], np.float32)[None] for k in env.kinds}
    mask = {k: (np.asarray(b.mask[k]) != 0)[None] for k in env.kinds}
    deciding = {k: np.ones(mask[k].shape[:2], bool) for k in env.kinds}
    expected, term = {}, {}
    for k in env.kinds:   # first valid location: the "CN move" at the bar; last: a gain above it for even agents
        term[k] = np.zeros(mask[k].shape, np.float32)
        for i in range(mask[k].shape[1]):
            valid = np.flatnonzero(mask[k][0, i, 1:]) + 1
            if valid.size < 2:
                continue
            term[k][0, i, valid[0]] = 3.0 / 8.0
            term[k][0, i, valid[-1]] = (4.0 if i % 2 == 0 else 2.0) / 8.0
            expected[(k, i)] = int(valid[-1] if i % 2 == 0 else valid[0])
    assert len(set(expected.values())) > 1
    step = model.act(obs, mask, deciding, lambda e: env.manager_obs(), np.random.default_rng(0), lookahead=term)
    for (k, i), a in expected.items():
        assert step.actions[k][0, i] == a


@pytest.mark.parametrize("change, message", [
    ({"lookahead": "", "lookahead_prior": 0.0, "lookahead_base_z": 2.0}, "lookahead_base_z"),
    ({"lookahead_base_z": 9.0}, r"\[0, 8\]"),
])
def test_base_bars_that_cannot_work_are_refused(change, message):
    with pytest.raises(WarehouseError, match=message):
        TrainConfig(**_config(**change))


def test_cns_move_as_the_only_input_plays_no_tries_and_cns_whole_episode_under_a_strong_prior(tmp_path):
    # rollout:candidates=1 tries nothing: with a bar the lookahead term is CN's move alone (a model-free
    # policy, CN as an input); a strong prior then plays CN's episode, every move to a location, sampled
    cfg = _config(lookahead="rollout:candidates=1", lookahead_prior=500.0, lookahead_base_z=8.0, episodes=2)
    Trainer(TrainConfig(**cfg), tmp_path / "run", env_factory=tiny_env).run()
    policy = load_policy(tmp_path / "run" / "checkpoints" / "latest.pt")
    choosing = []   # per step, per kind: the agents with a location to choose (the others' moves are ignored)
    summary, moves = play(tiny_env(), policy, 3, check=lambda env, b, a: choosing.append(
        {k: (np.asarray(m)[:, 1:] != 0).any(1) for k, m in b.mask.items()}))
    cn_summary, cn_moves = play(tiny_env(), CoordinatedNearest(), 3)
    assert len(moves) == len(cn_moves) and summary == cn_summary
    decided = 0
    for mine, theirs, who in zip(moves, cn_moves, choosing):
        for k in theirs:   # where CN waits (0) the bar marks nothing: only its moves to a location are CN's input
            goes = who[k] & (theirs[k] > 0)
            np.testing.assert_array_equal(mine[k][goes], theirs[k][goes])
            decided += int(goes.sum())
    assert decided > 10 and policy._lookahead.planners[0].tries == 0


def test_a_new_run_names_its_certain_gains_and_a_checkpoint_that_names_none_plays_the_gains_in_lines(tmp_path):
    from warehouse.learn.checkpoint import load_checkpoint, save_checkpoint
    Trainer(TrainConfig(**_config(episodes=2)), tmp_path / "run", env_factory=tiny_env).run()
    ckpt = load_checkpoint(tmp_path / "run" / "checkpoints" / "latest.pt")
    assert ckpt["config"]["lookahead"] == PLANNER + ",certain=sure"   # stored as it is read
    old = dict(ckpt, config={**ckpt["config"], "lookahead": PLANNER})   # as runs before session 20 stored it
    save_checkpoint(tmp_path / "old.pt", old)
    for path, certain in ((tmp_path / "run" / "checkpoints" / "latest.pt", "sure"), (tmp_path / "old.pt", "lines")):
        policy = load_policy(path)
        policy.reset(tiny_env(), seed=0)
        assert policy._lookahead.planners[0].certain == certain
    # the unnamed planner given again resumes the run that named it
    Trainer(TrainConfig(**_config(episodes=3)), tmp_path / "run", env_factory=tiny_env).run()
    assert load_checkpoint(tmp_path / "run" / "checkpoints" / "latest.pt")["counters"]["episodes"] == 3
