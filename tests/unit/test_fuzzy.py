"""The rule bases: terms, rules, activation, defuzzification, and the compiled evaluator."""
import math
import os
import random
import re
import shutil
import subprocess

import fuzzylite as fl
import pytest

from caa_mi.fuzzy import (RuleBase, RuleBaseError, _membership_function, _readiness_checks,
                          config_dir, load_rule_base)


@pytest.fixture(scope="module")
def caa():
    return load_rule_base("caa_mi")


@pytest.fixture(scope="module")
def mi():
    return load_rule_base("mi")


#: The tolerance of pyfuzzylite's own Largest of Maximum: 8 compares exactly, 7 (the newest
#: for Python 3.8) within its lib.abs_tolerance (1e-5).
LIBRARY_TIE_TOLERANCE = fl.lib.abs_tolerance if hasattr(fl, "lib") else 0.0


def inputs(error, speed, loa, availability=None):
    values = {"error": error, "speed": speed, "current_loa": loa}
    if availability is not None:
        values["cognitive_availability"] = availability
    return values


# (variable, term, x, membership): every corner of every term, plus a midpoint of each slope.
CORNERS = [
    ("error", "small", 0.0, 1.0), ("error", "small", 0.035, 1.0), ("error", "small", 0.0475, 0.5),
    ("error", "small", 0.06, 0.0), ("error", "small", 0.07, 0.0),
    ("error", "medium", 0.045, 0.0), ("error", "medium", 0.05, 0.5), ("error", "medium", 0.055, 1.0),
    ("error", "medium", 0.065, 1.0), ("error", "medium", 0.0725, 0.5), ("error", "medium", 0.08, 0.0),
    ("error", "large", 0.065, 0.0), ("error", "large", 0.075, 0.5), ("error", "large", 0.085, 1.0),
    ("error", "large", 0.1, 1.0),
    ("speed", "reverse", -0.4, 1.0), ("speed", "reverse", -0.03, 1.0),
    ("speed", "reverse", -0.025, 0.5), ("speed", "reverse", -0.02, 0.0), ("speed", "reverse", 0.0, 0.0),
    ("speed", "zero", -0.03, 0.0), ("speed", "zero", -0.015, 0.5), ("speed", "zero", 0.0, 1.0),
    ("speed", "zero", 0.015, 0.5), ("speed", "zero", 0.03, 0.0),
    ("speed", "forward", 0.02, 0.0), ("speed", "forward", 0.025, 0.5), ("speed", "forward", 0.03, 1.0),
    ("speed", "forward", 0.4, 1.0),
    ("current_loa", "teleop", 0.89, 0.0), ("current_loa", "teleop", 0.9, 1.0),
    ("current_loa", "teleop", 1.0, 1.0), ("current_loa", "teleop", 1.1, 1.0),
    ("current_loa", "teleop", 1.11, 0.0), ("current_loa", "auto", 1.89, 0.0),
    ("current_loa", "auto", 1.9, 1.0), ("current_loa", "auto", 2.1, 1.0), ("current_loa", "auto", 2.11, 0.0),
    ("cognitive_availability", "available", 0.0, 1.0),
    ("cognitive_availability", "available", 18.0, 1.0),
    ("cognitive_availability", "available", 20.0, 0.5),
    ("cognitive_availability", "available", 22.0, 0.0),
    ("cognitive_availability", "unavailable", 18.0, 0.0),
    ("cognitive_availability", "unavailable", 20.0, 0.5),
    ("cognitive_availability", "unavailable", 22.0, 1.0),
    ("cognitive_availability", "unavailable", 50.0, 1.0),
]


@pytest.mark.parametrize("variable,term,x,expected", CORNERS)
def test_membership_corners(caa, variable, term, x, expected):
    library_term = caa.engine.input_variable(variable).term(term)
    assert float(library_term.membership(x)) == pytest.approx(expected, abs=1e-9)
    assert _membership_function(library_term)(x) == pytest.approx(expected, abs=1e-9)


