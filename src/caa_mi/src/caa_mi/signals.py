"""The controller's inputs as the latest value of each signal, with timeouts.

The controller node fills a :class:`TickSampler` from its subscriptions and samples it at
every tick; the offline replay fills one from a rosbag in time order, so a replayed trial
sees exactly what the node saw.
"""
import dataclasses
import math
from dataclasses import dataclass

from caa_mi.controller import TickInput

GOAL_STATUS_ACTIVE = 1  # actionlib_msgs/GoalStatus.ACTIVE
AVAILABILITY_UNKNOWN = 0  # caa_mi_msgs/Availability.UNKNOWN


class LatestValue:
    """The last value of one signal and when it came; stale after ``timeout`` seconds."""

    def __init__(self, timeout=math.inf):
        self.timeout = timeout
        self.value = None
        self.stamp = -math.inf

    def set(self, value, stamp):
        """Record ``value`` received at ``stamp`` (s)."""
        self.value = value
        self.stamp = stamp

    def get(self, now, default=None):
        """The value if it is at most ``timeout`` old at ``now``, else ``default``."""
        if self.value is None or now - self.stamp > self.timeout:
            return default
        return self.value


@dataclass
class SamplerTimeouts:
    """How long each input stays valid without a new message (s)."""

    command_timeout: float = 0.5       # cmd_vel, cmd_vel_expert: then read as zero
    goal_status_timeout: float = 1.0   # the expert's status: then its goal is not ACTIVE
    availability_timeout: float = 1.0  # availability: then unknown

    def validate(self):
        """Raise ValueError naming the first timeout out of range."""
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if not value > 0:
                raise ValueError("parameter %s = %r is out of range: it must be > 0"
                                 % (f.name, value))
        return self


class TickSampler:
    """Latest expert and robot commands, goal status, LOA and availability."""

    def __init__(self, timeouts=None):
        timeouts = (timeouts or SamplerTimeouts()).validate()
        self.v_expert = LatestValue(timeouts.command_timeout)
        self.v_cmd = LatestValue(timeouts.command_timeout)
        self.goal_active = LatestValue(timeouts.goal_status_timeout)
        self.loa = LatestValue()  # latched by the mixer: never stale
        self.availability = LatestValue(timeouts.availability_timeout)

    def set_goal_statuses(self, statuses, stamp):
        """Record the status codes of an actionlib GoalStatusArray."""
        self.goal_active.set(any(s == GOAL_STATUS_ACTIVE for s in statuses), stamp)

    def set_availability(self, state, cognitive_availability, stamp):
        """Record a caa_mi_msgs/Availability; state UNKNOWN or a NaN value reads as unknown."""
        known = state != AVAILABILITY_UNKNOWN and math.isfinite(cognitive_availability)
        self.availability.set(float(cognitive_availability) if known else math.nan, stamp)

    def sample(self, now):
        """Return the :class:`caa_mi.controller.TickInput` at ``now``."""
        availability = self.availability.get(now)
        if availability is not None and math.isnan(availability):
            availability = None
        return TickInput(t=now, v_expert=self.v_expert.get(now, 0.0),
                         v_cmd=self.v_cmd.get(now, 0.0),
                         goal_active=self.goal_active.get(now, False),
                         loa=self.loa.get(now), availability=availability)
