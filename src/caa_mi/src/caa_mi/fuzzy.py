"""The fuzzy rule bases of the MI and CAA-MI controllers.

A rule base is an FLL file (the FuzzyLite Language, as the original C++ controller on
fuzzylite 6 used) loaded with pyfuzzylite. Two ship under ``config/``: ``caa_mi`` (rules 1-5,
First activation) and ``mi`` (rules 3-5, General activation); a lab may pass its own file.

pyfuzzylite evaluates one sample in about 0.3-0.8 ms, too slow to replay a one-hour trial
(18,000 ticks) in under 2 s, so each engine is also compiled into plain Python closures
(:class:`RuleBase.evaluate`). The compiled path supports the terms, hedges and operators
that Mamdani rule bases like these use; anything else falls back to pyfuzzylite, which stays
the reference (:meth:`RuleBase.evaluate_reference`) that the tests compare against.
"""
import inspect
import math
import os
from dataclasses import dataclass

import fuzzylite as fl
import numpy as np

from caa_mi.message_constants import message_constants
from caa_mi.paths import package_path

#: The rule bases that ship with the package, named as the controllers they are
#: (caa_mi_msgs/TrialInfo's CONTROLLER_*): CAA-MI, and MI, its fallback without availability.
CAA_MI_RULE_BASE = message_constants("TrialInfo")["CONTROLLER_CAA_MI"]
MI_RULE_BASE = message_constants("TrialInfo")["CONTROLLER_MI"]
BUILTIN_RULE_BASES = (CAA_MI_RULE_BASE, MI_RULE_BASE)

#: Name of the operator's cognitive-availability input; a rule base without it ignores
#: availability (the MI controller).
AVAILABILITY_INPUT = "cognitive_availability"
#: fuzzylite 6's default tolerance of its comparisons (fuzzylite::macheps): the compiled
#: evaluator breaks Largest of Maximum ties with it, as the original controller did.
FUZZYLITE6_MACHEPS = 1e-6


class RuleBaseError(ValueError):
    """A rule base cannot be found, parsed or evaluated."""


@dataclass(frozen=True)
class FuzzyResult:
    """The outcome of one evaluation.

    output: the defuzzified change_LOA value, NaN when no rule fired.
    rule: 1-based index of the fired rule (for General activation the strongest one,
        the first on ties); 0 when none fired.
    switch: True when output > 0 (the controller then toggles the LOA).
    """

    output: float
    rule: int
    switch: bool


def config_dir():
    """Return the package's ``config/`` directory (source, devel or install space)."""
    try:
        return os.path.dirname(package_path("caa_mi", "config/caa_mi.fll", __file__))
    except FileNotFoundError as error:
        raise RuleBaseError(str(error)) from None


def resolve_rule_base(name_or_path):
    """Return the FLL file path for a builtin name ("caa_mi", "mi") or a file path."""
    if name_or_path in BUILTIN_RULE_BASES:
        return os.path.join(config_dir(), name_or_path + ".fll")
    if os.path.isfile(name_or_path):
        return name_or_path
    raise RuleBaseError("unknown rule base %r: use %s or the path of an FLL file"
                        % (name_or_path, " or ".join(BUILTIN_RULE_BASES)))


def load_rule_base(name_or_path):
    """Load a builtin rule base by name or an FLL file by path; see :class:`RuleBase`."""
    path = resolve_rule_base(name_or_path)
    try:
        with open(path, encoding="utf-8") as stream:
            text = stream.read()
        engine = fl.FllImporter().from_string(text)
    except OSError as error:
        raise RuleBaseError("cannot read rule base %s: %s" % (path, error)) from None
    except Exception as error:  # pyfuzzylite raises SyntaxError, ValueError, KeyError...
        raise RuleBaseError("cannot parse rule base %s: %s" % (path, error)) from None
    return RuleBase(engine, path)


def _readiness_problems(engine):
    """Why pyfuzzylite cannot run ``engine``, as a list of sentences (empty when it can).

    pyfuzzylite 8's ``is_ready(errors)`` says; pyfuzzylite 7 (the newest for Python 3.8)
    has an ``is_ready()`` without that argument, which raises NotImplementedError, so
    :func:`_readiness_checks` makes 8's checks instead.
    """
    if not inspect.signature(engine.is_ready).parameters:
        return _readiness_checks(engine)
    problems = []
    engine.is_ready(problems)
    return problems


