"""The population's fit (caa_mi_sim.calibration) and calibrate_population, on a synthetic
simulator whose answer is known."""
import json
import math
import os

import pytest
import yaml

from caa_mi_experiment.analysis.stats import PAPER
from caa_mi_sim import calibrate_population as cp
from caa_mi_sim import calibration as cal
from caa_mi_sim import trial_task as tt
from caa_mi_sim.operator_profile import (draw_profile, load_population, parse_population,
                                         population_path, population_provenance)

BASE = population_path("uncalibrated")


def base_data():
    with open(BASE, encoding="utf-8") as stream:
        return yaml.safe_load(stream)


# --------------------------------------------------------------------------- the pieces

def test_the_papers_values_and_standard_errors():
    assert cal.paper_value(("mi", "completion_time_s", "mean")) == pytest.approx(
        (242.0, 21.8 / math.sqrt(8)))
    assert cal.paper_value(("mi", "completion_time_s", "sd")) == pytest.approx(
        (21.8, 21.8 / math.sqrt(14)))
    assert cal.paper_value(("baseline", "secondary_correct", "mean")) == pytest.approx(
        (8.6, 3.1 / math.sqrt(8)))


def test_the_fit_never_looks_at_the_caa_mi_column():
    assert {condition for condition, _, _ in cal.TARGETS} == {"mi", "baseline"}
    assert len(cal.FREE) <= 8


def summary_with(values):
    """A summarize()-shaped summary holding ``values``: {(condition, metric, stat): v}."""
    metrics = {}
    for (condition, metric, statistic), value in values.items():
        entry = metrics.setdefault(metric, {"metric": metric, "by_controller": {}})
        entry["by_controller"].setdefault(condition, {})[statistic] = value
    return {"metrics": list(metrics.values())}


def test_the_objective_is_the_sum_of_squared_standard_errors_off():
    exact = {t: cal.paper_value(t)[0] for t in cal.TARGETS}
    assert cal.objective(summary_with(exact))[0] == 0.0
    one_off = dict(exact)
    target = ("mi", "loa_switches", "mean")
    one_off[target] += 2 * cal.paper_value(target)[1]  # two standard errors high
    value, terms = cal.objective(summary_with(one_off))
    assert value == pytest.approx(4.0) and terms["mi loa_switches mean"] == pytest.approx(2.0)
    missing = dict(exact)
    missing[("baseline", "secondary_correct", "mean")] = None
    value, terms = cal.objective(summary_with(missing))
    assert value == cal.NO_VALUE_PENALTY and terms["baseline secondary_correct mean"] is None


def test_a_moved_population_keeps_each_ranges_width_within_the_parameters_limits():
    data = base_data()
    ranges = parse_population(data)
    values = [0.6, 0.5, 0.99, 3.0, 2.5, 0.99]  # takeover and accuracy pushed to their top
    moved = parse_population(cal.moved_population(data, values))
    for name, centre in zip(cal.FREE, values):
        low, high = moved[name]
        _, _, lowest, highest = cal.FREE[name]
        width = ranges[name][1] - ranges[name][0]
        assert lowest <= low <= high <= highest
        if centre - width / 2 >= lowest and centre + width / 2 <= highest:
            assert (low, high) == pytest.approx((centre - width / 2, centre + width / 2),
                                                abs=1e-4)
    assert moved["accuracy"][1] == 1.0 and moved["takeover_probability"][1] == 1.0
    untouched = set(ranges) - set(cal.FREE)
    assert all(moved[n] == ranges[n] for n in untouched)


def test_the_log_reads_back_what_it_wrote_and_names_a_bad_line(tmp_path):
    path = str(tmp_path / "evaluations.jsonl")
    log = cal.EvaluationLog(path)
    entry = {"centres": dict(zip(cal.FREE, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6])), "objective": 3.0}
    log.add(entry)
    log.add(dict(entry, centres=dict(zip(cal.FREE, [0.2] * 6)), objective=1.0))
    again = cal.EvaluationLog(path)
    assert again.get([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])["objective"] == 3.0
    assert again.get([0.1000000001, 0.2, 0.3, 0.4, 0.5, 0.6]) is not None  # rounded key
    assert again.best()["objective"] == 1.0
    with open(path, "a") as stream:
        stream.write("{not json\n")
    with pytest.raises(ValueError, match="line 3 is not an evaluation"):
        cal.EvaluationLog(path)


def test_the_search_finds_a_known_minimum_and_repeats_with_its_seed():
    target = [0.8, 0.3, 0.6, 5.0, 3.0, 0.9]
    scale = [high - low for low, high in cal.bounds()]
    batches = []

    def evaluate(candidates):
        batches.append(len(candidates))
        return [sum(((c - t) / s) ** 2 for c, t, s in zip(x, target, scale))
                for x in candidates]

    x0 = list(cal.centres(parse_population(base_data())).values())
    result = cal.search(evaluate, x0, seed=3, generations=60, popsize=4)
    assert result.fun < 1e-3
    assert result.x == pytest.approx(target, rel=0.05)
    # A generation at a time: DE hands over its whole population (popsize x parameters).
    assert batches[0] == 4 * len(cal.FREE)
    again = cal.search(evaluate, x0, seed=3, generations=60, popsize=4)
    assert list(again.x) == list(result.x)


