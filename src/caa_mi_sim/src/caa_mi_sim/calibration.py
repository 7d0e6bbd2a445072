"""Fitting the simulated operators' population to the paper's MI column and baseline.

A population (config/operator_population.yaml) draws each participant's parameters
uniformly from ranges. The fit moves the centres of the :data:`FREE` ranges, each keeping
its width (clipped to what the parameter allows), to minimise :func:`objective` over
:data:`TARGETS`: the paper's MI column and baseline only. The CAA-MI column is the
out-of-sample test: no CAA-MI session is ever run by the fit, so nothing can be tuned to it.

Every candidate is judged on the same simulated participants with the same seeds (common
random numbers: a difference between two candidates is theirs, not the noise's). The
search is scipy's differential evolution, seeded; each generation's candidates are run
together on the Dask engine. Each candidate's result is kept (:class:`EvaluationLog`), so
a rerun of the same command replays the finished evaluations from the log instead of
simulating them again and goes on where it stopped.
"""
import hashlib
import json
import math
import os
from collections import OrderedDict

import yaml

from caa_mi_experiment.analysis.stats import PAPER, PAPER_PARTICIPANTS
from caa_mi_experiment.trial import BASELINE, MI
from caa_mi_sim.operator_profile import PROVENANCE, parse_population

#: The fitted parameters: name -> (lowest centre, highest centre, lowest value, highest
#: value). Each moves its range's centre within the first pair; the range keeps its width
#: from the base population, clipped to the second pair.
FREE = OrderedDict([
    ("drive_speed", (0.35, 1.0, 0.05, 1.0)),          # fraction of full stick
    ("autonomy_preference", (0.05, 0.95, 0.0, 1.0)),  # probability a leg is in autonomy
    ("takeover_probability", (0.05, 0.95, 0.0, 1.0)),
    ("count_time", (1.0, 10.0, 0.5, 20.0)),           # s at each waypoint
    ("answer_base_time", (1.0, 7.0, 0.3, 12.0)),      # s, median response at 0 deg
    ("accuracy", (0.6, 1.0, 0.5, 1.0)),               # probability right at 0 deg
])

#: What the fit matches: (condition, metric, statistic) of the paper's table. The
#: completion time's SD too: the spread of the population, not only its centre.
TARGETS = (
    (MI, "completion_time_s", "mean"),
    (MI, "completion_time_s", "sd"),
    (MI, "loa_switches", "mean"),
    (MI, "ai_switches", "mean"),
    (MI, "secondary_correct", "mean"),
    (MI, "secondary_accuracy", "mean"),
    (BASELINE, "secondary_correct", "mean"),
)

#: The objective of a candidate whose sessions gave no value for some target (a trial that
#: failed, none complete): worse than any real fit.
NO_VALUE_PENALTY = 1e6

OBJECTIVE_TEXT = (
    "sum over the targets of ((simulated - paper) / the paper's standard error)^2: the "
    "standard error of a mean is SD / sqrt(%d), of an SD it is SD / sqrt(2 (%d - 1)); "
    "a value near the number of targets is a fit as close as the paper's own sampling "
    "error" % (PAPER_PARTICIPANTS, PAPER_PARTICIPANTS))


def target_name(target):
    """"mi completion_time_s mean": a target as the log and the provenance name it."""
    return " ".join(target)


def paper_value(target):
    """(value, standard error) of a target in the paper (8 participants)."""
    condition, metric, statistic = target
    mean, sd = PAPER[condition][metric]
    if statistic == "mean":
        return mean, sd / math.sqrt(PAPER_PARTICIPANTS)
    return sd, sd / math.sqrt(2.0 * (PAPER_PARTICIPANTS - 1))


def simulated_value(summary, target):
    """A target's value in a :func:`caa_mi_experiment.analysis.stats.summarize`, or None."""
    condition, metric, statistic = target
    entry = next(e for e in summary["metrics"] if e["metric"] == metric)
    return entry["by_controller"].get(condition, {}).get(statistic)


def objective(summary):
    """(value, {target name: z}) of a candidate's summary (see :data:`OBJECTIVE_TEXT`); a
    target with no simulated value makes the value :data:`NO_VALUE_PENALTY`."""
    terms, missing = OrderedDict(), False
    for target in TARGETS:
        simulated = simulated_value(summary, target)
        paper, error = paper_value(target)
        if simulated is None:
            terms[target_name(target)] = None
            missing = True
        else:
            terms[target_name(target)] = (simulated - paper) / error
    if missing:
        return NO_VALUE_PENALTY, terms
    return sum(z * z for z in terms.values()), terms


def centres(ranges):
    """The centres of the :data:`FREE` ranges of a population (parse_population's)."""
    return OrderedDict((name, 0.5 * (ranges[name][0] + ranges[name][1])) for name in FREE)


