"""The simulation bridge's timing and parameters, free of ROS: what fires when, how
simulation time is held to a real-time factor, and the bridge's status report."""
import math
from dataclasses import dataclass

from caa_mi.diagnostics import report
from caa_mi.validation import require_at_least, require_positive

#: Below this fraction of the asked real-time factor the bridge reports the machine as slow.
SLOW_PACE = 0.8


@dataclass
class BridgeParameters:
    """The bridge's own parameters, defaults as in config/sim.yaml."""

    world: str = ""
    real_time_factor: float = 1.0   # sim s per wall s; 0: as fast as the machine allows
    physics_timestep: float = 0.01  # s
    odometry_rate: float = 50.0     # Hz, odom, ground truth and tf
    clock_rate: float = 100.0       # Hz of /clock in sim time (at most one per physics step)
    odometry_noise: float = 0.0     # std of the velocity noise, as a fraction of it
    camera: bool = True
    gui: bool = False
    map_frame: str = "map"
    odom_frame: str = "odom"
    base_frame: str = "base_link"
    laser_frame: str = "laser"
    camera_frame: str = "camera_link"
    camera_optical_frame: str = "camera_optical_frame"  # the image's frame (z forward)
    publish_direct: bool = True     # write clock, odom, tf, scan in the stepping thread

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        require_at_least(self, ("real_time_factor",), 0, "0 runs as fast as possible")
        require_positive(self, ("physics_timestep", "odometry_rate", "clock_rate"))
        if not 0 <= self.odometry_noise < 1:
            raise ValueError("parameter odometry_noise must be in [0, 1)")
        return self


class Schedule:
    """Fires every ``period`` of simulation time, at t = 0, period, 2 period, ..."""

    def __init__(self, rate):
        self.period = 1.0 / rate
        self.next = 0.0

    def due(self, now):
        """True when the schedule fires at ``now`` (s); a late call fires once and skips the
        missed slots rather than bursting to catch up."""
        if now + 1e-9 < self.next:
            return False
        self.next += self.period * max(1, math.floor((now - self.next) / self.period + 1e-9) + 1)
        return True


class Pacer:
    """Holds simulation time to ``real_time_factor`` x wall time (0: no pacing at all).

    A pacer that falls more than ``max_lag`` wall seconds behind (the machine is too slow)
    starts again from now instead of racing to catch up.
    """

    def __init__(self, real_time_factor, max_lag=0.5):
        self.real_time_factor = real_time_factor
        self.max_lag = max_lag
        self._origin = None

    def restart(self):
        """Count from the next call on (after a pause, a reset or a change of pace)."""
        self._origin = None

    def delay(self, sim_now, wall_now):
        """Wall seconds to wait before simulating past ``sim_now`` (0 for none)."""
        if self.real_time_factor <= 0:
            return 0.0
        if self._origin is None:
            self._origin = (sim_now, wall_now)
            return 0.0
        ahead = (sim_now - self._origin[0]) / self.real_time_factor - (wall_now - self._origin[1])
        if ahead < -self.max_lag:
            self._origin = (sim_now, wall_now)
            return 0.0
        return max(0.0, ahead)


def bridge_report(asked_pace, pace, paused, collisions, commanded, camera):
    """The bridge's diagnostics: real-time factor asked and achieved (sim s per wall s over
    the last period; asked 0 means as fast as possible), paused, collisions so far, whether
    a velocity command is in force, camera on."""
    problems = []
    if paused:
        problems.append("paused")
    elif asked_pace > 0 and pace < SLOW_PACE * asked_pace:
        problems.append("running at %.2fx of the %.2fx asked: the machine is too slow"
                        % (pace, asked_pace))
    return report("caa_mi_sim: bridge", problems, "running at %.2fx" % pace,
                  real_time_factor=pace, real_time_factor_asked=asked_pace, paused=paused,
                  collisions=collisions, commanded=commanded, camera=camera)
