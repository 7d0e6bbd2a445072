"""The analysis of a set of trials: descriptive statistics and paired tests against scipy
called directly, undefined cases in words, the NASA-TLX and trials CSV files, the paper's
table, parameter sweeps, box plots, and the analyze CLI on synthetic bags."""
import errno
import json
import math
import os
import warnings

import numpy as np
import pytest
from scipy import stats

from caa_mi.loa import Initiator, Level
from caa_mi_experiment import analyze_cli
from caa_mi_experiment import metrics as m
from caa_mi_experiment.analysis.plots import box_plots
from caa_mi_experiment.analysis.report import summary_json, summary_markdown, write_report
from caa_mi_experiment.analysis.rows import (AI_SWITCH_COLUMNS, LATER_COLUMNS, TRIAL_COLUMNS,
                                             order_by_start, read_tlx_csv, read_trials_csv,
                                             trial_row, write_trials_csv)
from caa_mi_experiment.analysis.stats import (METRICS, PAPER, PRIMARY_METRIC,
                                              SCIPY_WILCOXON_CURRENT, TLX_METRICS, describe,
                                              holm, paired_t_test, paper_interval, spread,
                                              summarize, wilcoxon_fallback, wilcoxon_test)
from caa_mi_experiment.analysis.sweeps import sweep_markdown, sweep_plot, sweep_summary


def row(participant, controller, complete=True, **values):
    """A trial row with every metric 0 except ``values``."""
    metrics = {key: 0 for key in TRIAL_COLUMNS}
    metrics.update(participant=participant, controller=controller, complete=complete,
                   timed_out=False, secondary_accuracy=None)
    metrics.update(values)
    return trial_row(metrics, bag="%s_%s.bag" % (participant, controller))


def metric(summary, key):
    return next(e for e in summary["metrics"] if e["metric"] == key)


# Six participants; no ties among |differences| of completion time, so the Wilcoxon p is exact.
MI_TIMES = [240.0, 250.0, 262.0, 231.0, 255.0, 247.0]
CAA_TIMES = [243.0, 245.0, 270.0, 232.0, 262.0, 241.0]


# scipy 1.15+ names the normal approximation "asymptotic"; older ones (1.10, the newest for
# Python 3.8) name it "approx".
ASYMPTOTIC = "asymptotic" if SCIPY_WILCOXON_CURRENT else "approx"


def signed_rank_sum(d, axis=-1):
    """The Wilcoxon statistic (sum of the ranks of |d| where d > 0) of non-zero d."""
    return np.sum((d > 0) * stats.rankdata(np.abs(d), axis=axis), axis=axis)


def scipy_permutation_p(d):
    """The two-sided p of scipy's exact permutation Wilcoxon test, zeros dropped: with
    stats.PermutationMethod() where scipy's wilcoxon takes it, else from permutation_test
    (scipy >= 1.8) with the same statistic."""
    d = np.asarray(d, float)
    if SCIPY_WILCOXON_CURRENT:
        return stats.wilcoxon(d, method=stats.PermutationMethod()).pvalue
    return stats.permutation_test((d[d != 0],), signed_rank_sum, permutation_type="samples",
                                  vectorized=True, n_resamples=np.inf).pvalue


def paired_rows():
    rows = []
    for i, (mi, caa) in enumerate(zip(MI_TIMES, CAA_TIMES)):
        p = "P%02d" % i
        rows.append(row(p, "mi", completion_time_s=mi, loa_switches=i + 2, ai_switches=2,
                        secondary_answers=10, secondary_correct=8,
                        secondary_accuracy=0.8))
        rows.append(row(p, "caa_mi", completion_time_s=caa, loa_switches=i + 1,
                        ai_switches=2, secondary_answers=10, secondary_correct=7 + i % 3,
                        secondary_accuracy=(7 + i % 3) / 10))
    return rows


# --------------------------------------------------------------------------- statistics

def test_means_and_sample_sds_per_controller_and_the_baseline():
    rows = [row("A", "mi", completion_time_s=240.0), row("B", "mi", completion_time_s=250.0),
            row("C", "mi", completion_time_s=260.0),
            row("A", "caa_mi", completion_time_s=230.0),
            row("B", "caa_mi", completion_time_s=250.0)]
    for p, correct, answers in (("A", 8, 10), ("B", 6, 10), ("C", 9, 9)):
        rows.append(row(p, "baseline", secondary_answers=answers, secondary_correct=correct,
                        secondary_accuracy=correct / answers, completion_time_s=99.0))
    summary = summarize(rows)
    assert summary["n_trials"] == {"mi": 3, "caa_mi": 2, "baseline": 3}
    time = metric(summary, "completion_time_s")["by_controller"]
    # One trial each: the SD between participants is the SD; none between replicates.
    assert time["mi"] == {"n": 3, "mean": 250.0, "sd": pytest.approx(10.0), "undefined": None,
                          "sd_participants": pytest.approx(10.0), "sd_replicates": None}
    assert time["caa_mi"]["mean"] == 240.0 and time["caa_mi"]["sd"] == pytest.approx(
        math.sqrt(200.0))
    # A baseline session has no completion time: trial_row blanked the 99 s.
    assert "baseline" not in time
    correct = metric(summary, "secondary_correct")["by_controller"]["baseline"]
    assert correct["mean"] == pytest.approx(23 / 3)
    assert correct["sd"] == pytest.approx(np.std([8, 6, 9], ddof=1))
    # Accuracy is reported in percent, as in the paper.
    accuracy = metric(summary, "secondary_accuracy")["by_controller"]["baseline"]
    assert accuracy["mean"] == pytest.approx(100 * (0.8 + 0.6 + 1.0) / 3)
    assert metric(summary, "completion_time_s")["paper"]["mi"] == {"mean": 242.0, "sd": 21.8}


