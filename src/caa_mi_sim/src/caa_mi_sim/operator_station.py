"""What the simulated operator sees on the display and does with the joystick, free of ROS.

The simulated operator node (caa_mi_sim.ros.simulated_operator_node) and the lockstep trial
(caa_mi_sim.lockstep) both build the model (caa_mi_sim.operator_model) here, read the
display's laser view and goal status through it, and press the joystick it holds; only the
messages are theirs.
"""
import math
from dataclasses import dataclass

import numpy as np

from caa_mi.loa import Level
from caa_mi.validation import require_positive
from caa_mi_sim.operator_model import SimulatedOperator, StickMapping
from caa_mi_sim.operator_profile import (draw_profile, load_population, population_path,
                                         profile_from_yaml)

#: s a button press is held: a few Joy messages, as a person's press lasts.
PRESS_DURATION = 0.15


@dataclass
class SimulatedOperatorParameters:
    """The node's own parameters, defaults as in config/simulated_operator.yaml."""

    profile: str = ""
    population: str = ""          # a file, or a shipped name; "": the package's fitted one
    participant: int = 1
    population_seed: int = 0
    seed: int = 1
    joy_rate: float = 20.0        # Hz, as a joystick driver publishes
    head_pose_rate: float = 20.0  # Hz, the vision node's rate on a CPU
    front_sector: float = 0.5     # rad either side of ahead in which obstacles count
    map_frame: str = "map"
    base_frame: str = "base_link"

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        require_positive(self, ("joy_rate", "head_pose_rate", "front_sector"))
        return self


def load_profile(p):
    """The participant of :class:`SimulatedOperatorParameters` ``p``: its profile file, or
    participant ``p.participant`` drawn from the population. ValueError (PopulationError
    for the population file) says what is wrong."""
    if p.profile:
        try:
            with open(p.profile, encoding="utf-8") as stream:
                return profile_from_yaml(stream.read(), p.profile)
        except OSError as error:
            raise ValueError("%s: cannot read: %s" % (p.profile, error.strerror)) from None
    return draw_profile(load_population(population_path(p.population)), p.participant,
                        p.population_seed)


def make_operator(profile, names, positions, waypoint_radius, mapping, seed, source="waypoints"):
    """The model once the display shows what it needs: trial/info's waypoint ``names`` and
    the ``positions`` (x, y) the map shows (None until it shows them; no names: a
    secondary-task-only session, which needs none). None while something is missing;
    ValueError when the info names more waypoints than ``source`` shows."""
    names = list(names)
    if names and positions is None:
        return None
    if names and len(names) > len(positions):
        raise ValueError("trial/info names %d waypoints but %s shows %d"
                         % (len(names), source, len(positions)))
    stick = StickMapping(mapping.linear_scale, mapping.angular_scale, mapping.deadzone)
    waypoints = [(n, x, y) for n, (x, y) in zip(names, positions or [])]
    return SimulatedOperator(profile, waypoints, waypoint_radius, stick, seed)


def laser_clearances(ranges, angle_min, angle_increment, range_min, sector):
    """(front, left, right): m to the nearest return within ``sector`` rad of ahead, and
    in the next ``2 sector`` on either side, as the display's laser view shows them (inf
    where nothing is seen)."""
    ranges = np.asarray(ranges, dtype=float)
    angles = angle_min + np.arange(len(ranges)) * angle_increment
    seen = np.isfinite(ranges) & (ranges >= range_min)

    def nearest(mask):
        values = ranges[mask & seen]
        return float(values.min()) if values.size else math.inf

    return (nearest(np.abs(angles) <= sector),
            nearest((angles > sector) & (angles <= 3 * sector)),
            nearest((angles < -sector) & (angles >= -3 * sector)))


def newest_goal_status(statuses):
    """The status of the newest goal of ``statuses`` ((goal stamp s, status) pairs), or None
    when there is none. actionlib drops a finished goal from its list after a few seconds;
    the display keeps showing how it ended until the next goal, so a caller keeps the last
    one this gave."""
    newest = max(statuses, key=lambda s: s[0], default=None)
    return None if newest is None else newest[1]


def observe_goal_status(observation, msg):
    """Set ``observation.goal_status`` from an actionlib_msgs/GoalStatusArray ``msg``: the
    newest goal's status, left as it was when the list is empty (see
    :func:`newest_goal_status`)."""
    status = newest_goal_status((s.goal_id.stamp.to_sec(), s.status) for s in msg.status_list)
    if status is not None:
        observation.goal_status = status


def observe_scan(observation, msg, sector):
    """Set ``observation``'s front, left and right clearances from a sensor_msgs/LaserScan
    ``msg`` (see :func:`laser_clearances`)."""
    observation.front_clearance, observation.left_clearance, observation.right_clearance = \
        laser_clearances(msg.ranges, msg.angle_min, msg.angle_increment, msg.range_min, sector)


class Joystick:
    """The joystick the model holds: its axes and buttons as Joy carries them, with the
    teleop node's mapping (caa_mi.teleop.TeleopParameters)."""

    def __init__(self, mapping):
        self.mapping = mapping
        n_axes = max(mapping.linear_axis, mapping.angular_axis, 5) + 1
        n_buttons = max(mapping.button_teleop, mapping.button_autonomy, mapping.button_stop,
                        mapping.enable_button, 11) + 1
        self.axes = [0.0] * n_axes
        self.buttons = [0] * n_buttons
        self._held = None  # (button index, release time)

    def apply(self, action, now):
        """Move the sticks and press the button of ``action`` (a model Action) at ``now``;
        a press is held for PRESS_DURATION, and no second one starts meanwhile. Returns the
        Level whose button was pressed now, or None."""
        m = self.mapping
        self.axes[m.linear_axis] = action.linear_axis
        self.axes[m.angular_axis] = action.angular_axis
        if self._held is not None and now >= self._held[1]:
            self.buttons[self._held[0]] = 0
            self._held = None
        if action.button is None:
            return None
        index = {Level.STOP: m.button_stop, Level.TELEOP: m.button_teleop,
                 Level.AUTONOMY: m.button_autonomy}[action.button]
        if index < 0 or self._held is not None:
            return None
        self.buttons[index] = 1
        self._held = (index, now + PRESS_DURATION)
        return action.button


def head_pose_fields(found, yaw):
    """caa_mi_msgs/HeadPose's fields for the model's (face found, yaw in degrees), as the
    vision node reports them."""
    return {"face_found": found, "yaw": yaw, "pitch": 0.0 if found else math.nan,
            "roll": 0.0 if found else math.nan, "confidence": 0.9 if found else 0.0}
