"""Levels of autonomy (LOA) and who initiates a switch between them.

The numbers match caa_mi_msgs/LoaState and the fuzzy input ``current_loa``.
"""
import enum


class Level(enum.IntEnum):
    """Level of autonomy of the robot."""

    STOP = 0
    TELEOP = 1
    AUTONOMY = 2


class Initiator(enum.IntEnum):
    """Who initiated a switch of level."""

    SYSTEM = 0
    OPERATOR = 1
    AI = 2


def parse_level(value):
    """Return the Level named or numbered by ``value`` ("teleop", "2", 1, ...).

    Raises ValueError naming the accepted values.
    """
    if isinstance(value, str):
        text = value.strip().lower()
        aliases = {"stop": Level.STOP, "teleop": Level.TELEOP, "teleoperation": Level.TELEOP,
                   "autonomy": Level.AUTONOMY, "auto": Level.AUTONOMY}
        if text in aliases:
            return aliases[text]
        try:
            value = int(text)
        except ValueError:
            raise ValueError("unknown level of autonomy %r: use stop (0), teleop (1) or autonomy (2)"
                             % value) from None
    try:
        return Level(int(value))
    except ValueError:
        raise ValueError("unknown level of autonomy %r: use stop (0), teleop (1) or autonomy (2)"
                         % value) from None


def toggled(level):
    """Return the other of teleop and autonomy; the AI only ever toggles between them."""
    if level == Level.TELEOP:
        return Level.AUTONOMY
    if level == Level.AUTONOMY:
        return Level.TELEOP
    raise ValueError("only teleop and autonomy toggle, not %s" % Level(level).name.lower())