def test_output_terms_and_engine_settings(caa, mi):
    for rb in (caa, mi):
        out = rb.engine.output_variable("change_LOA")
        assert (out.minimum, out.maximum) == (-1.0, 1.0)
        assert math.isnan(out.default_value)
        assert out.defuzzifier.resolution == 200
        assert [t.name for t in out.terms] == ["change", "no_change"]
        assert all(v.lock_range for v in rb.engine.input_variables)
    assert type(caa.engine.rule_blocks[0].activation).__name__ == "First"
    assert type(mi.engine.rule_blocks[0].activation).__name__ == "General"
    assert len(caa.rules) == 5 and list(mi.rules) == list(caa.rules[2:])
    assert caa.uses_availability and not mi.uses_availability


# (inputs, rule expected to fire, switch, output): each rule of caa_mi fires alone.
RULE_CASES = [
    (inputs(0.02, 0.3, 1, 40), 1, True, 0.995),    # away while teleoperating: change
    (inputs(0.1, 0.3, 2, 40), 2, False, -0.995),   # away while autonomous: no change
    (inputs(0.02, 0.3, 1, 5), 3, False, -0.995),   # small error
    (inputs(0.06, 0.3, 2, 5), 3, False, -0.995),   # medium error
    (inputs(0.1, 0.3, 1, 5), 4, True, 0.995),      # very large error, going forward
    (inputs(0.1, 0.0, 2, 5), 4, True, 0.995),      # very large error, standing still
    (inputs(0.1, -0.3, 1, 5), 5, False, -0.995),   # large error while reversing
]


@pytest.mark.parametrize("values,rule,switch,output", RULE_CASES)
def test_each_rule(caa, values, rule, switch, output):
    for result in (caa.evaluate(values), caa.evaluate_reference(values)):
        assert (result.rule, result.switch) == (rule, switch)
        assert result.output == pytest.approx(output, abs=1e-12)


def test_first_activation_fires_only_the_first_rule(caa, mi):
    # Rules 1 and 4 both have degree 1: only rule 1 fires.
    assert caa.evaluate(inputs(0.1, 0.3, 1, 40)).rule == 1
    # Medium (0.133) fires rule 3 before very large (0.4225) can fire rule 4 ...
    values = inputs(0.078, 0.1, 1, 5)
    first = caa.evaluate(values)
    assert (first.rule, first.switch) == (3, False)
    assert first.output == pytest.approx(-0.135, abs=1e-12)
    # ... while MI's General activation lets the stronger rule 4 (its 2nd rule) win.
    general = mi.evaluate(values)
    assert (general.rule, general.switch) == (2, True)
    assert general.output == pytest.approx(0.995, abs=1e-12)


@pytest.mark.parametrize("error,output", [(0.0475, -0.505), (0.075, -0.335), (0.0705, -0.635)])
def test_largest_of_maximum_on_200_midpoints(caa, error, output):
    # No change clipped at degree d: the largest midpoint -1 + (i + 0.5) / 100 at or below -d.
    result = caa.evaluate(inputs(error, 0.1, 1, 5))
    assert result.rule == 3
    assert result.output == pytest.approx(output, abs=1e-12)


def test_inputs_are_locked_to_their_range(caa):
    # The original let a yaw above 50 degrees count as "not unavailable".
    assert caa.evaluate(inputs(0.02, 0.3, 1, 75)).rule == 1
    assert caa.evaluate(inputs(0.5, 0.3, 2, 5)).rule == 4      # error above 0.1 reads as 0.1
    assert caa.evaluate(inputs(0.1, -2.0, 1, 5)).rule == 5     # reversing faster than 0.4


def test_no_rule_fires_gives_nan():
    # MI with only its first rule (small or medium error) weighted: a large error fires none.
    rb = load_rule_base("mi")
    for rule in rb.engine.rule_blocks[0].rules[1:]:
        rule.weight = 0.0
    rb = RuleBase(rb.engine)
    for result in (rb.evaluate(inputs(0.1, 0.3, 1)), rb.evaluate_reference(inputs(0.1, 0.3, 1))):
        assert math.isnan(result.output) and result.rule == 0 and not result.switch


