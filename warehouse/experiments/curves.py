"""Learning curves: pick rate against training episodes, mean over seeds with CI bands.

Like the paper's Figures 3-4: one figure per paradigm (PTG, GTP), one subplot per
layout, one line per algorithm. Each run's per-episode pick rates are smoothed by
a trailing moving average (the paper: 300 episodes of 10,000; default here: 3% of
the longest run), averaged into episode bins, and the mean over seeds of every bin
gets a percentile bootstrap band (whole curves resampled over seeds). Heuristics
do not learn: they are drawn as a flat dashed line at their mean pick rate over
all episodes, with a band over seeds.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from warehouse.atomic import atomic_write
from warehouse.experiments.bootstrap import DEFAULT_CI, bootstrap_curves
from warehouse.experiments.run_spec import paradigm_of
from warehouse.experiments.row_names import ALGO_ORDER, algo_label, heuristic_rows, layout_label, ordered, ordered_layouts
from warehouse.experiments.table import cell_seed

DEFAULT_POINTS = 100
SMOOTH_FRACTION = 0.03


class Record(Protocol):
    algo: str
    layout: str
    seed: int
    episodes: np.ndarray     # float [n], episode numbers of progress.csv rows
    pick_rate: np.ndarray    # float [n]


@dataclass(frozen=True)
class Curve:
    algo: str
    layout: str
    x: np.ndarray        # episode at the end of each bin
    mean: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    n_seeds: int
    flat: bool           # a heuristic: x spans the plot, values are constant


def smooth(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing moving average; the first values average what exists so far."""
    values = np.asarray(values, dtype=np.float64)
    if window <= 1 or values.size == 0:
        return values.copy()
    c = np.concatenate([[0.0], np.cumsum(values)])
    idx = np.arange(1, values.size + 1)
    start = np.maximum(0, idx - window)
    return (c[idx] - c[start]) / (idx - start)


