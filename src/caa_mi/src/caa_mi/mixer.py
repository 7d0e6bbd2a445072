"""The command mixer: forwards only the active LOA's velocity source to the base.

LOA stop sends zero; teleop forwards the teleoperation command; autonomy forwards the
navigation command. A source silent for longer than its timeout gives zero velocity, never
a replay of its last command. Every change of level is followed by a zero command, and the
mixer counts who initiated each switch.

For a twist_mux set-up: an e-stop lock (as twist_mux's locks) forces zero while engaged;
quiet_when_idle stops the zeros after a short burst while no source is active, so that the
mixer can sit above other inputs; joystick_override makes a moving stick in autonomy a
switch to teleop by the operator.

With the operator station on another machine (heartbeat_timeout > 0) the mixer, on the
robot, forces zero while the station's heartbeat is silent, and before it is first heard:
a lost link stops the robot in autonomy too.
"""
import math
import time
from dataclasses import dataclass

from caa_mi.latest import LatestValue
from caa_mi.loa import Initiator, Level, parse_level
from caa_mi.validation import require_at_least, require_positive

#: Zero commands a quiet mixer sends when its level's source falls silent.
IDLE_ZEROS = 3
#: Which source each level forwards; stop forwards none.
SOURCE_OF_LEVEL = {Level.TELEOP: "teleop", Level.AUTONOMY: "navigation"}


def finite_command(values):
    """Whether every component of a velocity command is finite: a NaN or inf one is
    ignored, and zero is sent instead."""
    return all(math.isfinite(v) for v in values)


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
    lock_timeout: float = 0.0       # s: an e-stop lock silent this long engages (0: never)
    quiet_when_idle: bool = False   # after IDLE_ZEROS zeros, send nothing while idle
    joystick_override: bool = False  # a moving stick in autonomy switches to teleop
    heartbeat_timeout: float = 0.0  # s of operator-station silence that forces zero (0: off)

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        require_positive(self, ("teleop_timeout", "navigation_timeout", "rate"))
        require_at_least(self, ("lock_timeout",), 0, "0: the lock never expires")
        require_at_least(self, ("heartbeat_timeout",), 0, "0: no operator-station heartbeat")
        parse_level(self.initial_level)
        return self