def bounds():
    """The search's box: (lowest, highest) centre of each :data:`FREE` parameter."""
    return [(low, high) for low, high, _, _ in FREE.values()]


def moved_population(data, values):
    """The population mapping ``data`` (a file's, parse_population-valid) with the ranges
    of :data:`FREE` centred on ``values`` (in FREE's order), their widths kept and
    clipped. Other entries and any provenance are left as they are."""
    ranges = parse_population(data)
    moved = OrderedDict(data)
    for (name, (_, _, lowest, highest)), centre in zip(FREE.items(), values):
        half = 0.5 * (ranges[name][1] - ranges[name][0])
        low = min(max(lowest, centre - half), highest)
        high = max(min(highest, centre + half), lowest)
        moved[name] = [round(float(low), 4), round(float(high), 4)]  # numpy's: plain
    parse_population(moved)
    return moved


def candidate_key(values):
    """A candidate's identity: its centres rounded to 6 decimals (as the log keeps them)."""
    return tuple(round(float(v), 6) for v in values)


def candidate_name(values):
    """A short, stable directory name for a candidate: e_ and 12 hex digits of its key."""
    digest = hashlib.sha256(json.dumps(candidate_key(values)).encode()).hexdigest()
    return "e_" + digest[:12]


class EvaluationLog:
    """The finished evaluations, one JSON line each, in a file that only grows: a rerun
    of the same fit reads them back instead of simulating those candidates again."""

    def __init__(self, path):
        self.path = path
        self.entries = OrderedDict()
        if os.path.exists(path):
            with open(path, encoding="utf-8") as stream:
                for number, line in enumerate(stream, start=1):
                    if not line.strip():
                        continue
                    try:
                        entry = json.loads(line)
                        key = candidate_key(entry["centres"].values())
                    except (ValueError, KeyError, AttributeError, TypeError):
                        raise ValueError("%s: line %d is not an evaluation: delete the file "
                                         "to start the fit again" % (path, number)) from None
                    self.entries[key] = entry

    def get(self, values):
        """The logged evaluation of a candidate, or None."""
        return self.entries.get(candidate_key(values))

    def add(self, entry):
        """Log an evaluation (a dict with "centres", "objective", "terms", ...)."""
        self.entries[candidate_key(entry["centres"].values())] = entry
        with open(self.path, "a", encoding="utf-8") as stream:
            stream.write(json.dumps(entry) + "\n")

    def best(self):
        """The evaluation with the lowest objective, or None."""
        return min(self.entries.values(), key=lambda e: e["objective"], default=None)


def search(evaluate, x0, seed, generations, popsize, on_generation=None):
    """Minimise ``evaluate`` over :func:`bounds` by scipy's differential evolution.

    evaluate: a list of candidates (each a list of centres) -> their objectives, all of a
    generation at once (run in parallel by the caller); x0: the start (the base
    population's centres, clipped into the box); seed: the search's; generations: DE's
    maxiter; popsize: DE's (candidates a generation = popsize x the free parameters).
    on_generation(best centres, convergence) after each. Returns scipy's OptimizeResult.
    """
    from scipy.optimize import differential_evolution
    box = bounds()
    x0 = [min(max(v, low), high) for v, (low, high) in zip(x0, box)]

    def batch_map(_function, candidates):
        # DE's "workers": it hands over a whole generation; evaluate runs it in parallel.
        return evaluate([list(c) for c in candidates])

    def callback(xk, convergence=0.0):
        if on_generation is not None:
            on_generation(list(xk), convergence)

    return differential_evolution(
        _unused_objective, box, maxiter=generations, popsize=popsize, seed=seed, x0=x0,
        init="latinhypercube", polish=False, updating="deferred", workers=batch_map,
        tol=0.0, callback=callback)


def _unused_objective(_x):
    # DE calls the objective only through its workers map (batch_map), which ignores it.
    raise AssertionError("the fit's objective is evaluated a generation at a time")


def fitted_population(data, values, provenance):
    """The population file's text: ``data`` moved to ``values``, with its provenance."""
    moved = moved_population(data, values)
    lines = ["# A population of simulated operators fitted by calibrate_population: the ranges",
             "# of %s" % ", ".join(FREE),
             "# were moved to fit the paper's MI column and baseline (provenance, at the end).",
             "# Each participant's parameters are drawn uniformly from [low, high]."]
    # One range a line, as the package's population file; JSON's numbers are YAML's.
    lines += ["%s: %s" % (name, json.dumps(value)) for name, value in moved.items()
              if name != PROVENANCE]
    return "\n".join(lines) + "\n" + yaml.safe_dump({PROVENANCE: _plain(provenance)},
                                                    sort_keys=False, width=90)


def _plain(value):
    # OrderedDicts and tuples as the plain YAML mappings and lists safe_dump writes.
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value