def binned(episodes: np.ndarray, values: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Mean of ``values`` in each (edges[i], edges[i+1]] bin of episode numbers; NaN where empty."""
    which = np.searchsorted(edges, episodes, side="left") - 1
    n_bins = edges.size - 1
    ok = (which >= 0) & (which < n_bins)
    sums = np.bincount(which[ok], weights=values[ok], minlength=n_bins)
    counts = np.bincount(which[ok], minlength=n_bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)


def learning_curves(records: Iterable[Record], *, points: int = DEFAULT_POINTS, smooth_episodes: int | None = None,
                    reps: int = 2_000, ci: float = DEFAULT_CI, seed: int = 0) -> dict[str, dict[str, list[Curve]]]:
    """{paradigm: {layout: [Curve per algo]}} from the runs' progress."""
    groups: dict[tuple[str, str], list[Record]] = {}
    paradigms: dict[str, str] = {}
    records = list(records)
    heuristic = heuristic_rows(records)
    for r in records:
        paradigms.setdefault(r.layout, getattr(r, "paradigm", None) or paradigm_of(r.layout) or "other")
        # the runs the table scores (finished, or partial with --include-partial): a failed run's short curve
        # pulled the mean down where it ended while the table left it out
        if len(r.episodes) and getattr(r, "score", 0.0) is not None:
            groups.setdefault((r.layout, r.algo), []).append(r)
    out: dict[str, dict[str, list[Curve]]] = {}
    layouts = ordered_layouts({lay for lay, _ in groups})
    for layout in layouts:
        algos = ordered({a for lay, a in groups if lay == layout}, ALGO_ORDER)
        learners = [a for a in algos if a not in heuristic]
        span_runs = [r for a in (learners or algos) for r in groups[(layout, a)]]
        x_max = max(float(np.max(r.episodes)) for r in span_runs)
        window = smooth_episodes if smooth_episodes is not None else max(1, round(SMOOTH_FRACTION * x_max))
        n_bins = int(max(1, min(points, x_max)))
        edges = np.linspace(0.0, x_max, n_bins + 1)
        curves = []
        for algo in algos:
            runs = groups[(layout, algo)]
            rng_seed = cell_seed(seed, "curve", algo, layout)
            if algo in heuristic:
                per_seed = np.array([[float(np.mean(r.pick_rate))] for r in runs])
                m, lo, hi = bootstrap_curves(per_seed, reps=reps, ci=ci, seed=rng_seed)
                x = np.array([0.0, x_max])
                curves.append(Curve(algo, layout, x, np.repeat(m, 2), np.repeat(lo, 2), np.repeat(hi, 2),
                                    len(runs), flat=True))
                continue
            mat = np.vstack([binned(np.asarray(r.episodes, float), smooth(r.pick_rate, window), edges)
                             for r in runs])
            m, lo, hi = bootstrap_curves(mat, reps=reps, ci=ci, seed=rng_seed)
            keep = np.isfinite(m)
            curves.append(Curve(algo, layout, edges[1:][keep], m[keep], lo[keep], hi[keep], len(runs), flat=False))
        para = paradigms[layout]
        out.setdefault(para, {})[layout] = curves
    return out


def plot_paradigm(layouts: dict[str, list[Curve]], title: str, stem: Path,
                  formats: tuple[str, ...] = ("png", "svg")) -> list[Path]:
    """One figure, one subplot per layout; writes ``stem.<fmt>`` for each format."""
    import matplotlib.pyplot as plt

    fig = curve_figure(layouts, title)
    paths = []
    stem = Path(stem)
    # A fixed salt for the SVG's element ids (random per process otherwise) and no date: the same runs give the
    # same file byte for byte, so a rebuilt committed report shows no change where nothing changed.
    with plt.rc_context({"svg.hashsalt": "warehouse-report"}):
        for fmt in formats:
            path = stem.with_suffix(f".{fmt}")
            atomic_write(path, lambda fh, fmt=fmt: fig.savefig(
                fh, format=fmt, dpi=120, metadata={"Date": None} if fmt == "svg" else None))
            paths.append(path)
    plt.close(fig)
    return paths


def curve_figure(layouts: dict[str, list[Curve]], title: str):
    """The matplotlib figure ``plot_paradigm`` writes: a subplot per layout, one legend below them."""
    import matplotlib
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    n = len(layouts)
    cols = min(n, 4)
    rows = int(np.ceil(n / cols))
    # The legend below the plots: as many columns as the width holds for the longest label (ten in a
    # one-layout figure clipped the outer entries), and the figure grown by the rows it then needs (a fixed
    # margin let two dozen variants' rows run over the plots).
    labels = list(dict.fromkeys(algo_label(c.algo) for curves in layouts.values() for c in curves))
    width_in = 4.2 * cols
    ncol = max(1, min(len(labels), int(width_in // (0.75 + 0.08 * max(map(len, labels), default=1)))))
    legend_in = 0.2 + 0.19 * -(-len(labels) // ncol)
    height_in = 3.4 * rows + legend_in
    fig, axes = plt.subplots(rows, cols, figsize=(width_in, height_in), squeeze=False)
    # One colour and dash per row, the same in every panel (each panel's own colour cycle gave a variant
    # another colour beside another layout than its legend entry's, and fixed colours for some algorithms
    # collided with the cycle's); past ten rows the dashes tell them apart.
    palette = matplotlib.colormaps["tab10"].colors
    handles: dict[str, object] = {}
    for ax, (layout, curves) in zip(axes.flat, layouts.items()):
        for c in curves:
            i = labels.index(algo_label(c.algo))
            color = palette[i % len(palette)]
            style = "--" if c.flat else ("-", "-.", ":")[(i // len(palette)) % 3]
            (line,) = ax.plot(c.x, c.mean, style, color=color, lw=1.6, label=algo_label(c.algo))
            ax.fill_between(c.x, c.lo, c.hi, color=line.get_color(), alpha=0.2, lw=0)
            handles.setdefault(algo_label(c.algo), line)
        ax.set_title(layout_label(layout))
        ax.set_xlabel("episodes")
        ax.set_ylabel("pick rate (order-lines/h)")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.suptitle(title)
    fig.legend(list(handles.values()), list(handles.keys()), loc="lower center", ncol=ncol, frameon=False)
    fig.tight_layout(rect=(0, (legend_in + 0.1) / height_in, 1, 1))
    return fig
