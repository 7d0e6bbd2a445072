"""The robot base's velocity interface: command checks, timeout and acceleration limits."""
import math
from dataclasses import dataclass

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
        self._target = (0.0, 0.0)
        self._stamp = -math.inf
        self.velocity = (0.0, 0.0)

    def command(self, linear, angular, now):
        """Accept a command at ``now``; return None, or the reason it was rejected.

        A rejected command (NaN, inf, absurdly large) stops the robot.
        """
        reason = None
        if not (math.isfinite(linear) and math.isfinite(angular)):
            reason = "not finite (linear %r, angular %r)" % (linear, angular)
        elif (abs(linear) > self.p.absurd_factor * self.p.max_linear
              or abs(angular) > self.p.absurd_factor * self.p.max_angular):
            reason = "absurd (linear %.3g m/s, angular %.3g rad/s)" % (linear, angular)
        if reason:
            self._target = (0.0, 0.0)
        else:
            self._target = (max(-self.p.max_linear, min(self.p.max_linear, linear)),
                            max(-self.p.max_angular, min(self.p.max_angular, angular)))
        self._stamp = now
        return reason

    def stop(self):
        """Forget the command and stand still at once (reset, teleport)."""
        self._target = (0.0, 0.0)
        self._stamp = -math.inf
        self.velocity = (0.0, 0.0)

    def update(self, now, dt):
        """Advance by ``dt`` toward the command (zero when stale); return (linear, angular)."""
        target = self._target if now - self._stamp <= self.p.command_timeout else (0.0, 0.0)

        def approach(current, goal, rate):
            step = rate * dt
            return goal if abs(goal - current) <= step else current + math.copysign(step,
                                                                                     goal - current)
        self.velocity = (approach(self.velocity[0], target[0], self.p.linear_acceleration),
                         approach(self.velocity[1], target[1], self.p.angular_acceleration))
        return self.velocity
