"""The paper-style results table: rows = algorithms, columns = layouts.

Each cell is the mean over seeds of the runs' final pick rate with a 95% percentile
bootstrap CI over those seeds (one stratum). The aggregate columns follow rliable's
aggregate metrics: every layout's scores are divided by that layout's best
heuristic mean (FM / PDM / CTA, whichever is higher; a fixed reference, not
resampled), then the mean over layouts of the per-layout means ("norm. mean") and
the interquartile mean over all runs ("norm. IQM") get a stratified bootstrap CI
(seeds resampled within each layout independently).

Cells print like the paper: ``mean ± h`` where h is half the CI's width (our
percentile intervals need not be symmetric; the CSV / JSON keep both bounds).
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
import zlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from warehouse.experiments.bootstrap import (
    DEFAULT_CI,
    DEFAULT_REPS,
    Interval,
    bootstrap_ratio,
    stratified_bootstrap,
)
from warehouse.experiments.run_spec import LEARNERS, algo_name, is_heuristic

ALGO_ORDER: tuple[str, ...] = ("fm", "pdm", "cta", "nearest", "coordinated", "rollout", "random") + LEARNERS
LAYOUT_ORDER: tuple[str, ...] = ("ptg_small", "ptg_medium", "ptg_large", "ptg_disjoint", "gtp_small", "gtp_large")
BASELINES: tuple[str, ...] = ("fm", "pdm", "cta")   # the paper's heuristics: the gains are over these
ALGO_LABEL = {"fm": "FM", "pdm": "PDM", "cta": "CTA", "nearest": "NL", "coordinated": "CN", "rollout": "Rollout",
              "random": "Random", "iac": "IAC", "snac": "SNAC", "seac": "SEAC", "hiac": "HIAC", "hsnac": "HSNAC", "hseac": "HSEAC"}
AGGREGATES = ("norm_mean", "norm_iqm")
AGGREGATE_LABEL = {"norm_mean": "Norm. mean", "norm_iqm": "Norm. IQM"}

# Krnjaic et al. 2024, Table I (mean, ± half-width), order-lines per hour; see FACTS.md §2.
PAPER_TABLE: dict[tuple[str, str], tuple[float, float]] = {}
_PAPER_ROWS = {
    "fm": [(901.3, 1.9), (1098.1, 3.8), (1230.2, 5.1), (568.4, 1.7), None, None],
    "pdm": [(783.6, 2.8), (982.2, 4.0), (1123.9, 4.9), (677.4, 2.1), None, None],
    "cta": [None, None, None, None, (52.7, 0.9), (67.1, 0.8)],
    "iac": [(1053.0, 2.8), (1206.4, 4.2), (1263.9, 5.8), (733.2, 2.7), (65.2, 0.5), (80.4, 0.6)],
    "snac": [(990.9, 2.8), (1142.7, 4.3), (1235.0, 5.7), (688.7, 2.7), (60.8, 0.7), (72.1, 0.9)],
    "seac": [(1019.7, 2.9), (1185.1, 5.1), (1262.9, 5.7), (739.8, 2.4), (64.8, 0.4), (82.2, 0.5)],
    "hiac": [(1025.9, 4.3), (1232.1, 4.8), (1354.2, 5.9), (794.1, 2.7), (66.7, 0.3), (86.0, 0.5)],
    "hsnac": [(1030.8, 3.8), (1232.8, 5.1), (1363.8, 6.0), (796.9, 2.4), (66.0, 0.7), (85.0, 0.5)],
    "hseac": [(1028.2, 3.9), (1242.1, 5.0), (1370.9, 5.7), (803.5, 2.6), (64.6, 0.4), (84.8, 0.6)],
}
for _algo, _cells in _PAPER_ROWS.items():
    for _layout, _cell in zip(LAYOUT_ORDER, _cells):
        if _cell is not None:
            PAPER_TABLE[(_algo, _layout)] = _cell


class Record(Protocol):
    """What the table needs of a run (``report.RunRecord`` has it)."""

    algo: str
    layout: str
    seed: int
    score: float | None    # the run's final pick rate; None when it has none


def _policy_label(spec: str) -> str:
    """``coordinated`` -> ``CN``; ``rollout:candidates=2`` -> ``Rollout(candidates=2)``: a heuristic with other options
    is another row."""
    name, _, options = spec.partition(":")
    return ALGO_LABEL.get(name, name.upper()) + (f"({options})" if options else "")


def _options_suffix(name: str, options: dict) -> str:
    """``env(n_agvs=3,n_orders=6)``: scalars as written, anything else as compact JSON."""
    def shown(v: Any) -> str:
        return v if isinstance(v, str) else json.dumps(v, sort_keys=True, separators=(",", ":"))
    return f"{name}(" + ",".join(f"{k}={shown(options[k])}" for k in sorted(options)) + ")"


def _expert_suffix(spec: str) -> str:
    """``coordinated`` -> ``fromCN``; ``rollout:candidates=2`` -> ``fromRollout(candidates=2)``."""
    return "from" + _policy_label(spec)


# Learner options that make a run a different row of the table ("hseac+dist"), so that runs with
# and without them never pool into one cell: (config field, test of its value that marks the
# variant, suffix or a function of the value giving it, the learners it applies to: "all", "h" or
# "flat"). A config.json without the field has the config's default, which is never a variant.
VARIANT_FLAGS: tuple[tuple[str, Callable[[Any], bool], str | Callable[[Any], str], str], ...] = (
    ("distance_features", lambda v: v is True, "dist", "all"),
    ("distance_prior", lambda v: bool(v), "prior", "all"),         # the distance gates start at -prior
    ("coordination_features", lambda v: v is True, "coord", "all"),  # PTG: the other kind's travel per action
    ("coordination_prior", lambda v: bool(v), "cprior", "all"),     # the coordination gates start at -prior
    ("zone_distance_features", lambda v: v is True, "zone", "h"),
    ("zone_coordination_features", lambda v: v is True, "zonecoord", "h"),
    ("goal_noop", lambda v: v is False, "nowait", "h"),            # workers given a zone must move (the paper's goals)
    ("worker_noop", lambda v: v is False, "nowait", "flat"),       # deciding workers must move
    ("expert", lambda v: bool(v), _expert_suffix, "all"),            # imitated a heuristic first
    ("init_from", lambda v: bool(v), "warm", "all"),                  # started from another run's networks
    ("lookahead", lambda v: bool(v), lambda v: "lookahead" + _policy_label(v).removeprefix("Rollout"), "all"),
    # the lookahead gates start at +prior; its value names the row: runs of one planner at priors 80 and 2,000 differ
    ("lookahead_prior", lambda v: bool(v), lambda v: f"lprior{v:g}", "all"),
    ("lookahead_base_z", lambda v: bool(v), lambda v: f"lbase{v:g}", "all"),   # CN's move scores a bar of v SEs
    # a heuristic run on an env changed by the sweep's env_kwargs (another fleet, other speeds) is another
    # warehouse than its layout's: its own row, never set beside the paper's figure for the layout
    ("options", lambda v: isinstance(v, dict) and bool(v.get("env_kwargs")),
     lambda v: _options_suffix("env", v["env_kwargs"]), "all"),
    # likewise a heuristic with constructor options (routing=sshape) is another policy than the paper's
    ("options", lambda v: isinstance(v, dict) and bool(v.get("policy_kwargs")),
     lambda v: _options_suffix("policy", v["policy_kwargs"]), "all"),
)


def variant_of(algo: str, config: dict) -> str:
    """``algo`` plus a ``+suffix`` for each variant option set in the run's config.json."""
    kind = "h" if algo.startswith("h") else "flat"
    suffixes = [suffix(config[name]) if callable(suffix) else suffix for name, marks, suffix, applies in VARIANT_FLAGS
                if name in config and marks(config[name]) and applies in ("all", kind)]
    return "+".join([algo, *suffixes])


