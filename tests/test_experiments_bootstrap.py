"""The bootstrap on data with known answers, its stratification, and rliable as a cross-check."""

from __future__ import annotations

import numpy as np
import pytest

from warehouse.experiments.bootstrap import (
    bootstrap_ci,
    bootstrap_curves,
    bootstrap_ratio,
    pooled_iqm,
    resample_strata,
    stratified_bootstrap,
)


def test_constant_sample_gives_zero_width_interval_at_the_constant():
    iv = bootstrap_ci([3.25] * 7, reps=500, seed=1)
    assert (iv.point, iv.lo, iv.hi) == (3.25, 3.25, 3.25)
    assert iv.halfwidth == 0.0 and iv.n == 7


def test_shifted_copy_shifts_the_interval_exactly():
    x = np.random.default_rng(0).normal(900.0, 15.0, size=5)
    a = bootstrap_ci(x, reps=4000, seed=7)
    b = bootstrap_ci(x + 125.5, reps=4000, seed=7)
    assert b.point == pytest.approx(a.point + 125.5, abs=1e-9)
    assert b.lo == pytest.approx(a.lo + 125.5, abs=1e-9)
    assert b.hi == pytest.approx(a.hi + 125.5, abs=1e-9)
    assert b.halfwidth == pytest.approx(a.halfwidth, abs=1e-9)


def test_same_seed_same_interval_other_seed_close():
    x = np.random.default_rng(3).normal(size=20)
    assert bootstrap_ci(x, seed=5) == bootstrap_ci(x, seed=5)
    other = bootstrap_ci(x, seed=6)
    assert other.lo == pytest.approx(bootstrap_ci(x, seed=5).lo, abs=0.05)


def test_coverage_of_the_mean_on_normal_samples_is_near_nominal():
    rng = np.random.default_rng(42)
    trials, n = 400, 40
    hits = 0
    for t in range(trials):
        iv = bootstrap_ci(rng.normal(10.0, 2.0, size=n), reps=1000, seed=t)
        hits += iv.lo <= 10.0 <= iv.hi
    # Percentile intervals undercover a little at small n (about 0.93-0.94 at n = 40).
    assert 0.89 <= hits / trials <= 0.98


def test_interval_width_matches_the_normal_theory():
    x = np.random.default_rng(1).normal(0.0, 1.0, size=400)
    iv = bootstrap_ci(x, reps=20_000, seed=0)
    se = x.std(ddof=0) / np.sqrt(x.size)
    assert iv.halfwidth == pytest.approx(1.96 * se, rel=0.05)


def test_strata_are_resampled_within_themselves_and_keep_their_sizes():
    big = np.arange(100.0)          # values 0..99
    small = np.array([1000.0, 2000.0, 3000.0])
    out = resample_strata([big, small], 50, np.random.default_rng(0))
    assert out[0].shape == (50, 100) and out[1].shape == (50, 3)
    assert np.isin(out[0], big).all() and np.isin(out[1], small).all()   # never crosses strata


def test_stratified_mean_of_means_weights_strata_equally_and_each_keeps_its_own_noise():
    # One noisy stratum of 3 runs, one constant stratum of 200 runs.
    noisy = np.array([0.0, 10.0, 20.0])
    constant = np.full(200, 50.0)
    iv = stratified_bootstrap([noisy, constant], "mean", reps=20_000, seed=0)
    assert iv.point == pytest.approx((10.0 + 50.0) / 2)       # not the pooled mean (~49.4)
    # All the spread comes from the noisy stratum: half of its own bootstrap spread.
    own = bootstrap_ci(noisy, reps=20_000, seed=0)
    assert iv.lo == pytest.approx((own.lo + 50.0) / 2, abs=0.2)
    assert iv.hi == pytest.approx((own.hi + 50.0) / 2, abs=0.2)
    # Pooling instead would let the big stratum swamp the small one.
    pooled = stratified_bootstrap([np.concatenate([noisy, constant])], "mean", reps=5000, seed=0)
    assert pooled.point != pytest.approx(iv.point)


def test_ratio_interval_of_identical_constants_is_one():
    iv = bootstrap_ratio([5.0, 5.0, 5.0], [2.5, 2.5], reps=100)
    assert (iv.point, iv.lo, iv.hi) == (2.0, 2.0, 2.0)


def test_iqm_trims_a_quarter_from_each_end():
    x = np.arange(8.0)[None, :]
    assert pooled_iqm([x])[0] == pytest.approx(np.mean([2, 3, 4, 5]))


def test_curve_band_contains_the_mean_and_collapses_for_identical_runs():
    curves = np.tile(np.linspace(0, 1, 11), (4, 1))
    mean, lo, hi = bootstrap_curves(curves, reps=200)
    np.testing.assert_allclose(mean, curves[0])
    np.testing.assert_allclose(lo, curves[0])
    np.testing.assert_allclose(hi, curves[0])
    noisy = curves + np.random.default_rng(0).normal(0, 0.1, size=curves.shape)
    mean, lo, hi = bootstrap_curves(noisy, reps=500)
    assert np.all(lo <= mean + 1e-12) and np.all(mean <= hi + 1e-12)


@pytest.mark.parametrize("bad", [[], [[]], [[1.0, np.nan]]])
def test_bad_input_is_rejected(bad):
    with pytest.raises(ValueError):
        stratified_bootstrap(bad)


def test_agrees_with_rliable_stratified_bootstrap():
    try:
        from rliable import library as rly
        from rliable import metrics
    except Exception as exc:  # noqa: BLE001 -- rliable's import chain (arch, pandas) may break
        pytest.skip(f"rliable does not import here: {type(exc).__name__}: {exc}")
    scores = np.random.default_rng(11).normal([900.0, 1100.0, 60.0], [10.0, 20.0, 3.0], size=(5, 3))
    reps = 5_000   # Monte Carlo error of each bound ~2% of the width; arch is slow beyond this
    for name, func in (("mean", metrics.aggregate_mean), ("iqm", metrics.aggregate_iqm)):
        np.random.seed(0)  # rliable draws from the global RNG
        points, intervals = rly.get_interval_estimates({"x": scores}, lambda s, f=func: np.array([f(s)]), reps=reps)
        ours = stratified_bootstrap(list(scores.T), name, reps=4 * reps, seed=0)
        assert ours.point == pytest.approx(points["x"][0], rel=1e-12)
        width = intervals["x"][1, 0] - intervals["x"][0, 0]
        assert ours.lo == pytest.approx(intervals["x"][0, 0], abs=0.08 * width)
        assert ours.hi == pytest.approx(intervals["x"][1, 0], abs=0.08 * width)
