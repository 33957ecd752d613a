"""Can a network learn the rollout planner's gains, so that a policy without tries departs where they pay?

    PYTHONPATH=. python benchmarks/probe_amortised_gains.py --train-seeds 9301-9360 --test-seeds 9401-9420 \
        --cache results/probe_amortised --out benchmarks/results/ptg_amortised_gains.txt

``probe_planner_departures.py`` asked whether the state predicts *where the planner departs* (a yes/no label
thresholded from noisy tries) and found no: ROC AUC 0.52-0.60. This probe asks the question a model-free
learner would have to answer instead: can a regression on many noisy measurements learn each tried move's
*gain* itself, and does a policy that departs on the learnt gain, with no tries, beat CN?

1. CN plays each episode. At every decision two side-by-side planners (``--planner``, the same options,
   different draws of the future orders) try every deciding worker's best few moves against CN's joint move
   and give their gains (``RolloutCN.candidate_gains``: paired gain over CN's move in standard errors of the
   draws; +-8 where every order is taken and the one copy plays the real future). Two independent measurements
   of the same gains tell how much of a measured gain is signal: their correlation r is the reliability, and
   no predictor of one measurement can correlate with it better than sqrt(r).
2. Per kind, regressions fitted on the train episodes' first measurement predict the test episodes' gains:
   CN's own score gap; ridge on a few summaries of the move (CN's score gap and rank, the step, the load, the
   clock, whether every order is taken) and what CN and the coordination features see of the tried location
   and of CN's (``PLACE``: cell, own travel, nearest picker's walk, when an AGV headed there arrives, AGVs
   headed, queued and needing a line there, a picker headed there); an MLP on those, and one with the
   worker's observation vector too, both stopped early on held-back train episodes. A learning curve
   refits the MLPs on a quarter and a half of the fit episodes: a curve still rising asks for more data.
3. On the test episodes a policy plays CN and moves a deciding worker to its tried move of the largest
   predicted gain where that clears ``--bars`` (side by side, as the planner with ``side_by_side=true``
   does; ``RolloutCN.candidates_of`` names the moves, nothing is tried). Paired against CN on the same episodes,
   and against the side-by-side planner itself (``--play-planner``: the tries, the level such a policy aims at).

Episodes are cached per seed (``--cache``) with the planner that measured them; another planner is refused.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from warehouse.compile import load_layout
from warehouse.envs.ptg import PTGEnv
from warehouse.envs.ptg.events import E_AGV_ARRIVE, E_DEPOT_DONE, E_PICK_DONE, E_PICKER_ARRIVE
from warehouse.experiments.sweep import parse_seeds
from warehouse.heuristics import make_policy
from warehouse.heuristics.coordinated_nearest import CoordinatedNearest
from warehouse.heuristics.nearest import location_metres
from warehouse.heuristics.rollout import RolloutCN

import record  # benchmarks/, the script's folder, is first on sys.path
from probe_planner_departures import auc, cached, padded
from probe_ptg_rollout import gain, play as play_heuristic

DEFAULT_PLANNER = ("rollout:candidates=5,horizon_s=150,future_orders=resampled,future_samples=8,depart_z=2,"
                   "side_by_side=true")
SUMMARIES = ("CN score gap", "relative gap", "rank among tried", "tried moves", "deciding workers", "order in step",
             "lines done", "time", "every order taken")   # then PLACE of the tried move and of CN's move
TAKEN = SUMMARIES.index("every order taken")
SECOND_DRAWS = 1_000_003   # the second planner's seed offset: other draws of the future orders, the same states
CLIP = 8.0


def make_planner(spec: str) -> RolloutCN:
    planner = make_policy(spec, paradigm="ptg")
    if not isinstance(planner, RolloutCN) or planner.gains != "side_by_side":
        raise ValueError(f"--planner {spec!r}: the probe needs a rollout planner with side-by-side gains")
    return planner


PLACE = ("row", "col", "own metres", "picker walk", "AGV there in", "AGVs headed", "AGVs queued",
         "picker headed", "AGVs needing")   # per location: of the tried move, then of CN's move


def place(env: PTGEnv, kind: str, agent: int, loc: int, walk: np.ndarray, there: np.ndarray,
          metres: np.ndarray) -> list[float]:
    """What CN and the coordination features see of one location for this worker (``PLACE``)."""
    sim, layout = env.sim, env.layout
    rows, cols = layout.grid_shape
    r, c = layout.location_cell[loc]
    me = int(sim.cur[agent + (env.n_agents["agv"] if kind == "picker" else 0)])
    return [r / max(rows - 1, 1), c / max(cols - 1, 1), metres[me, loc] / 100.0, walk[loc] / 100.0,
            (there[loc] - sim.t) / 100.0, float(sim.loc_agv_count[loc]), float(sim.loc_queue_len[loc]),
            float(sim.loc_picker[loc] >= 0), float(sim.agv_need[:, loc].sum())]


def agent_timing(sim) -> np.ndarray:
    """float32 [V + P]: seconds / 100 until each agent's current activity ends (its arrival, its pick or the pick
    it is being served, the depot), from the simulator's event queue; 0 for an agent idle, waiting or queued.
    The observation does not carry these (it has cells and busy flags), the planner's copies do."""
    V = sim.V
    out = np.full(V + sim.P, np.inf)
    for t, _, kind, a in sim.heap:
        if kind in (E_AGV_ARRIVE, E_DEPOT_DONE):
            out[a] = min(out[a], t)
        elif kind == E_PICKER_ARRIVE:
            out[V + a] = min(out[V + a], t)
        elif kind == E_PICK_DONE:
            out[V + a] = min(out[V + a], t)
            v = int(sim.pk_serving[a])
            out[v] = min(out[v], t)
    return np.where(np.isfinite(out), (out - sim.t) / 100.0, 0.0).astype(np.float32)