def algo_label(algo: str) -> str:
    """``hseac`` -> ``HSEAC``; a variant ``hseac+dist`` -> ``HSEAC +dist``; ``rollout:horizon_s=300`` ->
    ``Rollout(horizon_s=300)``."""
    base, *suffixes = split_variant(algo)
    return " ".join([_policy_label(base), *("+" + s for s in suffixes)])


def split_variant(algo: str) -> list[str]:
    """``fm+env(x=1e+20)+dist`` -> ``["fm", "env(x=1e+20)", "dist"]``: on each ``+`` outside parentheses."""
    parts, depth, start = [], 0, 0
    for i, ch in enumerate(algo):
        depth += (ch == "(") - (ch == ")")
        if ch == "+" and depth == 0:
            parts.append(algo[start:i])
            start = i + 1
    return parts + [algo[start:]]


def is_heuristic_row(algo: str) -> bool:
    """Whether a table row is a heuristic's, its variants included (``fm+env(n_agvs=3)`` is FM on another fleet:
    no gain over FM, and a flat line in the curves)."""
    return is_heuristic(split_variant(algo)[0])


def heuristic_rows(records: Iterable[Record]) -> set[str]:
    """The rows of heuristic runs: by what each run recorded (``RunRecord.heuristic``: a policy plugin's runs
    stay heuristics on a machine without the plugin), else by name."""
    return {r.algo for r in records if getattr(r, "heuristic", False) or is_heuristic_row(r.algo)}


