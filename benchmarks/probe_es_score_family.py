"""Is there a reactive rule well above CN? CMA-ES over a richer family of CN-like scores, with common random numbers.

    pip install cma   # or the package's [probes] extra
    PYTHONPATH=. python benchmarks/probe_es_score_family.py --generations 50 --popsize 16 --episodes 16 \
        --seed 2 --train-seed 60000 --out benchmarks/results/ptg_es_score_family.txt

The model-free learners stay at or under CN (+3.7% over FM on PTG Medium) and the gradient is
buried in noise near their policies (``ptg_gradient_noise.txt``). This probe searches a policy
family directly on the pick rate, with no gradient: every deciding worker scores each location
it may go to by a weighted sum of what CN and the coordination features see of it, plus a few
things they do not (queues, shared lines, the next stop), and goes to the lowest score, as CN
does. CN is the point ``CN_WEIGHTS`` of the family (every evaluation checks that it replays CN), so the
search starts at CN.

AGV ``v`` with item lines left, per location ``l`` of its order (metres):

    travel(v, l) + w . [nearest picker's walk to l, nearest free picker's walk to l,
                        10 x AGVs headed to l, 10 x [a picker is headed to l],
                        l to the nearest other line of v's order, l to the depot if l is v's last line,
                        10 x other AGVs whose order has a line at l]

Picker ``p``, per location ``l`` where an AGV is headed and no picker (seconds):

    max(own arrival, the AGV's) + u . [own walk, own wait for the AGV, 10 x AGVs headed to l,
                                       10 x AGVs whose order has a line at l and not headed there,
                                       l to the nearest other location open to pickers / picker speed]

CMA-ES (the ``cma`` package) plays every candidate of a generation on the same seeded episodes
(fresh seeds each generation, none of the evaluation's), so it ranks candidates on paired
differences. The final mean is then played on episodes 0..N-1 beside CN and FM (paired).
A negative weight attracts: e.g. pickers drawn to locations several AGVs need.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import time

import numpy as np

from warehouse.compile import load_layout
from warehouse.envs.ptg.env import PTGEnv
from warehouse.experiments.evaluate import mean_ci
from warehouse.heuristics import make_policy
from warehouse.heuristics.coordinated_nearest import CoordinatedNearest

import record  # benchmarks/, the script's folder, is first on sys.path

AGV_TERMS = ("picker_walk", "free_picker_walk", "agvs_headed", "picker_headed", "next_line", "last_to_depot",
             "shared_line")
PICKER_TERMS = ("own_walk", "own_wait", "agvs_headed", "lines_not_headed", "next_open")
CN_WEIGHTS = np.array([2.0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0])   # CN's weight 2 on the nearest picker's walk
COUNT_M = 10.0   # a count term's unit: 10 metres (AGVs) or 10 seconds (pickers) per AGV


class ScoredCN(CoordinatedNearest):
    """CN with every deciding worker's score a weighted sum of the terms above (``weights``: AGV terms, then
    picker terms). At ``CN_WEIGHTS`` it is CN move for move."""

    def __init__(self, weights) -> None:
        super().__init__(weight=float(weights[0]))
        w = np.asarray(weights, np.float64)
        if w.shape != (len(AGV_TERMS) + len(PICKER_TERMS),) or not np.isfinite(w).all():
            raise ValueError(f"weights: {len(AGV_TERMS) + len(PICKER_TERMS)} finite numbers "
                             f"({', '.join(AGV_TERMS)}; then {', '.join(PICKER_TERMS)}), got {weights!r}")
        self.w_agv, self.w_pk = w[:len(AGV_TERMS)], w[len(AGV_TERMS):]

    def reset(self, env, seed=None) -> None:
        super().reset(env, seed)
        nd = env.layout.n_delivery
        self._depot = self._from[:, :nd].min(1)

    def act(self, obs, mask):
        if self.env is None:
            raise RuntimeError("call reset(env, seed) before act()")
        sim, V = self.env.sim, self.env.n_agents["agv"]
        m_agv, m_pk = np.asarray(mask["agv"]) != 0, np.asarray(mask["picker"]) != 0
        agv = np.zeros(V, np.int64)
        terms = None   # computed once, when some AGV has item lines to choose from (as CN's walk)
        for v in np.flatnonzero(m_agv[:, 1:].any(1)).tolist():
            valid = m_agv[v, 1:]
            if terms is None and valid[sim.n_delivery:].any():
                terms = self._shared_agv_terms()
            score = self.agv_scores(v, valid, None if terms is None else terms[0])   # CN's own score
            if score is None:                                    # delivering: the nearest depot, as CN
                score = np.where(valid, self._from[int(sim.cur[v])], np.inf)
            else:
                score = self._more_agv_terms(v, score, terms)
            agv[v] = int(np.argmin(score)) + 1
        return {"agv": agv, "picker": self._scored_picks(m_pk)}

    def _shared_agv_terms(self) -> list[np.ndarray]:
        sim = self.env.sim
        walk = self.picker_walk()
        free = sim.pk_tgt < 0
        free_walk = self._from[sim.pk_loc[free]].min(0) if free.any() else walk
        headed = COUNT_M * sim.loc_agv_count
        picker_headed = COUNT_M * (sim.loc_picker >= 0)
        return [walk, free_walk, headed, picker_headed, COUNT_M * sim.agv_need.sum(0)]

    def _more_agv_terms(self, v: int, score: np.ndarray, terms: list[np.ndarray]) -> np.ndarray:
        """CN's score of AGV ``v`` (travel + ``weight`` x the nearest picker's walk; inf where not allowed) plus
        the family's other terms."""
        sim, w = self.env.sim, self.w_agv
        _, free_walk, headed, picker_headed, needing = terms
        score = score + w[1] * free_walk + w[2] * headed + w[3] * picker_headed
        lines = np.flatnonzero(sim.agv_need[v])
        if len(lines) > 1 and w[4] != 0:
            d = self._from[:, lines]                                  # [L, lines]
            other = np.where(d > 0, d, np.inf).min(1)                 # nearest *other* line (a line is 0 from itself)
            score = score + w[4] * np.where(np.isfinite(other), other, 0.0)
        if len(lines) == 1:
            score = score + w[5] * self._depot
        return score + w[6] * (needing - COUNT_M * sim.agv_need[v])

    def _scored_picks(self, m: np.ndarray) -> np.ndarray:
        sim, u = self.env.sim, self.w_pk
        actions = np.zeros(m.shape[0], np.int64)
        deciding = np.flatnonzero(m[:, 1:].any(1)).tolist()
        if not deciding:
            return actions
        there = self.agv_there()
        headed = COUNT_M * sim.loc_agv_count
        not_headed = COUNT_M * np.maximum(sim.agv_need.sum(0) - sim.loc_agv_count, 0)
        open_ = m[:, 1:].any(0)                                   # locations open to pickers
        taken = np.zeros(sim.L, bool)
        V = self.env.n_agents["agv"]
        for p in deciding:
            valid = m[p, 1:] & ~taken
            if not valid.any():
                continue
            walk_s = self._from[int(sim.cur[V + p])] / sim.p.picker_speed
            arrive = sim.t + walk_s
            start = np.maximum(arrive, there)                         # CN's pick_starts, before its mask
            score = start + u[0] * walk_s + u[1] * (start - arrive) + u[2] * headed + u[3] * not_headed
            if u[4] != 0:
                locs = np.flatnonzero(open_ & ~taken)
                d = self._from[:, locs]
                other = np.where(d > 0, d, np.inf).min(1)
                score = score + u[4] * np.where(np.isfinite(other), other, 0.0) / sim.p.picker_speed
            loc = int(np.argmin(np.where(valid, score, np.inf)))
            actions[p] = loc + 1
            taken[loc] = True
        return actions


