"""The robot base's velocity interface: command checks, timeout and acceleration limits."""
import math
import time
from dataclasses import dataclass

from caa_mi.latest import LatestValue
from caa_mi.validation import require_positive


@dataclass
class DriveParameters:
    """Limits of a Husky-class differential drive (husky_control's defaults)."""

    max_linear: float = 1.0          # m/s; larger commands are clipped
    max_angular: float = 2.0         # rad/s
    linear_acceleration: float = 3.0   # m/s^2
    angular_acceleration: float = 6.0  # rad/s^2
    command_timeout: float = 0.5     # s: an older command stops the robot
    absurd_factor: float = 10.0      # commands beyond factor x max are rejected, not clipped

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        require_positive(self, ("max_linear", "max_angular", "linear_acceleration", "angular_acceleration",
                     "command_timeout", "absurd_factor"))
        return self


class DifferentialDrive:
    """Turns (possibly bad, possibly stale) Twist commands into wheel-feasible velocities."""

    def __init__(self, parameters=None):
        self.p = (parameters or DriveParameters()).validate()
        self._target = LatestValue(self.p.command_timeout)
        self._wall_stamp = -math.inf
        self.velocity = (0.0, 0.0)

    def command(self, linear, angular, now, wall=None):
        """Accept a command at sim time ``now`` (and wall time ``wall``, monotonic s);
        return None, or the reason it was rejected.

        A rejected command (NaN, inf, absurdly large) stops the robot.
        """
        self._wall_stamp = time.monotonic() if wall is None else wall
        reason = None
        if not (math.isfinite(linear) and math.isfinite(angular)):
            reason = "not finite (linear %r, angular %r)" % (linear, angular)
        elif (abs(linear) > self.p.absurd_factor * self.p.max_linear
              or abs(angular) > self.p.absurd_factor * self.p.max_angular):
            reason = "absurd (linear %.3g m/s, angular %.3g rad/s)" % (linear, angular)
        self._target.set((0.0, 0.0) if reason else
                         (max(-self.p.max_linear, min(self.p.max_linear, linear)),
                          max(-self.p.max_angular, min(self.p.max_angular, angular))), now)
        return reason

    def resume(self, wall=None):
        """After a pause, in which sim time stood still while the command aged: a command
        older than command_timeout in wall time stops the robot, as a stale one does."""
        wall = time.monotonic() if wall is None else wall
        if wall - self._wall_stamp > self.p.command_timeout:
            self._target.clear()

    def commanded(self, now):
        """Whether a command is in force at sim time ``now`` (not yet timed out)."""
        return self._target.fresh(now)

    def stop(self):
        """Forget the command and stand still at once (reset, teleport)."""
        self._target.clear()
        self.velocity = (0.0, 0.0)

    def update(self, now, dt):
        """Advance by ``dt`` toward the command (zero when stale); return (linear, angular)."""
        target = self._target.get(now, (0.0, 0.0))

        def approach(current, goal, rate):
            step = rate * dt
            return goal if abs(goal - current) <= step else current + math.copysign(step,
                                                                                     goal - current)
        self.velocity = (approach(self.velocity[0], target[0], self.p.linear_acceleration),
                         approach(self.velocity[1], target[1], self.p.angular_acceleration))
        return self.velocity