def layout_label(layout: str) -> str:
    """``ptg_small`` -> ``PTG Small``."""
    head, _, rest = layout.partition("_")
    if head in ("ptg", "gtp") and rest:
        name, *variant = rest.split("_")     # ptg_medium_lr1e-3 -> PTG Medium lr1e-3
        return " ".join([head.upper(), name.title(), *variant])
    return layout


def ordered(values: Iterable[str], order: tuple[str, ...]) -> list[str]:
    """In ``order``; a variant (``base+suffix``, ``base:options``) right after its base; the unknown last, by name."""
    def key(v: str) -> tuple[int, str]:
        base = algo_name(v.split("+", 1)[0])
        return (order.index(base) if base in order else len(order), "" if v == base else v)
    return sorted(set(values), key=key)


def ordered_layouts(values: Iterable[str]) -> list[str]:
    """The paper's columns first, then others: PTG before GTP (as in the paper), by name."""
    known = [v for v in LAYOUT_ORDER if v in set(values)]
    rest = sorted(set(values) - set(known), key=lambda k: ({"ptg": 0, "gtp": 1}.get(k.split("_", 1)[0], 2), k))
    return known + rest


def cell_seed(seed: int, *parts: str) -> int:
    """A bootstrap seed per cell that depends only on the base seed and the cell's names."""
    return (seed * 1_000_003 + zlib.crc32("/".join(parts).encode())) % 2**32


@dataclass
class Table:
    algos: list[str]
    layouts: list[str]
    cells: dict[tuple[str, str], Interval]
    seeds: dict[tuple[str, str], list[int]]
    baselines: dict[str, str]                               # layout -> its reference heuristic
    aggregates: dict[str, dict[str, Interval]] = field(default_factory=dict)   # algo -> name -> interval
    aggregate_layouts: dict[str, list[str]] = field(default_factory=dict)     # algo -> layouts aggregated
    reps: int = DEFAULT_REPS
    ci: float = DEFAULT_CI
    seed: int = 0
    partial: set[tuple[str, str]] = field(default_factory=set)   # cells scored with unfinished runs

    def cell(self, algo: str, layout: str) -> Interval | None:
        return self.cells.get((algo, layout))


def build_table(records: Iterable[Record], *, reps: int = DEFAULT_REPS, ci: float = DEFAULT_CI,
                seed: int = 0) -> Table:
    scores: dict[tuple[str, str], list[tuple[int, float]]] = {}
    partial = set()
    for r in records:
        if r.score is not None and np.isfinite(r.score):
            scores.setdefault((r.algo, r.layout), []).append((r.seed, float(r.score)))
            if getattr(r, "status", "done") != "done":
                partial.add((r.algo, r.layout))
    algos = ordered({a for a, _ in scores}, ALGO_ORDER)
    layouts = ordered_layouts({lay for _, lay in scores})
    cells, seeds = {}, {}
    for (algo, layout), pairs in scores.items():
        pairs.sort()
        seeds[(algo, layout)] = [s for s, _ in pairs]
        cells[(algo, layout)] = stratified_bootstrap([[v for _, v in pairs]], "mean", reps=reps, ci=ci,
                                                     seed=cell_seed(seed, algo, layout))
    baselines = {}
    for layout in layouts:
        present = [(cells[(h, layout)].point, h) for h in BASELINES if (h, layout) in cells]
        if present:
            baselines[layout] = max(present)[1]
    table = Table(algos, layouts, cells, seeds, baselines, reps=reps, ci=ci, seed=seed, partial=partial)
    for algo in algos:
        lays = [lay for lay in layouts if (algo, lay) in scores and lay in baselines]
        if not lays:
            continue
        strata = [np.array([v for _, v in scores[(algo, lay)]]) / cells[(baselines[lay], lay)].point
                  for lay in lays]
        table.aggregate_layouts[algo] = lays
        table.aggregates[algo] = {
            "norm_mean": stratified_bootstrap(strata, "mean", reps=reps, ci=ci, seed=cell_seed(seed, algo, "mean")),
            "norm_iqm": stratified_bootstrap(strata, "iqm", reps=reps, ci=ci, seed=cell_seed(seed, algo, "iqm")),
        }
    return table