def test_paired_tests_agree_with_scipy():
    summary = summarize(paired_rows())
    entry = metric(summary, "completion_time_s")
    assert entry["n_pairs"] == 6 and entry["unpaired_participants"] == []
    oracle = stats.wilcoxon(CAA_TIMES, MI_TIMES)
    w = entry["wilcoxon"]
    assert w["undefined"] is None and w["method"] == "exact"
    assert w["statistic"] == pytest.approx(oracle.statistic)
    assert w["p"] == pytest.approx(oracle.pvalue)
    # Z by hand: W+ against its mean n(n+1)/4 over its SD, no ties, no correction.
    d = np.subtract(CAA_TIMES, MI_TIMES)
    ranks = stats.rankdata(np.abs(d))
    n = len(d)
    z = (ranks[d > 0].sum() - n * (n + 1) / 4) / math.sqrt(n * (n + 1) * (2 * n + 1) / 24)
    assert w["z"] == pytest.approx(z) and w["r"] == pytest.approx(z / math.sqrt(6))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scipy 1.10: "sample size too small"
        asymptotic = stats.wilcoxon(CAA_TIMES, MI_TIMES, method=ASYMPTOTIC)
    assert abs(w["z"]) == pytest.approx(abs(asymptotic.zstatistic))
    t = entry["ttest"]
    oracle = stats.ttest_rel(CAA_TIMES, MI_TIMES)
    assert (t["t"], t["p"], t["df"]) == (pytest.approx(oracle.statistic),
                                         pytest.approx(oracle.pvalue), 5)
    assert t["mean_difference"] == pytest.approx(d.mean())
    assert t["d_z"] == pytest.approx(d.mean() / d.std(ddof=1))


@pytest.mark.parametrize("n", [8, 20])
def test_wilcoxon_with_ties_and_zeros_matches_scipy_auto(n):
    # Ties and zero differences: scipy's auto (1.15+) picks a permutation test (n <= 13) or
    # the normal approximation; the method named must be the one that gives scipy's p.
    rng = np.random.default_rng(n)
    mi = rng.integers(0, 10, n).astype(float)
    caa = mi + rng.choice([-2.0, -1.0, 0.0, 1.0, 3.0], n)
    caa[0] = mi[0]  # at least one zero difference
    w = wilcoxon_test(caa, mi)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "sample size too small for normal approximation"
        asymptotic = stats.wilcoxon(caa, mi, method=ASYMPTOTIC)
        signed = stats.wilcoxon(caa, mi, method=ASYMPTOTIC, alternative="greater")
    oracle = scipy_permutation_p(caa - mi) if n <= 13 else asymptotic.pvalue
    assert w["p"] == pytest.approx(oracle) and w["statistic"] == asymptotic.statistic
    if SCIPY_WILCOXON_CURRENT:
        assert w["p"] == pytest.approx(stats.wilcoxon(caa, mi).pvalue)
    assert w["n_nonzero"] == np.count_nonzero(caa - mi)
    assert ("permutation" in w["method"]) == (n <= 13)
    assert w["z"] == pytest.approx(signed.zstatistic)


# Differences with ties and zeros (the permutation test's case, n <= 13) and larger ones.
FALLBACK_SAMPLES = [
    [1.0, 0.0, 2.0, -2.0, 3.0, 0.0, 1.0],
    [-1.0, -1.0, 2.0, 0.0],
    [0.5, -0.5, 0.5, 1.5, -2.5, 0.0, 0.0, 3.0, 3.0, -3.0, 4.0, 0.5, 1.0],
    [2.0, 2.0, 2.0, 2.0, 0.0],
    [1.0, 3.0, -2.0, 5.0, 4.0, -6.0, 7.0, 8.0],
    [float(v) for v in np.random.default_rng(5).choice([-3, -1, 0, 1, 2, 4], 40)],
]


@pytest.mark.parametrize("d", FALLBACK_SAMPLES)
def test_the_wilcoxon_fallback_equals_scipys_methods(d):
    """wilcoxon_fallback, what an older scipy (Python 3.8's) runs, against scipy's
    permutation method (permutation_test on an older one) and normal approximation."""
    d = np.array(d)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        asymptotic = stats.wilcoxon(d, method=ASYMPTOTIC)
        signed = stats.wilcoxon(d, method=ASYMPTOTIC, alternative="greater")
    statistic, p, z = wilcoxon_fallback(d, "asymptotic")
    assert (statistic, p, z) == (asymptotic.statistic, pytest.approx(asymptotic.pvalue),
                                 pytest.approx(signed.zstatistic))
    if len(d) <= 13:
        assert wilcoxon_fallback(d, "permutation") == (
            asymptotic.statistic, pytest.approx(scipy_permutation_p(d)), z)
    nonzero = d[d != 0]
    if len(np.unique(np.abs(nonzero))) == len(d):  # no ties, no zeros: exact
        exact = stats.wilcoxon(d, method="exact")
        assert wilcoxon_fallback(d, "exact")[:2] == (exact.statistic,
                                                     pytest.approx(exact.pvalue))


def test_pairs_only_participants_with_both_and_excludes_incomplete_trials():
    rows = [row("A", "mi", completion_time_s=100.0), row("A", "caa_mi", completion_time_s=90.0),
            row("B", "mi", completion_time_s=100.0), row("B", "caa_mi", completion_time_s=95.0),
            row("B", "caa_mi", completion_time_s=105.0),  # repeated: B's mean, 100, pairs
            row("C", "mi", completion_time_s=100.0), row("C", "caa_mi", completion_time_s=80.0),
            row("D", "mi", completion_time_s=120.0),  # no CAA-MI trial
            row("E", "mi", completion_time_s=100.0),
            row("E", "caa_mi", complete=False, completion_time_s=20.0, bag="e.bag")]
    summary = summarize(rows)
    assert summary["excluded"] == [{"participant": "E", "controller": "caa_mi",
                                    "bag": "E_caa_mi.bag",
                                    "reason": "incomplete (the trial was interrupted)"}]
    assert summary["repeated"] == [{"participant": "B", "controller": "caa_mi", "trials": 2}]
    entry = metric(summary, "completion_time_s")
    assert entry["n_pairs"] == 3 and entry["unpaired_participants"] == ["D", "E"]
    oracle = stats.ttest_rel([90.0, 100.0, 80.0], [100.0, 100.0, 100.0])
    assert entry["ttest"]["p"] == pytest.approx(oracle.pvalue)
    assert entry["by_controller"]["caa_mi"]["n"] == 4  # trials, E's interrupted one left out
    assert "E_caa_mi.bag" in summary_markdown(summary)


