"""Can the state tell where the rollout planner departs from CN?

    PYTHONPATH=. python benchmarks/probe_planner_departures.py --train-seeds 9101-9116 --test-seeds 9201-9204 \
        --cache results/probe_departures --out benchmarks/results/ptg_planner_departures.txt

The planner (``--planner``, a ``rollout`` with its options: by default a 300 s try per move, replaying
the real future orders; ``future_orders=resampled`` makes it honest about them) plays PTG episodes; its
trace names, at every decision where it tried alternatives, CN's move, the moves tried and the move kept. Each such decision
becomes a row of state features and a label, "the planner departed from CN". Classifiers fitted on the
train episodes score the test episodes (ROC AUC: 0.5 is a coin, 1 is perfect):
- one feature: how close CN's second choice is to its first (near ties might be where lookahead pays);
- logistic regression on a few summaries of the decision (CN's score gaps, the time, the load);
- a small MLP on those and the agent's own observation vector (the learner's view of the state).

A learner that imitates the planner can copy its departures only as far as the state predicts them. High
AUCs say the departures are learnable and weighting them in the imitation loss is worth a try; AUCs
near 0.5 say that they depend on what the planner sees ahead, and a learner needs lookahead to make them.
Episodes are cached per seed (``--cache``), so a rerun fits again without replaying the planner; a
cached episode records its planner, and one played by another planner is refused.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from warehouse.atomic import atomic_write
from warehouse.compile import load_layout
from warehouse.envs.ptg import PTGEnv
from warehouse.experiments.sweep import parse_seeds
from warehouse.heuristics import make_policy
from warehouse.heuristics.rollout import RolloutCN

import record  # benchmarks/, the script's folder, is first on sys.path
from probe_ptg_rollout import gain, play as play_heuristic

DEFAULT_PLANNER = "rollout:horizon_s=300"
SUMMARIES = ("gap to CN's 2nd choice", "relative gap", "gap to 3rd", "deciding agents", "order in step",
             "lines done", "time")


def make_planner(spec: str) -> RolloutCN:
    planner = make_policy(spec, paradigm="ptg")
    if not isinstance(planner, RolloutCN):
        raise ValueError(f"--planner {spec!r} is not a rollout planner: only rollout traces its departures from CN")
    return planner


def play(layout: str, seed: int, spec: str) -> dict[str, np.ndarray]:
    """One planner episode: per traced decision, its kind, summaries, the agent's observation and the label."""
    env = PTGEnv(load_layout(layout))
    planner = make_planner(spec)
    planner.trace = []
    batch = env.reset(seed=seed)
    planner.reset(env, seed)
    kinds, rows, obs_rows, labels = [], [], [], []
    while not batch.done:
        start = len(planner.trace)
        moves = planner.act(batch.obs, batch.mask)
        step = planner.trace[start:]
        sim = env.sim
        for order, (kind, agent, cn_move, tried, scores, kept) in enumerate(step):
            base = scores[0] - (sim.t if kind == "picker" else 0.0)   # pickers' scores are clock times
            gap = scores[1] - scores[0]
            gap3 = scores[2] - scores[0] if len(scores) > 2 else 1e4
            rows.append([gap, gap / max(abs(base), 1.0), gap3, len(step), order, sim.lines_done / sim.lines_total,
                         sim.t / 3600.0])
            kinds.append(kind == "picker")
            obs_rows.append(np.asarray(batch.obs[kind][agent], np.float32).ravel())
            labels.append(kept != cn_move)
        batch = env.step(moves)
    return {"picker": np.array(kinds), "summary": np.array(rows, np.float64), "obs": padded(obs_rows),
            "departs": np.array(labels), "pick_rate": np.array(env.pick_rate()), "planner": np.array(spec)}


def padded(rows: list[np.ndarray], width: int | None = None) -> np.ndarray:
    """float32 [len(rows), width]: observation vectors of different lengths (the kinds differ), zero-padded to
    ``width`` (the longest by default)."""
    out = np.zeros((len(rows), max(len(r) for r in rows) if width is None else width), np.float32)
    for i, r in enumerate(rows):
        out[i, :len(r)] = r
    return out