# ---------------------------------------------------------------------------
# relative gains

@dataclass(frozen=True)
class Gain:
    algo: str
    baseline: str
    layout: str
    percent: Interval     # 100 * (mean(algo) / mean(baseline) - 1), CI from independent resampling


def relative_gains(records: Iterable[Record], table: Table) -> list[Gain]:
    """Every non-heuristic algo against every paper heuristic on the layouts both ran."""
    records = list(records)
    heuristic = heuristic_rows(records)
    by_cell: dict[tuple[str, str], list[float]] = {}
    for r in records:
        if r.score is not None and np.isfinite(r.score):
            by_cell.setdefault((r.algo, r.layout), []).append(float(r.score))
    gains = []
    for base in BASELINES:
        for algo in table.algos:
            if algo in heuristic:
                continue
            for layout in table.layouts:
                if (algo, layout) in by_cell and (base, layout) in by_cell:
                    ratio = bootstrap_ratio(by_cell[(algo, layout)], by_cell[(base, layout)], reps=table.reps,
                                            ci=table.ci, seed=cell_seed(table.seed, algo, base, layout))
                    pct = Interval(100 * (ratio.point - 1), 100 * (ratio.lo - 1), 100 * (ratio.hi - 1),
                                   ratio.n, ratio.ci)
                    gains.append(Gain(algo, base, layout, pct))
    return gains


# ---------------------------------------------------------------------------
# formats

def fmt_cell(iv: Interval | None, digits: int = 1, *, single: bool | None = None) -> str:
    """``mean ± h``; ``mean (n=1)`` when there is one seed per stratum (no interval to speak of)."""
    if iv is None:
        return "–"
    if single if single is not None else iv.n < 2:
        return f"{iv.point:.{digits}f} (n=1)"
    return f"{iv.point:.{digits}f} ± {iv.halfwidth:.{digits}f}"


def _rows(table: Table, digits: int, aggregates: bool) -> tuple[list[str], list[list[str]]]:
    header = [""] + [layout_label(lay) for lay in table.layouts]
    if aggregates and table.aggregates:
        header += [AGGREGATE_LABEL[a] for a in AGGREGATES]
    rows = []
    for algo in table.algos:
        row = [algo_label(algo)] + [fmt_cell(table.cell(algo, lay), digits)
                                    + ("*" if (algo, lay) in table.partial else "") for lay in table.layouts]
        if aggregates and table.aggregates:
            agg = table.aggregates.get(algo)
            partial = agg is not None and len(table.aggregate_layouts[algo]) < len(table.baselines)
            mark = f" ({len(table.aggregate_layouts[algo])}/{len(table.baselines)})" if partial else ""
            single = agg is not None and max(len(table.seeds[(algo, lay)]) for lay in table.aggregate_layouts[algo]) < 2
            row += [fmt_cell(agg[a], 3, single=single) + mark if agg else "–" for a in AGGREGATES]
        rows.append(row)
    return header, rows


