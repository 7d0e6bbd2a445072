"""What a move_base node does around its Navigator at each control cycle, free of ROS.

The node (caa_mi_sim.ros.move_base_node) and the lockstep trial (caa_mi_sim.lockstep) both
feed a :class:`MoveBase` what they receive (the map, the latest scan, odometry, the action
server's goal and preempt callbacks) and act on what it returns; the action server itself,
tf and the messages stay theirs.
"""
import enum
import math

import numpy as np

from caa_mi_sim.navigation.costmap import Costmap
from caa_mi_sim.navigation.local_planner import LocalPlanner
from caa_mi_sim.navigation.navigator import Navigator


class Request(enum.Enum):
    """What the action server asked for since the last control cycle."""

    GOAL = "goal"        # a new goal to accept (it preempts the current one)
    PREEMPT = "preempt"  # cancel the current goal


class MoveBase:
    """One navigation's map, scan, velocity and pending action requests.

    window_from_command: the expert, which never drives, takes its own last command as its
    velocity: it shows what an ideal robot would do, not a window around the real robot's
    stall. Otherwise the velocity is odometry's.
    """

    def __init__(self, navigator_parameters, local_parameters, costmap_parameters,
                 window_from_command=False):
        self.navigator_parameters = navigator_parameters
        self.local_parameters = local_parameters
        self.costmap_parameters = costmap_parameters
        self.window_from_command = bool(window_from_command)
        self.navigator = None
        self.map_problem = None  # why the last map was rejected
        self._scan = None
        self._velocity = (0.0, 0.0)
        self._commanded = (0.0, 0.0)
        self._was_active = False
        # The action server calls back with its own lock held: its callbacks only raise
        # these flags, and the control cycle acts on them (see take_request).
        self._goal_pending = False
        self._preempt_pending = False

    # --- inputs ------------------------------------------------------------------------

    def set_map(self, data, width, height, resolution, origin, source="map"):
        """A new map (an OccupancyGrid's data, size, resolution and origin (x, y)) from
        topic ``source``: a new navigator over it. A bad map raises ValueError saying why,
        and the navigator (if any) keeps the map it had."""
        try:
            if len(data) != width * height:
                raise ValueError("%d cells for %d x %d" % (len(data), width, height))
            cells = np.asarray(data, dtype=np.int16).reshape(height, width)
            costmap = Costmap(cells, resolution, origin, self.costmap_parameters)
        except ValueError as error:
            self.map_problem = "the map on %s was rejected: %s" % (source, error)
            raise ValueError(self.map_problem) from None
        self.navigator = Navigator(costmap, LocalPlanner(self.local_parameters),
                                   self.navigator_parameters)
        self.map_problem = None

    def no_map_reason(self, source="map"):
        """Why a goal cannot be planned for want of a map, or None when there is one."""
        if self.navigator is not None:
            return None
        return self.map_problem or "no map yet on %s" % source

    def set_scan(self, scan):
        """The latest scan (any LaserScan-like object); integrated at the next cycle, the
        newest first."""
        self._scan = scan

    def take_scan(self):
        """The scan received since the last cycle (None if none), forgotten once taken."""
        scan, self._scan = self._scan, None
        return scan

    def set_odometry(self, linear, angular):
        """The robot's velocity (v, w) from odometry."""
        self._velocity = (linear, angular)

    def flag_goal(self):
        """The action server has a new goal."""
        self._goal_pending = True

    def flag_preempt(self):
        """The action server was asked to cancel the current goal."""
        self._preempt_pending = True

    def take_request(self):
        """The :class:`Request` to act on now (a new goal wins, and also answers a preempt
        raised with it), or None; forgotten once taken."""
        if self._goal_pending:
            self._goal_pending = self._preempt_pending = False
            return Request.GOAL
        if self._preempt_pending:
            self._preempt_pending = False
            return Request.PREEMPT
        return None

    # --- the cycle ---------------------------------------------------------------------

    def integrate_scan(self, scan, origin):
        """Mark and clear ``scan`` in the costmap, taken from ``origin`` (x, y, yaw of the
        scan's frame on the map)."""
        x, y, yaw = origin
        angles = scan.angle_min + np.arange(len(scan.ranges)) * scan.angle_increment + yaw
        self.navigator.costmap.update_from_scan((x, y), angles, scan.ranges, scan.range_min,
                                                scan.range_max)

    def start_goal(self, x, y, yaw, pose, now):
        """Start the goal (x, y, yaw) from ``pose`` at ``now``: the navigator's Step, or
        None with the reason when the position is not finite (the goal is then aborted)."""
        if not all(math.isfinite(v) for v in (x, y)):
            return None, "the goal's position is not finite"
        return self.navigator.set_goal(x, y, yaw, pose, now), ""

    def cancel(self):
        """Drop the current goal (it was preempted)."""
        if self.navigator is not None:
            self.navigator.cancel()

    def idle(self):
        """The cycle found no active goal: True the first time after one was active (the
        robot must then be sent a zero command once)."""
        stop = self._was_active
        self._was_active = False
        return stop

    def update(self, pose, now):
        """One cycle of the active goal at ``pose``: (the navigator's Step, whether its path
        changed, so the plan is published again)."""
        self._was_active = True
        before = self.navigator.path
        velocity = self._commanded if self.window_from_command else self._velocity
        step = self.navigator.update(pose, velocity, now)
        self._commanded = (step.linear, step.angular)
        return step, self.navigator.path is not before
