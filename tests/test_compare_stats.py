import numpy as np
import pytest
from scipy import stats

from slip_gym.compare.stats import (
    bootstrap_ci,
    iqm,
    paired_statistics,
    performance_profile,
    probability_of_improvement,
    stratified_bootstrap_ci,
)


def test_iqm_of_known_samples():
    assert iqm(np.arange(8.0)) == pytest.approx(np.mean([2, 3, 4, 5]))
    x = np.random.default_rng(0).normal(size=400)
    assert iqm(x) == pytest.approx(stats.trim_mean(x, 0.25))
    # n not divisible by 4: fractional edge weights; 1..5 -> middle half is [1.25, 3.75)
    assert iqm(np.array([1.0, 2.0, 3.0, 4.0, 5.0])) == pytest.approx(3.0)
    assert iqm(np.array([1.0, 100.0, 2.0, 3.0, -50.0, 2.5, 2.2, 2.8])) == pytest.approx(
        np.mean([2.0, 2.2, 2.5, 2.8]))
    assert np.isnan(iqm(np.array([])))


def test_bootstrap_interval_covers_true_iqm_most_of_the_time():
    # IQM of an exponential(1): mean of the distribution between its quartiles
    q1, q3 = np.log(4 / 3), np.log(4)
    true = (stats.expon.expect(lambda x: x, lb=q1, ub=q3)) / 0.5
    rng = np.random.default_rng(1)
    trials, covered = 100, 0
    for t in range(trials):
        sample = rng.exponential(size=(10, 20))
        lo, hi = stratified_bootstrap_ci(sample, reps=300, seed=t)
        assert lo <= iqm(sample) <= hi
        covered += lo <= true <= hi
    assert covered >= 85  # nominal 95 %


def test_stratified_resampling_keeps_each_seed_whole():
    # (eval seeds, episodes): seed 0 all 0, seed 1 all 1: any stratified resample has mean 0.5
    s = np.vstack([np.zeros(6), np.ones(6)])
    lo, hi = stratified_bootstrap_ci(s, statistic=lambda r: r.mean(axis=(1, 2, 3)), reps=200)
    assert lo == hi == pytest.approx(0.5)
    # a training seed is resampled as a whole: seeds of constant offset 0 and 1
    t = np.stack([np.zeros((2, 5)), np.ones((2, 5))])
    reps = []
    lo, hi = stratified_bootstrap_ci(t, statistic=lambda r: reps.append(r) or r.mean(
        axis=(1, 2, 3)), reps=300)
    assert {float(v) for v in np.unique(reps[0].mean(axis=(2, 3)))} <= {0.0, 1.0}
    assert lo == 0.0 and hi == 1.0


def test_iqm_along_an_axis_matches_the_scalar_one():
    x = np.random.default_rng(3).normal(size=(7, 37))
    assert np.allclose(iqm(x, axis=-1), [iqm(row) for row in x])


def test_probability_of_improvement_definition():
    """rliable's P(X > Y) for errors: pairs of runs compared on each task, ties half."""
    x = np.array([[[0.1, 0.5, 0.3]], [[0.2, 0.1, 0.3]]])   # 2 training seeds, 1 seed, 3 eps
    y = np.array([[[0.2, 0.4, 0.3]]])                      # 1 training seed
    # task 0: 0.1<0.2, 0.2=0.2 -> 0.75; task 1: 0.5>0.4, 0.1<0.4 -> 0.5; task 2: ties -> 0.5
    assert probability_of_improvement(x, y) == pytest.approx((0.75 + 0.5 + 0.5) / 3)
    assert probability_of_improvement(x, y) + probability_of_improvement(y, x) == \
        pytest.approx(1.0)
    stats = paired_statistics(x, y, reps=100)
    assert stats["episodes"] == 3
    assert (stats["wins"], stats["ties"], stats["losses"]) == (2, 1, 0)  # means 0.15/0.3/0.3
    assert stats["error_difference"] == pytest.approx(np.mean(x.mean(0) - y.mean(0)))


def test_paired_interval_sees_a_consistent_small_gain():
    """A 1 % better agent on every one of 200 shared episodes: P = 1 with a tight CI,
    though the two agents' error distributions overlap almost entirely."""
    rng = np.random.default_rng(4)
    y = rng.uniform(0.5, 1.5, size=(1, 10, 20))
    x = 0.99 * y
    s = paired_statistics(x, y, reps=500)
    assert s["probability_of_improvement"] == 1.0 and s["wins"] == 200
    assert s["probability_of_improvement_ci_low"] == 1.0
    assert s["error_difference_ci_high"] < 0
    _, hi_x = stratified_bootstrap_ci(x, reps=500)
    lo_y, _ = stratified_bootstrap_ci(y, reps=500)
    assert lo_y < hi_x  # unpaired IQM intervals overlap


def test_paired_interval_covers_a_coin_flip():
    rng = np.random.default_rng(5)
    covered = 0
    for t in range(40):
        x = rng.exponential(size=(2, 5, 10))
        y = rng.exponential(size=(1, 5, 10))
        s = paired_statistics(x, y, reps=300, seed=t)
        covered += s["probability_of_improvement_ci_low"] <= 0.5 <= \
            s["probability_of_improvement_ci_high"]
    assert covered >= 34  # nominal 95 % of 40


def test_performance_profile_is_the_empirical_cdf():
    s = np.array([0.3, 0.1, 0.2, 0.2])
    assert performance_profile(s, [0.05, 0.1, 0.2, 0.25, 1.0]).tolist() == \
        [0.0, 0.25, 0.75, 0.75, 1.0]


def test_plain_bootstrap():
    rng = np.random.default_rng(2)
    lo, hi = bootstrap_ci(rng.normal(3.0, 1.0, 500), reps=500)
    assert lo < 3.0 < hi and hi - lo < 0.3
