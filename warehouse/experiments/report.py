"""The report of one or more results folders: table, learning curves, markdown summary.

``load_results(roots)`` finds every run folder under the roots (any folder with a
``final.json``, ``progress.csv``, ``spec.json`` or ``config.json``), identified as
``<layout>/<algo>/seed_<s>`` by its ``spec.json`` (written by the sweep) or else
its path; a run with options beyond the paper gets its own row (a learner's ``hseac+dist``, a heuristic's
``fm+env(n_agvs=3)``; ``row_names.variant_of``). A run's score is ``final.json``'s ``pick_rate_final`` (the mean of
its last 50 episodes, per the run-folder contract, or a learner's ``final_window``); with ``last=K`` it is recomputed
from the last K rows of ``progress.csv``. Unfinished runs are left out of the
table unless ``include_partial`` (then their progress so far counts, flagged).

``write_report(roots, out)`` writes into ``out``: ``report.md``, ``table.md``,
``table.csv``, ``table.json``, ``table.tex``, ``table.txt``, ``gains.csv`` and
``curves_<paradigm>.{png,svg}``.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from warehouse.atomic import atomic_write_text
from warehouse.experiments import curves as curves_mod
from warehouse.experiments import table as table_mod
from warehouse.experiments.bootstrap import DEFAULT_CI, DEFAULT_REPS
from warehouse.experiments.paper_table import PAPER_TABLE
from warehouse.experiments.row_names import ALGO_ORDER, LAYOUT_ORDER, algo_label, layout_label, ordered, variant_of
from warehouse.experiments.run_folder import FINAL_WINDOW
from warehouse.experiments.run_spec import PARADIGMS, layout_key, paradigm_of
from warehouse.run_files import read_json, read_progress

RUN_FILES = ("final.json", "progress.csv", "spec.json", "config.json")
_SEED_DIR = re.compile(r"^seed_(\d+)$")


@dataclass
class RunRecord:
    path: Path
    algo: str
    layout: str
    seed: int
    status: str                  # done | partial | failed
    final: dict = field(default_factory=dict)
    episodes: np.ndarray = field(default_factory=lambda: np.zeros(0))
    pick_rate: np.ndarray = field(default_factory=lambda: np.zeros(0))
    score: float | None = None   # what the table uses
    error: str | None = None
    paradigm: str | None = None  # from config.json, else from the layout name
    synthetic: bool = False      # made by the synthetic runner: made-up figures that test the sweep machinery
    heuristic: bool = False      # made by the heuristic runner (a plugin's runs too, wherever the report is made)

    @property
    def n_episodes(self) -> int:
        """Episodes the run has: final.json's count when finished, else progress.csv's rows."""
        return int(self.final.get("episodes", len(self.pick_rate))) if self.status == "done" else len(self.pick_rate)


def _identify(folder: Path) -> tuple[str, str, int] | None:
    # A learner run's options beyond the paper (distance features) make it its own row: variant_of.
    config = read_json(folder / "config.json") or {}
    spec = read_json(folder / "spec.json")
    if spec and {"algo", "layout", "seed"} <= spec.keys():
        return variant_of(str(spec["algo"]).lower(), config), layout_key(str(spec["layout"])), int(spec["seed"])
    # A run's own config names its layout, so runs of one layout land in one column whatever the
    # folders around them are called (e.g. train_learning.sh's <layout>_lr<lr>/<algo>/seed_<s>).
    if {"algo", "layout", "seed"} <= config.keys() and config["layout"]:
        return variant_of(str(config["algo"]).lower(), config), layout_key(str(config["layout"])), int(config["seed"])
    m = _SEED_DIR.match(folder.name)
    if m and folder.parent != folder and folder.parent.parent != folder.parent:
        return folder.parent.name.lower(), folder.parent.parent.name, int(m.group(1))
    return None


def load_run(folder: Path, *, last: int | None = None, include_partial: bool = False) -> RunRecord | None:
    ident = _identify(folder)
    if ident is None:
        return None
    algo, layout, seed = ident
    final = read_json(folder / "final.json") or {}
    rows = read_progress(folder / "progress.csv")
    try:
        episodes = np.array([float(r["episode"]) for r in rows])
        rates = np.array([float(r["pick_rate"]) for r in rows])
    except (KeyError, ValueError):
        episodes = rates = np.zeros(0)
    done = final.get("status") == "done"
    status = "done" if done else ("failed" if (folder / "error.txt").exists() else "partial")
    config = read_json(folder / "config.json") or {}
    paradigm = config.get("paradigm") if config.get("paradigm") in PARADIGMS else paradigm_of(layout)
    rec = RunRecord(folder, algo, layout, seed, status, final, episodes, rates, paradigm=paradigm,
                    synthetic=config.get("runner") == "synthetic", heuristic=config.get("runner") == "heuristic")
    if (folder / "error.txt").exists() and not done:
        lines = (folder / "error.txt").read_text().strip().splitlines()
        rec.error = lines[-1] if lines else "error"
    elif (folder / "final.json").exists() and not final:
        rec.error = "final.json is not readable JSON"
    window = last or FINAL_WINDOW
    if done and last is None and "pick_rate_final" in final:
        rec.score = float(final["pick_rate_final"])
    elif (done or include_partial) and rates.size:
        rec.score = float(np.mean(rates[-window:]))
    if rec.score is not None and not math.isfinite(rec.score):
        # a diverged or empty run (final_summary writes NaN for no episodes) dropped out of its cell unseen, and
        # the cell's mean over the other seeds read higher
        rec.error, rec.score = f"its score is {rec.score} (pick_rate_final or its progress is not finite)", None
    return rec


def left_out(records: Sequence[RunRecord]) -> list[str]:
    """One line per run the table does not score, saying why, so that no run drops out unseen."""
    def why(r: RunRecord) -> str:
        if r.status == "failed":
            return f"failed: {r.error}"
        return r.error or "not finished (--include-partial scores it on its progress so far)"

    return [f"{r.path}: {why(r)}" for r in records if r.score is None]


def load_results(roots: Sequence[str | Path], *, last: int | None = None,
                 include_partial: bool = False) -> list[RunRecord]:
    """Every run folder under ``roots``. A run found twice (same layout/algo/seed) is an error
    when both copies finished; otherwise the finished (or further along) copy is kept."""
    records: dict[tuple[str, str, int], RunRecord] = {}
    for root in map(Path, roots):
        if not root.is_dir():
            raise FileNotFoundError(f"{root}: no such results folder")
        folders = sorted({p.parent for name in RUN_FILES for p in root.rglob(name)})
        for folder in folders:
            if any(q in folders for q in folder.parents):
                continue  # a checkpoint folder inside a run
            rec = load_run(folder, last=last, include_partial=include_partial)
            if rec is None:
                continue
            key = (rec.layout, rec.algo, rec.seed)
            old = records.get(key)
            if old is not None:
                if old.status == "done" and rec.status == "done":
                    raise ValueError(f"run {'/'.join(map(str, key))} found twice: {old.path} ({old.n_episodes} episodes) "
                                     f"and {folder} ({rec.n_episodes}); a cell pools one run per seed, so pass "
                                     f"results folders that hold one of them (move the other out)")
                if old.status == "done" or (rec.status != "done" and len(old.pick_rate) >= len(rec.pick_rate)):
                    continue  # keep the finished (or further along) copy
            records[key] = rec
    kinds: dict[tuple[str, str], set[bool]] = {}
    for (layout, algo, _), rec in records.items():
        if rec.score is not None:   # a run the table scores (an unfinished synthetic one pools nothing)
            kinds.setdefault((layout, algo), set()).add(rec.synthetic)
    mixed = [f"{algo} on {layout}" for (layout, algo), k in sorted(kinds.items()) if len(k) == 2]
    if mixed:   # the made-up curves pooled into a real learner's cell without a mark
        raise ValueError(f"{', '.join(mixed)}: the cell would pool runs of the synthetic runner (made-up figures "
                         "that test the sweep) with real runs; report them from separate folders")
    return [records[k] for k in sorted(records)]


# ---------------------------------------------------------------------------
# the report

@dataclass
class Report:
    records: list[RunRecord]
    table: table_mod.Table
    gains: list[table_mod.Gain]
    files: list[Path] = field(default_factory=list)
    last: int | None = None   # the episodes each score averages when recomputed from progress.csv


def build_report(roots: Sequence[str | Path], *, reps: int = DEFAULT_REPS, ci: float = DEFAULT_CI, seed: int = 0,
                 last: int | None = None, include_partial: bool = False) -> Report:
    records = load_results(roots, last=last, include_partial=include_partial)
    table = table_mod.build_table(records, reps=reps, ci=ci, seed=seed)
    gains = table_mod.relative_gains(records, table)
    return Report(records, table, gains, last=last)


def write_report(roots: Sequence[str | Path], out_dir: str | Path, *, reps: int = DEFAULT_REPS,
                 ci: float = DEFAULT_CI, seed: int = 0, last: int | None = None, include_partial: bool = False,
                 curves: bool = True, smooth_episodes: int | None = None,
                 formats: tuple[str, ...] = ("png", "svg")) -> Report:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rep = build_report(roots, reps=reps, ci=ci, seed=seed, last=last, include_partial=include_partial)
    t = rep.table
    figures: dict[str, list[Path]] = {}
    if curves:
        by_paradigm = curves_mod.learning_curves(rep.records, smooth_episodes=smooth_episodes, ci=ci, seed=seed)
        for para, layouts in by_paradigm.items():
            title = {"ptg": "Person-to-goods (PTG)", "gtp": "Goods-to-person (GTP)"}.get(para, para)
            figures[para] = curves_mod.plot_paradigm(layouts, f"{title}: pick rate during training",
                                                     out / f"curves_{para}", formats)
    texts = {
        "table.md": table_mod.to_markdown(t),
        "table.txt": table_mod.to_terminal(t),
        "table.csv": table_mod.to_csv(t),
        "table.tex": table_mod.to_latex(t),
        "table.json": json.dumps(table_mod.to_json(t), indent=2) + "\n",
        "gains.csv": gains_csv(rep.gains),
        "report.md": render_markdown(rep, roots, figures, out),
    }
    for name, text in texts.items():
        atomic_write_text(out / name, text)   # a kill mid-write left a 0-byte table.json in place of the old one
    rep.files = [out / n for n in texts] + [p for ps in figures.values() for p in ps]
    return rep


def gains_csv(gains: Iterable[table_mod.Gain]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    # n: the fewer seeds of the two sides; report.md prints "(n=1)" where the bounds say nothing
    w.writerow(["algo", "baseline", "layout", "gain_percent", "lo", "hi", "n"])
    for g in gains:
        w.writerow([g.algo, g.baseline, g.layout, repr(g.percent.point), repr(g.percent.lo), repr(g.percent.hi),
                    g.percent.n])
    return buf.getvalue()


def _fmt_gain(iv) -> str:
    if iv.n < 2:
        return f"{iv.point:+.1f}% (n=1)"
    return f"{iv.point:+.1f}% [{iv.lo:+.1f}, {iv.hi:+.1f}]"


def render_markdown(rep: Report, roots: Sequence[str | Path], figures: dict[str, list[Path]], out: Path) -> str:
    t = rep.table
    lines = ["# Results", ""]
    lines += ["Sources: " + ", ".join(f"`{r}`" for r in roots), ""]
    for root in map(Path, roots):
        manifest = read_json(root / "sweep.json")
        if manifest:
            for inv in manifest.get("invocations", []):
                cmd = " ".join(inv.get("command") or [])
                summary = ", ".join(f"{n} {s}" for s, n in (inv.get("summary") or {}).items())
                lines.append(f"- `{cmd}` ({inv.get('started')} → {inv.get('finished', 'unfinished')}"
                             + (f"; {summary}" if summary else "") + ")")
    counts = {s: sum(r.status == s for r in rep.records) for s in ("done", "partial", "failed")}
    lines += ["", (f"Runs: {len(rep.records)} ({counts['done']} finished, {counts['partial']} unfinished, "
                   f"{counts['failed']} failed).")]
    synthetic = sum(r.synthetic for r in rep.records)
    if synthetic:
        lines.append(f"{synthetic} of them are the synthetic runner's made-up figures (`--runner synthetic`, a test "
                     "of the sweep machinery), not simulations.")
    lines.append("")
    lines += ["## Pick rate (order-lines per hour)", "",
              ("Mean over seeds of each run's final pick rate"
               + (f" (the mean of its last {rep.last} episodes)" if rep.last else "")
               + f" ± half-width of the {t.ci:.0%} percentile bootstrap "
               f"CI over seeds ({t.reps} resamples, seed {t.seed}). Norm. columns: scores divided by the layout's "
               "best mean of the paper's heuristics (FM, PDM, CTA; not NL, CN or the planner), aggregated over layouts with seeds resampled within each layout "
               "(stratified bootstrap; mean of per-layout means, and IQM of all runs); (k/n) = over k of n layouts."),
              "", table_mod.to_markdown(t)]
    if t.partial:
        lines.append("\\* = includes unfinished runs, scored on their progress so far.")
    lines.append("")
    budgets: dict[str, set[int]] = {}
    for r in rep.records:
        if r.score is not None:
            budgets.setdefault(r.algo, set()).add(r.n_episodes)
    if budgets:
        lines += ["Episodes per run (heuristics: evaluation episodes; learners: training episodes; the paper "
                  "trained 10,000): " + ", ".join(f"{algo_label(a)} {'/'.join(map(str, sorted(budgets[a])))}"
                                                  for a in t.algos if a in budgets), ""]
    seeds = {(a, lay): len(s) for (a, lay), s in t.seeds.items()}
    if len(set(seeds.values())) > 1:
        lines += ["Seeds per cell: " + ", ".join(f"{algo_label(a)}/{layout_label(lay)} {n}"
                                                 for (a, lay), n in sorted(seeds.items())), ""]
    partial = [r for r in rep.records if r.status != "done" and r.score is not None]
    if partial:
        lines += [f"Includes {len(partial)} unfinished run(s), scored on their last {rep.last or FINAL_WINDOW} episodes so far: "
                  + ", ".join(f"{r.layout}/{r.algo}/seed_{r.seed} ({len(r.pick_rate)} ep.)" for r in partial), ""]
    if rep.gains:
        lines += ["## Relative gains over the heuristics", "",
                  f"100 × (mean / heuristic mean − 1), with a {t.ci:.0%} bootstrap CI (both sides resampled over seeds).", ""]
        for base in table_mod.BASELINES:
            gs = [g for g in rep.gains if g.baseline == base]
            if not gs:
                continue
            lays = ordered({g.layout for g in gs}, LAYOUT_ORDER)
            algos = ordered({g.algo for g in gs}, ALGO_ORDER)
            cell = {(g.algo, g.layout): g for g in gs}
            lines += [f"vs {algo_label(base)}:", "",
                      "| | " + " | ".join(layout_label(x) for x in lays) + " |",
                      "|:---|" + "---:|" * len(lays)]
            for a in algos:
                lines.append(f"| {algo_label(a)} | " + " | ".join(
                    _fmt_gain(cell[(a, x)].percent) if (a, x) in cell else "–" for x in lays) + " |")
            lines.append("")
        headline = [g for g in rep.gains if g.algo == "hseac" and g.baseline == t.baselines.get(g.layout)]
        if headline:
            lines += ["Headline (HSEAC vs the best of the paper's heuristics per layout): " + "; ".join(
                f"{layout_label(g.layout)} vs {algo_label(g.baseline)} {g.percent.point:+.1f}%" for g in headline), ""]
    compare = [(a, lay) for (a, lay) in t.cells if (a, lay) in PAPER_TABLE]
    if compare:
        lines += ["## Against the paper (Table I)", "", "| | layout | ours | paper | ours / paper |",
                  "|:---|:---|---:|---:|---:|"]
        for a, lay in sorted(compare, key=lambda k: (t.algos.index(k[0]), t.layouts.index(k[1]))):
            ours = t.cells[(a, lay)]
            paper = PAPER_TABLE[(a, lay)]
            lines.append(f"| {algo_label(a)} | {layout_label(lay)} | {table_mod.fmt_cell(ours)} | "
                         f"{paper[0]:.1f} ± {paper[1]:.1f} | {ours.point / paper[0]:.3f} |")
        lines.append("")
    if figures:
        lines += ["## Learning curves", "",
                  (f"Mean over seeds of the smoothed per-episode pick rate, {t.ci:.0%} bootstrap band over seeds; "
                   "heuristics dashed (mean over all their episodes)."), ""]
        for para, paths in figures.items():
            png = next((p for p in paths if p.suffix == ".png"), paths[0])
            lines.append(f"![{para.upper()} learning curves]({png.relative_to(out).as_posix()})")
        lines.append("")
    failed = [r for r in rep.records if r.status == "failed"]
    unfinished = [r for r in rep.records if r.status == "partial"]
    if failed or unfinished:
        lines += ["## Not finished", ""]
        lines += [f"- failed: `{r.layout}/{r.algo}/seed_{r.seed}`: {r.error}" for r in failed]
        lines += [f"- unfinished: `{r.layout}/{r.algo}/seed_{r.seed}` ({len(r.pick_rate)} episodes so far)"
                  for r in unfinished]
        lines.append("")
    return "\n".join(lines)
