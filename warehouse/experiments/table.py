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

Rows' names, labels and order are ``row_names.py``; the paper's figures beside ours ``paper_table.py``.
"""

from __future__ import annotations

import csv
import io
import math
import re
import zlib
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from warehouse.experiments.bootstrap import (
    DEFAULT_CI,
    DEFAULT_REPS,
    Interval,
    bootstrap_ratio,
    stratified_bootstrap,
)
from warehouse.experiments.paper_table import PAPER_TABLE
from warehouse.experiments.row_names import (
    ALGO_ORDER,
    algo_label,
    heuristic_rows,
    layout_label,
    ordered,
    ordered_layouts,
)

BASELINES: tuple[str, ...] = ("fm", "pdm", "cta")   # the paper's heuristics: the gains are over these
AGGREGATES = ("norm_mean", "norm_iqm")
AGGREGATE_LABEL = {"norm_mean": "Norm. mean", "norm_iqm": "Norm. IQM"}


class Record(Protocol):
    """What the table needs of a run (``report.RunRecord`` has it)."""

    algo: str
    layout: str
    seed: int
    score: float | None    # the run's final pick rate; None when it has none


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
        # a best heuristic at 0 lines/h (a warehouse it cannot work) is no scale: that layout is left out of the
        # aggregates, as one without a heuristic is, instead of failing the whole report on a division by 0
        if present and max(present)[0] > 0:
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
    percent: Interval     # 100 * (mean(algo) / mean(baseline) - 1), CI from independent resampling; n = fewer seeds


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
                # a baseline at 0 lines/h gives no percentage (an infinite gain and NaN bounds)
                if (algo, layout) in by_cell and (base, layout) in by_cell and np.mean(by_cell[(base, layout)]) > 0:
                    ratio = bootstrap_ratio(by_cell[(algo, layout)], by_cell[(base, layout)], reps=table.reps,
                                            ci=table.ci, seed=cell_seed(table.seed, algo, base, layout))
                    # n = the fewer seeds of the two sides: one seed on either side leaves no interval to speak
                    # of (a 1-vs-1 gain printed "+10.0% [+10.0, +10.0]")
                    n = min(len(by_cell[(algo, layout)]), len(by_cell[(base, layout)]))
                    pct = Interval(100 * (ratio.point - 1), 100 * (ratio.lo - 1), 100 * (ratio.hi - 1), n, ratio.ci)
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
            partial = "*" if (algo, lay) in table.partial else ""
            if iv is None:
                cells.append("--")
            elif iv.n < 2:   # as fmt_cell: one seed has no interval ("$100.0 \pm 0.0$" looked certain)
                cells.append(f"${iv.point:.{digits}f}$ (n=1){partial}")
            else:
                cells.append(f"${iv.point:.{digits}f} \\pm {iv.halfwidth:.{digits}f}${partial}")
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
