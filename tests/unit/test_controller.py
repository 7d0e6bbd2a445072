"""The controller's tick logic: warm-up, average, lockout, goal gating and fallback."""
import math

import pytest

from caa_mi.controller import (ControllerParameters, ControllerState, MixedInitiativeController,
                               TickInput, TickResult, build_controller, diagnostics_fields)
from caa_mi.fuzzy import load_rule_base
from caa_mi.loa import Level

PERIOD = 0.2


@pytest.fixture(scope="module")
def rule_bases():
    return load_rule_base("caa_mi"), load_rule_base("mi")


def make(rule_bases, **params):
    caa, mi = rule_bases
    return MixedInitiativeController(caa, mi, ControllerParameters(**params))


def run(controller, ticks, start=0, v_expert=0.5, v_cmd=0.5, goal=True, loa=Level.TELEOP,
        availability=5.0):
    return [controller.tick(TickInput(t=(start + k) * PERIOD, v_expert=v_expert, v_cmd=v_cmd,
                                      goal_active=goal, loa=loa, availability=availability))
            for k in range(ticks)]


def test_first_16_ticks_build_the_average_without_deciding(rule_bases):
    c = make(rule_bases)
    errors = [0.01 * (k % 5) for k in range(16)]
    results = [c.tick(TickInput(t=k * PERIOD, v_expert=0.5, v_cmd=0.5 - e, goal_active=True,
                                loa=Level.TELEOP, availability=5.0))
               for k, e in enumerate(errors)]
    assert results and all(r.state == ControllerState.WARMUP and r.rule == 0
                           and math.isnan(r.output) for r in results)
    assert [r.ticks_in_average for r in results] == list(range(1, 17))
    assert results[3].error_average == pytest.approx(sum(errors[:4]) / 16)
    assert results[-1].error_average == pytest.approx(sum(errors) / 16)
    # The 17th tick averages exponentially and decides.
    r17 = run(c, 1, start=16, v_cmd=0.4)[0]
    assert r17.state == ControllerState.DECIDING
    assert r17.error == pytest.approx(0.1)
    assert r17.error_average == pytest.approx(0.06 * 0.1 + 0.94 * sum(errors) / 16)
    assert r17.rule == 3 and not r17.switch


def test_error_is_clipped_and_speed_is_the_robot_command(rule_bases):
    c = make(rule_bases)
    results = run(c, 17, v_expert=0.5, v_cmd=-0.3)
    assert results[0].error == pytest.approx(0.1)
    assert results[-1].inputs["speed"] == -0.3
    assert results[-1].rule == 5 and not results[-1].switch  # reversing with a large error


def test_large_error_switches_then_locks_out_for_10_s(rule_bases):
    c = make(rule_bases)
    results = run(c, 17 + 60, v_cmd=0.0)  # robot stands, expert drives: error 0.1
    switch = results[16]
    assert switch.switch and switch.rule == 4 and switch.target_loa == Level.AUTONOMY
    assert switch.lockout_remaining == pytest.approx(10.0)
    lockout = results[17:17 + 49]
    assert all(r.state == ControllerState.LOCKOUT and not r.switch for r in lockout)
    assert lockout[0].lockout_remaining == pytest.approx(9.8)
    assert lockout[-1].lockout_remaining == pytest.approx(0.2)
    # 10 s after the switch the 16-tick average restarts from nothing.
    restarted = results[17 + 49]
    assert restarted.state == ControllerState.WARMUP and restarted.ticks_in_average == 1
    assert restarted.error_average == pytest.approx(0.1 / 16)
    assert c.switches == 1


def test_lockout_accumulates_nothing(rule_bases):
    c = make(rule_bases)
    run(c, 17, v_cmd=0.0)
    before = c.average
    run(c, 49, start=17, v_cmd=0.5)  # perfect tracking during the lockout is ignored
    assert c.average == before


def test_no_active_goal_keeps_the_average(rule_bases):
    c = make(rule_bases)
    run(c, 10, v_cmd=0.45)
    kept = c.average
    idle = run(c, 20, start=10, v_cmd=0.0, goal=False)
    assert all(r.state == ControllerState.IDLE for r in idle)
    assert c.average == kept
    resumed = run(c, 6, start=30, v_cmd=0.45)
    assert resumed[-1].ticks_in_average == 16 and resumed[-1].state == ControllerState.WARMUP
    assert run(c, 1, start=36, v_cmd=0.45)[0].state == ControllerState.DECIDING


def test_operator_away_switches_teleop_to_autonomy(rule_bases):
    c = make(rule_bases)
    results = run(c, 17, v_cmd=0.5, availability=35.0)  # no error at all
    assert results[-1].switch and results[-1].rule == 1
    assert results[-1].target_loa == Level.AUTONOMY