def test_undefined_statistics_are_said_in_words_never_nan():
    assert wilcoxon_test([1.0, 2.0], [1.0, 2.0])["undefined"] == \
        "undefined: all differences are zero"
    assert paired_t_test([1.0, 2.0], [1.0, 2.0])["undefined"] == \
        "undefined: all differences are zero"
    one = paired_t_test([3.0], [1.0])
    assert one["undefined"] == "undefined: fewer than 2 pairs (1)" and one["t"] is None
    assert wilcoxon_test([], [])["undefined"] == "undefined: fewer than 2 pairs (0)"
    constant = paired_t_test([2.0, 3.0, 4.0], [1.0, 2.0, 3.0])
    assert constant["undefined"] == "undefined: every difference is 1, so their SD is zero"
    assert constant["t"] is None and constant["d_z"] is None
    # Float noise in a subtraction is no difference.
    assert paired_t_test([0.3, 0.7], [0.1 + 0.2, 0.7])["undefined"] == \
        "undefined: all differences are zero"
    assert describe([5.0]) == {"n": 1, "mean": 5.0, "sd": None,
                               "undefined": "SD undefined: fewer than 2 values"}
    assert describe([])["undefined"] == "undefined: no values"

    rows = [row("A", "mi", loa_switches=3), row("A", "caa_mi", loa_switches=3),
            row("B", "mi", loa_switches=4), row("B", "caa_mi", loa_switches=4)]
    summary = summarize(rows)
    text = summary_json(summary)
    assert "NaN" not in text and "Infinity" not in text
    assert json.loads(text)["metrics"][1]["wilcoxon"]["undefined"] == \
        "undefined: all differences are zero"
    markdown = summary_markdown(summary)
    assert "LOA switches: 2 pairs; Wilcoxon undefined: all differences are zero" in markdown
    assert "Secondary task: accuracy (%): 0 pairs; Wilcoxon undefined: fewer than 2 pairs" \
        in markdown
    with pytest.raises(ValueError, match="holds nan"):
        summary_json({"x": [1.0, float("nan")]})


# --------------------------------------------------------------------------- NASA-TLX

TLX = ("participant,controller,mental,physical,temporal,performance,effort,frustration,notes\n"
       "P01,mi,60,10,40,30,50,50,tired\n"
       "P01,CAA-MI,30,10,20,30,40,20,\n"
       "\n"
       "P02,mi,50,20,30,20,40,40,\n"
       "P02,caa_mi,45.5,20,30,20,40,30,\n")


def test_tlx_file_raw_score_and_its_paired_tests(tmp_path):
    path = tmp_path / "tlx.csv"
    path.write_text(TLX)
    tlx = read_tlx_csv(str(path))
    assert [(r["participant"], r["controller"], r["line"]) for r in tlx] == [
        ("P01", "mi", 2), ("P01", "caa_mi", 3), ("P02", "mi", 5), ("P02", "caa_mi", 6)]
    assert tlx[0]["tlx_raw"] == pytest.approx(240 / 6) and tlx[3]["effort"] == 40.0
    summary = summarize(paired_rows(), tlx=tlx)
    raw = metric(summary, "tlx_raw")
    assert raw["by_controller"]["mi"]["mean"] == pytest.approx((240 / 6 + 200 / 6) / 2)
    caa = [150 / 6, 185.5 / 6]
    oracle = stats.ttest_rel(caa, [240 / 6, 200 / 6])
    assert raw["ttest"]["p"] == pytest.approx(oracle.pvalue)
    frustration = metric(summary, "tlx_frustration")
    assert frustration["by_controller"]["caa_mi"]["mean"] == 25.0
    assert "NASA-TLX frustration" in summary_markdown(summary)


HEADER = "participant,controller,mental,physical,temporal,performance,effort,frustration\n"


@pytest.mark.parametrize("text, line, what", [
    ("participant,controller,mental,physical,temporal,performance,effort\nP1,mi,1,2,3,4,5\n",
     1, "lacks column 'frustration'"),
    (HEADER + "P1,mi,10,10,10,10,10,10\nP2,mi,10,10,10,10,10\n", 3, "'frustration': missing"),
    (HEADER + "P1,mi,10,10,,10,10,10\n", 2, "'temporal': missing"),
    (HEADER + "P1,mi,10,10,ten,10,10,10\n", 2, "'temporal': 'ten' is not a number"),
    (HEADER + "P1,mi,10,10,10,10,10,nan\n", 2, "'frustration': 'nan' is not a number"),
    (HEADER + "P1,mi,10,10,10,101,10,10\n", 2, "'performance': 101 is outside 0-100"),
    (HEADER + "P1,mi,10,10,10,10,-5,10\n", 2, "'effort': -5 is outside 0-100"),
    (HEADER + "P1,mi,1,1,1,1,1,1\nP2,mi,1,1,1,1,1,1\nP1,MI,2,2,2,2,2,2\n", 4,
     "second rating of participant P1 with mi (the first is on line 2)"),
    (HEADER + "P1,fuzzy,1,1,1,1,1,1\n", 2, "unknown controller 'fuzzy'"),
    (HEADER + ",mi,1,1,1,1,1,1\n", 2, "'participant': missing"),
    (HEADER + "P1,mi,1,1,1,1,1,1,1\n", 2, "extra field"),
    ("", None, "the file is empty"),
])
def test_malformed_tlx_file_names_the_line_and_the_fault(tmp_path, text, line, what):
    path = tmp_path / "tlx.csv"
    path.write_text(text)
    with pytest.raises(ValueError) as error:
        read_tlx_csv(str(path))
    message = str(error.value)
    assert message.startswith(str(path) + ": ") and "\n" not in message
    if line is not None:
        assert "line %d" % line in message
    assert what in message