def held_out_inputs(seed=7, count=3000):
    """Inputs across every term's edges, the crossovers and beyond the ranges."""
    rng = random.Random(seed)
    specials = [-0.03, -0.025, -0.02, 0.0, 0.02, 0.03]
    return [inputs(rng.choice([rng.uniform(-0.01, 0.11), rng.choice([0.045, 0.06, 0.065, 0.08])]),
                   rng.choice([rng.uniform(-0.45, 0.45), rng.choice(specials)]),
                   rng.choice([0, 1, 2, 0.9, 1.1, 1.9, 2.1, rng.uniform(0, 3)]),
                   rng.choice([rng.uniform(-5, 60), 18.0, 20.0, 22.0]))
            for _ in range(count)]


needs_fuzzylite6 = pytest.mark.skipif(
    shutil.which("fuzzylite") is None,
    reason="Debian's fuzzylite (6.0) command is not installed: scripts/setup.sh installs it")


def fuzzylite6_outputs(tmp_path, name, rows):
    """fuzzylite 6.0's outputs of rule base ``name`` on ``rows`` (lists of input values),
    with the inputs as it read them."""
    rb = load_rule_base(name)
    columns = len(rb.input_names)
    data = tmp_path / ("%s.fld" % name)
    data.write_text("".join(" ".join("%.9f" % v for v in row[:columns]) + "\n" for row in rows))
    out = tmp_path / ("%s.out.fld" % name)
    subprocess.run(["fuzzylite", "-i", os.path.join(config_dir(), name + ".fll"), "-of", "fld",
                    "-d", str(data), "-o", str(out), "-decimals", "9", "-dheader", "false",
                    "-dinputs", "true"], check=True, capture_output=True)
    results = [line.split() for line in out.read_text().split("\n") if line.strip()]
    assert len(results) == len(rows)
    return [(dict(zip(rb.input_names, [float(v) for v in r[:columns]])), float(r[columns]))
            for r in results]


@pytest.mark.parametrize("name", ["caa_mi", "mi"])
def test_compiled_with_the_library_tolerance_equals_pyfuzzylite(name):
    """With pyfuzzylite's own tie tolerance in Largest of Maximum (none in 8) the compiled
    evaluator equals it bit for bit on every input."""
    rb = RuleBase(load_rule_base(name).engine, tie_tolerance=LIBRARY_TIE_TOLERANCE)
    assert rb.compiled
    for values in held_out_inputs():
        fast, slow = rb.evaluate(values), rb.evaluate_reference(values)
        assert (fast.rule, fast.switch) == (slow.rule, slow.switch), values
        assert fast.output == slow.output or (math.isnan(fast.output) and math.isnan(slow.output))


@needs_fuzzylite6
@pytest.mark.parametrize("name", ["caa_mi", "mi"])
def test_ties_are_broken_as_fuzzylite_6_breaks_them(tmp_path, name):
    """Where fuzzylite 6's tolerance (1e-6) changes Largest of Maximum, the default
    evaluator follows fuzzylite 6, the original's engine, not pyfuzzylite."""
    fl6 = load_rule_base(name)
    exact = RuleBase(load_rule_base(name).engine, tie_tolerance=0.0)
    ties = [v for v in held_out_inputs() if not (
        fl6.evaluate(v).output == exact.evaluate(v).output
        or math.isnan(fl6.evaluate(v).output) and math.isnan(exact.evaluate(v).output))]
    if name == "mi":
        assert ties, "the held-out inputs hold a tie case (MI gave -0.765 vs -0.755)"
    rows = [[v[c] for c in fl6.input_names] for v in ties]
    for values, expected in fuzzylite6_outputs(tmp_path, name, rows) if rows else []:
        assert fl6.evaluate(values).output == pytest.approx(expected, abs=1e-6), values
        # The decision follows too: some ties flip it (MI at current_loa 0.9, error 0.1046,
        # speed -0.025: fuzzylite 6 switches at 0.995, pyfuzzylite stays at -0.505).
        assert fl6.evaluate(values).switch == (expected > 0.0)


@needs_fuzzylite6
@pytest.mark.parametrize("name", ["caa_mi", "mi"])
def test_agrees_with_fuzzylite_6(tmp_path, name):
    """fuzzylite 6.0, the original controller's engine, is the oracle of the FLL files."""
    rb = load_rule_base(name)
    rng = random.Random(3)
    rows = [[rng.uniform(0, 0.1), rng.uniform(-0.4, 0.4), rng.choice([1, 2]), rng.uniform(0, 50)]
            for _ in range(400)] + [[v[c] for c in ("error", "speed", "current_loa",
                                                    "cognitive_availability")]
                                    for v in held_out_inputs(count=600)
                                    if all(math.isfinite(x) for x in v.values())]
    for values, expected in fuzzylite6_outputs(tmp_path, name, rows):
        got = rb.evaluate(values).output
        if math.isnan(expected):
            assert math.isnan(got)
        else:
            assert got == pytest.approx(expected, abs=1e-6), values


