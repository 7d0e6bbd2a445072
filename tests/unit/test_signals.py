"""The controller's input sampler: freshness, command speeds and availability checks."""
import math

import pytest

from caa_mi.controller import MixedInitiativeController
from caa_mi.fuzzy import load_rule_base
from caa_mi.loa import Level
from caa_mi.signals import SamplerTimeouts, TickSampler, availability_problem, command_speed


@pytest.mark.parametrize("state,value,problem", [
    (7, 30.0, "state 7 is not UNKNOWN (0), AVAILABLE (1), UNAVAILABLE (2)"),
    (2, -30.0, "-30 deg is outside [0, 180]"),
    (2, 1e30, "1e+30 deg is outside [0, 180]"),
    (1, math.nan, "nan is not a finite number"),
    (1, math.inf, "inf is not a finite number"),
    (0, 10.0, "reports UNKNOWN"),
])
def test_unusable_availability_reads_as_unknown_with_its_reason(state, value, problem):
    sampler = TickSampler()
    sampler.set_availability(state, value, 10.0)
    assert sampler.sample(10.1).availability is None
    assert problem in sampler.availability_unknown_reason(10.1)
    assert problem in availability_problem(state, value)


def test_usable_availability_and_stale_availability():
    sampler = TickSampler()
    assert sampler.availability_unknown_reason(0.0, "/availability") == \
        "nothing on /availability for 1.0 s"
    for state, value in ((1, 0.0), (2, 180.0), (2, 35.0)):
        sampler.set_availability(state, value, 5.0)
        assert sampler.sample(5.5).availability == value
        assert sampler.availability_unknown_reason(5.5) is None
    assert sampler.sample(6.5).availability is None  # older than its 1 s timeout
    assert "nothing on availability" in sampler.availability_unknown_reason(6.5)


def test_an_invalid_state_does_not_make_the_ai_take_over():
    """State 7 with 30 deg once made CAA-MI switch an attentive operator to autonomy."""
    controller = MixedInitiativeController(load_rule_base("caa_mi"), load_rule_base("mi"))
    sampler = TickSampler()
    switches = []
    for k in range(40):
        t = 0.2 * k
        sampler.set_command(sampler.v_expert, 0.5, t)
        sampler.set_command(sampler.v_cmd, 0.5, t)  # no error: MI has no reason to switch
        sampler.set_goal_statuses([1], t)
        sampler.loa.set(int(Level.TELEOP), t)
        sampler.set_availability(7, 30.0, t)
        result = controller.tick(sampler.sample(t))
        switches.append(result.switch)
        assert result.rule_base == "mi" or result.rule == 0
    assert not any(switches)


def test_command_speed_reads_nan_and_inf_as_zero():
    assert command_speed(0.4) == 0.4
    assert command_speed(math.nan) == 0.0 and command_speed(-math.inf) == 0.0
    sampler = TickSampler()
    sampler.set_command(sampler.v_cmd, math.nan, 1.0)
    assert sampler.sample(1.1).v_cmd == 0.0


def test_every_input_goes_stale_after_its_own_timeout():
    sampler = TickSampler(SamplerTimeouts(command_timeout=0.5, goal_status_timeout=1.0,
                                          availability_timeout=2.0))
    sampler.set_command(sampler.v_expert, 0.4, 0.0)
    sampler.set_command(sampler.v_cmd, 0.3, 0.0)
    sampler.set_goal_statuses([3, 1], 0.0)  # one SUCCEEDED, one ACTIVE
    sampler.set_availability(1, 5.0, 0.0)
    sampler.loa.set(int(Level.TELEOP), 0.0)
    fresh = sampler.sample(0.4)
    assert (fresh.v_expert, fresh.v_cmd, fresh.goal_active, fresh.availability) == \
        (0.4, 0.3, True, 5.0)
    later = sampler.sample(0.9)  # commands stale: zero; the rest still fresh
    assert (later.v_expert, later.v_cmd, later.goal_active) == (0.0, 0.0, True)
    later = sampler.sample(1.5)  # goal status stale: no active goal
    assert later.goal_active is False and later.availability == 5.0
    later = sampler.sample(2.5)  # availability stale: unknown; the LOA is latched, never stale
    assert later.availability is None and later.loa == Level.TELEOP
    sampler.set_goal_statuses([3], 3.0)
    assert sampler.sample(3.1).goal_active is False


def test_a_silent_expert_is_told_apart_from_an_idle_one():
    sampler = TickSampler()
    assert sampler.expert_silent(0.0)  # never heard
    sampler.set_goal_statuses([], 1.0)  # heard: no goal right now
    assert not sampler.expert_silent(1.5) and not sampler.sample(1.5).goal_active
    assert sampler.expert_silent(2.5)  # silent for longer than its 1 s timeout