def test_missing_tlx_file(tmp_path):
    with pytest.raises(ValueError, match="cannot read the NASA-TLX file"):
        read_tlx_csv(str(tmp_path / "none.csv"))


# --------------------------------------------------------------------------- trials.csv

def test_trials_csv_round_trip(tmp_path):
    rows = paired_rows()[:2] + [
        row("P09", "baseline", secondary_answers=7, secondary_correct=6,
            secondary_accuracy=6 / 7, loa_switches=4),
        trial_row(dict(row("P10", "mi", complete=False, timed_out=True,
                           completion_time_s=12.345678, path_length_m=1 / 3,
                           waypoints_visited=None)), order=2, bag="dir/with,comma.bag")]
    assert rows[2]["loa_switches"] is None and rows[2]["secondary_correct"] == 6
    path = str(tmp_path / "trials.csv")
    write_trials_csv(rows, path)
    with open(path) as stream:
        assert stream.readline().strip() == ",".join(TRIAL_COLUMNS)
    back = read_trials_csv(path)
    assert back == [dict(r) for r in rows]
    assert all(type(x[k]) is type(y[k]) for x, y in zip(back, rows) for k in TRIAL_COLUMNS)


def test_a_trials_csv_from_before_the_later_columns_reads_them_as_unknown(tmp_path):
    rows = paired_rows()[:2]
    path = str(tmp_path / "trials.csv")
    write_trials_csv(rows, path)
    with open(path) as stream:
        lines = [line.rstrip("\n").split(",") for line in stream]
    keep = [i for i, name in enumerate(lines[0]) if name not in LATER_COLUMNS]
    with open(path, "w") as stream:
        stream.writelines(",".join(line[i] for i in keep) + "\n" for line in lines)
    back = read_trials_csv(path)
    assert [r["ai_switches"] for r in back] == [r["ai_switches"] for r in rows]
    assert all(r[c] is None for r in back for c in LATER_COLUMNS)


@pytest.mark.parametrize("edit, line, column, what", [
    (lambda rows: rows.__setitem__(2, rows[2].replace(",false,", ",maybe,", 1)), 3,
     "timed_out", "'maybe' is not true or false"),
    (lambda rows: rows.__setitem__(1, rows[1].replace("P00,mi,,", "P00,mi,x,", 1)), 2,
     "order", "'x' is not an integer"),
    (lambda rows: rows.__setitem__(1, rows[1].replace(",240.0,", ",inf,", 1)), 2,
     "completion_time_s", "'inf' is not a (finite) number"),
    (lambda rows: rows.__setitem__(1, rows[1].replace("P00,mi,,", "P00,mi,0,", 1)), 2,
     "order", "0 is not a positive integer"),
    (lambda rows: rows.__setitem__(2, rows[2].rsplit(",", 1)[0]), 3, "bag", "missing"),
    (lambda rows: rows.__setitem__(1, rows[1] + ",extra"), 2, str(len(TRIAL_COLUMNS) + 1),
     "extra field"),
    (lambda rows: rows.__setitem__(0, rows[0].replace(",collisions", "")), 1, None,
     "lacks column 'collisions'"),
])
def test_malformed_trials_csv_names_line_and_column(tmp_path, edit, line, column, what):
    path = str(tmp_path / "trials.csv")
    write_trials_csv(paired_rows()[:2], path)
    with open(path) as stream:
        lines = stream.read().splitlines()
    edit(lines)
    with open(path, "w") as stream:
        stream.write("\n".join(lines) + "\n")
    with pytest.raises(ValueError) as error:
        read_trials_csv(path)
    message = str(error.value)
    assert message.startswith("%s: line %d" % (path, line)) and what in message
    if column is not None:
        assert "column %s" % (column if column.isdigit() else repr(column)) in message


def test_trial_row_rejects_a_bad_order():
    with pytest.raises(ValueError, match="order must be a positive integer"):
        trial_row({}, order=0)


def test_order_by_start_needs_distinct_wall_clock_stamps():
    wall = 1.7e9
    trials = [("a", "P1", "caa_mi", wall + 600), ("b", "P1", "mi", wall),
              ("c", "P1", "baseline", wall - 600),
              ("d", "P2", "mi", 5.5), ("e", "P2", "caa_mi", 5.6),  # sim time: unknown
              ("f", "P3", "mi", wall), ("g", "P3", "caa_mi", wall),  # equal: unknown
              ("h", "P4", "mi", None)]
    assert order_by_start(trials) == {"a": 2, "b": 1, "c": None, "d": None, "e": None,
                                      "f": None, "g": None, "h": None}


# --------------------------------------------------------------------------- markdown

