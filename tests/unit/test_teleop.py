"""Joystick mapping: deadzone, scales, buttons, silence."""
import math

import pytest

from caa_mi.loa import Level, parse_level, toggled
from caa_mi.teleop import SILENT_ZEROS, JoyTeleop, TeleopParameters, apply_deadzone

AXES_CENTRED = [0.0] * 6
NO_BUTTONS = [0] * 8


def buttons(*pressed):
    return [1 if i in pressed else 0 for i in range(8)]


def test_deadzone_is_continuous():
    assert apply_deadzone(0.1, 0.15) == 0.0
    assert apply_deadzone(-0.15, 0.15) == 0.0
    assert apply_deadzone(0.15 + 1e-9, 0.15) == pytest.approx(0.0, abs=1e-6)
    assert apply_deadzone(1.0, 0.15) == 1.0 and apply_deadzone(-1.0, 0.15) == -1.0
    assert apply_deadzone(0.575, 0.15) == pytest.approx(0.5)
    assert apply_deadzone(math.nan, 0.15) == 0.0


def test_default_mapping_scales_axes():
    t = JoyTeleop()
    axes = [-1.0, 1.0, 0, 0, 0, 0]  # full forward, full right
    t.on_joy(axes, NO_BUTTONS, 0.0)
    assert t.velocity(0.0) == (pytest.approx(0.5), pytest.approx(-0.9))
    t.on_joy([0.1, -0.1, 0, 0, 0, 0], NO_BUTTONS, 0.1)
    assert t.velocity(0.1) == (0.0, 0.0)


def test_silent_joystick_gives_zero():
    t = JoyTeleop()
    t.on_joy([0.0, 1.0], NO_BUTTONS, 0.0)
    assert t.velocity(0.5)[0] == pytest.approx(0.5)
    assert t.velocity(0.51) == (0.0, 0.0)


def test_commands_stop_a_few_times_then_go_quiet():
    t = JoyTeleop()
    assert t.command(0.0) is None  # no joystick ever: nothing to publish
    t.on_joy([0.0, 1.0], NO_BUTTONS, 1.0)
    assert t.command(1.1)[0] == pytest.approx(0.5)
    after = [t.command(1.6 + 0.1 * k) for k in range(10)]
    assert after[:SILENT_ZEROS] == [(0.0, 0.0)] * SILENT_ZEROS
    assert after[SILENT_ZEROS:] == [None] * (10 - SILENT_ZEROS)
    t.on_joy([0.0, 1.0], NO_BUTTONS, 3.0)  # speaks again
    assert t.command(3.1)[0] == pytest.approx(0.5)
    assert t.command(4.0) == (0.0, 0.0)


def test_buttons_request_levels_on_press_only():
    t = JoyTeleop()
    assert t.on_joy(AXES_CENTRED, buttons(0), 0.0) == [Level.AUTONOMY]
    assert t.on_joy(AXES_CENTRED, buttons(0), 0.1) == []       # held: no repeat
    assert t.on_joy(AXES_CENTRED, buttons(), 0.2) == []
    assert t.on_joy(AXES_CENTRED, buttons(3), 0.3) == [Level.TELEOP]
    assert t.on_joy(AXES_CENTRED, buttons(0, 4), 0.4) == [Level.STOP]  # stop wins


def test_enable_button_and_remapping():
    t = JoyTeleop(TeleopParameters(linear_axis=3, angular_axis=2, enable_button=5,
                                button_stop=-1))
    axes = [0, 0, 1.0, 1.0]
    t.on_joy(axes, buttons(), 0.0)
    assert t.velocity(0.0) == (0.0, 0.0)
    t.on_joy(axes, buttons(5), 0.1)
    assert t.velocity(0.1) == (pytest.approx(0.5), pytest.approx(0.9))
    assert t.on_joy(axes, buttons(4, 5), 0.2) == []


def test_missing_axis_reads_zero_and_is_reported():
    t = JoyTeleop()
    t.on_joy([1.0], NO_BUTTONS, 0.0)
    assert t.velocity(0.0) == (0.0, pytest.approx(0.9))
    assert t.problems == ["axis 1 is configured but the joystick has only 1 axes: "
                          "check config/teleop.yaml"]


def test_bad_mapping():
    for bad in ({"deadzone": 1.0}, {"joy_timeout": 0}, {"linear_axis": -1}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            TeleopParameters(**bad).validate()


def test_levels():
    assert parse_level("Autonomy") == Level.AUTONOMY and parse_level("1") == Level.TELEOP
    assert parse_level(0) == Level.STOP
    with pytest.raises(ValueError, match="unknown level"):
        parse_level("fast")
    assert toggled(Level.TELEOP) == Level.AUTONOMY and toggled(Level.AUTONOMY) == Level.TELEOP
    with pytest.raises(ValueError):
        toggled(Level.STOP)


def test_a_joy_node_without_autorepeat_is_detected():
    """joy publishes on change only unless autorepeat_rate is set: a held stick then falls
    silent and the robot stops. Repeated Joy is fine; one silence (an unplug) is not it."""
    repeating = JoyTeleop()
    for k in range(50):
        repeating.on_joy([0.0, 1.0], NO_BUTTONS, 0.05 * k)
    assert repeating.problems == []
    on_change = JoyTeleop()
    t = 0.0
    for deflection in (1.0, 0.8, 1.0):
        on_change.on_joy([0.0, deflection], NO_BUTTONS, t)
        t += 2.0  # held still: nothing arrives
        assert on_change.velocity(t) == (0.0, 0.0)
    on_change.on_joy([0.0, 0.9], NO_BUTTONS, t)
    assert len(on_change.problems) == 1 and "autorepeat_rate" in on_change.problems[0]
    unplugged = JoyTeleop()
    unplugged.on_joy([0.0, 1.0], NO_BUTTONS, 0.0)
    unplugged.on_joy([0.0, 1.0], NO_BUTTONS, 5.0)
    assert unplugged.problems == []