def test_operator_away_keeps_autonomy_even_with_a_large_error(rule_bases):
    c = make(rule_bases)
    results = run(c, 100, v_cmd=0.0, loa=Level.AUTONOMY, availability=35.0)
    assert not any(r.switch for r in results)
    assert {r.rule for r in results[16:]} == {2}


def test_unknown_availability_falls_back_to_mi(rule_bases):
    c = make(rule_bases)
    results = run(c, 17, v_cmd=0.42, availability=None)
    last = results[-1]
    assert last.rule_base == "mi" and not last.availability_known
    assert "cognitive_availability" not in last.inputs
    known = make(rule_bases)
    assert run(known, 17, v_cmd=0.42, availability=3.0)[-1].rule_base == "caa_mi"


def test_mi_rule_base_ignores_availability(rule_bases):
    _, mi = rule_bases
    c = MixedInitiativeController(mi)
    results = run(c, 17, v_cmd=0.5, availability=40.0)  # looking away, no error
    assert results[-1].rule_base == "mi" and not results[-1].switch


def test_stop_or_unknown_loa_makes_no_decision(rule_bases):
    c = make(rule_bases)
    for loa in (Level.STOP, None):
        results = run(c, 30, v_cmd=0.0, loa=loa)
        assert all(r.state == ControllerState.NO_LOA and not r.switch for r in results)
    assert c.average == 0.0


def test_parameters_are_checked(rule_bases):
    for bad in ({"rate": 0}, {"warmup_ticks": 0}, {"ema_alpha": 1.5}, {"lockout_duration": -1},
                {"error_clip": math.nan}):
        with pytest.raises(ValueError, match="parameter %s" % next(iter(bad))):
            make(rule_bases, **bad)
    caa, _ = rule_bases
    with pytest.raises(ValueError, match="fallback"):
        MixedInitiativeController(caa, None)


def test_parameters_change_the_timing(rule_bases):
    c = make(rule_bases, warmup_ticks=4, lockout_duration=1.0)
    results = run(c, 12, v_cmd=0.0)
    assert [r.switch for r in results[:6]] == [False] * 4 + [True, False]
    assert results[9].state == ControllerState.WARMUP and results[9].ticks_in_average == 1


def test_states_are_numbered_as_the_diagnostics_message():
    msgs = pytest.importorskip("caa_mi_msgs.msg", reason="caa_mi_msgs is not built: "
                               "run scripts/setup.sh and source devel/setup.bash")
    d = msgs.ControllerDiagnostics
    assert tuple(ControllerState) == (d.STATE_IDLE, d.STATE_WARMUP, d.STATE_DECIDING,
                                      d.STATE_LOCKOUT, d.STATE_NO_LOA, d.STATE_DISABLED)


def test_disabled_never_switches_and_restarts_its_average_when_enabled_again(rule_bases):
    c = make(rule_bases)
    c.set_parameters(ControllerParameters(enabled=False))
    results = run(c, 60, v_cmd=0.0)  # an error that switches an enabled controller
    assert {r.state for r in results} == {ControllerState.DISABLED}
    assert not any(r.switch for r in results) and c.switches == 0
    c.set_parameters(ControllerParameters(enabled=True))
    again = run(c, 60, start=60, v_cmd=0.0)
    assert again[0].state == ControllerState.WARMUP and again[0].ticks_in_average == 1
    assert any(r.switch for r in again)


def test_a_new_lockout_applies_from_the_next_switch(rule_bases):
    c = make(rule_bases)
    c.set_parameters(ControllerParameters(lockout_duration=2.0))
    switch = next(r for r in run(c, 100, v_cmd=0.0) if r.switch)
    assert switch.lockout_remaining == 2.0
    with pytest.raises(ValueError, match="lockout_duration"):
        c.set_parameters(ControllerParameters(lockout_duration=-1.0))
    assert c.parameters.lockout_duration == 2.0


def test_the_controller_of_a_nodes_parameters_and_its_calibration(tmp_path):
    controller, limits = build_controller("caa_mi", "mi")
    assert (controller.rule_base.name, controller.fallback.name, limits) == ("caa_mi", "mi",
                                                                             None)
    calibration = tmp_path / "attention.yaml"
    calibration.write_text("yaw_offset: 2.0\navailable_max: 10.0\nunavailable_min: 14.0\n")
    _, limits = build_controller("caa_mi", "mi", str(calibration))
    assert limits == {"yaw_offset": 2.0, "available_max": 10.0, "unavailable_min": 14.0}
    with pytest.raises(ValueError, match="needs a fallback"):
        build_controller("caa_mi", "caa_mi")


def test_the_diagnostics_fields_of_a_tick_before_loa_and_availability_are_known():
    fields = diagnostics_fields(TickInput(1.0, 0.2, 0.1, True, None, None),
                                TickResult(1.0, 1, 0.1, 0.05, 3))
    assert (fields["current_loa"], fields["speed"], fields["ticks_in_average"]) == (0, 0.1, 3)
    assert math.isnan(fields["cognitive_availability"]) and math.isnan(fields["output"])