# --------------------------------------------------------------------------- the command

#: The synthetic participant: metrics as known functions of the drawn profile.
def synthetic_metrics(profile, controller):
    if controller == "caa_mi":
        raise AssertionError("the fit ran a CAA-MI session")
    answers = 60.0 / (profile.answer_base_time + 1.5)
    correct = answers * profile.accuracy * (0.95 if controller == "mi" else 1.0)
    metrics = {"secondary_answers": round(answers), "secondary_correct": round(correct, 3),
               "secondary_accuracy": correct / answers}
    if controller == "mi":
        metrics.update(completion_time_s=120.0 + 150.0 * (1.0 - profile.drive_speed)
                       + 6 * profile.count_time,
                       loa_switches=12.0 * profile.autonomy_preference,
                       ai_switches=4.0 * profile.takeover_probability)
    return metrics


def synthetic_task(spec):
    """A session of the synthetic simulator, its participant drawn from --population."""
    args = spec["args"]

    def value(option):
        return args[args.index(option) + 1] if option in args else None
    controller = "baseline" if "--baseline" in args else value("--controller")
    profile = draw_profile(load_population(value("--population")), int(value("--participant")))
    metrics = {"participant": value("--participant"), "controller": controller,
               "seed": int(value("--seed")), "operator": "simulated", "outcome": "completed",
               "complete": True, "timed_out": False}
    metrics.update(synthetic_metrics(profile, controller))
    return tt.task_result("completed", metrics=metrics, wall_s=0.01,
                          files={"metrics.json": json.dumps(metrics).encode()})


@pytest.mark.slow  # a Dask local cluster of two worker processes
def test_calibrate_population_fits_writes_its_provenance_and_resumes(tmp_path, capsys):
    out = tmp_path / "fitted.yaml"
    argv = ["--out", str(out), "--participants", "3", "--generations", "4", "--popsize", "1",
            "--jobs", "2", "--search-seed", "5"]
    assert cp.main(argv, task=synthetic_task) == 0, capsys.readouterr().err
    printed = capsys.readouterr().out
    assert "generation 1: best objective" in printed
    fitted = load_population(str(out))  # a valid population file
    provenance = population_provenance(str(out))
    assert provenance["fitted_to"] == ["mi", "baseline"]
    assert provenance["participants_per_evaluation"] == 3
    assert provenance["seeds"]["search_seed"] == 5
    assert provenance["engine"] == "lockstep"
    assert provenance["commit"] and provenance["base_population"] == "uncalibrated"
    assert set(provenance["data"]["targets"]) == {cal.target_name(t) for t in cal.TARGETS}
    assert provenance["data"]["targets"]["mi ai_switches mean"]["value"] == \
        PAPER["mi"]["ai_switches"][0]
    # The fit improved on the base population (the search's first candidate).
    log = cal.EvaluationLog(str(tmp_path / "fitted.work" / "evaluations.jsonl"))
    first = next(iter(log.entries.values()))
    assert provenance["objective_value"] <= first["objective"]
    assert len(log.entries) > 6
    # Every candidate's sessions: baselines and MI trials, never CAA-MI (synthetic_task
    # would have failed them).
    sessions = {os.path.basename(p) for p, _, files in os.walk(tmp_path / "fitted.work")
                if "metrics.json" in files}
    assert sessions == {"p01_baseline", "p02_baseline", "p03_baseline", "p01_mi", "p02_mi",
                        "p03_mi"}
    # The same command again replays the log: nothing simulated, the same population.
    text = out.read_text()
    assert cp.main(argv, task=synthetic_task) == 0
    again = capsys.readouterr().out
    assert "%d evaluations logged already" % len(log.entries) in again
    assert "0 simulated in this run" in again
    assert fitted == load_population(str(out))
    assert [line for line in out.read_text().splitlines() if "written" not in line] == \
        [line for line in text.splitlines() if "written" not in line]


@pytest.mark.parametrize("argv, expected", [
    (["--out", "x.txt"], "--out must name a .yaml file"),
    (["--out", "x.yaml", "--participants", "0"], "--participants must be >= 1"),
    (["--out", "x.yaml", "--popsize", "0"], "--popsize must be >= 1"),
])
def test_calibrate_population_rejects_bad_arguments(capsys, argv, expected):
    with pytest.raises(SystemExit) as exit_:
        cp.parse_args(argv)
    assert exit_.value.code == 2 and expected in capsys.readouterr().err


def test_calibrate_population_names_a_bad_base_population(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("drive_speed: [1.0, 0.5]\n")
    assert cp.main(["--out", str(tmp_path / "f.yaml"), "--base", str(bad)],
                   task=synthetic_task) == 2
    err = capsys.readouterr().err
    assert err.startswith("calibrate_population: error: %s" % bad) and err.count("\n") == 1
