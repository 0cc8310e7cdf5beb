"""Pure estimators on hand-made matrices with exact answers, and the t interval's coverage."""

import numpy as np
import pytest
from scipy import stats

from windswarm.evaluation import metrics


def test_mean_and_iqm_of_hand_made_matrices():
    x = np.array([[1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 7.0, 100.0]])  # 2 seeds x 4 episodes
    assert metrics.aggregate_mean(x) == pytest.approx(128 / 8)
    # 8 pooled scores: cut 2 from each end -> mean of 3, 4, 5, 6
    assert metrics.aggregate_iqm(x) == 4.5
    # rliable's example: IQM of 1..4 is the mean of the middle two
    assert metrics.aggregate_iqm(np.array([[1.0, 2.0, 3.0, 4.0]])) == 2.5
    # fewer than 4 scores: nothing is cut
    assert metrics.aggregate_iqm(np.array([[1.0, 2.0, 9.0]])) == 4.0


def test_iqm_equals_scipy_trim_mean_and_carries_trailing_axes():
    x = np.random.default_rng(0).normal(size=(3, 7, 5))  # seeds, episodes, times
    expected = stats.trim_mean(x.reshape(21, 5), 0.25, axis=0)
    np.testing.assert_allclose(metrics.aggregate_iqm(x), expected, rtol=1e-12)
    assert metrics.aggregate_mean(x).shape == (5,)


def test_t_interval_matches_the_textbook_formula():
    mean, low, high = metrics.t_interval(np.array([[1.0, 2.0, 3.0, 4.0, 5.0]]), 0.95)
    half = 2.7764451051977987 * np.sqrt(2.5) / np.sqrt(5)  # t_{0.975, 4} s / sqrt(n)
    assert mean == 3.0
    assert low == pytest.approx(3.0 - half, rel=1e-12) and high == pytest.approx(3.0 + half)


def test_t_interval_covers_a_known_mean_95_percent_of_the_time():
    rng = np.random.default_rng(1)
    trials, episodes, true_mean = 4000, 20, 0.3
    x = rng.normal(true_mean, 0.1, size=(1, episodes, trials))  # trials on a trailing axis
    _, low, high = metrics.t_interval(x, 0.95)
    coverage = np.mean((low <= true_mean) & (true_mean <= high))
    assert 0.94 <= coverage <= 0.96  # binomial sd 0.0034 at 4000 trials


def test_t_interval_refuses_several_seeds_and_single_episodes():
    with pytest.raises(ValueError, match="one seed"):
        metrics.t_interval(np.ones((2, 5)))
    with pytest.raises(ValueError, match="2 episodes"):
        metrics.t_interval(np.ones((1, 1)))


def test_cluster_means_average_the_episodes_of_each_field():
    x = np.array([[1.0, 3.0, 10.0, 20.0]])
    out = metrics.cluster_means(x, np.array([7, 2, 7, 2]))
    np.testing.assert_array_equal(out, [[11.5, 5.5]])  # fields 2 then 7
    assert metrics.aggregate_mean(out) == metrics.aggregate_mean(x)  # balanced clusters