def _readiness_checks(engine):
    """pyfuzzylite 8's ``Engine.is_ready`` checks, in its words, on any pyfuzzylite.

    As in 8, a missing disjunction counts only when the conjunction is missing too, so that
    a rule base loads, or not, alike on both.
    """
    problems = []
    if not engine.input_variables:
        problems.append("Engine '%s' does not have any input variables" % engine.name)
    if not engine.output_variables:
        problems.append("Engine '%s' does not have any output variables" % engine.name)
    for variable in engine.output_variables:
        if not variable.terms:
            problems.append("Output variable '%s' does not have any terms" % variable.name)
        if not variable.defuzzifier:
            problems.append("Output variable '%s' does not have any defuzzifier"
                            % variable.name)
        if not variable.aggregation and isinstance(variable.defuzzifier,
                                                   fl.IntegralDefuzzifier):
            problems.append("Output variable '%s' does not have any aggregation operator"
                            % variable.name)
    if not engine.rule_blocks:
        problems.append("Engine '%s' does not have any rule blocks" % engine.name)
    for index, block in enumerate(engine.rule_blocks):
        name = "'%s'" % block.name if block.name else "[%d]" % index
        if not block.rules:
            problems.append("Rule block %s does not have any rules" % name)
        texts = [rule.antecedent.text for rule in block.rules]
        needs = {"conjunction": sum(" %s " % fl.Rule.AND in text for text in texts),
                 "disjunction": sum(" %s " % fl.Rule.OR in text for text in texts),
                 "implication": sum(rule.is_loaded() and any(
                     isinstance(c.variable, fl.OutputVariable)
                     and isinstance(c.variable.defuzzifier, fl.IntegralDefuzzifier)
                     for c in rule.consequent.conclusions) for rule in block.rules)}
        if block.conjunction:
            del needs["disjunction"]
        for operator, needed in needs.items():
            if needed and not getattr(block, operator):
                problems.append("Rule block %s does not have any %s operator and is needed "
                                "by %d rule%s" % (name, operator, needed, "s"[:needed ^ 1]))
    return problems


class RuleBase:
    """One FLL engine with one output variable and one rule block.

    Every input variable locks its value to its range, whatever the file says: a deliberate
    fix of the original, where a yaw above 50 degrees counted as "not unavailable".
    """

    def __init__(self, engine, path="", tie_tolerance=FUZZYLITE6_MACHEPS):
        if len(engine.output_variables) != 1 or len(engine.rule_blocks) != 1:
            raise RuleBaseError("rule base %s: expected one output variable and one rule block, "
                                "found %d and %d" % (path or engine.name,
                                                     len(engine.output_variables),
                                                     len(engine.rule_blocks)))
        problems = _readiness_problems(engine)
        if problems:
            raise RuleBaseError("rule base %s is not ready: %s"
                                % (path or engine.name, "; ".join(problems)))
        for variable in engine.input_variables:
            variable.lock_range = True
        self.engine = engine
        self.path = path
        self.name = engine.name
        self.input_names = tuple(v.name for v in engine.input_variables)
        self.output_name = engine.output_variables[0].name
        self.rules = tuple(rule.text for rule in engine.rule_blocks[0].rules)
        try:
            self._compiled = _CompiledEngine(engine, tie_tolerance)
        except _NotCompilable:
            self._compiled = None

    def set_availability_thresholds(self, available_max, unavailable_min):
        """Move the available/unavailable crossover to a calibrated one (degrees):
        available 0 0 available_max unavailable_min, unavailable available_max
        unavailable_min max max (the defaults are 18 and 22)."""
        if not self.uses_availability:
            return
        if not 0 <= available_max < unavailable_min:
            raise RuleBaseError("attention thresholds must satisfy 0 <= available_max < "
                                "unavailable_min, got %r and %r" % (available_max,
                                                                   unavailable_min))
        variable = self.engine.input_variable(AVAILABILITY_INPUT)
        top = float(variable.maximum)
        available, unavailable = variable.term("available"), variable.term("unavailable")
        available.top_right, available.bottom_right = available_max, unavailable_min
        unavailable.bottom_left, unavailable.top_left = available_max, unavailable_min
        unavailable.top_right = unavailable.bottom_right = top
        self._compiled = (_CompiledEngine(self.engine, self._compiled.tie_tolerance)
                          if self._compiled else None)

    def availability_thresholds(self):
        """(available_max, unavailable_min) in degrees: where the rule base's available
        term ends and its unavailable term is full (None if it reads no availability).
        The availability node's defaults must agree (a test holds them together)."""
        if not self.uses_availability:
            return None
        variable = self.engine.input_variable(AVAILABILITY_INPUT)
        available, unavailable = variable.term("available"), variable.term("unavailable")
        edges = ((available.top_right, available.bottom_right),
                 (unavailable.bottom_left, unavailable.top_left))
        if edges[0] != edges[1]:
            raise RuleBaseError("rule base %s: the available term ends at %s but the "
                                "unavailable term rises over %s" % (self.name, *edges))
        return float(edges[0][0]), float(edges[0][1])

    def input_range(self, name):
        """(minimum, maximum) of input ``name``: values beyond are locked to it."""
        variable = self.engine.input_variable(name)
        return float(variable.minimum), float(variable.maximum)

    @property
    def uses_availability(self):
        """True when the rule base reads the operator's cognitive availability."""
        return AVAILABILITY_INPUT in self.input_names

    @property
    def compiled(self):
        """True when :meth:`evaluate` runs the compiled fast path."""
        return self._compiled is not None

    def _checked_values(self, values):
        missing = [name for name in self.input_names if name not in values]
        if missing:
            raise RuleBaseError("rule base %s needs the inputs %s" % (self.name, ", ".join(missing)))
        checked = []
        for name in self.input_names:
            value = float(values[name])
            if not math.isfinite(value):
                raise RuleBaseError("input %s is %r: expected a finite number" % (name, value))
            checked.append(value)
        return checked

    def evaluate(self, values):
        """Evaluate the rule base on ``values``, a mapping of input name to number.

        Inputs the rule base does not have are ignored; NaN or infinite inputs raise
        RuleBaseError; finite ones beyond a variable's range are locked to it.
        """
        checked = self._checked_values(values)
        if self._compiled is None:
            return self._evaluate_library(checked)
        return self._compiled.evaluate(checked)

    def evaluate_reference(self, values):
        """Evaluate with pyfuzzylite itself: the test oracle of :meth:`evaluate`."""
        return self._evaluate_library(self._checked_values(values))

    def _evaluate_library(self, checked):
        engine = self.engine
        for variable, value in zip(engine.input_variables, checked):
            variable.value = value
        engine.process()
        output = float(np.take(engine.output_variables[0].value, -1))
        rule = 0
        best = 0.0
        for index, candidate in enumerate(engine.rule_blocks[0].rules, start=1):
            degree = float(np.take(candidate.activation_degree, -1))
            if candidate.triggered and degree > best:
                rule, best = index, degree
        return FuzzyResult(output, rule, bool(output > 0.0))


