"""``rosrun caa_mi bench_replay``: replay speed, compiled rule base against pyfuzzylite."""
import argparse
import math
import random
import time
import warnings

from caa_mi.bench_figures import add_json_option, write_figures
from caa_mi.controller import TickInput
from caa_mi.fuzzy import CAA_MI_RULE_BASE, MI_RULE_BASE, load_rule_base
from caa_mi.replay import replay_series


def synthetic_trial(ticks, rate=5.0, seed=1):
    """A reproducible trial: goals of 30-120 s, the robot lagging the expert at times,
    the operator looking away at times, LOA switching now and then."""
    rng = random.Random(seed)
    inputs = []
    goal_left = 0
    loa = 1
    lag = 0.0
    yaw = 5.0
    for k in range(ticks):
        if goal_left <= 0:
            goal_left = int(rng.uniform(30, 120) * rate)
            loa = rng.choice((1, 2))
        goal_left -= 1
        if rng.random() < 0.02:
            lag = rng.choice((0.0, 0.02, 0.08, 0.3))
        if rng.random() < 0.01:
            yaw = rng.choice((3.0, 10.0, 30.0, 45.0))
        v_expert = 0.5 + rng.gauss(0.0, 0.02)
        inputs.append(TickInput(t=k / rate, v_expert=v_expert, v_cmd=v_expert - lag,
                                goal_active=goal_left > 5, loa=loa,
                                availability=None if rng.random() < 0.01 else yaw))
    return inputs


class _LibraryRuleBase:
    """A rule base evaluated by pyfuzzylite alone: the baseline."""

    def __init__(self, rule_base):
        self._rule_base = rule_base
        self.name = rule_base.name
        self.uses_availability = rule_base.uses_availability
        self.evaluate = rule_base.evaluate_reference


def _time_replay(inputs, rule_base, fallback):
    start = time.perf_counter()
    rows = list(replay_series(inputs, rule_base, fallback))
    return time.perf_counter() - start, rows


def main(argv=None):
    """Entry point: print ticks per second of replay for both evaluators."""
    parser = argparse.ArgumentParser(
        prog="bench_replay",
        description="Benchmark mi_replay's tick loop on a synthetic trial: the compiled rule "
                    "base against pyfuzzylite (the baseline) in the same run.")
    parser.add_argument("--ticks", type=int, default=18000,
                        help="ticks of the synthetic trial (default 18000: one hour at 5 Hz)")
    parser.add_argument("--baseline-ticks", type=int, default=3000,
                        help="ticks replayed with pyfuzzylite, which is slow (default 3000)")
    parser.add_argument("--rule-base", default=CAA_MI_RULE_BASE, help="caa_mi, mi or an FLL file")
    add_json_option(parser)
    args = parser.parse_args(argv)
    if args.ticks < 1 or args.baseline_ticks < 1:
        parser.error("--ticks and --baseline-ticks must be >= 1")
    warnings.simplefilter("ignore", DeprecationWarning)  # pyfuzzylite on numpy 1.26
    rule_base = load_rule_base(args.rule_base)
    fallback = load_rule_base(MI_RULE_BASE)
    inputs = synthetic_trial(args.ticks)
    seconds, rows = _time_replay(inputs, rule_base, fallback)
    evaluated = sum(1 for r in rows if not math.isnan(r.output) or r.rule)
    switches = sum(r.switch for r in rows)
    base_inputs = synthetic_trial(args.baseline_ticks)
    base_seconds, base_rows = _time_replay(base_inputs, _LibraryRuleBase(rule_base),
                                           _LibraryRuleBase(fallback))
    same = [r.cells() for r in rows[:len(base_rows)]] == [r.cells() for r in base_rows]
    figures = {"rule_base": rule_base.name, "ticks": args.ticks,
               "baseline_ticks": args.baseline_ticks,
               "compiled_ticks_per_s": args.ticks / seconds,
               "library_ticks_per_s": args.baseline_ticks / base_seconds,
               "hour_compiled_s": 18000 * seconds / args.ticks,
               "hour_library_s": 18000 * base_seconds / args.baseline_ticks, "identical": same}
    print("rule base: %s (compiled: %s)" % (rule_base.name, rule_base.compiled))
    print("compiled:    %6d ticks in %.3f s = %8.0f ticks/s; %d evaluated, %d switches"
          % (args.ticks, seconds, figures["compiled_ticks_per_s"], evaluated, switches))
    print("pyfuzzylite: %6d ticks in %.3f s = %8.0f ticks/s (baseline, same run)"
          % (args.baseline_ticks, base_seconds, figures["library_ticks_per_s"]))
    print("one hour (18000 ticks): compiled %.3f s, pyfuzzylite %.3f s; speed-up %.1fx"
          % (figures["hour_compiled_s"], figures["hour_library_s"],
             figures["hour_library_s"] / figures["hour_compiled_s"]))
    print("identical results on the first %d ticks: %s" % (len(base_rows), same))
    write_figures(args.json, figures)
    return 0 if same else 1
