"""Statistical power of a paired study, by resampling a simulated pool of participants.

A pool is P simulated participants, each under both controllers (their mean per metric and
controller, as the analysis pairs them). The power of a study of n participants is the
fraction of resamples of n participants from the pool (drawn with replacement, so n may
exceed P: the pool stands in for the population) in which the analysis's own paired tests
(:func:`caa_mi_experiment.analysis.stats.wilcoxon_test` and ``paired_t_test``, CAA-MI minus
MI) reject at ``alpha``, after the analysis's correction: the primary endpoint raw, a
secondary one Holm-adjusted within the family of the secondary metrics in the pool, as
summary.md adjusts them. Each power comes with its Monte-Carlo 95% interval (Wilson's, over
the resamples).
"""
import math
from collections import OrderedDict
from dataclasses import dataclass
from typing import Dict, List

import numpy as np
from scipy import stats as scipy_stats

from caa_mi_experiment.analysis import stats
from caa_mi_experiment.analysis.rows import CAA_MI, MI

ALPHA = 0.05
TARGET_POWER = 0.8
RESAMPLES = 1000
#: The paired tests the power is computed for: the keys of the analysis's summaries.
TESTS = ("wilcoxon", "ttest")
TEST_LABELS = {"wilcoxon": "Wilcoxon", "ttest": "paired t"}


@dataclass
class Pool:
    """Each participant's mean per metric under CAA-MI and MI (NaN where they have none)."""
    participants: List[str]
    caa_mi: Dict[str, np.ndarray]
    mi: Dict[str, np.ndarray]

    @property
    def metrics(self):
        """The metrics of the pool, in the analysis's order."""
        return list(self.caa_mi)

    def __len__(self):
        return len(self.participants)


def pool_from_rows(rows, metrics=None):
    """The pool of trial rows (trials.csv's): the complete, unstarved trials of MI and
    CAA-MI, each participant's mean per controller (over replicates) of each metric of
    ``metrics`` (default: the analysis's table, :data:`stats.METRICS`)."""
    specs = list((metrics or stats.METRICS).values())
    rows = [r for r in rows if stats.is_complete(r) and r.get("controller") in (MI, CAA_MI)
            and r.get("participant")]
    participants = sorted({r["participant"] for r in rows})
    caa_mi, mi = OrderedDict(), OrderedDict()
    for spec in specs:
        for controller, into in ((CAA_MI, caa_mi), (MI, mi)):
            means = stats.participant_means(rows, spec.name, spec.scale, controller)
            into[spec.name] = np.array([means.get(p, math.nan) for p in participants])
    return Pool(participants, caa_mi, mi)