def to_markdown(table: Table, *, digits: int = 1, aggregates: bool = True) -> str:
    header, rows = _rows(table, digits, aggregates)
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join([":---"] + ["---:"] * (len(header) - 1)) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def to_terminal(table: Table, *, digits: int = 1, aggregates: bool = True) -> str:
    header, rows = _rows(table, digits, aggregates)
    widths = [max(len(r[i]) for r in [header] + rows) for i in range(len(header))]
    def line(r: list[str]) -> str:
        return "  ".join([r[0].ljust(widths[0])] + [c.rjust(w) for c, w in zip(r[1:], widths[1:])])
    rule = "-" * len(line(header))
    out = [line(header), rule] + [line(r) for r in rows]
    seeds = sorted({len(v) for v in table.seeds.values()})
    out += [rule, (f"pick rate (order-lines/h), mean ± half-width of the {table.ci:.0%} bootstrap CI over seeds "
                   f"({'/'.join(map(str, seeds))} seeds per cell, {table.reps} resamples)")]
    if table.partial:
        out.append("* = includes unfinished runs, scored on their progress so far")
    if table.aggregates:
        refs = ", ".join(f"{layout_label(lay)}: {algo_label(a)}" for lay, a in table.baselines.items())
        out.append(f"norm. = pick rate / the best of the paper's heuristics (FM, PDM, CTA) on that layout ({refs}); "
                   "stratified over layouts")
    return "\n".join(out) + "\n"


CSV_FIELDS = ("algo", "layout", "mean", "lo", "hi", "halfwidth", "n_seeds", "seeds", "paper_mean", "paper_halfwidth")


def to_csv(table: Table) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_FIELDS)
    for algo in table.algos:
        for layout in table.layouts:
            iv = table.cell(algo, layout)
            if iv is None:
                continue
            paper = PAPER_TABLE.get((algo, layout), ("", ""))
            w.writerow([algo, layout, repr(iv.point), repr(iv.lo), repr(iv.hi), repr(iv.halfwidth), iv.n,
                        " ".join(map(str, table.seeds[(algo, layout)])), *paper])
        for name, iv in table.aggregates.get(algo, {}).items():
            w.writerow([algo, name, repr(iv.point), repr(iv.lo), repr(iv.hi), repr(iv.halfwidth), iv.n,
                        " ".join(table.aggregate_layouts[algo]), "", ""])
    return buf.getvalue()


def to_json(table: Table) -> dict:
    return {
        "ci": table.ci, "reps": table.reps, "seed": table.seed, "method": "percentile bootstrap over seeds",
        "algos": table.algos, "layouts": table.layouts, "baselines": table.baselines,
        "cells": [{"algo": a, "layout": lay, **iv.to_dict(), "seeds": table.seeds[(a, lay)],
                   "paper": PAPER_TABLE.get((a, lay))} for (a, lay), iv in sorted(table.cells.items())],
        "aggregates": [{"algo": a, "metric": m, **iv.to_dict(), "layouts": table.aggregate_layouts[a]}
                       for a, aggs in table.aggregates.items() for m, iv in aggs.items()],
    }


_LATEX_SPECIAL = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
                  "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}"}


def _latex(text: str) -> str:
    """Labels as LaTeX text: ``horizon_s`` in a planner's name broke the table."""
    return "".join(_LATEX_SPECIAL.get(ch, ch) for ch in text)


def to_latex(table: Table, *, digits: int = 1) -> str:
    cols = table.layouts
    out = [r"\begin{tabular}{l" + "c" * len(cols) + "}", r"\hline",
           " & ".join([""] + [_latex(layout_label(c)) for c in cols]) + r" \\", r"\hline"]
    for algo in table.algos:
        cells = []
        for lay in cols:
            iv = table.cell(algo, lay)
            cells.append("--" if iv is None else f"${iv.point:.{digits}f} \\pm {iv.halfwidth:.{digits}f}$")
        out.append(" & ".join([_latex(algo_label(algo))] + cells) + r" \\")
    out += [r"\hline", r"\end{tabular}"]
    return "\n".join(out) + "\n"


_CELL = re.compile(r"^\s*(-?[\d.]+)\s*(?:±\s*([\d.]+)|\(n=1\))")


def parse_markdown(text: str) -> dict[tuple[str, str], tuple[float, float]]:
    """The first markdown table in ``text`` back into {(row label, column label): (mean, ±h)}
    (h is NaN for single-seed cells)."""
    lines = [ln.strip() for ln in text.splitlines()]
    start = next(i for i, ln in enumerate(lines) if ln.startswith("|"))
    header = [c.strip() for c in lines[start].strip("|").split("|")]
    cells = {}
    for ln in lines[start + 2:]:
        if not ln.startswith("|"):
            break
        row = [c.strip() for c in ln.strip("|").split("|")]
        for col, value in zip(header[1:], row[1:]):
            m = _CELL.match(value)
            if m:
                cells[(row[0], col)] = (float(m.group(1)), float(m.group(2)) if m.group(2) else math.nan)
    return cells
