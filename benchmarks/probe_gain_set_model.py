"""Does a model over the whole joint state learn the pickers' planner gains better than one over a few features?

    PYTHONPATH=. python benchmarks/probe_gain_set_model.py --cache results/probe_amortised3 \
        --out benchmarks/results/ptg_gain_set_model.txt

``probe_amortised_gains.py`` found the planner's gains real (two independent measurements agree) and its regressions
on a tried move's features and the worker's flat observation vector weak (pickers: r 0.27 on held-out episodes,
a ceiling of 0.83, a flat learning curve). The flat vector makes an MLP learn each agent's slot apart. Here the
pickers' observations are read as a set, one element per agent: its block (cells, busy, waiting), its order's head
(AGVs), its kind, whether it is the deciding picker, and its relation to the tried location and to CN's (grid
distance of its current and target cells; its order's lines there). A DeepSets model (a shared encoder, mean and max
pooled, with the move's summaries) is fitted on the same cache, the same split and the same measurement as
``probe_amortised_gains.py``, and scored beside that probe's place-feature MLP. Pickers only: they see every AGV's
order, AGVs only their own.

Where the cache holds each agent's time to its next event (``agent_timing``; caches made since session 22),
both models are fitted again with it: the observation has each agent's cells and busy flag, not when it will be
free, which the planner's copies know (``ptg_gain_set_model_timing.txt``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from warehouse.compile import load_layout
from warehouse.envs.ptg import PTGEnv
from warehouse.experiments.sweep import parse_seeds

import record  # benchmarks/, the script's folder, is first on sys.path
from probe_amortised_gains import (DEFAULT_PLANNER, SUMMARIES, TAKEN, GainModel, correlation, episodes, held_back,
                                   stack)

PLACE_AT = len(SUMMARIES)   # the tried location's (row, col) in the summary rows; CN's follow nine columns later


def elements(data: dict, n_agv: int, n_picker: int, max_lines: int, timing: bool = False) -> np.ndarray:
    """[moves, agents, features]: each agent of the deciding picker's observation, relative to the tried location;
    with ``timing``, also the seconds until the agent's current activity ends (``agent_timing``: not observed)."""
    obs, summary = data["obs"], data["summary"]
    n, order_dim = n_agv + n_picker, 3 + 3 * max_lines
    blocks = obs[:, 6:6 + 6 * n].reshape(-1, n, 6)
    orders = np.zeros((len(obs), n, order_dim), np.float32)
    orders[:, :n_agv] = obs[:, 6 + 6 * n:6 + 6 * n + n_agv * order_dim].reshape(-1, n_agv, order_dim)
    slots = orders[:, :, 3:].reshape(len(obs), n, max_lines, 3)
    rel = []
    for at in (PLACE_AT, PLACE_AT + 9):   # the tried location, then CN's
        loc = summary[:, at:at + 2].astype(np.float32)
        for r, c in ((0, 1), (2, 3)):      # current and target cells
            rel.append(np.abs(blocks[:, :, r] - loc[:, None, 0]) + np.abs(blocks[:, :, c] - loc[:, None, 1]))
        there = ((slots[..., 0] > 0) & (np.abs(slots[..., 1] - loc[:, None, None, 0]) < 1e-4)
                 & (np.abs(slots[..., 2] - loc[:, None, None, 1]) < 1e-4))
        rel.append(there.sum(-1).astype(np.float32))
    kind = np.zeros((len(obs), n, 1), np.float32)
    kind[:, n_agv:] = 1
    me = (np.abs(blocks - obs[:, None, :6]).sum(-1) < 1e-6).astype(np.float32)[..., None]
    extra = [data["timing"][..., None]] if timing else []
    return np.concatenate([blocks, orders[:, :, :3], np.stack(rel, -1), kind, me, *extra], -1).astype(np.float32)


class SetModel(torch.nn.Module):
    def __init__(self, element_dim: int, summary_dim: int, hidden: int = 64):
        super().__init__()
        self.encode = torch.nn.Sequential(torch.nn.Linear(element_dim, hidden), torch.nn.ReLU(),
                                          torch.nn.Linear(hidden, hidden), torch.nn.ReLU())
        self.head = torch.nn.Sequential(torch.nn.Linear(2 * hidden + summary_dim, hidden), torch.nn.ReLU(),
                                        torch.nn.Linear(hidden, 1))

    def forward(self, elems: torch.Tensor, summary: torch.Tensor) -> torch.Tensor:
        z = self.encode(elems)
        return self.head(torch.cat([z.mean(1), z.max(1).values, summary], -1)).squeeze(-1)