def test_unknown_rule_base_and_bad_files(tmp_path):
    with pytest.raises(RuleBaseError, match="unknown rule base 'nope'"):
        load_rule_base("nope")
    bad = tmp_path / "bad.fll"
    bad.write_text("Engine: x\nInputVariable: a\n  range: 0 1\n  term: t Nonsense 1 2\n")
    with pytest.raises(RuleBaseError, match="cannot parse rule base"):
        load_rule_base(str(bad))
    with pytest.raises(RuleBaseError, match="expected a finite number"):
        load_rule_base("mi").evaluate(inputs(math.nan, 0.0, 1))
    with pytest.raises(RuleBaseError, match="expected a finite number"):
        load_rule_base("mi").evaluate(inputs(0.05, math.inf, 1))
    with pytest.raises(RuleBaseError, match="needs the inputs"):
        load_rule_base("caa_mi").evaluate({"error": 0.0})


def test_lab_rule_base_file(tmp_path):
    """A lab's own FLL file loads by path; a term the compiled path lacks falls back."""
    text = open(os.path.join(config_dir(), "mi.fll")).read().replace(
        "term: reverse Trapezoid -0.400 -0.400 -0.030 -0.020", "term: reverse Ramp -0.020 -0.030")
    path = tmp_path / "lab.fll"
    path.write_text(text)
    rb = load_rule_base(str(path))
    assert not rb.compiled
    assert rb.evaluate(inputs(0.1, 0.3, 1)).switch


# (text of mi.fll, its replacement, what pyfuzzylite 8's is_ready says): rule bases that
# parse; those with problems cannot run.
READINESS = [
    ("  defuzzifier: LargestOfMaximum 200\n", "",
     ["Output variable 'change_LOA' does not have any defuzzifier"]),
    ("  aggregation: Maximum\n", "  aggregation: none\n",
     ["Output variable 'change_LOA' does not have any aggregation operator"]),
    ("  conjunction: Minimum\n  disjunction: Maximum\n",
     "  conjunction: none\n  disjunction: none\n",
     ["Rule block 'mi' does not have any conjunction operator and is needed by 2 rules",
      "Rule block 'mi' does not have any disjunction operator and is needed by 1 rule"]),
    ("  implication: Minimum\n", "  implication: none\n",
     ["Rule block 'mi' does not have any implication operator and is needed by 3 rules"]),
    # pyfuzzylite 8 asks for a disjunction only when the conjunction is missing too.
    ("  disjunction: Maximum\n", "  disjunction: none\n", []),
]


@pytest.mark.parametrize("old,new,problems", READINESS)
def test_a_rule_base_that_cannot_run_is_refused(tmp_path, old, new, problems):
    """As pyfuzzylite 8's is_ready says; pyfuzzylite 7 has none, and _readiness_checks
    says the same in its place."""
    text = open(os.path.join(config_dir(), "mi.fll")).read()
    assert old in text
    path = tmp_path / "lab.fll"
    path.write_text(text.replace(old, new))
    if problems:
        with pytest.raises(RuleBaseError, match=re.escape("is not ready: " + "; ".join(problems))):
            load_rule_base(str(path))
    else:
        load_rule_base(str(path))
    assert _readiness_checks(fl.FllImporter().from_string(path.read_text())) == problems


def test_a_rule_block_without_rules_is_refused(tmp_path):
    text = open(os.path.join(config_dir(), "mi.fll")).read()
    path = tmp_path / "lab.fll"
    path.write_text(text[:text.index("  rule:")])
    with pytest.raises(RuleBaseError, match="Rule block 'mi' does not have any rules"):
        load_rule_base(str(path))
    assert _readiness_checks(fl.FllImporter().from_string(path.read_text())) == [
        "Rule block 'mi' does not have any rules"]
