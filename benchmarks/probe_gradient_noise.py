"""How much signal is in the workers' policy gradients? The gradient noise scale of a learner's actors.

    PYTHONPATH=. python benchmarks/probe_gradient_noise.py --updates 400 \
        "IAC +dist, at the start=fresh:results/learn_distance_nonoop/ptg_medium_lr3e-4_ep3000/iac/seed_0" \
        "IAC +dist, after 3,000 episodes=results/learn_distance_nonoop/ptg_medium_lr3e-4_ep3000/iac/seed_0" \
        --out benchmarks/results/ptg_gradient_noise.txt

Each LABEL=RUN continues a copy of the run's checkpoint (``fresh:RUN``: the run's config from its
initial weights) with the actors frozen: every update computes the training loss and its gradient
as training does, records each kind's actor gradient (before clipping) and drops it, so the policy
that collects the data stays the one being measured; the critics (and a manager) go on learning as
in training. Over N recorded updates, with g_i the gradient of update i:

* ``noise scale`` B = tr(Sigma) / |G|^2 (McCandlish et al. 2018, "An Empirical Model of Large-Batch
  Training", B_simple), Sigma the covariance of the g_i and |G|^2 = |mean g|^2 - tr(Sigma) / N an
  unbiased estimate of the true gradient's squared norm. It is the number of update batches whose
  average gradient has as much signal as noise. ``inf``: the mean gradient is within noise of 0.
* ``split-half cos``: the cosine between the mean gradients of the first and the second half of the
  updates (about 1 for a clear direction; about 0 for noise).
* ``|t|>3``: the share of actor parameters whose mean gradient is more than 3 standard errors from 0
  (0.27% from noise alone). Adam scales each parameter's step by its own gradient's size, so a few
  parameters with a steady gradient (a distance gate, say) can move while the whole vector is noise.
"""

from __future__ import annotations

import argparse
import json
import shutil
import signal
import tempfile
from pathlib import Path

import numpy as np
import torch

import warehouse.learn.trainer as trainer_module
from warehouse.learn.config import TrainConfig
from warehouse.learn.trainer import Trainer

import record  # benchmarks/, the script's folder, is first on sys.path


def record_actor_gradients(run: Path, fresh: bool, updates: int) -> dict[str, np.ndarray]:
    """[updates, params] actor gradients per kind, from a frozen copy of ``run``'s policy."""
    cfg = json.loads((run / "config.json").read_text())
    tmp = Path(tempfile.mkdtemp(prefix="grad_noise_"))
    try:
        if not fresh:
            (tmp / "checkpoints").mkdir()
            shutil.copy(run / "checkpoints" / "latest.pt", tmp / "checkpoints" / "latest.pt")
        fields = {k: v for k, v in cfg.items() if k in TrainConfig.__dataclass_fields__}
        fields.update(episodes=10**6, progress=False, tensorboard=False, checkpoint_every=10**9)
        trainer = Trainer(TrainConfig.from_dict(fields), tmp, resume=not fresh)
        kind_of = {id(trainer.model.workers[k].actor): k for k in trainer.spec.kinds}
        grads: dict[str, list[np.ndarray]] = {k: [] for k in trainer.spec.kinds}
        clip = trainer_module.clip_per_member

        def record_then_clip(modules, max_norm):
            actor, critic = modules
            kind = kind_of[id(actor)]
            if all(p.grad is not None for p in actor.parameters()):
                grads[kind].append(torch.cat([p.grad.flatten() for p in actor.parameters()]).double().numpy())
            for p in actor.parameters():
                p.grad = None          # Adam skips parameters without a gradient: the actor stays as it is
            clip([critic], max_norm)
            if min(len(g) for g in grads.values()) >= updates and trainer.stop_signal is None:
                trainer.stop_signal = signal.SIGTERM   # finish the episodes in flight, then stop

        trainer_module.clip_per_member = record_then_clip
        try:
            trainer.run()
        finally:
            trainer_module.clip_per_member = clip
        return {k: np.stack(g[:updates]) for k, g in grads.items()}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def noise_stats(g: np.ndarray) -> tuple[float, float, float, float]:
    """(noise scale B, split-half cosine, |mean g|, share of parameters with |t| > 3) of [N, D] gradients."""
    n = len(g)
    mean = g.mean(0)
    trace_sigma = ((g - mean) ** 2).sum(1).sum() / (n - 1)
    signal_sq = float(mean @ mean) - trace_sigma / n
    scale = trace_sigma / signal_sq if signal_sq > 0 else float("inf")
    a, b = g[: n // 2].mean(0), g[n // 2:].mean(0)
    cos = float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))
    se = g.std(0, ddof=1) / np.sqrt(n)
    moving = se > 0                                  # parameters that got a gradient at all
    steady = float((np.abs(mean[moving]) > 3 * se[moving]).mean()) if moving.any() else 0.0
    return scale, cos, float(np.linalg.norm(mean)), steady


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+", metavar="LABEL=[fresh:]RUN")
    p.add_argument("--updates", type=int, default=400, help="recorded updates per run (at least 4)")
    p.add_argument("--out", default=None)
    args = p.parse_args()
    if args.updates < 4:
        p.error("--updates must be at least 4")
    lines = [*record.header(),
             f"# {args.updates} updates per run, actors frozen; B = gradient noise scale in update batches "
             "(inf: no signal above noise); cos = split-half cosine of the mean gradients",
             f"{'run':<44} {'kind':<7} {'B':>9} {'cos':>6} {'|mean g|':>9} {'|t|>3':>7}"]
    print("\n".join(lines), flush=True)
    for item in args.runs:
        label, sep, target = item.partition("=")
        if not sep:
            p.error(f"expected LABEL=[fresh:]RUN, got {item!r}")
        fresh = target.startswith("fresh:")
        run = Path(target.removeprefix("fresh:"))
        for kind, g in record_actor_gradients(run, fresh, args.updates).items():
            scale, cos, norm, steady = noise_stats(g)
            lines.append(f"{label:<44} {kind:<7} {scale:>9.1f} {cos:>6.2f} {norm:>9.2e} {100 * steady:>6.1f}%")
            print(lines[-1], flush=True)
    if args.out:
        record.emit(lines, args.out, echo=False)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
