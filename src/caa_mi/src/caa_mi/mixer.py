"""The command mixer: forwards only the active LOA's velocity source to the base.

LOA stop sends zero; teleop forwards the teleoperation command; autonomy forwards the
navigation command. A source silent for longer than its timeout gives zero velocity, never
a replay of its last command. Every change of level is followed by a zero command, and the
mixer counts who initiated each switch.
"""
from dataclasses import dataclass

from caa_mi.latest import LatestValue
from caa_mi.loa import Initiator, Level, parse_level
from caa_mi.validation import require_positive

#: Which source each level forwards; stop forwards none.
SOURCE_OF_LEVEL = {Level.TELEOP: "teleop", Level.AUTONOMY: "navigation"}


@dataclass
class LevelChange:
    """A switch of level that the mixer carried out."""

    previous: Level
    level: Level
    initiator: Initiator
    reason: str


@dataclass
class MixerParameters:
    """The mixer node's parameters, defaults as in config/mixer.yaml."""

    teleop_timeout: float = 0.5     # s of silence before the teleop command is zero
    navigation_timeout: float = 0.5  # s of silence before the navigation command is zero
    rate: float = 10.0              # Hz at which zero is sent while the active source is silent
    initial_level: str = "teleop"   # stop, teleop or autonomy

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        require_positive(self, ("teleop_timeout", "navigation_timeout", "rate"))
        parse_level(self.initial_level)
        return self


class Mixer:
    """Chooses the velocity command for the base.

    Commands are opaque to the mixer (the node passes geometry_msgs/Twist messages); None
    stands for zero velocity.
    """

    def __init__(self, teleop_timeout=0.5, navigation_timeout=0.5, initial_level=Level.TELEOP):
        self.teleop_timeout, self.navigation_timeout = teleop_timeout, navigation_timeout
        require_positive(self, ("teleop_timeout", "navigation_timeout"))
        self._sources = {"teleop": LatestValue(teleop_timeout),
                         "navigation": LatestValue(navigation_timeout)}
        self.level = Level(initial_level)
        self.previous_level = self.level
        self.initiator = Initiator.SYSTEM
        self.reason = "start-up"
        self.switch_counts = {initiator: 0 for initiator in Initiator}

    @property
    def active_source(self):
        """Name of the source the current level forwards, or None in stop."""
        return SOURCE_OF_LEVEL.get(self.level)

    def request(self, level, initiator, reason=""):
        """Switch to ``level``; return the :class:`LevelChange`, or None when already there."""
        level = Level(level)
        initiator = Initiator(initiator)
        if level == self.level:
            return None
        change = LevelChange(self.level, level, initiator, reason)
        self.previous_level = self.level
        self.level = level
        self.initiator = initiator
        self.reason = reason
        self.switch_counts[initiator] += 1
        # Neither source's last command may leak into the new level.
        for source in self._sources.values():
            source.clear()
        return change

    def on_command(self, source, command, now):
        """Record ``command`` from ``source`` at ``now``; return it when it is to be sent now."""
        self._sources[source].set(command, now)
        return command if source == self.active_source else None

    def output(self, now):
        """Return the command to hold at ``now``: the active source's if fresh, else None."""
        name = self.active_source
        if name is None:
            return None
        return self._sources[name].get(now)