def test_the_papers_intervals_beside_this_runs_means_with_their_roles():
    """The paper's 95% CI: mean +/- t(0.975, 7) SD / sqrt(8); MI and baseline rows are
    "fitted" for a population fitted to them, CAA-MI "predicted"; else all "compared"."""
    assert paper_interval(242.0, 21.8) == pytest.approx(
        (242.0 - 2.3646 * 21.8 / math.sqrt(8), 242.0 + 2.3646 * 21.8 / math.sqrt(8)),
        abs=1e-3)
    rows = paired_rows()  # MI 240-ish s, CAA-MI 248.8 s on average; no baseline
    fitted = summarize(rows, fitted_to=["mi", "baseline"])
    beside = {(r["metric"], r["condition"]): r for r in fitted["beside_paper"]}
    assert set(beside) == {(metric, c) for c in PAPER for metric in PAPER[c]}
    time_mi = beside["completion_time_s", "mi"]
    time_caa = beside["completion_time_s", "caa_mi"]
    assert (time_mi["role"], time_caa["role"]) == ("fitted", "predicted")
    assert beside["secondary_correct", "baseline"]["role"] == "fitted"
    mean = fitted["metrics"][0]["by_controller"]["caa_mi"]["mean"]
    assert time_caa["mean"] == mean
    assert time_caa["inside"] is bool(time_caa["low"] <= mean <= time_caa["high"])
    # 2 AI switches a trial in both: inside the paper's intervals; 80% accuracy in MI too.
    assert beside["ai_switches", "mi"]["inside"] is True
    assert beside["loa_switches", "caa_mi"]["inside"] is True  # 4.5 within [2.66, 8.34]
    assert beside["secondary_correct", "baseline"]["mean"] is None  # no baseline trials
    assert beside["secondary_correct", "baseline"]["inside"] is None
    # Outside: 8 correct answers a trial against the paper's MI 7.6 (3.1)? Inside; shift it.
    far = [dict(r, secondary_correct=20) if r["controller"] == "mi" else r for r in rows]
    assert {(r["metric"], r["condition"]): r["inside"]
            for r in summarize(far)["beside_paper"]}["secondary_correct", "mi"] is False
    text = summary_markdown(fitted)
    assert "## Beside the paper's 95% confidence intervals" in text
    assert "fitted to the paper's MI and baseline columns only" in text
    assert ("| Completion time (s) | CAA-MI | predicted | 243.5 [223.10, 263.90] | %.1f | yes |"
            % mean) in text
    assert all(r["role"] == "compared" for r in summarize(rows)["beside_paper"])
    assert "fitted to none of the paper's columns" in summary_markdown(summarize(rows))
    summary_json(fitted)  # strict JSON: no NaN from a missing condition


def table_rows(text):
    """A Markdown text's table rows by their first cell, the first row of each name (the
    paper's table comes before the tables that repeat its metrics' names)."""
    rows = {}
    for line in text.splitlines():
        if line.startswith("| "):
            rows.setdefault(line.split(" | ")[0], line)
    return rows


def test_markdown_table_beside_the_papers_figures():
    text = summary_markdown(summarize(paired_rows()))
    header = ("| metric | MI sim mean (SD) | CAA-MI sim mean (SD) | baseline sim | paper MI | "
              "paper CAA-MI | paper baseline | Wilcoxon p | Wilcoxon p, Holm | t-test p | "
              "t-test p, Holm |")
    assert header in text
    lines = table_rows(text)
    assert "242 (21.8) | 243.5 (24.4) | — |" in lines["| Completion time (s)"]
    assert "6.4 (3.8) | 5.5 (3.4) | — |" in lines["| LOA switches"]
    assert "2 (1.6) | 1.75 (1.5) | — |" in lines["| AI switches"]
    assert "7.6 (3.1) | 8.5 (3.5) | 8.6 (3.1) |" in lines["| Secondary task: correct answers"]
    assert "84.2% (15.6%) | 87.2% (18.9%) | 82.9% (14.2%) |" in \
        lines["| Secondary task: accuracy (%)"]
    # This data's column: mean (SD) of MI completion times, and the exact Wilcoxon p.
    mean, sd = np.mean(MI_TIMES), np.std(MI_TIMES, ddof=1)
    assert lines["| Completion time (s)"].startswith(
        "| Completion time (s) | %.1f (%.1f) |" % (mean, sd))
    assert "%.3f |" % stats.wilcoxon(CAA_TIMES, MI_TIMES).pvalue in lines["| Completion time (s)"]
    assert "AI switches: 6 pairs; Wilcoxon undefined: all differences are zero" in text
    assert "| MI human mean (SD) |" in summary_markdown(summarize(paired_rows()), "human")


# --------------------------------------------------------------------------- the report

def test_spread_between_participants_and_between_replicates_by_hand():
    # Two participants, MI twice each: means 11 and 20; within, 10/12 and 18/22.
    rows = [row("P1", "mi", completion_time_s=10.0), row("P1", "mi", completion_time_s=12.0),
            row("P2", "mi", completion_time_s=18.0), row("P2", "mi", completion_time_s=22.0),
            row("P1", "caa_mi", completion_time_s=15.0),
            row("P2", "caa_mi", completion_time_s=16.0)]
    between, within = spread(rows, "completion_time_s", 1.0, "mi")
    assert between == pytest.approx(np.std([11.0, 20.0], ddof=1))
    assert within == pytest.approx(math.sqrt((1 + 1 + 4 + 4) / 2))  # squares / (1 + 1)
    assert spread(rows, "completion_time_s", 1.0, "caa_mi") == (pytest.approx(0.5 ** 0.5),
                                                                None)
    summary = summarize(rows)
    mi = metric(summary, "completion_time_s")["by_controller"]["mi"]
    assert (mi["sd_participants"], mi["sd_replicates"]) == (pytest.approx(between),
                                                            pytest.approx(within))
    text = summary_markdown(summary)
    assert "## Between participants and between replicates" in text
    assert "| Completion time (s) | %.1f | %.1f | 0.7 | — |" % (between, within) in text
    assert "## Between participants" not in summary_markdown(summarize(paired_rows()))


def test_holm_steps_down_and_leaves_undefined_p_out_of_the_family():
    # By hand: m = 3 defined; 0.01 x 3, 0.03 x 2, then 0.04 x 1 raised to the 0.06 before it.
    assert holm([0.01, 0.04, 0.03, None]) == pytest.approx([0.03, 0.06, 0.06, None])
    assert holm([0.5, 0.9]) == [1.0, 1.0] and holm([]) == [] and holm([None]) == [None]


def test_one_primary_endpoint_raw_and_the_secondary_family_holm_adjusted():
    summary = summarize(paired_rows())
    assert summary["primary"] == PRIMARY_METRIC
    entries = {e["metric"]: e for e in summary["metrics"]}
    assert [m for m, e in entries.items() if e["role"] == "primary"] == [PRIMARY_METRIC]
    secondary = [e for e in summary["metrics"] if e["role"] == "secondary"]
    for test in ("wilcoxon", "ttest"):
        assert [e[test]["p_holm"] for e in secondary] == holm([e[test]["p"] for e in secondary])
        primary = entries[PRIMARY_METRIC][test]
        assert primary["p_holm"] == primary["p"]
    time = entries["completion_time_s"]["ttest"]
    assert time["p_holm"] > time["p"]  # several defined p in the family: adjusted upward
    text = summary_markdown(summary)
    assert "Primary endpoint: AI switches to teleop while unavailable." in text
    assert "| AI switches to teleop while unavailable (primary) |" in text


