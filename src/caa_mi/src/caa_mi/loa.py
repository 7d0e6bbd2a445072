"""Levels of autonomy (LOA) and who initiates a switch between them.

Both are caa_mi_msgs/LoaState's constants (its levels STOP, TELEOP, AUTONOMY and its
INITIATOR_*), read from the message definition; the levels are also the fuzzy input
``current_loa``.
"""
import enum

from caa_mi.message_constants import constants_with_prefix, message_constants

#: The robot's level of autonomy: LoaState's STOP, TELEOP and AUTONOMY.
Level = enum.IntEnum("Level", {name: value for name, value in message_constants("LoaState")
                               .items() if not name.startswith("INITIATOR_")},
                     module=__name__)

#: Who initiated a switch of level: LoaState's INITIATOR_SYSTEM, _OPERATOR and _AI.
Initiator = enum.IntEnum("Initiator", constants_with_prefix("LoaState", "INITIATOR_"),
                         module=__name__)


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