class _NotCompilable(Exception):
    """The engine uses something the compiled path does not implement."""


def _membership_function(term):
    """Return a float -> float membership function equal to the pyfuzzylite term's."""
    height = float(term.height)
    if isinstance(term, fl.Trapezoid):
        a, b, c, d = (float(term.bottom_left), float(term.top_left),
                      float(term.top_right), float(term.bottom_right))

        def trapezoid(x):
            if x < a or x > d:
                return 0.0
            if (b <= x <= c) or (a == -math.inf and x < b) or (d == math.inf and x > c):
                return height
            if x < b:
                return height * ((x - a) / (b - a))
            return height * ((d - x) / (d - c))
        return trapezoid
    if isinstance(term, fl.Triangle):
        a, b, c = float(term.left), float(term.top), float(term.right)

        def triangle(x):
            if x < a or x > c:
                return 0.0
            if x == b or (a == -math.inf and x < b) or (c == math.inf and x > b):
                return height
            if x < b:
                return height * ((x - a) / (b - a))
            return height * ((c - x) / (c - b))
        return triangle
    if isinstance(term, fl.Rectangle):
        start, end = min(term.start, term.end), max(term.start, term.end)

        def rectangle(x):
            return height if start <= x <= end else 0.0
        return rectangle
    raise _NotCompilable(type(term).__name__)


_HEDGES = {fl.Very: lambda x: x ** 2, fl.Not: lambda x: 1 - x}