def cached(path: Path | None, spec: str, make, played_before: str = DEFAULT_PLANNER) -> tuple[dict, bool]:
    """(the episode cached at ``path``, False), refused if another planner played it; else (``make()``, True),
    cached there. ``played_before``: the planner of episodes cached before the planner was recorded."""
    if path and path.exists():
        with np.load(path) as data:
            ep = dict(data)
        played = str(ep.get("planner", played_before))
        if played != spec:
            raise SystemExit(f"{path} was played by --planner {played!r}, not {spec!r}: "
                             "give this planner its own --cache folder")
        return ep, False
    ep = make()
    if path:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, lambda fh: np.savez(fh, **ep))
    return ep, True


def episodes(layout: str, seeds: tuple[int, ...], spec: str, cache: Path | None) -> list[dict[str, np.ndarray]]:
    out = []
    for seed in seeds:
        # Episodes cached before the planner was recorded were all played by the then only planner.
        ep, made = cached(cache / f"seed_{seed}.npz" if cache else None, spec, lambda: play(layout, seed, spec))
        if made:
            print(f"seed {seed}: {len(ep['departs'])} decisions, {ep['departs'].mean():.1%} departures, "
                  f"{float(ep['pick_rate']):.1f} lines/h", flush=True)
        out.append(ep)
    return out