def test_a_starved_trial_is_excluded_with_its_reason():
    rows = paired_rows()
    rows[0] = dict(rows[0], starved=True)
    summary = summarize(rows)
    assert [(e["bag"], e["reason"].split(" (")[0]) for e in summary["excluded"]] == \
        [(rows[0]["bag"], "starved")]
    assert summary["n_trials"][rows[0]["controller"]] == \
        sum(r["controller"] == rows[0]["controller"] for r in rows) - 1
    assert "%s (participant %s, %s): starved (a node fell behind" % (
        rows[0]["bag"], rows[0]["participant"], rows[0]["controller"]) in \
        summary_markdown(summary)


def test_summary_breaks_the_ai_switches_down_by_direction_and_situation():
    rows = [row("P%d" % k, controller, ai_switches=3, ai_switches_to_teleop=k,
                ai_switches_to_autonomy=3 - k, ai_switches_in_noise=1,
                ai_switches_operator_away=0 if controller == "caa_mi" else 1,
                ai_switches_operator_driving=k % 2, ai_switches_hands_off=2 - k % 2)
            for k in range(3) for controller in ("mi", "caa_mi")]
    summary = summarize(rows)
    by = {e["metric"]: e["by_controller"] for e in summary["ai_switches_by"]}
    assert list(by) == list(AI_SWITCH_COLUMNS)
    assert by["ai_switches_to_teleop"]["mi"]["mean"] == pytest.approx(1.0)
    assert by["ai_switches_operator_away"]["caa_mi"]["mean"] == 0.0
    text = summary_markdown(summary)
    assert "## AI switches by direction and situation" in text
    lines = table_rows(text)
    assert lines["| AI switches, operator unavailable"] == \
        "| AI switches, operator unavailable | 1.00 (0.00) | 0.00 (0.00) |"
    assert lines["| AI switches, hands off"].startswith("| AI switches, hands off | 1.67 (0.58)")


def test_write_report_writes_the_rows_the_markdown_the_json_and_the_plots(tmp_path):
    rows = paired_rows()
    markdown = "# a report\n"
    record = dict(summarize(rows), failed=["x"])
    paths = write_report(str(tmp_path), rows, markdown, record)
    assert read_trials_csv(str(tmp_path / "trials.csv")) == [dict(r) for r in rows]
    assert (tmp_path / "summary.md").read_text() == markdown
    assert (tmp_path / "summary.json").read_text() == summary_json(record) + "\n"
    assert json.loads((tmp_path / "summary.json").read_text())["failed"] == ["x"]
    assert sorted(paths) == sorted(str(tmp_path / ("box_%s.png" % k)) for k in METRICS)
    assert all(os.path.getsize(p) > 1000 for p in paths)

    bare = tmp_path / "bare"
    bare.mkdir()
    assert write_report(str(bare), rows, markdown, record, plots=False) == []
    assert sorted(p.name for p in bare.iterdir()) == ["summary.json", "summary.md",
                                                      "trials.csv"]


def test_write_report_names_the_file_a_full_disk_stopped(tmp_path):
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full here")
    # /dev/full opens, then fails the write with ENOSPC and no file name, as a full disk does.
    (tmp_path / "summary.json").symlink_to("/dev/full")
    with pytest.raises(OSError) as error:
        write_report(str(tmp_path), paired_rows(), "# a report\n", {"n": 1})
    assert error.value.errno == errno.ENOSPC
    assert error.value.filename == str(tmp_path / "summary.json")
    assert (tmp_path / "summary.md").read_text() == "# a report\n"  # written before it


# --------------------------------------------------------------------------- sweeps

def test_sweep_difference_and_ci_by_hand(tmp_path):
    def trials(differences):
        rows = []
        for i, d in enumerate(differences):
            rows.append(row("P%d" % i, "mi", collisions=10))
            rows.append(row("P%d" % i, "caa_mi", collisions=10 + d))
        return rows

    results = {0.5: trials([1, 2, 3, 6]), 0.1: trials([4]),
               0.3: trials([2, 2]) + [row("X", "mi", collisions=1)]}
    sweep = sweep_summary(results, metrics=["collisions", "completion_time_s"])
    assert sweep["values"] == [0.1, 0.3, 0.5]
    points = sweep["metrics"][0]["points"]
    # n = 4: mean 3, SD sqrt(14/3), t(0.975, 3) = 3.182446305284263.
    half = 3.182446305284263 * math.sqrt(14 / 3) / 2
    assert points[2]["mean_difference"] == 3.0
    assert points[2]["ci_low"] == pytest.approx(3 - half)
    assert points[2]["ci_high"] == pytest.approx(3 + half)
    assert points[0]["undefined"] == "undefined: fewer than 2 pairs (1)"
    assert points[0]["mean_difference"] == 4.0 and points[0]["ci_low"] is None
    assert (points[1]["ci_low"], points[1]["ci_high"], points[1]["unpaired"]) == (2.0, 2.0, 1)
    table = sweep_markdown(sweep, varied="noise")
    assert "| metric | noise | pairs | CAA-MI − MI mean | 95% CI |" in table
    assert "| Collisions | 0.5 | 4 | 3.000 | [%.3f, %.3f] |" % (3 - half, 3 + half) in table
    assert "| Collisions | 0.1 | 1 | 4.000 | undefined: fewer than 2 pairs (1) |" in table
    json.dumps(sweep, allow_nan=False)
    png = tmp_path / "sweep.png"
    sweep_plot(sweep, str(png), varied="noise")
    assert png.stat().st_size > 5000
    with pytest.raises(ValueError, match="unknown metric 'speed'"):
        sweep_summary(results, metrics=["speed"])