def move_rows(env: PTGEnv, obs: dict, candidates: list, cn: CoordinatedNearest,
              metres: np.ndarray) -> tuple[list, list, list, list]:
    """Per tried move of this decision: (kind is picker, summaries and both locations' ``PLACE``, the worker's
    observation, (agent, move)); ``cn`` has acted on this step."""
    sim = env.sim
    taken = sim.next_order >= sim.n_orders
    walk, there = cn.picker_walk(), cn.agv_there()
    kinds, rows, obs_rows, keys = [], [], [], []
    for order, (kind, agent, score, tried) in enumerate(candidates):
        cn_move = int(np.argmin(score)) + 1
        base = float(score[cn_move - 1]) - (sim.t if kind == "picker" else 0.0)   # pickers' scores are clock times
        at_cn = place(env, kind, agent, cn_move - 1, walk, there, metres)
        for rank, move in enumerate(tried):
            gap = float(score[move - 1] - score[cn_move - 1])
            rows.append([gap, gap / max(abs(base), 1.0), rank, len(tried), len(candidates), order,
                         sim.lines_done / sim.lines_total, sim.t / 3600.0, float(taken),
                         *place(env, kind, agent, move - 1, walk, there, metres), *at_cn])
            kinds.append(kind == "picker")
            obs_rows.append(np.asarray(obs[kind][agent], np.float32).ravel())
            keys.append((agent, move))
    return kinds, rows, obs_rows, keys


