"""The controller's inputs as the latest value of each signal, with timeouts.

The controller node fills a :class:`TickSampler` from its subscriptions and samples it at
every tick; the offline replay fills one from a rosbag in time order, so a replayed trial
sees exactly what the node saw.
"""
import dataclasses
import math
from dataclasses import dataclass

from caa_mi.availability import AvailabilityState
from caa_mi.controller import TickInput
from caa_mi.latest import LatestValue
from caa_mi.validation import require_positive

# actionlib_msgs/GoalStatus's codes that the core reads (the ROS-free core has no actionlib).
GOAL_STATUS_ACTIVE = 1
GOAL_STATUS_ABORTED = 4
#: The largest head yaw an availability message can mean (deg): beyond it the value is junk.
AVAILABILITY_MAX_DEG = 180.0


def command_speed(value):
    """The forward speed a controller reads from a command: a NaN or infinite one is zero,
    as the base treats it (it rejects the command and stops). Live node and bag replay
    both read commands through this."""
    value = float(value)
    return value if math.isfinite(value) else 0.0


def availability_problem(state, cognitive_availability):
    """Why an Availability message does not give a usable value, or None when it does.

    A state outside :class:`caa_mi.availability.AvailabilityState`, UNKNOWN, or a value
    that is not a finite number of degrees in [0, AVAILABILITY_MAX_DEG] all make
    availability unknown.
    """
    if state not in tuple(AvailabilityState):
        return "state %r is not %s" % (state, ", ".join(
            "%s (%d)" % (s.name, s.value) for s in AvailabilityState))
    if state == AvailabilityState.UNKNOWN:
        return "the availability node reports UNKNOWN (no camera frames)"
    value = float(cognitive_availability)
    if not math.isfinite(value):
        return "cognitive_availability %r is not a finite number" % value
    if not 0.0 <= value <= AVAILABILITY_MAX_DEG:
        return "cognitive_availability %g deg is outside [0, %g]" % (value, AVAILABILITY_MAX_DEG)
    return None


@dataclass
class SamplerTimeouts:
    """How long each input stays valid without a new message (s)."""

    command_timeout: float = 0.5       # cmd_vel, cmd_vel_expert: then read as zero
    goal_status_timeout: float = 1.0   # the expert's status: then its goal is not ACTIVE
    availability_timeout: float = 1.0  # availability: then unknown

    def validate(self):
        """Raise ValueError naming the first timeout out of range."""
        require_positive(self, [f.name for f in dataclasses.fields(self)])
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
        self.availability_problem = None  # why the last availability message was unusable

    def set_goal_statuses(self, statuses, stamp):
        """Record the status codes of an actionlib GoalStatusArray."""
        self.goal_active.set(any(s == GOAL_STATUS_ACTIVE for s in statuses), stamp)

    def set_command(self, latest, value, stamp):
        """Record a velocity command's forward speed in ``latest`` (v_expert or v_cmd)."""
        latest.set(command_speed(value), stamp)

    def set_availability(self, state, cognitive_availability, stamp):
        """Record a caa_mi_msgs/Availability; see :func:`availability_problem` for what
        reads as unknown."""
        self.availability_problem = availability_problem(state, cognitive_availability)
        self.availability.set(math.nan if self.availability_problem
                              else float(cognitive_availability), stamp)

    def expert_silent(self, now):
        """True when the expert's goal status has not come for its timeout: without it the
        AI never has an active goal, so it never decides."""
        return not self.goal_active.fresh(now)

    def availability_unknown_reason(self, now, topic="availability"):
        """Why availability is unknown at ``now`` (None when it is known)."""
        value = self.availability.get(now)
        if value is None:
            return "nothing on %s for %.1f s" % (topic, self.availability.timeout)
        if math.isnan(value):
            return self.availability_problem
        return None

    def sample(self, now):
        """Return the :class:`caa_mi.controller.TickInput` at ``now``."""
        availability = self.availability.get(now)
        if availability is not None and math.isnan(availability):
            availability = None
        return TickInput(t=now, v_expert=self.v_expert.get(now, 0.0),
                         v_cmd=self.v_cmd.get(now, 0.0),
                         goal_active=self.goal_active.get(now, False),
                         loa=self.loa.get(now), availability=availability)
