"""The seed x episode bootstrap: determinism, no global RNG, coverage, exact paired ratios."""

import numpy as np
import pytest

from windswarm.evaluation import bootstrap, metrics


def test_same_seed_same_interval_and_the_global_rng_is_never_used():
    x = np.random.default_rng(0).normal(size=(3, 20, 4))
    # rliable's trap is the legacy global RNG: this test is the one place that touches it
    np.random.seed(123)  # noqa: NPY002
    state = np.random.get_state()  # noqa: NPY002
    a = bootstrap.bootstrap_ci(x, metrics.aggregate_iqm, 500, np.random.default_rng(7))
    assert np.random.get_state()[1].tolist() == state[1].tolist()  # noqa: NPY002 - untouched
    np.random.seed(999)  # noqa: NPY002 - another global state changes nothing
    b = bootstrap.bootstrap_ci(x, metrics.aggregate_iqm, 500, np.random.default_rng(7))
    c = bootstrap.bootstrap_ci(x, metrics.aggregate_iqm, 500, np.random.default_rng(8))
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(a[1], c[1])


def test_interval_brackets_the_point_and_does_not_depend_on_chunking(monkeypatch):
    x = np.random.default_rng(2).lognormal(size=(4, 15, 6))
    for statistic in (metrics.aggregate_mean, metrics.aggregate_iqm):
        point, ci = bootstrap.bootstrap_ci(x, statistic, 400, np.random.default_rng(0))
        assert np.all(ci[0] < point) and np.all(point < ci[1])
        monkeypatch.setattr(bootstrap, "CHUNK_ELEMENTS", 1000)  # many small chunks
        _, ci_small = bootstrap.bootstrap_ci(x, statistic, 400, np.random.default_rng(0))
        np.testing.assert_allclose(ci_small, ci, rtol=1e-12)
        monkeypatch.undo()


def test_fast_kernels_equal_the_generic_path():
    x = np.random.default_rng(3).normal(size=(3, 9, 5))
    for statistic in (metrics.aggregate_mean, metrics.aggregate_iqm):
        fast = bootstrap.bootstrap_replicates(x, statistic, 60, np.random.default_rng(1))
        generic = bootstrap.bootstrap_replicates(
            x, lambda a, f=statistic: f(a), 60, np.random.default_rng(1)
        )
        np.testing.assert_allclose(fast, generic, rtol=1e-12, atol=1e-15)


def test_bootstrap_over_episodes_covers_a_known_mean():
    rng = np.random.default_rng(4)
    trials, true_mean = 600, 1.0
    x = rng.normal(true_mean, 0.5, size=(1, 20, trials))  # one seed, trials on the last axis
    _, ci = bootstrap.bootstrap_ci(x, metrics.aggregate_mean, 2000, np.random.default_rng(5))
    coverage = np.mean((ci[0] <= true_mean) & (true_mean <= ci[1]))
    # the percentile bootstrap under-covers slightly at 20 samples (about 0.93)
    assert 0.89 <= coverage <= 0.97


def test_seeds_are_resampled_as_whole_checkpoints():
    # the seed effect is everything: 3 checkpoints, each constant over its 20 episodes
    x = np.repeat(np.array([[0.0], [1.0], [2.0]]), 20, axis=1)
    _, ci = bootstrap.bootstrap_ci(x, metrics.aggregate_mean, 4000, np.random.default_rng(0))
    # the mean of 3 draws from {0, 1, 2} is 0 or 2 with probability 1/27 > 2.5 % each
    assert ci[0] == 0.0 and ci[1] == 2.0
    # rliable's independent seed draws per episode would average 60 draws: about [0.8, 1.2]


def test_paired_ratio_is_exact_when_one_method_halves_the_other_episode_by_episode():
    rng = np.random.default_rng(6)
    base = rng.lognormal(size=(1, 20, 3))
    point, ci = bootstrap.ratio_ci(0.5 * base, base, metrics.aggregate_mean, 300, rng)
    np.testing.assert_allclose(point, 0.5)
    np.testing.assert_allclose(ci, 0.5)  # paired: the same episodes in both every time