class _CompiledEngine:
    """A Mamdani engine (Minimum/Maximum operators, LargestOfMaximum) as Python closures."""

    def __init__(self, engine, tie_tolerance=FUZZYLITE6_MACHEPS):
        block = engine.rule_blocks[0]
        output = engine.output_variables[0]
        if not (isinstance(block.conjunction, (fl.Minimum, type(None)))
                and isinstance(block.disjunction, (fl.Maximum, type(None)))
                and isinstance(block.implication, fl.Minimum)
                and isinstance(output.aggregation, fl.Maximum)
                and isinstance(output.defuzzifier, fl.LargestOfMaximum)
                and type(block.activation) in (fl.General, fl.First)
                and not output.lock_previous and not output.lock_range
                and all(v.enabled for v in engine.input_variables)
                and output.enabled and block.enabled):
            raise _NotCompilable("operators")
        self._limits = [(float(v.minimum), float(v.maximum)) for v in engine.input_variables]
        index_of = {v.name: i for i, v in enumerate(engine.input_variables)}
        self._rules = []
        for rule in block.rules:
            if len(rule.consequent.conclusions) != 1 or rule.consequent.conclusions[0].hedges:
                raise _NotCompilable("consequent")
            term = rule.consequent.conclusions[0].term
            self._rules.append((float(rule.weight),
                                self._compile_expression(rule.antecedent.expression, index_of),
                                output.terms.index(term)))
        if isinstance(block.activation, fl.First):
            self._first_n = int(block.activation.rules)
            self._threshold = float(block.activation.threshold)
        else:
            self._first_n = None
        self._default = float(output.default_value)
        # The library's own term memberships at the defuzzifier's midpoints, so that the
        # aggregate and its maximum are bit-for-bit the library's. The midpoints as both
        # pyfuzzylite 8 (Op.midpoints) and 7 (its defuzzifiers' loop) compute them; one
        # float at a time, as 7's terms take no arrays.
        minimum, maximum = float(output.minimum), float(output.maximum)
        resolution = output.defuzzifier.resolution
        self._x = minimum + (np.arange(resolution) + 0.5) * ((maximum - minimum) / resolution)
        self.tie_tolerance = tie_tolerance
        self._term_values = [np.array([float(t.membership(x)) for x in self._x.tolist()])
                             for t in output.terms]

    def _compile_expression(self, node, index_of):
        if isinstance(node, fl.Proposition):
            if not isinstance(node.variable, fl.InputVariable):
                raise _NotCompilable("proposition on an output variable")
            index = index_of[node.variable.name]
            membership = _membership_function(node.term)
            hedges = []
            for hedge in reversed(node.hedges):
                if type(hedge) not in _HEDGES:
                    raise _NotCompilable(type(hedge).__name__)
                hedges.append(_HEDGES[type(hedge)])

            def proposition(values):
                result = membership(values[index])
                for hedge in hedges:
                    result = hedge(result)
                return result
            return proposition
        left = self._compile_expression(node.left, index_of)
        right = self._compile_expression(node.right, index_of)
        if node.name == fl.Rule.AND:
            return lambda values: min(left(values), right(values))
        if node.name == fl.Rule.OR:
            return lambda values: max(left(values), right(values))
        raise _NotCompilable(node.name)

    def _largest_of_maximum(self, aggregate):
        """fuzzylite 6's LargestOfMaximum: scanning the midpoints upwards, the last x whose
        membership is >= the running maximum, ">=" within tie_tolerance (fuzzylite 6's
        Op::isGE with its macheps); a tolerance of 0 is pyfuzzylite's exact comparison."""
        if self.tie_tolerance == 0.0:
            return float(self._x[np.flatnonzero(aggregate == aggregate.max())[-1]])
        ymax, best = -1.0, len(aggregate) - 1
        for index, y in enumerate(aggregate.tolist()):
            if y >= ymax or abs(y - ymax) < self.tie_tolerance:
                ymax, best = y, index
        return float(self._x[best])

    def evaluate(self, values):
        values = [min(max(v, lo), hi) for v, (lo, hi) in zip(values, self._limits)]
        fired = []  # (rule index, degree, output term index)
        for index, (weight, antecedent, term) in enumerate(self._rules, start=1):
            degree = weight * antecedent(values)
            if self._first_n is None:
                if degree > 0.0:
                    fired.append((index, degree, term))
            elif len(fired) < self._first_n and degree > 0.0 and degree >= self._threshold:
                fired.append((index, degree, term))
        if not fired:
            return FuzzyResult(self._default, 0, bool(self._default > 0.0))
        aggregate = None
        for _, degree, term in fired:
            activated = np.minimum(degree, self._term_values[term])
            aggregate = activated if aggregate is None else np.maximum(aggregate, activated)
        if aggregate.max() > 0.0:
            output = self._largest_of_maximum(aggregate)
        else:
            output = self._default
        strongest = max(fired, key=lambda item: (item[1], -item[0]))[0]
        return FuzzyResult(output, strongest, bool(output > 0.0))