def test_sweep_keeps_the_order_of_named_values():
    sweep = sweep_summary({"high": paired_rows(), "low": paired_rows()})
    assert sweep["values"] == ["high", "low"]


# --------------------------------------------------------------------------- plots

def test_box_plot_per_metric(tmp_path):
    tlx_path = tmp_path / "tlx.csv"
    tlx_path.write_text(TLX)
    rows = paired_rows() + [row("P00", "baseline", secondary_correct=9, secondary_answers=10,
                                secondary_accuracy=0.9)]
    paths = box_plots(rows, str(tmp_path), tlx=read_tlx_csv(str(tlx_path)))
    names = sorted(os.path.basename(p) for p in paths)
    assert names == sorted("box_%s.png" % k for k in list(METRICS) + list(TLX_METRICS))
    import matplotlib.image
    image = matplotlib.image.imread(str(tmp_path / "box_completion_time_s.png"))
    assert image.shape[:2] == (450, 600)
    colours = {tuple(p) for p in (image[::3, ::3, :3] * 255).astype(int).reshape(-1, 3)}
    assert len(colours) > 20


# --------------------------------------------------------------------------- analyze CLI

def msgs_or_skip():
    pytest.importorskip("rosbag")
    return pytest.importorskip("caa_mi_msgs.msg", reason="caa_mi_msgs is not built: run "
                               "scripts/setup.sh and source devel/setup.bash")


def write_bag(path, participant="P1", controller="mi", t0=1.0, duration=100.0,
              ai_switches=1, correct=2, cut=None):
    """A small trial bag as the recorder stores it: info, events, LOA switches, secondary
    answers (3, ``correct`` of them right), collisions; messages after trial time ``cut``
    are missing (with trial_end: an interrupted trial). t0: the trial's start stamp."""
    msgs = msgs_or_skip()
    import rosbag
    import rospy
    from std_msgs.msg import UInt32

    queue = []

    def write(topic, msg, t):
        if cut is None or t <= cut:
            if hasattr(msg, "header"):
                msg.header.stamp = rospy.Time.from_sec(t0 + t)
            queue.append((t, len(queue), topic, msg))

    write("trial/info", msgs.TrialInfo(participant=participant, controller=controller,
                                       seed=7, operator="simulated", world="arena.yaml",
                                       waypoint_radius=0.5, timeout=600.0), 0.0)
    write("trial/events", msgs.TrialEvent(name="trial_start"), 0.0)
    write("loa_state", msgs.LoaState(level=Level.TELEOP, previous_level=Level.TELEOP,
                                     initiator=Initiator.SYSTEM), 0.0)
    level = Level.TELEOP
    for k in range(ai_switches):
        new = Level.AUTONOMY if level == Level.TELEOP else Level.TELEOP
        write("loa_state", msgs.LoaState(level=new, previous_level=level,
                                         initiator=Initiator.AI), 10.0 + 10 * k)
        level = new
    for k in range(3):
        write("secondary_task/events", msgs.SecondaryTaskEvent(
            type=m.EventType.ANSWER, session="trial", correct=k < correct), 20.0 + k)
    write("collisions", UInt32(0), 0.0)
    write("trial/events", msgs.TrialEvent(name="trial_end", detail="completed"), duration)
    write("collisions", UInt32(0), duration)
    with rosbag.Bag(path, "w") as bag:
        for t, _, topic, msg in sorted(queue, key=lambda q: q[:2]):
            bag.write(topic, msg, rospy.Time.from_sec(t0 + t))


def run_cli(capsys, *argv):
    status = analyze_cli.main([str(x) for x in argv])
    out, err = capsys.readouterr()
    return status, out, err


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    """Two participants with both controllers (wall-clock stamps, CAA-MI first for P1), a
    third participant's interrupted trial, and a fourth with only sim-time stamps."""
    folder = tmp_path_factory.mktemp("bags")
    wall = 1.7e9
    spec = {"p1_mi": dict(participant="P1", controller="mi", t0=wall + 900, duration=120.0,
                          ai_switches=3),
            "p1_caa": dict(participant="P1", controller="caa_mi", t0=wall, duration=110.0,
                           ai_switches=1),
            "p2_mi": dict(participant="P2", controller="mi", t0=wall + 50, duration=130.0,
                          ai_switches=2, correct=1),
            "p2_caa": dict(participant="P2", controller="caa_mi", t0=wall + 2000,
                           duration=100.0, ai_switches=2, correct=3),
            "p3_caa_cut": dict(participant="P3", controller="caa_mi", t0=wall, cut=40.0),
            "p4_mi": dict(participant="P4", controller="mi", t0=2.0)}
    paths = {}
    for name, kwargs in spec.items():
        paths[name] = str(folder / (name + ".bag"))
        write_bag(paths[name], **kwargs)
    return paths


def test_analyze_writes_the_table_csv_json_and_plots(bags, tmp_path, capsys):
    out = tmp_path / "out"
    status, stdout, err = run_cli(capsys, *bags.values(), "--out", out)
    assert status == 0, err
    assert stdout.startswith("analyze: 6 trials (1 excluded: incomplete or starved)")
    assert err.count("\n") == 1 and "p3_caa_cut.bag: the trial was interrupted" in err
    rows = {os.path.basename(r["bag"]): r for r in read_trials_csv(str(out / "trials.csv"))}
    assert rows["p1_mi.bag"]["order"] == 2 and rows["p1_caa.bag"]["order"] == 1
    assert rows["p2_mi.bag"]["order"] == 1 and rows["p2_caa.bag"]["order"] == 2
    assert rows["p4_mi.bag"]["order"] is None  # sim time: no order
    assert rows["p1_mi.bag"]["completion_time_s"] == 120.0
    assert rows["p1_mi.bag"]["ai_switches"] == 3
    assert rows["p2_mi.bag"]["secondary_accuracy"] == pytest.approx(1 / 3)
    cut = rows["p3_caa_cut.bag"]
    # Analysed as far as it goes: to its last message, the third answer at 22 s.
    assert cut["complete"] is False and cut["completion_time_s"] == 22.0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["excluded"][0]["bag"] == bags["p3_caa_cut"]
    entry = metric(summary, "completion_time_s")
    # P3 is not unpaired: their only trial was interrupted, so left out.
    assert entry["n_pairs"] == 2 and entry["unpaired_participants"] == ["P4"]
    oracle = stats.ttest_rel([110.0, 100.0], [120.0, 130.0])
    assert entry["ttest"]["p"] == pytest.approx(oracle.pvalue)
    markdown = (out / "summary.md").read_text()
    assert "| paper MI |" in markdown and "243.5 (24.4)" in markdown
    assert "Trials excluded from every statistic (1):" in markdown
    assert "%s (participant P3, caa_mi): incomplete" % bags["p3_caa_cut"] in markdown
    for key in METRICS:
        assert (out / ("box_%s.png" % key)).stat().st_size > 1000