def stack(eps: list[dict[str, np.ndarray]], picker: bool, width: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One kind's decisions of ``eps``: summaries, observations zero-padded to ``width``, labels."""
    summary, obs, y = [], [], []
    for e in eps:
        keep = e["picker"] == picker
        summary.append(e["summary"][keep])
        obs.append(np.pad(e["obs"][keep], ((0, 0), (0, width - e["obs"].shape[1]))))
        y.append(e["departs"][keep])
    return np.concatenate(summary), np.concatenate(obs), np.concatenate(y).astype(np.float32)


def auc(score: np.ndarray, y: np.ndarray) -> float:
    """P(a random departure scores above a random non-departure), ties counted half (Mann-Whitney)."""
    pos, neg = score[y > 0], score[y == 0]
    if not len(pos) or not len(neg):
        return float("nan")
    order = np.argsort(np.concatenate([pos, neg]), kind="stable")
    ranks = np.empty(len(order))
    ranks[order] = np.arange(1, len(order) + 1)
    values = np.concatenate([pos, neg])
    for v in np.unique(values):   # average ranks over ties
        tie = values == v
        ranks[tie] = ranks[tie].mean()
    return float((ranks[:len(pos)].sum() - len(pos) * (len(pos) + 1) / 2) / (len(pos) * len(neg)))


def fit(x: np.ndarray, y: np.ndarray, hidden: int, seed: int = 0, epochs: int = 300) -> torch.nn.Module:
    """Logistic regression (hidden 0) or a one-hidden-layer MLP, full batch, weighted to balance the classes."""
    torch.manual_seed(seed)
    net = (torch.nn.Linear(x.shape[1], 1) if hidden == 0 else
           torch.nn.Sequential(torch.nn.Linear(x.shape[1], hidden), torch.nn.ReLU(), torch.nn.Linear(hidden, 1)))
    xt, yt = torch.as_tensor(x, dtype=torch.float32), torch.as_tensor(y)
    pos_weight = torch.tensor((len(y) - y.sum()) / max(y.sum(), 1.0))
    opt = torch.optim.Adam(net.parameters(), lr=1e-2, weight_decay=1e-3)
    for _ in range(epochs):
        opt.zero_grad()
        loss = torch.nn.functional.binary_cross_entropy_with_logits(net(xt).squeeze(1), yt, pos_weight=pos_weight)
        loss.backward()
        opt.step()
    return net


def standardise(train: np.ndarray, test: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    mu, sd = train.mean(0), train.std(0) + 1e-6
    return (train - mu) / sd, (test - mu) / sd


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--layout", default="ptg/medium")
    p.add_argument("--planner", default=DEFAULT_PLANNER,
                   help="the rollout planner and its options, e.g. "
                        "rollout:horizon_s=300,future_orders=resampled,future_samples=8,depart_z=2")
    p.add_argument("--train-seeds", default="9101-9116")
    p.add_argument("--test-seeds", default="9201-9204")
    p.add_argument("--cache", default=None, help="folder for the played episodes (seed_S.npz)")
    p.add_argument("--out", default=None)
    args = p.parse_args()
    try:
        make_planner(args.planner)   # bad options fail here, before any episode is played
    except ValueError as err:
        p.error(str(err))
    torch.set_num_threads(1)
    cache = Path(args.cache) if args.cache else None
    train_seeds, test_seeds = parse_seeds(args.train_seeds), parse_seeds(args.test_seeds)
    train = episodes(args.layout, train_seeds, args.planner, cache)
    test = episodes(args.layout, test_seeds, args.planner, cache)
    seeds = train_seeds + test_seeds
    rate = np.array([float(e["pick_rate"]) for e in train + test])
    env = PTGEnv(load_layout(args.layout))   # FM and CN on the planner's seeds, for its gains (seconds)
    fm, cn = (np.array([play_heuristic(env, make_policy(n), s) for s in seeds]) for n in ("fm", "coordinated"))
    lines = [*record.header(f"{args.layout}, planner {args.planner} ({rate.mean():.1f} lines/h); "
                            f"fitted on seeds {args.train_seeds}, scored on {args.test_seeds}; ROC AUC of "
                            "'departs from CN' on the test decisions"),
             f"# on these {len(seeds)} seeds: FM {fm.mean():.1f}, CN {cn.mean():.1f}, the planner {rate.mean():.1f} "
             f"({gain(rate, fm).strip()} vs FM, {gain(rate, cn).strip()} vs CN; "
             f">= CN on {int((rate >= cn).sum())} of {len(seeds)})",
             f"{'kind':7} {'train':>6} {'test':>5} {'departs':>8} {'near tie':>9} {'logistic':>9} "
             f"{'MLP+obs':>8} {'MLP+obs (train)':>16}"]
    width = max(e["obs"].shape[1] for e in train + test)   # observations differ in length by kind
    for kind, picker in (("agv", False), ("picker", True)):
        s_tr, o_tr, y_tr = stack(train, picker, width)
        s_te, o_te, y_te = stack(test, picker, width)
        if not len(y_tr) or not len(y_te):
            lines.append(f"{kind:7} {len(y_tr):6d} {len(y_te):5d}  (no decisions to fit or score)")
            continue
        tie = auc(-s_te[:, 0], y_te)   # a smaller gap to CN's second choice: more likely a departure?
        a, b = standardise(s_tr, s_te)
        logistic = fit(a, y_tr, hidden=0)
        full_tr, full_te = standardise(np.hstack([s_tr, o_tr]), np.hstack([s_te, o_te]))
        mlp = fit(full_tr, y_tr, hidden=32)
        with torch.no_grad():
            lg = auc(logistic(torch.as_tensor(b, dtype=torch.float32)).squeeze(1).numpy(), y_te)
            ml = auc(mlp(torch.as_tensor(full_te, dtype=torch.float32)).squeeze(1).numpy(), y_te)
            ml_train = auc(mlp(torch.as_tensor(full_tr, dtype=torch.float32)).squeeze(1).numpy(), y_tr)
        lines.append(f"{kind:7} {len(y_tr):6d} {len(y_te):5d} {y_te.mean():8.1%} {tie:9.3f} {lg:9.3f} {ml:8.3f} "
                     f"{ml_train:16.3f}")
    lines.append("# train/test = decisions where the planner tried alternatives; departs = share of test decisions "
                 "where it kept one; near tie, logistic, MLP+obs = test AUCs (MLP+obs (train): on its own train rows)")
    lines.append(f"# summaries: {', '.join(SUMMARIES)}")
    record.emit(lines, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