def measure(layout: str, seed: int, spec: str) -> dict[str, np.ndarray]:
    """One CN episode; at each decision both planners' gains of every tried move, with the move's features."""
    env = PTGEnv(load_layout(layout))
    first, second = make_planner(spec), make_planner(spec)
    batch = env.reset(seed=seed)
    first.reset(env, seed)
    second.reset(env, seed + SECOND_DRAWS)
    metres = location_metres(env.layout)
    kinds, rows, obs_rows, g1, g2, step_of, timing = [], [], [], [], [], [], []
    step = 0
    while not batch.done:
        cn, candidates = first.candidates_of(batch.obs, batch.mask)
        if candidates:
            k, r, o, keys = move_rows(env, batch.obs, candidates, first.base, metres)
            gains = first.candidate_gains(batch.obs, batch.mask), second.candidate_gains(batch.obs, batch.mask)
            for picker, (agent, move) in zip(k, keys):
                kind = "picker" if picker else "agv"
                g1.append(gains[0][kind][agent, move])
                g2.append(gains[1][kind][agent, move])
            kinds += k
            rows += r
            obs_rows += o
            step_of += [step] * len(k)
            timing += [agent_timing(env.sim)] * len(k)
        batch = env.step(cn)
        step += 1
    return {"picker": np.array(kinds), "summary": np.array(rows, np.float64), "obs": padded(obs_rows),
            "gain": np.array(g1, np.float32), "gain_again": np.array(g2, np.float32), "step": np.array(step_of),
            "timing": np.array(timing, np.float32),
            "pick_rate": np.array(env.pick_rate()), "planner": np.array(spec)}


def episodes(layout: str, seeds: tuple[int, ...], spec: str, cache: Path | None) -> list[dict[str, np.ndarray]]:
    out = []
    for seed in seeds:
        ep, made = cached(cache / f"seed_{seed}.npz" if cache else None, spec, lambda: measure(layout, seed, spec),
                          played_before="")
        if made:
            print(f"seed {seed}: {len(ep['gain'])} tried moves, CN {float(ep['pick_rate']):.1f} lines/h", flush=True)
        out.append(ep)
    return out


def stack(eps: list[dict], picker: bool, width: int) -> dict[str, np.ndarray]:
    """One kind's tried moves of ``eps``: summaries, observations zero-padded to ``width``, both gains, and the
    agents' timing where every episode's cache holds it (caches made before it was measured do not)."""
    parts = {"summary": [], "obs": [], "gain": [], "gain_again": []}
    if all("timing" in e for e in eps):
        parts["timing"] = []
    for e in eps:
        keep = e["picker"] == picker
        for name in parts:
            value = e[name][keep]
            if name == "obs":
                value = np.pad(value, ((0, 0), (0, width - value.shape[1])))
            parts[name].append(value)
    return {name: np.concatenate(v) for name, v in parts.items()}


class GainModel:
    """Standardised inputs -> predicted gain: ridge (hidden 0) or an MLP of two layers, early stopped; on the
    move's summaries and places, with the worker's observation vector where ``with_obs``."""

    def __init__(self, hidden: int, with_obs: bool = False):
        self.hidden, self.with_obs = hidden, with_obs

    def _x(self, data: dict) -> np.ndarray:
        return np.hstack([data["summary"], data["obs"]]) if self.with_obs else data["summary"]

    def fit(self, train: dict, valid: dict, seed: int = 0) -> "GainModel":
        x, xv = self._x(train), self._x(valid)
        self.mu, self.sd = x.mean(0), x.std(0) + 1e-6
        x, xv = (x - self.mu) / self.sd, (xv - self.mu) / self.sd
        y, yv = np.clip(train["gain"], -CLIP, CLIP), np.clip(valid["gain"], -CLIP, CLIP)
        if self.hidden == 0:
            a = np.hstack([x, np.ones((len(x), 1))])
            self.w = np.linalg.solve(a.T @ a + 1.0 * np.eye(a.shape[1]), a.T @ y)
            return self
        torch.manual_seed(seed)
        h = self.hidden
        self.net = torch.nn.Sequential(torch.nn.Linear(x.shape[1], h), torch.nn.ReLU(), torch.nn.Linear(h, h),
                                       torch.nn.ReLU(), torch.nn.Linear(h, 1))
        opt = torch.optim.Adam(self.net.parameters(), lr=1e-3, weight_decay=1e-4)
        xt, yt = torch.as_tensor(x, dtype=torch.float32), torch.as_tensor(y, dtype=torch.float32)
        xvt, yvt = torch.as_tensor(xv, dtype=torch.float32), torch.as_tensor(yv, dtype=torch.float32)
        gen = torch.Generator().manual_seed(seed)
        best, best_state, patience = np.inf, None, 0
        for _ in range(200):   # epochs; stops when the held-back episodes stop improving
            for idx in torch.randperm(len(xt), generator=gen).split(256):
                opt.zero_grad()
                loss = torch.nn.functional.mse_loss(self.net(xt[idx]).squeeze(1), yt[idx])
                loss.backward()
                opt.step()
            with torch.no_grad():
                v = float(torch.nn.functional.mse_loss(self.net(xvt).squeeze(1), yvt))
            if v < best - 1e-4:
                best, patience = v, 0
                best_state = {k: t.clone() for k, t in self.net.state_dict().items()}
            else:
                patience += 1
                if patience >= 8:
                    break
        self.net.load_state_dict(best_state)
        return self

    def predict(self, data: dict) -> np.ndarray:
        x = (self._x(data) - self.mu) / self.sd
        if self.hidden == 0:
            return np.hstack([x, np.ones((len(x), 1))]) @ self.w
        with torch.no_grad():
            return self.net(torch.as_tensor(x, dtype=torch.float32)).squeeze(1).numpy()


