"""The seed-by-seed "reaches a level sooner" test: first episodes, pair counts, exact p-values by hand."""

import numpy as np
import pytest

from warehouse.experiments import sooner
from warehouse.experiments.sooner import first_episode_at, sooner_test

LENGTH = 10


def run_reaching(episode: int | None) -> list[float]:
    """Pick rate 0 until ``episode`` (1-based), 1 from there on; None: never reaches 1."""
    if episode is None:
        return [0.0] * LENGTH
    return [0.0] * (episode - 1) + [1.0] * (LENGTH - episode + 1)


def test_first_episode_reads_the_smoothed_curve():
    rates = [0.0, 0.0, 10.0, 10.0]
    assert first_episode_at(rates, 5.0, window=1) == 3
    assert first_episode_at(rates, 5.0, window=2) == 3    # trailing means 0, 0, 5, 10
    assert first_episode_at(rates, 7.5, window=2) == 4
    assert first_episode_at(rates, 7.5, window=4) is None  # 0, 0, 3.33, 5


def test_every_fast_run_first_gives_the_smallest_exact_p():
    t = sooner_test([run_reaching(e) for e in (1, 2, 3)], [run_reaching(e) for e in (4, 5, 6)], 0.5, window=1)
    assert (t.fast, t.slow) == ((1, 2, 3), (4, 5, 6))
    assert (t.fast_first, t.pairs) == (9, 9)
    assert t.p_value == pytest.approx(1 / 20)   # one split of C(6, 3) = 20 puts the three smallest together
    assert (t.fast_median, t.slow_median) == (2, 5)


def test_runs_that_never_reach_the_level_tie_one_past_the_longest_run():
    fast = [run_reaching(e) for e in (1, 2, 3, None)]
    slow = [run_reaching(e) for e in (4, 5, 6, None)]
    t = sooner_test(fast, slow, 0.5, window=1)
    assert t.never == LENGTH + 1
    assert t.fast == (1, 2, 3, LENGTH + 1) and t.slow == (4, 5, 6, LENGTH + 1)
    assert t.fast_first == 16 - 3.5           # the fast never loses to 4, 5, 6 and ties the slow never
    # mid-ranks 1, 2, 3, 7.5 | 4, 5, 6, 7.5: of the C(8, 4) = 70 splits, 8 have a rank sum <= 13.5
    # (six without a 7.5: 10, 11, 12, 12, 13, 13; {1, 2, 3, 7.5} with either 7.5)
    assert t.p_value == pytest.approx(8 / 70)


def test_a_slower_learner_gets_a_large_p():
    t = sooner_test([run_reaching(e) for e in (6, 7, 8)], [run_reaching(e) for e in (1, 2, 3)], 0.5, window=1)
    assert t.fast_first == 0
    assert t.p_value == pytest.approx(1.0)


def test_too_few_runs_are_refused():
    with pytest.raises(ValueError, match="at least 2 runs"):
        sooner_test([run_reaching(1)], [run_reaching(2), run_reaching(3)], 0.5)


def test_past_the_exact_limit_the_splits_are_sampled_reproducibly(monkeypatch):
    fast = [run_reaching(e) for e in (1, 2, 3, 5, 6, 7, 8, 10, 11)]
    slow = [run_reaching(e) for e in (2, 4, 5, 6, 8, 9, 10, 11, 12)]
    exact = sooner_test(fast, slow, 0.5, window=1)
    # C(18, 9) = 48,620 splits; with fewer draws than splits scipy samples them (it counts every split otherwise)
    monkeypatch.setattr(sooner, "MAX_EXACT_SPLITS", 10)
    monkeypatch.setattr(sooner, "SAMPLED_SPLITS", 20_000)
    sampled = sooner_test(fast, slow, 0.5, window=1)
    assert exact.exact and not sampled.exact
    assert sampled.fast_first == exact.fast_first
    assert sampled.p_value != exact.p_value                              # sampled, not counted
    assert sampled.p_value == pytest.approx(exact.p_value, abs=0.015)   # 20,000 draws: sd about 0.0035
    assert sooner_test(fast, slow, 0.5, window=1) == sampled             # a fixed seed: the same p again


def test_the_p_value_is_counted_not_sampled():
    rng = np.random.default_rng(3)
    fast = [list(rng.normal(1.0, 0.5, LENGTH)) for _ in range(4)]
    slow = [list(rng.normal(0.8, 0.5, LENGTH)) for _ in range(4)]
    assert sooner_test(fast, slow, 1.0, window=3) == sooner_test(fast, slow, 1.0, window=3)


def test_a_lucky_first_episode_does_not_reach_a_level_before_the_first_full_window():
    # the trailing mean over fewer episodes than the window made episode 1 "reach" a level it alone touched
    rates = [10.0] + [0.0] * 8 + [10.0] * 11
    assert first_episode_at(rates, 9.0, window=5) == 14     # means of full windows only: 10s from episode 10
    assert first_episode_at(rates[:3], 9.0, window=5) == 1  # a run shorter than the window: its partial means
