"""Joystick teleoperation: sensor_msgs/Joy axes to a velocity, buttons to LOA requests.

The mapping comes from YAML (config/teleop.yaml); no button number is hard-coded here.
"""
import math
from dataclasses import dataclass

from caa_mi.latest import LatestValue
from caa_mi.loa import Level
from caa_mi.validation import require_at_least, require_positive


#: Zero commands sent after the joystick falls silent (a lost one may be missed).
SILENT_ZEROS = 3


@dataclass
class TeleopParameters:
    """Axes, scales, buttons and rate of the joystick teleoperation.

    A button index of -1 disables that button. enable_button, when >= 0, is a deadman
    switch: no motion unless it is held.
    """

    linear_axis: int = 1
    linear_scale: float = 0.5      # m/s at full deflection
    angular_axis: int = 0
    angular_scale: float = 0.9     # rad/s at full deflection
    deadzone: float = 0.15         # |axis| below this reads as zero
    button_teleop: int = 3
    button_autonomy: int = 0
    button_stop: int = 4
    enable_button: int = -1
    joy_timeout: float = 0.5       # s without Joy messages before the command is zero
    rate: float = 10.0             # Hz at which the velocity is published
    heartbeat_rate: float = 0.0    # Hz of operator_heartbeat for a mixer on the robot (0: off)

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        if not 0.0 <= self.deadzone < 1.0:
            raise ValueError("parameter deadzone = %r is out of range: it must be in [0, 1)"
                             % self.deadzone)
        require_positive(self, ("joy_timeout", "rate"))
        require_at_least(self, ("heartbeat_rate",), 0, "0: no heartbeat")
        for name in ("linear_scale", "angular_scale"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError("parameter %s must be finite" % name)
        require_at_least(self, ("linear_axis", "angular_axis"), 0)
        return self


def apply_deadzone(value, deadzone):
    """Zero inside the deadzone, rescaled outside it so the output stays continuous."""
    if not math.isfinite(value) or abs(value) <= deadzone:
        return 0.0
    return math.copysign((min(abs(value), 1.0) - deadzone) / (1.0 - deadzone), value)


class JoyTeleop:
    """Turns Joy messages into a velocity and LOA requests."""

    def __init__(self, parameters=None):
        self.mapping = (parameters or TeleopParameters()).validate()
        self._velocity = LatestValue(self.mapping.joy_timeout)
        self._zeros_sent = SILENT_ZEROS  # never spoke: nothing to stop
        self._silent_while_held = 0  # Joy came back after a silence with the stick deflected
        self._buttons = ()
        self.problems = []  # configuration problems seen in the Joy messages, for the node to log

    def on_joy(self, axes, buttons, now):
        """Record one Joy message; return the LOA levels whose buttons were just pressed."""
        m = self.mapping

        def axis(index):
            if index >= len(axes):
                self._report("axis %d is configured but the joystick has only %d axes: "
                             "check config/teleop.yaml" % (index, len(axes)))
                return 0.0
            return apply_deadzone(axes[index], m.deadzone)

        def held(index, pressed):
            return 0 <= index < len(pressed) and bool(pressed[index])

        held_stick = self._velocity.value not in (None, (0.0, 0.0))
        if held_stick and now - self._velocity.stamp > m.joy_timeout:
            # A driver that repeats Joy never leaves the stick deflected and silent this long;
            # twice, so that one unplugged joystick is not taken for it.
            self._silent_while_held += 1
        if self._silent_while_held >= 2:
            self._report("Joy arrives only when it changes (%.1f s of silence with the stick "
                         "held): the robot stops while the stick is held still; set the joy "
                         "node's autorepeat_rate (e.g. 20)" % (now - self._velocity.stamp))
        enabled = m.enable_button < 0 or held(m.enable_button, buttons)
        self._velocity.set((axis(m.linear_axis) * m.linear_scale,
                            axis(m.angular_axis) * m.angular_scale) if enabled else (0.0, 0.0),
                           now)
        requests = [level for index, level in ((m.button_stop, Level.STOP),
                                               (m.button_teleop, Level.TELEOP),
                                               (m.button_autonomy, Level.AUTONOMY))
                    if held(index, buttons) and not held(index, self._buttons)]
        self._buttons = tuple(buttons)
        # Stop wins over anything pressed in the same message.
        return requests[:1]

    def velocity(self, now):
        """Return (linear.x, angular.z); zero when the joystick has been silent too long."""
        return self._velocity.get(now, (0.0, 0.0))

    def command(self, now):
        """What to publish at ``now``: the velocity while the joystick speaks, zero the
        first SILENT_ZEROS times after it falls silent, then None (stay quiet) until it
        speaks again, and None before it ever spoke: a quiet teleop source leaves the
        topic to any other one instead of overwriting it with zeros."""
        if self._velocity.fresh(now):
            self._zeros_sent = 0
            return self._velocity.value
        if self._zeros_sent >= SILENT_ZEROS:
            return None
        self._zeros_sent += 1
        return (0.0, 0.0)

    def _report(self, problem):
        if problem not in self.problems:
            self.problems.append(problem)