class AmortisedCN:
    """CN, with a deciding worker moved to its tried move of the largest predicted gain where that clears ``bar``
    (side by side, every other worker's gain predicted against CN's joint move); no tries."""

    def __init__(self, spec: str, models: dict[str, GainModel], width: int, bar: float):
        self.planner, self.models, self.width, self.bar = make_planner(spec), models, width, bar
        self.departures = self.decisions = 0

    def reset(self, env, seed=None) -> None:
        self.env = env
        self.planner.reset(env, seed)
        self.metres = location_metres(env.layout)

    def act(self, obs: dict, mask: dict) -> dict:
        actions, candidates = self.planner.candidates_of(obs, mask)
        if not candidates:
            return actions
        kinds, rows, obs_rows, keys = move_rows(self.env, obs, candidates, self.planner.base, self.metres)
        kinds, rows, obs_m = np.array(kinds), np.array(rows), padded(obs_rows, self.width)
        pred = np.empty(len(keys))
        for kind, picker in (("agv", False), ("picker", True)):
            sel = kinds == picker
            if sel.any():
                pred[sel] = self.models[kind].predict({"summary": rows[sel], "obs": obs_m[sel]})
        chosen = {k: v.copy() for k, v in actions.items()}
        best: dict = {}
        for j, (picker, (agent, move)) in enumerate(zip(kinds, keys)):
            kind = "picker" if picker else "agv"
            if pred[j] > best.get((kind, agent), (self.bar, 0))[0]:
                best[(kind, agent)] = (pred[j], move)
        self.decisions += len(candidates)
        for (kind, agent), (_, move) in best.items():
            if kind == "picker" and move in np.delete(chosen["picker"], agent):
                continue
            chosen[kind][agent] = move
            self.departures += 1
        return chosen


def held_back(n_train: int, share: float) -> int:
    """How many of ``n_train`` train episodes (the last ones) are held back to stop the fits; ValueError when
    that leaves none to fit or none held back."""
    n_valid = max(1, int(round(share * n_train)))
    if not 0 < n_valid < n_train:
        raise ValueError(f"the train seeds give {n_train} episodes: the models need some to fit and --valid-share "
                         f"{share} of them ({n_valid}) held back; give more train seeds")
    return n_valid