def test_analyze_info_overrides_and_tlx(bags, tmp_path, capsys):
    info = tmp_path / "info.csv"
    folder = os.path.dirname(bags["p4_mi"])
    info.write_text("bag,participant,controller,order\n"
                    "%s,P9,CAA-MI,2\n%s,P9,mi,\n%s,P9,mi,1\n"
                    % (bags["p4_mi"], os.path.relpath(bags["p2_mi"], str(tmp_path)),
                       os.path.join(folder, "absent.bag")))
    tlx = tmp_path / "tlx.csv"
    tlx.write_text(HEADER + "P9,mi,50,50,50,50,50,50\nP9,caa_mi,40,40,40,40,40,40\n")
    out = tmp_path / "out"
    status, _, err = run_cli(capsys, bags["p4_mi"], bags["p2_mi"], "--info", info, "--tlx", tlx,
                             "--out", out)
    assert status == 0, err
    assert "line 4 names %s" % os.path.join(folder, "absent.bag") in err
    rows = read_trials_csv(str(out / "trials.csv"))
    assert [(r["participant"], r["controller"], r["order"]) for r in rows] == [
        ("P9", "caa_mi", 2), ("P9", "mi", None)]  # P9's stamps: sim time and wall: no order
    summary = json.loads((out / "summary.json").read_text())
    assert summary["tlx"] and metric(summary, "tlx_raw")["by_controller"]["mi"]["mean"] == 50
    assert (out / "box_tlx_raw.png").exists() and (out / "box_tlx_frustration.png").exists()


def test_analyze_population_labels_the_papers_rows(bags, tmp_path, capsys):
    population = tmp_path / "population.yaml"
    population.write_text("drive_speed: [0.7, 1.0]\nprovenance:\n  fitted_to: [mi]\n")
    out = tmp_path / "out"
    status, _, err = run_cli(capsys, bags["p1_mi"], bags["p1_caa"], "--population",
                             population, "--out", out)
    assert status == 0, err
    roles = {(r["metric"], r["condition"]): r["role"]
             for r in json.loads((out / "summary.json").read_text())["beside_paper"]}
    assert roles["ai_switches", "mi"] == "fitted"
    assert roles["ai_switches", "caa_mi"] == roles["secondary_correct", "baseline"] == "predicted"
    population.write_text("provenance:\n  fitted_to: [mi, people]\n")
    status, _, err = run_cli(capsys, bags["p1_mi"], "--population", population, "--out", out)
    assert status == 2 and err.count("\n") == 1
    assert "fitted_to must list conditions of mi, caa_mi, baseline, not ['mi', 'people']" in err


def test_analyze_bad_inputs_are_one_line_and_exit_2(bags, tmp_path, capsys):
    bad = tmp_path / "bad.bag"
    bad.write_bytes(b"not a bag")
    out = tmp_path / "out"
    status, stdout, err = run_cli(capsys, bags["p1_mi"], bad, "--out", out)
    assert status == 2 and stdout == "" and err.count("\n") == 1
    assert err.startswith("analyze: error: %s: not a rosbag" % bad)
    assert not (out / "trials.csv").exists()

    status, stdout, err = run_cli(capsys, bags["p1_mi"], bad, "--skip-bad", "--out", out)
    assert status == 0 and err.startswith("analyze: warning: skipping: %s" % bad)
    assert len(read_trials_csv(str(out / "trials.csv"))) == 1

    status, _, err = run_cli(capsys, bad, "--skip-bad", "--out", out)
    assert status == 2 and err.endswith("analyze: error: no bag could be analysed\n")

    tlx = tmp_path / "tlx.csv"
    tlx.write_text(HEADER + "P1,mi,10,10,10,10,10,200\n")
    status, _, err = run_cli(capsys, bags["p1_mi"], "--tlx", tlx, "--out", out)
    assert status == 2 and err.count("\n") == 1
    assert "%s: line 2, column 'frustration': 200 is outside 0-100" % tlx in err

    info = tmp_path / "info.csv"
    info.write_text("bag,participant\nx.bag,P1\n")
    status, _, err = run_cli(capsys, bags["p1_mi"], "--info", info, "--out", out)
    assert status == 2 and "lacks column 'controller'" in err

    status, _, err = run_cli(capsys, bags["p1_mi"], bags["p1_mi"], "--out", out)
    assert status == 2 and "given twice" in err

    blocked = tmp_path / "file"
    blocked.write_text("")
    status, _, err = run_cli(capsys, bags["p1_mi"], "--out", blocked / "sub")
    assert status == 2 and "cannot write" in err and err.count("\n") == 1

    if os.path.exists("/dev/full"):
        full = tmp_path / "full"
        full.mkdir()
        (full / "summary.md").symlink_to("/dev/full")
        status, _, err = run_cli(capsys, bags["p1_mi"], "--out", full)
        assert status == 2 and err == "analyze: error: %s: cannot write: %s\n" % (
            full / "summary.md", os.strerror(errno.ENOSPC))

