import numpy as np
import pytest
from scipy import stats

from slip_gym.compare.stats import bootstrap_ci, iqm, stratified_bootstrap_ci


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


def test_stratified_resampling_keeps_columns():
    # column 0 always 0, column 1 always 1: any stratified resample has IQM 0.5
    s = np.column_stack([np.zeros(6), np.ones(6)])
    lo, hi = stratified_bootstrap_ci(s, statistic=np.mean, reps=200)
    assert lo == hi == pytest.approx(0.5)


def test_plain_bootstrap():
    rng = np.random.default_rng(2)
    lo, hi = bootstrap_ci(rng.normal(3.0, 1.0, 500), reps=500)
    assert lo < 3.0 < hi and hi - lo < 0.3
