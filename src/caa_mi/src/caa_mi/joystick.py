"""The Linux joystick API (/dev/input/js*), read without any ROS package.

Each event is ``struct js_event {__u32 time; __s16 value; __u8 type; __u8 number;}``
(linux/joystick.h). Axes are scaled as the ROS joy driver (joy_node) scales them:
-value / 32767, so a stick pushed up reads +1 and pushed right reads -1 (REP 103: forward
and counter-clockwise positive).
"""
import errno
import os
import select
import struct
from dataclasses import dataclass

from caa_mi.validation import require_positive

EVENT_FORMAT = "IhBB"
EVENT_SIZE = struct.calcsize(EVENT_FORMAT)
JS_EVENT_BUTTON = 0x01
JS_EVENT_AXIS = 0x02
JS_EVENT_INIT = 0x80
AXIS_MAX = 32767.0


@dataclass
class JoystickParameters:
    """The joystick node's parameters, defaults as in config/joystick.yaml."""

    dev: str = "/dev/input/js0"
    autorepeat_rate: float = 20.0  # Hz
    retry_period: float = 1.0      # s between attempts to open a missing device
    frame_id: str = "joy"

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        require_positive(self, ("autorepeat_rate", "retry_period"))
        return self


class JoystickState:
    """Axes and buttons of one joystick, grown as events name new ones."""

    def __init__(self):
        self.axes = []
        self.buttons = []

    def apply(self, event_type, number, value):
        """Apply one decoded event; return True when it changed the state."""
        kind = event_type & ~JS_EVENT_INIT
        if kind == JS_EVENT_AXIS:
            target, new = self.axes, max(-1.0, min(1.0, -value / AXIS_MAX))
            fill = 0.0
        elif kind == JS_EVENT_BUTTON:
            target, new, fill = self.buttons, 1 if value else 0, 0
        else:
            return False
        if number >= len(target):
            target.extend([fill] * (number + 1 - len(target)))
        changed = target[number] != new
        target[number] = new
        return changed


def decode_events(data):
    """Decode whole js_event records from ``data``; return (events, leftover bytes)."""
    whole = len(data) - len(data) % EVENT_SIZE
    events = [struct.unpack_from(EVENT_FORMAT, data, offset)
              for offset in range(0, whole, EVENT_SIZE)]
    return [(etype, number, value) for _, value, etype, number in events], data[whole:]


class JoystickDevice:
    """An open joystick device; :meth:`read` raises OSError when it is unplugged."""

    def __init__(self, path):
        self.path = path
        self.fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        self.state = JoystickState()
        self._pending = b""

    def read(self, timeout):
        """Wait up to ``timeout`` s for events and apply them; return True if the state changed.

        Raises OSError (ENODEV) when the device is gone.
        """
        ready, _, _ = select.select([self.fd], [], [], timeout)
        if not ready:
            return False
        try:
            data = os.read(self.fd, 64 * EVENT_SIZE)
        except BlockingIOError:
            return False
        if not data:  # end of file: the device (or the FIFO feeding a test) went away
            raise OSError(errno.ENODEV, "joystick %s closed" % self.path)
        events, self._pending = decode_events(self._pending + data)
        changed = False
        for event in events:
            changed = self.state.apply(*event) or changed
        return changed

    def close(self):
        """Close the device; safe to call twice."""
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None