def correlation(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.corrcoef(a, b)[0, 1]) if len(a) > 2 and a.std() > 0 and b.std() > 0 else float("nan")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--layout", default="ptg/medium")
    p.add_argument("--planner", default=DEFAULT_PLANNER)
    p.add_argument("--train-seeds", default="9301-9360")
    p.add_argument("--test-seeds", default="9401-9420")
    p.add_argument("--valid-share", type=float, default=0.2, help="share of the train episodes held back to stop the MLP")
    p.add_argument("--bars", default="0.5,1,2", help="predicted gains a departure must clear, comma-separated")
    p.add_argument("--play-planner", action="store_true", help="also play the planner itself on the test episodes")
    p.add_argument("--measure-only", action="store_true", help="fill the cache and stop")
    p.add_argument("--cache", default=None)
    p.add_argument("--out", default=None)
    args = p.parse_args()
    try:
        make_planner(args.planner)
        bars = [float(b) for b in args.bars.split(",")]
    except ValueError as err:
        p.error(str(err))
    train_seeds, test_seeds = parse_seeds(args.train_seeds), parse_seeds(args.test_seeds)
    try:
        n_valid = 0 if args.measure_only else held_back(len(train_seeds), args.valid_share)
    except ValueError as err:
        p.error(f"--train-seeds {args.train_seeds}: {err}")
    torch.set_num_threads(1)
    cache = Path(args.cache) if args.cache else None
    train = episodes(args.layout, train_seeds, args.planner, cache)
    test = episodes(args.layout, test_seeds, args.planner, cache)
    if args.measure_only:
        return 0
    fit_eps, valid_eps = train[:-n_valid], train[-n_valid:]
    width = max(e["obs"].shape[1] for e in train + test)
    lines = [*record.header(f"{args.layout}, planner {args.planner}; measured on CN's episodes, fitted on seeds "
                            f"{args.train_seeds} (the last {n_valid} held back to stop the MLP), scored on "
                            f"{args.test_seeds}"),
             "## The gains of the tried moves on the test episodes: how much is signal, how much a model predicts",
             "# r(again) = correlation of the two planners' measurements (reliability); ceiling = sqrt(r(again)),",
             "# the best correlation any predictor of one measurement can reach; the models' columns are their",
             "# correlations with the first measurement. depart AUC: per worker, 'the first measurement clears 2",
             "# standard errors on some tried move' scored by the largest predicted (or second-measured) gain.",
             f"{'kind':7} {'future':9} {'moves':>7} {'gain>2':>7} {'r(again)':>9} {'ceiling':>8} {'CN gap':>7} "
             f"{'ridge':>7} {'MLP':>7} {'MLP+obs':>8} {'MLP+obs(train)':>15}"]
    models: dict[str, GainModel] = {}
    auc_lines = []
    for kind, picker in (("agv", False), ("picker", True)):
        fit_d, valid_d, test_d = (stack(eps, picker, width) for eps in (fit_eps, valid_eps, test))
        ridge = GainModel(0).fit(fit_d, valid_d)
        mlp_place = GainModel(64).fit(fit_d, valid_d)
        mlp = GainModel(64, with_obs=True).fit(fit_d, valid_d)
        preds = {"CN gap": -test_d["summary"][:, 0], "ridge": ridge.predict(test_d),
                 "MLP": mlp_place.predict(test_d), "MLP+obs": mlp.predict(test_d)}
        best = max(("MLP", mlp_place), ("MLP+obs", mlp), key=lambda m: correlation(
            m[1].predict(valid_d), valid_d["gain"]))   # the policy plays the one better on the held-back episodes
        models[kind] = best[1]
        train_mlp = mlp.predict(fit_d)
        for future, sel, sel_tr in (("orders", test_d["summary"][:, TAKEN] == 0, fit_d["summary"][:, TAKEN] == 0),
                                    ("all taken", test_d["summary"][:, TAKEN] == 1, fit_d["summary"][:, TAKEN] == 1)):
            g1, g2 = test_d["gain"][sel], test_d["gain_again"][sel]
            r = correlation(g1, g2)
            cells = " ".join(f"{correlation(pr[sel], g1):{max(7, len(name))}.3f}" for name, pr in preds.items())
            lines.append(f"{kind:7} {future:9} {int(sel.sum()):7d} {float((g1 > 2).mean()):7.1%} {r:9.3f} "
                         f"{np.sqrt(max(r, 0)):8.3f} {cells} "
                         f"{correlation(train_mlp[sel_tr], fit_d['gain'][sel_tr]):15.3f}")
        auc_lines.append(departure_aucs(kind, picker, test, preds[best[0]]) + f" ({best[0]})")
    lines += ["", "## Learning curve: the MLPs' correlation with the first measurement on the test episodes, tried moves",
              "## with orders left, fitted on the first share of the fit episodes (more data: a better fit?)",
              f"{'kind':7} {'episodes':>8} {'MLP':>7} {'MLP+obs':>8}"]
    for kind, picker in (("agv", False), ("picker", True)):
        valid_d, test_d = (stack(eps, picker, width) for eps in (valid_eps, test))
        sel = test_d["summary"][:, TAKEN] == 0
        for share in (0.25, 0.5, 1.0):
            part = fit_eps[:max(1, int(round(share * len(fit_eps))))]
            fit_d = stack(part, picker, width)
            cells = [correlation(GainModel(64, with_obs=o).fit(fit_d, valid_d).predict(test_d)[sel], test_d["gain"][sel])
                     for o in (False, True)]
            lines.append(f"{kind:7} {len(part):8d} {cells[0]:7.3f} {cells[1]:8.3f}")
    lines += ["", "## Departure AUC on the test decisions (per deciding worker)",
              f"{'kind':7} {'decisions':>9} {'departs':>8} {'second measurement':>19} {'model':>7}", *auc_lines]
    # play: CN, the amortised policy at each bar, optionally the planner itself
    env = PTGEnv(load_layout(args.layout))
    seeds = list(test_seeds)
    fm = np.array([play_heuristic(env, make_policy("fm"), s) for s in seeds])
    cn = np.array([float(e["pick_rate"]) for e in test])
    lines += ["", f"## Played on the test episodes ({len(seeds)}): paired against CN and FM (± 95% CI over episodes)",
              f"FM {fm.mean():.1f}, CN {cn.mean():.1f} ({gain(cn, fm).strip()} vs FM)"]
    for bar in bars:
        policy = AmortisedCN(args.planner, models, width, bar)
        rate = np.array([play_heuristic(env, policy, s) for s in seeds])
        lines.append(f"amortised, bar {bar:g}: {rate.mean():.1f} ({gain(rate, cn).strip()} vs CN, "
                     f"{gain(rate, fm).strip()} vs FM; departs on {policy.departures / max(policy.decisions, 1):.1%} "
                     "of decisions)")
        print(lines[-1], flush=True)
    if args.play_planner:
        rate = np.array([play_heuristic(env, make_planner(args.planner), s) for s in seeds])
        lines.append(f"the side-by-side planner itself: {rate.mean():.1f} ({gain(rate, cn).strip()} vs CN, "
                     f"{gain(rate, fm).strip()} vs FM)")
    record.emit(lines, args.out)
    return 0


def departure_aucs(kind: str, picker: bool, test: list[dict], pred: np.ndarray) -> str:
    """'The first measurement clears 2 on some tried move of this worker's decision', scored per worker."""
    labels, second, model = [], [], []
    start = 0
    for e in test:
        keep = e["picker"] == picker
        g1, g2, steps = e["gain"][keep], e["gain_again"][keep], e["step"][keep]
        agents = e["summary"][keep][:, SUMMARIES.index("order in step")]   # one per deciding worker of the step
        p = pred[start:start + len(g1)]
        start += len(g1)
        groups = np.unique(np.stack([steps, agents], 1), axis=0, return_inverse=True)[1].ravel()
        for gid in np.unique(groups):
            sel = groups == gid
            labels.append(float(g1[sel].max() > 2))
            second.append(float(g2[sel].max()))
            model.append(float(p[sel].max()))
    y = np.array(labels)
    return (f"{kind:7} {len(y):9d} {y.mean():8.1%} {auc(np.array(second), y):19.3f} "
            f"{auc(np.array(model), y):7.3f}")


if __name__ == "__main__":
    raise SystemExit(main())
