"""The Linux joystick reader, fed through a FIFO as a device would feed it."""
import errno
import os
import struct

import pytest

from caa_mi.joystick import (EVENT_FORMAT, JS_EVENT_AXIS, JS_EVENT_BUTTON, JS_EVENT_INIT,
                             JoystickDevice, JoystickState, decode_events)


def event(etype, number, value, time_ms=0):
    return struct.pack(EVENT_FORMAT, time_ms, value, etype, number)


def test_decode_keeps_partial_records():
    data = event(JS_EVENT_AXIS, 1, -32767) + event(JS_EVENT_BUTTON, 3, 1)[:5]
    events, rest = decode_events(data)
    assert events == [(JS_EVENT_AXIS, 1, -32767)]
    assert len(rest) == 5


def test_state_scales_axes_like_joy_node():
    s = JoystickState()
    assert s.apply(JS_EVENT_AXIS | JS_EVENT_INIT, 1, -32767)
    assert s.apply(JS_EVENT_BUTTON, 4, 1)
    assert s.axes == [0.0, 1.0]          # stick pushed up reads +1
    assert s.buttons == [0, 0, 0, 0, 1]
    assert not s.apply(JS_EVENT_BUTTON, 4, 1)  # no change
    s.apply(JS_EVENT_AXIS, 0, 32767)
    assert s.axes[0] == -1.0             # pushed right reads -1
    s.apply(JS_EVENT_AXIS, 0, -32768)
    assert s.axes[0] == 1.0              # clamped


def test_device_reads_and_reports_unplug(tmp_path):
    path = str(tmp_path / "js0")
    os.mkfifo(path)
    writer_fd = None
    reader = None
    try:
        reader_holder = os.open(path, os.O_RDONLY | os.O_NONBLOCK)  # lets the writer open
        writer_fd = os.open(path, os.O_WRONLY)
        reader = JoystickDevice(path)
        os.close(reader_holder)
        assert not reader.read(0.01)
        os.write(writer_fd, event(JS_EVENT_AXIS, 1, -16384) + event(JS_EVENT_BUTTON, 0, 1))
        assert reader.read(1.0)
        assert reader.state.axes[1] == pytest.approx(16384 / 32767)
        assert reader.state.buttons == [1]
        os.close(writer_fd)
        writer_fd = None
        with pytest.raises(OSError) as raised:
            reader.read(1.0)
        assert raised.value.errno == errno.ENODEV
    finally:
        if writer_fd is not None:
            os.close(writer_fd)
        if reader is not None:
            reader.close()
            reader.close()


def test_missing_device():
    with pytest.raises(OSError):
        JoystickDevice("/nonexistent/js9")
