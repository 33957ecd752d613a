"""How far above FM can a PTG policy go? Rollout over CN, against FM and CN on the same episodes.

    PYTHONPATH=. python benchmarks/probe_ptg_rollout.py --layouts medium --episodes 10 --candidates 3 \
        --out benchmarks/results/ptg_rollout_headroom.txt

The rollout planner (``warehouse.heuristics.rollout``) tries each deciding agent's best few moves by
playing CN to the end of the episode in copies of the env. It is far too slow to deploy (minutes per
episode) but it is a policy: what it reaches, a learner could reach. The simple work bounds
(``probe_ptg_bounds.py``) are too loose to say that. Episode i is seed i for every policy, so the
gains are paired. The table is rewritten after every episode, so a stopped run keeps what it made.

``--future-orders known,resampled --future-samples 4`` (or ``none``) plays one planner column per setting:
what the copies know of the orders no AGV has taken yet (``benchmarks/results/ptg_rollout_future_orders.txt``).
Seed ranges run side by side (``--first-seed 0 --episodes 5`` and ``--first-seed 5 ...``) are summarised
together with ``--pool RECORD RECORD``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import time

import numpy as np

from warehouse.compile import load_layout
from warehouse.envs.ptg.env import PTGEnv
from warehouse.heuristics import make_policy
from warehouse.heuristics.rollout import RolloutCN

import record  # benchmarks/, the script's folder, is first on sys.path


def play(env: PTGEnv, policy, seed: int) -> float:
    batch = env.reset(seed=seed)
    policy.reset(env, seed=seed)
    while not batch.done:
        batch = env.step(policy.act(batch.obs, batch.mask))
    return env.pick_rate()


def gain(rates: np.ndarray, base: np.ndarray) -> str:
    diff = 100.0 * (rates - base) / base.mean()
    half = 1.96 * diff.std(ddof=1) / np.sqrt(len(diff)) if len(diff) > 1 else float("nan")
    return f"{diff.mean():+6.1f}% ± {half:.1f}"


def summarise(layout: str, names: list[str], rows: list[list[float]]) -> str:
    """One line per layout: FM, CN and each planner column (rows: FM, CN, then one rate per planner)."""
    a = np.asarray(rows)
    parts = [f"{layout}: {len(a)} episodes; FM {a[:, 0].mean():.1f}, CN {a[:, 1].mean():.1f} "
             f"({gain(a[:, 1], a[:, 0])} vs FM)"]
    for j, n in enumerate(names, start=2):
        parts.append(f"{n} {a[:, j].mean():.1f} ({gain(a[:, j], a[:, 0])} vs FM, {gain(a[:, j], a[:, 1])} vs CN; "
                     f">= CN on {int((a[:, j] >= a[:, 1]).sum())} of {len(a)})")
    if "rollout" in names:
        k = 2 + names.index("rollout")
        parts += [f"{n} vs rollout: {gain(a[:, j], a[:, k])}" for j, n in enumerate(names, start=2) if j != k]
    return "; ".join(parts)


def pool(paths: list[str]) -> str:
    """The per-episode rows of earlier records of this probe (e.g. seed ranges run side by side), summarised
    together. They must have the same columns; a seed found twice is refused."""
    header, rows, seen = None, {}, set()
    for path in paths:
        lines = [ln for ln in Path(path).read_text(encoding="utf-8").splitlines() if ln and not ln.startswith("#")]
        if not lines or not lines[0].startswith("layout"):
            raise SystemExit(f"{path}: not a record of probe_ptg_rollout.py (no 'layout seed ...' table)")
        if header is not None and lines[0] != header:
            raise SystemExit(f"{path}: its columns differ from {paths[0]}'s:\n  {lines[0]}\n  {header}")
        header = lines[0]
        for ln in lines[1:]:
            cells = ln.split()
            if len(cells) != len(header.split()) or not cells[1].isdigit():
                continue   # the summary lines
            key = (cells[0], int(cells[1]))
            if key in seen:
                raise SystemExit(f"{path}: {cells[0]} seed {cells[1]} is in an earlier file too")
            seen.add(key)
            rows.setdefault(cells[0], []).append([float(cells[2]), float(cells[3])]
                                                 + [float(c) for c in cells[4::3]])
    names = header.split()[4::3]
    return "\n".join(summarise(layout, names, r) for layout, r in rows.items())


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--layouts", nargs="+", default=["medium"])
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--first-seed", type=int, default=0)
    p.add_argument("--candidates", type=int, default=3, help="moves tried per deciding agent, CN's own included")
    p.add_argument("--horizon-s", type=float, default=None, help="simulated seconds per try (default: to the end)")
    p.add_argument("--future-orders", default="known",
                   help="comma-separated: known (the copies replay the real future orders), resampled (each decision's "
                        "tries play fresh draws of them), none (the copies get no more orders); one rollout "
                        "column per setting")
    p.add_argument("--future-samples", type=int, default=1,
                   help="with resampled: draws of the future orders per decision, each try scored by their mean")
    p.add_argument("--depart-z", type=float, default=0.0,
                   help="with resampled: keep CN's move unless another's paired gain over the draws clears this "
                        "many standard errors")
    p.add_argument("--pool", nargs="+", metavar="RECORD",
                   help="play nothing: summarise the per-episode rows of these earlier records together")
    p.add_argument("--out", default=None)
    args = p.parse_args()
    if args.pool:
        record.emit("\n".join(record.header("pooled from: " + " ".join(args.pool)) + [pool(args.pool)]) + "\n",
                    args.out)
        return 0
    futures = [f.strip() for f in args.future_orders.split(",") if f.strip()]

    def planner(future: str) -> RolloutCN:
        draws = dict(future_samples=args.future_samples, depart_z=args.depart_z) if future == "resampled" else {}
        return RolloutCN(args.candidates, horizon_s=args.horizon_s, future_orders=future, **draws)

    for f in futures:   # bad options fail here, before any episode is played
        try:
            planner(f)
        except ValueError as err:
            p.error(f"--future-orders {f}: {err}")
    resampled = f"ro:res{args.future_samples}" + (f"z{args.depart_z:g}" if args.depart_z else "")
    names = [{"known": "rollout", "none": "ro:none"}.get(f, resampled) for f in futures]
    head = record.header("episode i = seed i for every policy; lines/h; "
                         "gains: paired mean difference, ± 95% CI (normal approximation)")
    per_episode = [f"{'layout':<8} {'seed':>4} {'FM':>8} {'CN':>8} "
                   + " ".join(f"{n:>8} {'tries':>6} {'seconds':>8}" for n in names)]
    summary: list[str] = []

    def write() -> None:
        text = "\n".join(head + per_episode + [""] + summary) + "\n"
        if args.out:
            record.emit(text, args.out, echo=False)

    for name in args.layouts:
        env = PTGEnv(load_layout(f"ptg/{name}"))
        rows = []
        for seed in range(args.first_seed, args.first_seed + args.episodes):
            fm, cn = play(env, make_policy("fm", paradigm="ptg"), seed), play(env, make_policy("coordinated"), seed)
            row, cells = [fm, cn], []
            for f in futures:
                ro = planner(f)
                t0 = time.perf_counter()
                row.append(play(env, ro, seed))
                cells.append(f"{row[-1]:>8.1f} {ro.tries:>6} {time.perf_counter() - t0:>8.0f}")
            rows.append(row)
            per_episode.append(f"{name:<8} {seed:>4} {fm:>8.1f} {cn:>8.1f} " + " ".join(cells))
            print(per_episode[-1], flush=True)
            write()
        summary.append(summarise(name, names, rows))
        print(summary[-1], flush=True)
        write()
    if not args.out:
        print("\n".join(head + per_episode + [""] + summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