def _exact_null_counts(n):
    """How many of the 2^n sign patterns of ranks 1..n give each positive rank sum 0..
    n(n+1)/2: the exact null distribution of the signed-rank statistic without ties."""
    counts = np.zeros(n * (n + 1) // 2 + 1)
    counts[0] = 1
    for rank in range(1, n + 1):
        counts[rank:] = counts[rank:] + counts[:-rank].copy()
    return counts


_NULL_COUNTS = {}
_SIGN_PATTERNS = {}


def batch_wilcoxon_p(differences):
    """The two-sided p of :func:`stats.wilcoxon_test` for each row of ``differences`` (R x n,
    finite), NaN where it is undefined (every difference zero, or n < 2), by the same
    method it picks (exact, exact permutation with ties or zeros for n <= 13, else the
    normal approximation), vectorized over the rows: scipy's permutation test takes most
    of a second a call with ties, so a power estimate of a thousand resamples could not
    call it. stats.wilcoxon_test is the oracle in the tests."""
    d = np.round(np.asarray(differences, dtype=float), stats.DIFFERENCE_DECIMALS)
    rows, n = d.shape
    p = np.full(rows, np.nan)
    if n < 2:
        return p
    magnitude = np.abs(d)
    nonzero = d != 0
    count = nonzero.sum(axis=1)
    # Per difference: how many non-zero magnitudes equal it (its tie group) and lie below.
    same = (magnitude[:, :, None] == magnitude[:, None, :]) & nonzero[:, None, :]
    below = (magnitude[:, None, :] < magnitude[:, :, None]) & nonzero[:, None, :]
    group = same.sum(axis=2)
    ranks = np.where(nonzero, below.sum(axis=2) + (group + 1) / 2.0, 0.0)
    r_plus = np.where(d > 0, ranks, 0.0).sum(axis=1)
    tied = np.where(nonzero, group, 1)
    has_ties = (tied > 1).any(axis=1)
    has_zeros = count < n
    defined = count > 0
    exact = defined & ~has_ties & ~has_zeros & (n <= 50)
    permutation = defined & ~exact & (n <= 13)
    asymptotic = defined & ~exact & ~permutation
    if asymptotic.any():
        m = count[asymptotic].astype(float)
        # sum over tie groups of t^3 - t is the sum over differences of t^2 - 1.
        ties = np.where(nonzero[asymptotic], tied[asymptotic] ** 2 - 1, 0).sum(axis=1)
        variance = (m * (m + 1) * (2 * m + 1) - ties / 2.0) / 24.0
        z = (r_plus[asymptotic] - m * (m + 1) / 4.0) / np.sqrt(variance)
        p[asymptotic] = np.minimum(1.0, 2 * scipy_stats.norm.sf(np.abs(z)))
    if exact.any():
        counts = _NULL_COUNTS.setdefault(n, _exact_null_counts(n))
        cumulative = np.cumsum(counts) / counts.sum()
        statistic = r_plus[exact].astype(int)
        lower = cumulative[statistic]
        upper = 1.0 - np.concatenate([[0.0], cumulative])[statistic]
        p[exact] = np.clip(2 * np.minimum(lower, upper), 0, 1)
    for m in np.unique(count[permutation]):
        chosen = np.flatnonzero(permutation & (count == m))
        if m not in _SIGN_PATTERNS:
            _SIGN_PATTERNS[m] = ((np.arange(2 ** m)[:, None] >> np.arange(m)) & 1).astype(float)
        patterns = _SIGN_PATTERNS[m]
        # Each row's non-zero ranks, in any order: a sign pattern covers every order.
        packed = np.sort(np.where(nonzero[chosen], ranks[chosen], -1.0), axis=1)[:, n - m:]
        for start in range(0, len(chosen), 256):
            block = chosen[start:start + 256]
            null = packed[start:start + 256] @ patterns.T
            observed = r_plus[block][:, None]
            gamma = np.abs(np.finfo(float).eps * 100 * observed)
            tails = np.minimum((null <= observed + gamma).sum(axis=1),
                               (null >= observed - gamma).sum(axis=1))
            p[block] = np.minimum(1.0, 2.0 * tails / patterns.shape[0])
    return p


def batch_t_p(differences):
    """The two-sided p of :func:`stats.paired_t_test` for each row of ``differences`` (R x
    n, finite), NaN where it is undefined (n < 2, every difference zero or all equal),
    vectorized over the rows; stats.paired_t_test is the oracle in the tests."""
    d = np.round(np.asarray(differences, dtype=float), stats.DIFFERENCE_DECIMALS)
    rows, n = d.shape
    p = np.full(rows, np.nan)
    if n < 2:
        return p
    sd = d.std(axis=1, ddof=1)
    defined = sd > 0
    t = d[defined].mean(axis=1) / (sd[defined] / math.sqrt(n))
    p[defined] = 2 * scipy_stats.t.sf(np.abs(t), n - 1)
    return p


BATCH_TESTS = OrderedDict([("wilcoxon", batch_wilcoxon_p), ("ttest", batch_t_p)])


def batch_p(test, caa_mi, mi):
    """``test``'s p for each row of paired samples (R x n arrays, NaN where a participant
    has no value): rows with every value known in one batch, the others one by one over
    their known pairs; NaN where undefined."""
    known = ~(np.isnan(caa_mi) | np.isnan(mi))
    complete = known.all(axis=1)
    p = np.full(len(caa_mi), np.nan)
    p[complete] = BATCH_TESTS[test](caa_mi[complete] - mi[complete])
    for row in np.flatnonzero(~complete):
        pairs = known[row]
        p[row] = BATCH_TESTS[test]((caa_mi[row, pairs] - mi[row, pairs])[None, :])[0]
    return p


def corrected_p(pool, endpoint, index, test):
    """The endpoint's p under ``test`` for each resample (a row of participant indices in
    ``index``, R x n), with the analysis's correction: the primary endpoint raw, a
    secondary one Holm-adjusted among the pool's secondary metrics; NaN where undefined."""
    def p(metric):
        return batch_p(test, pool.caa_mi[metric][index], pool.mi[metric][index])
    if endpoint == stats.PRIMARY_METRIC:
        return p(endpoint)
    family = [m for m in pool.metrics if m != stats.PRIMARY_METRIC]
    raw = np.column_stack([p(m) for m in family])
    at = family.index(endpoint)
    adjusted = [stats.holm([None if math.isnan(v) else float(v) for v in row])[at]
                for row in raw]
    return np.array([math.nan if v is None else v for v in adjusted])


def wilson_interval(successes, trials, confidence=0.95):
    """Wilson's interval of a proportion (scipy.stats.binomtest's): (low, high)."""
    interval = scipy_stats.binomtest(int(successes), int(trials)).proportion_ci(
        confidence_level=confidence, method="wilson")
    return float(interval.low), float(interval.high)


def resampled_power(pool, endpoint, sizes, resamples=RESAMPLES, alpha=ALPHA, seed=0,
                    progress=None):
    """The power of each test at each study size in ``sizes``: a list of {n, test, power,
    low, high, resamples, undefined} (low and high: the Monte-Carlo 95% interval;
    undefined: the resamples whose p does not exist, which never reject). The same seed
    gives the same resamples; progress(1) is called after each size, if given."""
    if endpoint not in pool.caa_mi:
        raise ValueError("endpoint %r is not a metric of the pool (%s)"
                         % (endpoint, ", ".join(pool.metrics)))
    if len(pool) < 2:
        raise ValueError("a pool needs at least 2 participants, has %d" % len(pool))
    rng = np.random.default_rng(seed)
    results = []
    for n in sizes:
        if n < 2:
            raise ValueError("a study needs at least 2 participants, not %d" % n)
        index = rng.integers(0, len(pool), size=(resamples, n))
        for test in TESTS:
            p = corrected_p(pool, endpoint, index, test)
            rejected = int(np.count_nonzero(p < alpha))
            low, high = wilson_interval(rejected, resamples)
            results.append(OrderedDict([("n", n), ("test", test),
                                        ("power", rejected / resamples), ("low", low),
                                        ("high", high), ("resamples", resamples),
                                        ("undefined", int(np.count_nonzero(np.isnan(p))))]))
        if progress:
            progress(1)
    return results


def always_undefined(results, test):
    """True when ``test``'s p was undefined in every resample of every size (every
    difference the same, say, so the t-test has no SD): its power is unknown, not 0."""
    rows = [r for r in results if r["test"] == test]
    return bool(rows) and all(r.get("undefined", 0) == r["resamples"] for r in rows)


def smallest_sufficient(results, test, target=TARGET_POWER):
    """The smallest n whose power under ``test`` reaches ``target``, or None."""
    reached = [r["n"] for r in results if r["test"] == test and r["power"] >= target]
    return min(reached) if reached else None


def effect_size(pool, endpoint, confidence=0.95, resamples=2000, seed=0):
    """The endpoint's paired effect over the whole pool (CAA-MI minus MI): {n, mean
    difference and its t interval, d_z (mean / SD of the differences) and its bootstrap
    percentile interval}; the intervals None where undefined."""
    caa, mi = pool.caa_mi[endpoint], pool.mi[endpoint]
    known = ~(np.isnan(caa) | np.isnan(mi))
    differences = caa[known] - mi[known]
    n = len(differences)
    result = OrderedDict([("n", n), ("mean_difference", None), ("mean_interval", None),
                          ("d_z", None), ("d_z_interval", None)])
    if n < 2:
        return result
    mean, sd = float(np.mean(differences)), float(np.std(differences, ddof=1))
    half = scipy_stats.t.ppf(0.5 + confidence / 2, n - 1) * sd / math.sqrt(n)
    result.update(mean_difference=mean, mean_interval=(mean - half, mean + half))
    if sd > 0:
        rng = np.random.default_rng(seed)
        samples = differences[rng.integers(0, n, size=(resamples, n))]
        sds = samples.std(axis=1, ddof=1)
        d = samples.mean(axis=1)[sds > 0] / sds[sds > 0]
        tail = 50 * (1 - confidence)
        result.update(d_z=mean / sd,
                      d_z_interval=tuple(float(v) for v in np.percentile(d, [tail, 100 - tail])))
    return result


def effect_spans_zero(effect):
    """True when an effect_size's mean difference has an interval and it holds 0."""
    interval = effect["mean_interval"]
    return interval is not None and interval[0] <= 0 <= interval[1]


def analytic_t_power(d_z, n, alpha=ALPHA):
    """The power of a two-sided paired t-test of n pairs whose differences are normal with
    standardized mean ``d_z`` (the noncentral t, scipy.stats.nct): the test oracle."""
    df = n - 1
    critical = scipy_stats.t.ppf(1 - alpha / 2, df)
    noncentrality = d_z * math.sqrt(n)
    return float(scipy_stats.nct.sf(critical, df, noncentrality)
                 + scipy_stats.nct.cdf(-critical, df, noncentrality))


#: power.csv's columns.
POWER_COLUMNS = ("protocol", "pool", "n", "test", "power", "low", "high", "resamples",
                 "undefined")


def write_power_csv(protocols, path):
    """power.csv: a row per protocol, study size and test (``protocols``: a list of
    {name, pool, results}, :func:`resampled_power`'s results)."""
    import csv
    with open(path, "w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream)
        writer.writerow(POWER_COLUMNS)
        for protocol in protocols:
            for r in protocol["results"]:
                writer.writerow([protocol["name"], protocol["pool"], r["n"], r["test"],
                                 "%.4f" % r["power"], "%.4f" % r["low"], "%.4f" % r["high"],
                                 r["resamples"], r["undefined"]])


def _interval(pair, decimals):
    if pair is None:
        return "undefined"
    return "[%.*f, %.*f]" % (decimals, pair[0], decimals, pair[1])


def _power_cell(result):
    if result.get("undefined", 0) == result["resamples"]:
        return "undefined in every resample*"
    return "%.3f [%.3f, %.3f]" % (result["power"], result["low"], result["high"])


def power_markdown(protocols, endpoint, sizes, target=TARGET_POWER, alpha=ALPHA):
    """power.md's per-protocol sections: the effect size with its CI and the smallest n
    reaching ``target`` power under each test, or "not within N", then the power table."""
    spec = stats.METRICS[endpoint]
    role = ("the primary endpoint, raw p" if endpoint == stats.PRIMARY_METRIC else
            "a secondary endpoint, p Holm-adjusted among the secondary metrics")
    lines = ["Endpoint: %s (`%s`; %s), CAA-MI minus MI, paired; two-sided tests at alpha "
             "%g; power is the share of resamples that reject, with its Monte-Carlo 95%% "
             "interval (Wilson)." % (spec.label, endpoint, role, alpha), "",
             "| protocol | pool | mean difference [95%% CI] | d_z [95%% CI] | %s |" % " | ".join(
                 "smallest n for %d%% power, %s" % (round(100 * target), TEST_LABELS[t])
                 for t in TESTS),
             "|---|---|---|---|" + "---|" * len(TESTS)]
    undefined_anywhere = spans_zero_anywhere = False
    for protocol in protocols:
        effect = protocol["effect"]
        name = protocol["name"]
        if effect_spans_zero(effect):
            spans_zero_anywhere = True
            name += " \u2020"
        mean = ("undefined" if effect["mean_difference"] is None else "%.3g %s" % (
            effect["mean_difference"], _interval(effect["mean_interval"], 3)))
        d_z = ("undefined" if effect["d_z"] is None else "%.2f %s" % (
            effect["d_z"], _interval(effect["d_z_interval"], 2)))
        smallest = []
        for test in TESTS:
            n = smallest_sufficient(protocol["results"], test, target)
            if n is None and always_undefined(protocol["results"], test):
                undefined_anywhere = True
                smallest.append("undefined in every resample*")
            else:
                smallest.append("not within %d" % max(sizes) if n is None else str(n))
        lines.append("| %s | %d | %s | %s | %s |" % (name, protocol["pool"], mean, d_z,
                                                     " | ".join(smallest)))
    if undefined_anywhere:
        lines += ["", "\\* The test's p exists in no resample (the t-test's when every "
                  "participant's difference is the same, so their SD is zero; the analysis "
                  "reports it undefined too): its power is unknown, not 0. Read the other test."]
    if spans_zero_anywhere:
        lines += ["", "\u2020 The pool's effect is indistinguishable from zero (its 95% CI "
                  "spans 0). Resampling a pool estimates the power at the pool's own effect, "
                  "so a pool drawn from no effect at all still shows power rising with n: "
                  "this protocol's smallest n is not evidence of an effect. A larger --pool "
                  "narrows the interval."]
    lines += ["", "| protocol | n | %s |" % " | ".join("power, %s [95%% MC]" % TEST_LABELS[t]
                                                    for t in TESTS),
              "|---|---|" + "---|" * len(TESTS)]
    for protocol in protocols:
        by = {(r["n"], r["test"]): r for r in protocol["results"]}
        for n in sizes:
            lines.append("| %s | %d | %s |" % (protocol["name"], n, " | ".join(
                _power_cell(by[n, t]) for t in TESTS)))
    return "\n".join(lines) + "\n"


def power_plot(protocols, endpoint, path, target=TARGET_POWER):
    """power.png: power against n per protocol, one panel per test, each curve with its
    Monte-Carlo 95% band, and the target power as a line."""
    from caa_mi_experiment.analysis.plots import agg_figure
    fig = agg_figure(5.0 * len(TESTS), 3.8)
    axes = fig.subplots(1, len(TESTS), squeeze=False)[0]
    for ax, test in zip(axes, TESTS):
        for protocol in protocols:
            points = sorted((r["n"], r["power"], r["low"], r["high"])
                            for r in protocol["results"] if r["test"] == test)
            n, value, low, high = (np.array(column) for column in zip(*points))
            line, = ax.plot(n, value, "o-", label="%s (pool %d)" % (protocol["name"],
                                                                    protocol["pool"]))
            ax.fill_between(n, low, high, color=line.get_color(), alpha=0.2)
        ax.axhline(target, color="gray", lw=0.8, ls="--")
        ax.set_ylim(0, 1)
        ax.set_xlabel("participants (paired)")
        ax.set_ylabel("power")
        ax.set_title(TEST_LABELS[test], fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    fig.suptitle("Power on %s, CAA-MI against MI" % stats.METRICS[endpoint].label)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    fig.savefig(path, format="png")