_ENV: PTGEnv | None = None


def _init(layout: str) -> None:
    global _ENV
    _ENV = PTGEnv(load_layout(f"ptg/{layout}"))


def _play(job: tuple[str, object, int]) -> float:
    kind, arg, seed = job
    policy = ScoredCN(arg) if kind == "scored" else make_policy(arg)
    b = _ENV.reset(seed=seed)
    policy.reset(_ENV, seed=seed)
    while not b.done:
        b = _ENV.step(policy.act(b.obs, b.mask))
    return float(_ENV.episode_summary()["pick_rate"])


def paired_line(name: str, rates: np.ndarray, base: np.ndarray, base_name: str) -> str:
    gain = mean_ci(100.0 * (rates / base - 1.0))
    return f"  {name:<10} vs {base_name:<3} {gain.mean:+6.2f}% ± {gain.half_width:.2f}  (above on {int((rates > base).sum())} of {len(rates)})"


def search(pool, args, names: list[str], lines: list[str], started: float) -> np.ndarray:
    """CMA-ES from CN's weights; every candidate of a generation (and CN) plays the same fresh seeds.
    Appends a line per generation to ``lines``; returns the final mean."""
    try:
        import cma
    except ImportError:
        raise SystemExit("the search needs the cma package: pip install cma (or the package's [probes] extra)") from None

    es = cma.CMAEvolutionStrategy(CN_WEIGHTS.tolist(), args.sigma,
                                  {"popsize": args.popsize, "seed": args.seed, "verbose": -9})
    lines.append(f"{'gen':>4} {'best':>8} {'median':>8} {'CN':>8}  mean weights ({', '.join(names)})")
    for g in range(args.generations):
        seeds = [args.train_seed + g * args.episodes + i for i in range(args.episodes)]
        xs = es.ask()
        jobs = [("scored", x, s) for x in xs for s in seeds] + [("coordinated", "coordinated", s) for s in seeds]
        r = np.array(pool.map(_play, jobs, chunksize=4))
        cand = r[:-args.episodes].reshape(len(xs), args.episodes).mean(1)
        cn = r[-args.episodes:].mean()
        es.tell(xs, (-cand).tolist())
        lines.append(f"{g:>4} {cand.max():8.1f} {np.median(cand):8.1f} {cn:8.1f}  "
                     + " ".join(f"{x:+.2f}" for x in es.mean))
        print(lines[-1], f"({time.time() - started:.0f} s)", flush=True)
    return np.asarray(es.mean)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--layout", default="medium")
    p.add_argument("--generations", type=int, default=60)
    p.add_argument("--popsize", type=int, default=12)
    p.add_argument("--episodes", type=int, default=8, help="seeded episodes per candidate per generation")
    p.add_argument("--sigma", type=float, default=0.5, help="CMA-ES's initial step (weights are O(1))")
    p.add_argument("--train-seed", type=int, default=50_000, help="generation g plays seeds S + g * episodes ...")
    p.add_argument("--eval-episodes", type=int, default=100, help="episodes 0..N-1, paired against CN and FM")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seed", type=int, default=1, help="CMA-ES's own seed")
    p.add_argument("--weights", default=None,
                   help="comma-separated weights (AGV terms, then picker terms): skip the search, evaluate these")
    p.add_argument("--out", default=None)
    args = p.parse_args()
    for name in ("coordinated", "fm"):
        make_policy(name)                                         # a wrong name fails now, not after the search
    given = None
    if args.weights is not None:
        try:
            given = ScoredCN([float(x) for x in args.weights.split(",")])
        except ValueError as e:
            p.error(f"--weights: {e}")
    if args.generations < 1 or args.popsize < 2 or args.episodes < 1 or args.eval_episodes < 2:
        p.error("--generations >= 1, --popsize >= 2, --episodes >= 1 and --eval-episodes >= 2")
    names = [f"agv.{t}" for t in AGV_TERMS] + [f"picker.{t}" for t in PICKER_TERMS]
    searched = "given weights" if given is not None else (
        f"CMA-ES popsize {args.popsize}, {args.generations} generations of {args.episodes} common seeded episodes "
        f"(seeds {args.train_seed}+), sigma0 {args.sigma}, started at CN")
    lines = [*record.header(f"PTG {args.layout}; {searched}; then episodes 0-{args.eval_episodes - 1} paired")]
    started = time.time()
    with mp.Pool(args.workers, initializer=_init, initargs=(args.layout,)) as pool:
        if given is None:
            final = search(pool, args, names, lines, started)
        else:
            final = np.concatenate((given.w_agv, given.w_pk))
        seeds = list(range(args.eval_episodes))
        rates = {name: np.array(pool.map(_play, [(kind, arg, s) for s in seeds], chunksize=4))
                 for name, kind, arg in (("ES mean", "scored", final), ("CN", "coordinated", "coordinated"),
                                         ("FM", "fm", "fm"), ("CN family", "scored", CN_WEIGHTS))}
    if not np.array_equal(rates["CN family"], rates["CN"]):
        raise SystemExit("the family at CN_WEIGHTS did not replay CN: the probe's terms are wrong")
    lines += ["", f"{'weights given' if given is not None else f'final mean weights after {args.generations} generations'} "
                  f"({time.time() - started:.0f} s; --weights {','.join(f'{x:.4f}' for x in final)}):"]
    lines += [f"  {n:<26} {x:+.3f}" for n, x in zip(names, final)]
    lines += ["", f"episodes 0-{args.eval_episodes - 1}, mean pick rate (lines/h):"]
    lines += [f"  {n:<10} {rates[n].mean():8.1f}" for n in ("ES mean", "CN", "FM")]
    lines += [paired_line("ES mean", rates["ES mean"], rates["CN"], "CN"),
              paired_line("ES mean", rates["ES mean"], rates["FM"], "FM"),
              paired_line("CN", rates["CN"], rates["FM"], "FM")]
    record.emit(lines, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