class Mixer:
    """Chooses the velocity command for the base.

    Commands are opaque to the mixer (the node passes geometry_msgs/Twist messages); None
    stands for zero velocity.
    """

    def __init__(self, teleop_timeout=0.5, navigation_timeout=0.5, initial_level=Level.TELEOP,
                 lock_timeout=0.0, quiet_when_idle=False, joystick_override=False,
                 heartbeat_timeout=0.0, heartbeat_clock=time.monotonic):
        self._lock = LatestValue()
        self._sources = {"teleop": LatestValue(), "navigation": LatestValue()}
        self.set_timeouts(teleop_timeout, navigation_timeout, lock_timeout)
        self.quiet_when_idle = quiet_when_idle
        self.joystick_override = joystick_override
        # The heartbeat has a clock of its own (wall time): a lost link is a real-time
        # event, and a simulation's clock may stall with it.
        self._heartbeat = LatestValue(heartbeat_timeout) if heartbeat_timeout > 0 else None
        self._heartbeat_clock = heartbeat_clock
        self._idle_zeros = 0
        self.level = Level(initial_level)
        self.previous_level = self.level
        self.initiator = Initiator.SYSTEM
        self.reason = "start-up"
        self.switch_counts = {initiator: 0 for initiator in Initiator}
        #: Set while the ROS master is lost: nothing may drive the base until it is back.
        self.master_lost = False

    @classmethod
    def from_parameters(cls, p, heartbeat_clock=time.monotonic):
        """The mixer of :class:`MixerParameters` ``p``; ValueError for a bad initial level."""
        return cls(p.teleop_timeout, p.navigation_timeout, parse_level(p.initial_level),
                   p.lock_timeout, p.quiet_when_idle, p.joystick_override, p.heartbeat_timeout,
                   heartbeat_clock)

    def state_fields(self):
        """caa_mi_msgs/LoaState's fields (its stamp aside): the level, the one before, who
        switched and why, and the switches each initiator made."""
        return dict(level=int(self.level), previous_level=int(self.previous_level),
                    initiator=int(self.initiator), reason=self.reason,
                    operator_switches=self.switch_counts[Initiator.OPERATOR],
                    ai_switches=self.switch_counts[Initiator.AI],
                    system_switches=self.switch_counts[Initiator.SYSTEM])

    def set_timeouts(self, teleop_timeout, navigation_timeout, lock_timeout):
        """Set the sources' and the e-stop lock's timeouts (s; lock 0: never), at start or
        while running (a lab's dynamic_reconfigure); raises ValueError when out of range."""
        self.teleop_timeout, self.navigation_timeout = teleop_timeout, navigation_timeout
        require_positive(self, ("teleop_timeout", "navigation_timeout"))
        if not lock_timeout >= 0:
            raise ValueError("parameter lock_timeout = %r is out of range: it must be >= 0"
                             % lock_timeout)
        self._sources["teleop"].timeout = teleop_timeout
        self._sources["navigation"].timeout = navigation_timeout
        self._lock.timeout = lock_timeout if lock_timeout > 0 else math.inf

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
        self._idle_zeros = 0
        return change

    def on_command(self, source, command, now):
        """Record ``command`` from ``source`` at ``now``; return it when it is to be sent now
        (never while halted)."""
        self._sources[source].set(command, now)
        if source != self.active_source or self.halted(now):
            return None
        self._idle_zeros = 0
        return command

    def set_lock(self, engaged, now):
        """Record the e-stop lock's state (std_msgs/Bool) at ``now``."""
        self._lock.set(bool(engaged), now)

    def locked(self, now):
        """True while the lock is engaged, or silent for longer than lock_timeout after it
        was first heard (a dead e-stop publisher stops the robot)."""
        if self._lock.value is None:
            return False
        return self._lock.get(now, True)

    def beat(self):
        """Record the operator station's heartbeat, now on the heartbeat clock."""
        if self._heartbeat is not None:
            self._heartbeat.set(True, self._heartbeat_clock())

    def station_silent(self):
        """True when a heartbeat is expected and has not been heard within its timeout."""
        return self._heartbeat is not None and \
            not self._heartbeat.fresh(self._heartbeat_clock())

    def halted(self, now):
        """True while nothing may drive the base: the lock is engaged, the operator
        station is silent, or the master is lost (with no master, a node that died cannot
        be seen and none can take its place)."""
        return self.master_lost or self.locked(now) or self.station_silent()

    def override(self, moving):
        """With joystick_override: a moving stick in autonomy switches to teleop, initiator
        operator. Returns the :class:`LevelChange`, or None."""
        if not (self.joystick_override and moving and self.level == Level.AUTONOMY):
            return None
        return self.request(Level.TELEOP, Initiator.OPERATOR, "joystick moved in autonomy")

    def zero_due(self, now):
        """Whether to send zero now (the watchdog's tick): always while halted (an e-stop
        or a lost master overrides whatever is below the mixer); while the active source is
        silent, with quiet_when_idle only IDLE_ZEROS times in a row."""
        if self.halted(now):
            return True
        if self.output(now) is not None:
            return False
        if not self.quiet_when_idle:
            return True
        self._idle_zeros += 1
        return self._idle_zeros <= IDLE_ZEROS

    def fresh_sources(self, now):
        """{source name: whether its last command is fresh at ``now``}."""
        return {name: source.fresh(now) for name, source in self._sources.items()}

    def output(self, now):
        """Return the command to hold at ``now``: the active source's if fresh and the mixer
        is not :meth:`halted`, else None."""
        name = self.active_source
        if name is None or self.halted(now):
            return None
        return self._sources[name].get(now)