def test_estimator_rule_and_interval_methods():
    assert bootstrap.choose_estimator({"full": 3, "mlp_base": 3}) == "iqm"
    assert bootstrap.choose_estimator({"full": 3, "mlp_base": 1}) == "mean"
    assert bootstrap.choose_estimator({}) == "mean"  # classical controllers only
    rng = np.random.default_rng(8)
    scores = {"tracking": rng.normal(size=(1, 10)), "full": rng.normal(size=(3, 10))}
    mean = bootstrap.interval_estimates(scores, "mean", 200, seed=0)
    assert mean["tracking"].ci_method == "t" and mean["full"].ci_method == "bootstrap"
    iqm = bootstrap.interval_estimates(scores, "iqm", 200, seed=0)
    assert iqm["tracking"].ci_method == "bootstrap" and iqm["full"].estimator == "iqm"
    # a method's interval does not depend on the others: a fresh generator per method
    alone = bootstrap.interval_estimates({"full": scores["full"]}, "iqm", 200, seed=0)
    np.testing.assert_array_equal(alone["full"].low, iqm["full"].low)


def test_cluster_unit_resamples_fields():
    x = np.random.default_rng(9).normal(size=(1, 6))
    fields = np.array([0, 1, 2, 0, 1, 2])
    est = bootstrap.interval_estimates({"m": x}, "mean", 100, 0, clusters=fields)["m"]
    assert est.n_units == 3 and est.ci_method == "t"
    assert est.point == pytest.approx(x.mean())


def test_field_unit_covers_where_the_episode_unit_does_not():
    # 10 fields x 3 episodes; a field effect (sd 1) shared by its episodes plus episode
    # noise (sd 0.3): episodes of one field correlate at 1 / 1.09 = 0.92, as measured
    rng = np.random.default_rng(10)
    trials, true_mean = 2000, 0.0
    fields = np.tile(np.arange(10), 3)  # episode i in field i mod 10, as the protocol
    x = rng.normal(0, 1.0, (1, 10, trials))[:, fields] + rng.normal(0, 0.3, (1, 30, trials))
    cover = {}
    for unit, clusters in (("episode", None), ("field", fields)):
        est = bootstrap.interval_estimates({"m": x}, "mean", 10, 0, clusters=clusters)["m"]
        cover[unit] = np.mean((est.low <= true_mean) & (true_mean <= est.high))
    assert 0.93 <= cover["field"] <= 0.97  # Student t over 10 independent field means
    assert cover["episode"] < 0.85  # 30 "independent" episodes: far too narrow


def test_a_field_level_interval_needs_two_fields():
    x = np.random.default_rng(11).normal(size=(1, 4))
    with pytest.raises(ValueError, match="needs >= 2 fields"):
        bootstrap.interval_estimates({"m": x}, "mean", 10, 0, clusters=np.zeros(4, int))


def test_crossed_interval_with_only_a_seed_effect_is_the_t_interval_over_seeds():
    # x_sf = 0.5 y_f + a_s: no field or interaction term left in d = x - R y, so the
    # crossed model's variance is the seeds' alone, with S - 1 degrees of freedom
    from scipy import stats

    rng = np.random.default_rng(3)
    y = rng.uniform(0.3, 0.6, size=10)
    a = np.array([-0.02, 0.005, 0.015])  # zero mean: the ratio is 0.5 exactly
    x = 0.5 * y[None, :] + a[:, None]
    ratio, low, high, dof = bootstrap.crossed_ratio_interval(x, y)
    d_seed = (x - ratio * y[None, :]).mean(axis=1)
    half = stats.t.ppf(0.975, 2) * d_seed.std(ddof=1) / np.sqrt(3) / y.mean()
    assert ratio == pytest.approx(x.mean() / y.mean())
    assert dof == pytest.approx(2.0)
    assert (high - low) / 2 == pytest.approx(half, rel=1e-9)


def test_crossed_interval_is_wider_than_the_seed_bootstrap_when_seeds_differ():
    rng = np.random.default_rng(4)
    y = rng.uniform(0.3, 0.6, size=10)
    x = 0.6 * y[None, :] * (1 + np.array([-0.03, 0.0, 0.03])[:, None])
    x = x + rng.normal(0, 0.002, size=x.shape)
    _, low, high, _ = bootstrap.crossed_ratio_interval(x, y)
    _, boot = bootstrap.ratio_ci(
        x, y[None, :], metrics.aggregate_mean, 4000, np.random.default_rng(0)
    )
    assert high - low > boot[1] - boot[0]


def test_crossed_interval_refuses_one_seed():
    with pytest.raises(ValueError, match="S >= 2"):
        bootstrap.crossed_ratio_interval(np.ones((1, 5)), np.ones(5))
