"""Percentile bootstrap confidence intervals, plain and stratified (numpy only).

The paper reports "mean ± 95% CI" from a stratified bootstrap (Agarwal et al. 2021,
"Deep RL at the edge of the statistical precipice"). Stratified means: the runs
(seeds) of each task (here: layout) are resampled with replacement *within* that
task, independently of the other tasks, so every bootstrap replicate keeps the same
number of runs per task. For a single table cell there is only one stratum and this
is the ordinary bootstrap over seeds.

Everything is vectorised: one ``rng.integers`` call per stratum draws all ``reps``
resamples at once. Results are reproducible for a given ``seed`` (a fresh
``np.random.default_rng(seed)``; no global RNG). Strata may have different sizes
(rliable's ``StratifiedBootstrap`` needs a rectangular runs x tasks matrix; we do not).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

DEFAULT_REPS = 10_000
DEFAULT_CI = 0.95

# A statistic maps a list of per-stratum resamples, each float64 [reps, n_k], to
# float64 [reps] (one value per replicate). It must also work with reps = 1, which
# is how the point estimate is computed (on the original data).
Statistic = Callable[[list[np.ndarray]], np.ndarray]


@dataclass(frozen=True)
class Interval:
    """A point estimate with a percentile bootstrap interval."""

    point: float
    lo: float
    hi: float
    n: int            # number of observations (over all strata)
    ci: float = DEFAULT_CI

    @property
    def halfwidth(self) -> float:
        """Half the interval's width: the paper's "± h" (percentile CIs need not be symmetric)."""
        return 0.5 * (self.hi - self.lo)

    def to_dict(self) -> dict:
        return {"mean": self.point, "lo": self.lo, "hi": self.hi, "halfwidth": self.halfwidth,
                "n": self.n, "ci": self.ci}


# ---------------------------------------------------------------------------
# statistics over strata

def mean_of_means(samples: list[np.ndarray]) -> np.ndarray:
    """Mean over strata of each stratum's mean (rliable's ``aggregate_mean``)."""
    return np.mean([s.mean(axis=-1) for s in samples], axis=0)


def median_of_means(samples: list[np.ndarray]) -> np.ndarray:
    """Median over strata of each stratum's mean (rliable's ``aggregate_median``)."""
    return np.median([s.mean(axis=-1) for s in samples], axis=0)


def pooled_mean(samples: list[np.ndarray]) -> np.ndarray:
    """Mean over all runs of all strata, each run weighted equally."""
    return np.concatenate(samples, axis=-1).mean(axis=-1)


def pooled_iqm(samples: list[np.ndarray]) -> np.ndarray:
    """Interquartile mean (25% trimmed mean) over all runs of all strata (rliable's IQM).

    Trims ``floor(0.25 * n)`` values from each end, as ``scipy.stats.trim_mean`` does.
    """
    pooled = np.sort(np.concatenate(samples, axis=-1), axis=-1)
    n = pooled.shape[-1]
    cut = int(0.25 * n)
    return pooled[..., cut:n - cut].mean(axis=-1)


STATISTICS: dict[str, Statistic] = {
    "mean": mean_of_means,
    "median": median_of_means,
    "pooled_mean": pooled_mean,
    "iqm": pooled_iqm,
}


# ---------------------------------------------------------------------------
# the bootstrap

def _as_strata(strata: Sequence[Sequence[float]] | np.ndarray) -> list[np.ndarray]:
    out = [np.asarray(s, dtype=np.float64).ravel() for s in strata]
    if not out:
        raise ValueError("bootstrap needs at least one stratum")
    for k, s in enumerate(out):
        if s.size == 0:
            raise ValueError(f"stratum {k} is empty")
        if not np.all(np.isfinite(s)):
            raise ValueError(f"stratum {k} holds non-finite values")
    return out


def resample_strata(strata: list[np.ndarray], reps: int, rng: np.random.Generator) -> list[np.ndarray]:
    """``reps`` resamples with replacement of every stratum, independently: [reps, n_k] each."""
    return [s[rng.integers(0, s.size, size=(reps, s.size))] for s in strata]


def _percentiles(replicates: np.ndarray, ci: float) -> tuple[np.ndarray, np.ndarray]:
    alpha = 1.0 - ci
    lo, hi = np.quantile(replicates, [alpha / 2, 1 - alpha / 2], axis=0)
    return lo, hi


def stratified_bootstrap(strata: Sequence[Sequence[float]], statistic: str | Statistic = "mean", *,
                         reps: int = DEFAULT_REPS, ci: float = DEFAULT_CI, seed: int = 0) -> Interval:
    """Point estimate and percentile CI of ``statistic`` with runs resampled within each stratum.

    ``strata``: one 1-D sample per stratum (e.g. the final pick rates of the seeds of
    one layout); sizes may differ. ``statistic``: a name from ``STATISTICS`` or a
    callable (see ``Statistic``).
    """
    if not 0.0 < ci < 1.0:
        raise ValueError(f"ci must be in (0, 1), got {ci}")
    if reps < 1:
        raise ValueError(f"reps must be >= 1, got {reps}")
    stat = STATISTICS[statistic] if isinstance(statistic, str) else statistic
    data = _as_strata(strata)
    point = float(stat([s[None, :] for s in data])[0])
    replicates = stat(resample_strata(data, reps, np.random.default_rng(seed)))
    lo, hi = _percentiles(replicates, ci)
    return Interval(point=point, lo=float(lo), hi=float(hi), n=sum(s.size for s in data), ci=ci)


def bootstrap_ci(sample: Sequence[float], *, reps: int = DEFAULT_REPS, ci: float = DEFAULT_CI,
                 seed: int = 0) -> Interval:
    """Mean and percentile CI of one sample (a single stratum)."""
    return stratified_bootstrap([sample], "mean", reps=reps, ci=ci, seed=seed)


def bootstrap_ratio(numerator: Sequence[float], denominator: Sequence[float], *,
                    reps: int = DEFAULT_REPS, ci: float = DEFAULT_CI, seed: int = 0) -> Interval:
    """CI of mean(numerator) / mean(denominator), the two samples resampled independently.

    Used for relative gains ("HSEAC vs FM: +x%" = 100 * (ratio - 1)).
    """
    def ratio(samples: list[np.ndarray]) -> np.ndarray:
        return samples[0].mean(axis=-1) / samples[1].mean(axis=-1)

    return stratified_bootstrap([numerator, denominator], ratio, reps=reps, ci=ci, seed=seed)


def bootstrap_curves(curves: np.ndarray, *, reps: int = 2_000, ci: float = DEFAULT_CI,
                     seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean and CI band over runs of ``curves`` float [n_runs, n_points], per point.

    The same run resample is used at every point (a replicate is a set of whole
    curves), so the band is that of the mean curve. Returns (mean, lo, hi), each
    [n_points]. NaNs (runs shorter than others) are ignored per point.
    """
    curves = np.asarray(curves, dtype=np.float64)
    if curves.ndim != 2 or curves.shape[0] == 0:
        raise ValueError(f"curves must be [n_runs >= 1, n_points], got shape {curves.shape}")
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, curves.shape[0], size=(reps, curves.shape[0]))
    with np.errstate(invalid="ignore"), _quiet_nan_warnings():
        mean = np.nanmean(curves, axis=0)
        replicates = np.nanmean(curves[idx], axis=1)          # [reps, n_points]
        lo, hi = np.nanquantile(replicates, [(1 - ci) / 2, 1 - (1 - ci) / 2], axis=0)
    return mean, lo, hi


class _quiet_nan_warnings:
    """Silence numpy's "mean of empty slice" for all-NaN columns (they stay NaN)."""

    def __enter__(self):
        import warnings
        self._ctx = warnings.catch_warnings()
        self._ctx.__enter__()
        warnings.simplefilter("ignore", category=RuntimeWarning)

    def __exit__(self, *exc):
        return self._ctx.__exit__(*exc)
