"""The study planner's power estimator (caa_mi_experiment.analysis.power): its vectorized
tests against the analysis's own, its power against the noncentral t's analytic power, a
null pool's power against alpha, the analysis's Holm correction, and the pool's rows."""
import math

import numpy as np
import pytest

from caa_mi_experiment.analysis import power, stats
from caa_mi_experiment.analysis.power import Pool

PRIMARY = stats.PRIMARY_METRIC


@pytest.mark.parametrize("n", [2, 5, 8, pytest.param(13, marks=pytest.mark.slow), 14, 30, 51])
@pytest.mark.parametrize("kind", ["continuous", "counts", "mostly zero"])
def test_the_batch_tests_give_the_analysis_tests_p_for_every_method(n, kind):
    rng = np.random.default_rng(n)
    rows = 3 if n == 13 else 12  # scipy's permutation test takes seconds a call at 13
    if kind == "continuous":  # Wilcoxon exact (n <= 50) or normal
        d = np.round(rng.normal(0.3, 1.0, (rows, n)), 3)
    elif kind == "counts":  # ties: exact permutation (n <= 13) or normal
        d = rng.integers(-2, 4, (rows, n)).astype(float)
    else:  # zeros, and rows whose differences are all zero: undefined
        d = np.zeros((rows, n))
        d[: rows // 2, 0] = 1.0
    for batch, oracle in ((power.batch_wilcoxon_p, stats.wilcoxon_test),
                          (power.batch_t_p, stats.paired_t_test)):
        p = batch(d)
        for row, value in zip(d, p):
            expected = oracle(row, np.zeros(n))["p"]
            if expected is None:
                assert math.isnan(value)
            else:
                assert value == pytest.approx(expected, rel=1e-9, abs=1e-12)


def _normal_pool(effect, size=4000, seed=1):
    rng = np.random.default_rng(seed)
    mi = rng.normal(5.0, 1.0, size)
    caa_mi = mi + rng.normal(effect, 1.0, size)
    return Pool([str(i) for i in range(size)], {PRIMARY: caa_mi}, {PRIMARY: mi})


def _monte_carlo_error(p, resamples):
    return 4 * math.sqrt(p * (1 - p) / resamples)


def test_power_matches_the_paired_t_tests_analytic_power():
    resamples = 2000
    results = power.resampled_power(_normal_pool(0.5), PRIMARY, [8, 16, 32],
                                    resamples=resamples, seed=2)
    for r in results:
        analytic = power.analytic_t_power(0.5, r["n"])
        # Monte-Carlo error, and the pool's own: 4000 draws stand in for the normal.
        margin = _monte_carlo_error(analytic, resamples) + 0.02
        if r["test"] == "ttest":
            assert r["power"] == pytest.approx(analytic, abs=margin), r
        else:  # Wilcoxon: about 0.95 of the t-test's efficiency on normal data
            assert analytic - 0.12 < r["power"] < analytic + margin, r
        assert r["low"] <= r["power"] <= r["high"]
    t_power = [r["power"] for r in results if r["test"] == "ttest"]
    assert t_power == sorted(t_power) and t_power[-1] > 0.7


def test_a_null_pool_rejects_at_about_alpha():
    resamples = 3000
    for r in power.resampled_power(_normal_pool(0.0), PRIMARY, [10, 24],
                                   resamples=resamples, seed=3):
        margin = _monte_carlo_error(power.ALPHA, resamples) + 0.01
        assert r["power"] == pytest.approx(power.ALPHA, abs=margin), r


def test_the_same_seed_gives_the_same_power():
    pool = _normal_pool(0.3, size=200)
    first = power.resampled_power(pool, PRIMARY, [8], resamples=200, seed=5)
    assert power.resampled_power(pool, PRIMARY, [8], resamples=200, seed=5) == first
    assert power.resampled_power(pool, PRIMARY, [8], resamples=200, seed=6) != first


def test_a_secondary_endpoint_is_holm_adjusted_among_the_pools_secondary_metrics():
    rng = np.random.default_rng(4)
    size, endpoint = 1000, "completion_time_s"
    mi = {m: rng.normal(10.0, 1.0, size) for m in ("completion_time_s", "loa_switches",
                                                   "ai_switches", PRIMARY)}
    caa = {m: v + rng.normal(0.0, 1.0, size) for m, v in mi.items()}
    caa[endpoint] = mi[endpoint] + rng.normal(0.6, 1.0, size)
    alone = Pool([str(i) for i in range(size)], {endpoint: caa[endpoint]},
                 {endpoint: mi[endpoint]})
    family = Pool([str(i) for i in range(size)], caa, mi)
    raw = power.resampled_power(alone, endpoint, [16], resamples=1000, seed=7)
    adjusted = power.resampled_power(family, endpoint, [16], resamples=1000, seed=7)
    for r, a in zip(raw, adjusted):
        # Holm over 3 secondary metrics (the primary is not in the family) needs p < 0.05/3
        # when the endpoint's p is the smallest.
        assert a["power"] < r["power"] - 0.05, (r, a)


def test_the_pool_pairs_each_participants_means_and_leaves_out_what_does_not_count():
    rows = [
        {"participant": "1", "controller": "mi", "ai_switches": 2, "complete": True},
        {"participant": "1", "controller": "mi", "ai_switches": 4, "complete": True},
        {"participant": "1", "controller": "caa_mi", "ai_switches": 1, "complete": True},
        {"participant": "2", "controller": "mi", "ai_switches": 5, "complete": True},
        {"participant": "2", "controller": "caa_mi", "ai_switches": 9, "complete": False},
        {"participant": "3", "controller": "mi", "ai_switches": 7, "starved": True},
        {"participant": "2", "controller": "baseline", "ai_switches": 3, "complete": True}]
    pool = power.pool_from_rows(rows, {"ai_switches": stats.METRICS["ai_switches"]})
    assert pool.participants == ["1", "2"] and len(pool) == 2
    assert pool.mi["ai_switches"].tolist() == [3.0, 5.0]
    assert pool.caa_mi["ai_switches"][0] == 1.0 and math.isnan(pool.caa_mi["ai_switches"][1])


def test_a_participant_without_a_value_is_left_out_of_that_resamples_pairs_only():
    pool = Pool(["1", "2", "3", "4"], {PRIMARY: np.array([1.0, 2.0, math.nan, 4.0])},
                {PRIMARY: np.array([0.0, 0.5, 1.0, 1.0])})
    index = np.array([[0, 1, 2, 3], [0, 1, 3, 3]])
    p = power.corrected_p(pool, PRIMARY, index, "ttest")
    assert p[0] == pytest.approx(stats.paired_t_test([1.0, 2.0, 4.0], [0.0, 0.5, 1.0])["p"])
    assert p[1] == pytest.approx(stats.paired_t_test([1, 2, 4, 4], [0, 0.5, 1, 1])["p"])


def test_the_effect_size_and_the_smallest_sufficient_study():
    pool = _normal_pool(0.5, size=400, seed=8)
    effect = power.effect_size(pool, PRIMARY)
    differences = pool.caa_mi[PRIMARY] - pool.mi[PRIMARY]
    assert effect["mean_difference"] == pytest.approx(differences.mean())
    low, high = effect["mean_interval"]
    assert low < differences.mean() < high and high - low == pytest.approx(
        2 * 1.966 * differences.std(ddof=1) / 20, rel=0.01)
    assert effect["d_z_interval"][0] < effect["d_z"] < effect["d_z_interval"][1]
    assert 0.35 < effect["d_z"] < 0.65
    results = [{"n": 8, "test": "ttest", "power": 0.5}, {"n": 16, "test": "ttest",
                                                         "power": 0.81},
               {"n": 32, "test": "ttest", "power": 0.97}, {"n": 32, "test": "wilcoxon",
                                                           "power": 0.7}]
    assert power.smallest_sufficient(results, "ttest") == 16
    assert power.smallest_sufficient(results, "wilcoxon") is None


def test_bad_requests_are_refused():
    pool = _normal_pool(0.5, size=10)
    with pytest.raises(ValueError, match="not a metric of the pool"):
        power.resampled_power(pool, "collisions", [8])
    with pytest.raises(ValueError, match="at least 2 participants, not 1"):
        power.resampled_power(pool, PRIMARY, [1])
    with pytest.raises(ValueError, match="at least 2 participants, has 1"):
        power.resampled_power(Pool(["1"], {PRIMARY: np.ones(1)}, {PRIMARY: np.zeros(1)}),
                              PRIMARY, [8])


def test_the_report_names_each_protocols_smallest_study_and_its_tables_are_whole(tmp_path):
    protocols = []
    for name, effect in (("strong", 1.0), ("weak", 0.1)):
        pool = _normal_pool(effect, size=300, seed=9)
        protocols.append({"name": name, "pool": len(pool),
                          "effect": power.effect_size(pool, PRIMARY),
                          "results": power.resampled_power(pool, PRIMARY, [8, 16],
                                                           resamples=1000, seed=1)})
    markdown = power.power_markdown(protocols, PRIMARY, [8, 16])
    tables = [line for line in markdown.splitlines() if line.startswith("|")]
    assert all(line.count("|") == tables[0].count("|") for line in tables[:4])
    assert all(line.count("|") == tables[4].count("|") for line in tables[4:])
    assert "| strong | 300 |" in markdown and "| 16 | 16 |" in markdown
    # The weak effect's interval spans zero in this pool of 300 (see the dagger's test).
    assert "| weak \u2020 | 300 |" in markdown and "| not within 16 | not within 16 |" in markdown
    power.write_power_csv(protocols, str(tmp_path / "power.csv"))
    lines = (tmp_path / "power.csv").read_text().splitlines()
    assert lines[0] == ",".join(power.POWER_COLUMNS) and len(lines) == 1 + 2 * 2 * 2
    power.power_plot(protocols, PRIMARY, str(tmp_path / "power.png"))
    assert (tmp_path / "power.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_small_null_pools_power_is_flagged_as_no_evidence_of_an_effect():
    """Resampling estimates power at the pool's own effect: a null pool of 30 can show power
    rising with n, so power.md marks a protocol whose effect interval spans zero."""
    protocols = []
    for name, effect, seed in (("null", 0.0, 4), ("strong", 1.0, 9)):
        pool = _normal_pool(effect, size=30, seed=seed)
        protocols.append({"name": name, "pool": len(pool),
                          "effect": power.effect_size(pool, PRIMARY),
                          "results": power.resampled_power(pool, PRIMARY, [8, 48],
                                                           resamples=1000, seed=1)})
    assert power.effect_spans_zero(protocols[0]["effect"])
    assert not power.effect_spans_zero(protocols[1]["effect"])
    markdown = power.power_markdown(protocols, PRIMARY, [8, 48])
    assert "| null \u2020 | 30 |" in markdown and "| strong | 30 |" in markdown
    assert "this protocol's smallest n is not evidence of an effect" in markdown
    alone = power.power_markdown(protocols[1:], PRIMARY, [8, 48])
    assert "\u2020" not in alone


def test_a_test_undefined_in_every_resample_is_reported_unknown_not_powerless(tmp_path):
    """Every simulated MI trial with one handover and no CAA-MI trial with one: the same
    difference for everyone, so the t-test has no SD in any resample; Wilcoxon still tests."""
    size = 20
    pool = Pool([str(i) for i in range(size)], {PRIMARY: np.zeros(size)},
                {PRIMARY: np.ones(size)})
    results = power.resampled_power(pool, PRIMARY, [8, 16], resamples=1000, seed=2)
    by = {(r["n"], r["test"]): r for r in results}
    assert by[8, "ttest"]["undefined"] == 1000 and by[8, "ttest"]["power"] == 0.0
    assert by[8, "wilcoxon"]["undefined"] == 0 and by[8, "wilcoxon"]["power"] == 1.0
    assert power.always_undefined(results, "ttest")
    assert not power.always_undefined(results, "wilcoxon")
    protocols = [{"name": "constant", "pool": size, "effect": power.effect_size(pool, PRIMARY),
                  "results": results}]
    markdown = power.power_markdown(protocols, PRIMARY, [8, 16])
    assert "| constant | 20 | -1 [-1.000, -1.000] | undefined | 8 | undefined in every " \
           "resample* |" in markdown
    assert "its power is unknown, not 0" in markdown
    assert "| constant | 16 | 1.000 [0.996, 1.000] | undefined in every resample* |" in markdown
    power.write_power_csv(protocols, str(tmp_path / "power.csv"))
    rows = (tmp_path / "power.csv").read_text().splitlines()
    assert rows[1:] == ["constant,20,8,wilcoxon,1.0000,0.9962,1.0000,1000,0",
                        "constant,20,8,ttest,0.0000,0.0000,0.0038,1000,1000",
                        "constant,20,16,wilcoxon,1.0000,0.9962,1.0000,1000,0",
                        "constant,20,16,ttest,0.0000,0.0000,0.0038,1000,1000"]