def fit_set_model(parts: dict, dims: tuple[int, int, int], hidden: int, seed: int = 0,
                  timing: bool = False) -> tuple[SetModel, dict]:
    """Fitted on parts["fit"], stopped on parts["valid"]; returns the model and each part's standardised tensors."""
    elems = {k: elements(d, *dims, timing=timing) for k, d in parts.items()}
    flat = elems["fit"].reshape(-1, elems["fit"].shape[-1])
    em, es = flat.mean(0), flat.std(0) + 1e-6
    sm, ss = parts["fit"]["summary"].mean(0), parts["fit"]["summary"].std(0) + 1e-6
    tensors = {k: (torch.tensor((elems[k] - em) / es, dtype=torch.float32),
                   torch.tensor((parts[k]["summary"] - sm) / ss, dtype=torch.float32),
                   torch.tensor(np.clip(parts[k]["gain"], -8.0, 8.0), dtype=torch.float32)) for k in parts}
    torch.manual_seed(seed)
    model = SetModel(flat.shape[-1], parts["fit"]["summary"].shape[1], hidden)
    opt = torch.optim.Adam(model.parameters(), lr=1e-3, weight_decay=1e-4)
    gen = torch.Generator().manual_seed(seed)
    best, best_state, patience = np.inf, None, 0
    e, s, y = tensors["fit"]
    for _ in range(60):
        for idx in torch.randperm(len(y), generator=gen).split(256):
            opt.zero_grad()
            torch.nn.functional.mse_loss(model(e[idx], s[idx]), y[idx]).backward()
            opt.step()
        with torch.no_grad():
            v = float(torch.nn.functional.mse_loss(model(*tensors["valid"][:2]), tensors["valid"][2]))
        if v < best - 1e-4:
            best, patience, best_state = v, 0, {k: t.clone() for k, t in model.state_dict().items()}
        else:
            patience += 1
            if patience >= 6:
                break
    model.load_state_dict(best_state)
    return model, tensors


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--layout", default="ptg/medium")
    p.add_argument("--planner", default=DEFAULT_PLANNER)
    p.add_argument("--train-seeds", default="9301-9400")
    p.add_argument("--test-seeds", default="9401-9420")
    p.add_argument("--valid-share", type=float, default=0.2)
    p.add_argument("--hidden", type=int, default=64, help="width of the DeepSets encoder and head")
    p.add_argument("--cache", required=True, help="probe_amortised_gains.py's cache of measured episodes")
    p.add_argument("--out", default=None)
    args = p.parse_args()
    train_seeds = parse_seeds(args.train_seeds)
    try:
        n_valid = held_back(len(train_seeds), args.valid_share)
    except ValueError as err:
        p.error(f"--train-seeds {args.train_seeds}: {err}")
    torch.set_num_threads(2)
    train = episodes(args.layout, train_seeds, args.planner, Path(args.cache))
    test = episodes(args.layout, parse_seeds(args.test_seeds), args.planner, Path(args.cache))
    env = PTGEnv(load_layout(args.layout))
    dims = (env.n_agents["agv"], env.n_agents["picker"], env.max_lines)
    width = max(e["obs"].shape[1] for e in train + test)
    parts = {"fit": stack(train[:-n_valid], True, width), "valid": stack(train[-n_valid:], True, width),
             "test": stack(test, True, width)}
    model, tensors = fit_set_model(parts, dims, args.hidden)
    mlp = GainModel(64).fit(parts["fit"], parts["valid"])
    left = parts["test"]["summary"][:, TAKEN] == 0
    g1, g2 = parts["test"]["gain"][left], parts["test"]["gain_again"][left]
    with torch.no_grad():
        set_test = model(*tensors["test"][:2]).numpy()[left]
        set_fit = model(*tensors["fit"][:2]).numpy()
    rows = [("the second measurement (reliability r; ceiling sqrt r)", correlation(g1, g2)),
            ("place-feature MLP (probe_amortised_gains.py's)", correlation(mlp.predict(parts["test"])[left], g1)),
            (f"DeepSets ({args.hidden} wide) over every agent, relative to the move", correlation(set_test, g1)),
            ("DeepSets on its own fit rows", correlation(set_fit, parts["fit"]["gain"]))]
    if "timing" in parts["fit"]:   # the cache holds each agent's time to its next event: is that what is missing?
        timed, timed_tensors = fit_set_model(parts, dims, args.hidden, timing=True)
        with_time = {k: {**d, "summary": np.hstack([d["summary"], d["timing"]])} for k, d in parts.items()}
        timed_mlp = GainModel(64).fit(with_time["fit"], with_time["valid"])
        with torch.no_grad():
            timed_test = timed(*timed_tensors["test"][:2]).numpy()[left]
        rows += [("place-feature MLP + every agent's time to its next event",
                  correlation(timed_mlp.predict(with_time["test"])[left], g1)),
                 ("DeepSets + each agent's time to its next event", correlation(timed_test, g1))]
    lines = [*record.header(f"{args.layout}, pickers' tried moves of {args.cache} (planner {args.planner}); fitted on "
                            f"{args.train_seeds} less the last {n_valid}, scored on {args.test_seeds} where orders are left"),
             f"# {int(left.sum())} test moves; correlation with the first measurement of each tried move's gain"]
    lines += [f"{name:56} {r:6.3f}" for name, r in rows]
    record.emit(lines, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
