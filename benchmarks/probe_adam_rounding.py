"""How far torch's fused Adam and foreach Adam part on the same gradients: rounding, not a different step.

    python benchmarks/probe_adam_rounding.py [--out benchmarks/results/replay_committed_runs_adam.txt]

The trainer moved from foreach to fused Adam (af4e7a3, for speed); the committed plain HIAC runs of GTP
Small made before it replay to the bit on the old code, and seed 1 parts from the new at episode 33
(replay_committed_runs.txt). This measures the parting's seed: the same parameters and the same gradient
stream through both optimisers, at the trainer's lr and eps.
"""

from __future__ import annotations

import argparse

import torch

import record


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--entries", type=int, default=200_000)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--eps", type=float, default=1e-3)
    ap.add_argument("--out")
    args = ap.parse_args()
    lines = [*record.header(f"{args.entries:,} float32 parameters drawn N(0, 0.1), gradients N(0, 0.01), "
                            f"lr {args.lr:g}, eps {args.eps:g}"),
             f"{'steps':>5}  {'entries that differ':>20}  {'largest difference':>18}  {'largest move':>12}"]
    for steps in (1, 10, 100):
        gen = torch.Generator().manual_seed(steps)
        start = torch.randn(args.entries, generator=gen) * 0.1
        params = {name: start.clone().requires_grad_() for name in ("foreach", "fused")}
        opts = {name: torch.optim.Adam([p], lr=args.lr, eps=args.eps, **{name: True}) for name, p in params.items()}
        for _ in range(steps):
            grad = torch.randn(args.entries, generator=gen) * 0.01
            for name, p in params.items():
                p.grad = grad.clone()
                opts[name].step()
        a, b = params["foreach"].detach(), params["fused"].detach()
        differ = int((a != b).sum())
        lines.append(f"{steps:>5}  {differ:>10,} ({differ / args.entries:6.2%})  {float((a - b).abs().max()):>18.3g}  "
                     f"{float((a - start).abs().max()):>12.3g}")
    record.emit(lines, args.out)


if __name__ == "__main__":
    main()
