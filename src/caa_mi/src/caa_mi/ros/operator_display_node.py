"""The operator display node: the LOA and the robot's status as text for rviz.

Debian's rviz has no overlay plugin, so the status is a text marker that floats above the
robot (frame-locked to ~robot_frame), coloured by the level of autonomy.

Subscribes: loa_state (caa_mi_msgs/LoaState), odom (nav_msgs/Odometry: the speed),
move_base/status (actionlib_msgs/GoalStatusArray: the newest goal's status and text, kept
after move_base drops a finished goal from the array), plan (nav_msgs/Path: the robot's
global plan; display.launch remaps it, e.g. to move_base/GlobalPlanner/plan for a real
move_base).
Publishes ~plan (nav_msgs/Path, latched: the plan relayed under one name, so that one rviz
configuration fits every planner) and, at ~rate: ~status (visualization_msgs/Marker, TEXT_VIEW_FACING in ~robot_frame:
LOA and who switched last, speed in m/s, navigation goal status) and ~footprint
(geometry_msgs/PolygonStamped in ~robot_frame, ~footprint_length x ~footprint_width).
Every stamp is the current ROS time (simulation time under /use_sim_time).
Parameters: see config/operator_display.yaml.
"""
import threading

import rospy
from actionlib_msgs.msg import GoalStatusArray
from caa_mi_msgs.msg import LoaState
from geometry_msgs.msg import Point32, PolygonStamped
from nav_msgs.msg import Odometry, Path
from visualization_msgs.msg import Marker

from caa_mi.display import (GoalMemory, OperatorDisplayParameters, footprint_corners,
                            planar_speed, status_text)
from caa_mi.ros.master_watch import init_node
from caa_mi.ros.params import exit_on_help, read_parameters


class OperatorDisplayNode:
    """Keeps the latest LOA, speed and goal status and republishes them as rviz shapes."""

    def __init__(self):
        self.p = p = read_parameters(OperatorDisplayParameters)
        self._corners = footprint_corners(p.footprint_length, p.footprint_width)
        # Callbacks run on rospy's subscriber threads and the timer on its own: the lock
        # keeps one tick from reading a half-updated state.
        self._lock = threading.Lock()
        self._loa = None          # (level, initiator) of the last LoaState
        self._speed = None        # (speed, receipt time)
        self._goals = GoalMemory()
        self._goal = None         # ((status, text) or None, receipt time) of the last array
        self._pub_status = rospy.Publisher("~status", Marker, queue_size=1)
        self._pub_footprint = rospy.Publisher("~footprint", PolygonStamped, queue_size=1)
        rospy.Subscriber("loa_state", LoaState, self._on_loa, queue_size=1)
        rospy.Subscriber("odom", Odometry, self._on_odom, queue_size=1)
        rospy.Subscriber("move_base/status", GoalStatusArray, self._on_goal_status,
                         queue_size=1)
        plan = rospy.Publisher("~plan", Path, queue_size=1, latch=True)
        rospy.Subscriber("plan", Path, plan.publish, queue_size=1)
        self._timer = rospy.Timer(rospy.Duration(1.0 / p.rate), self._tick)

    def _on_loa(self, msg):
        with self._lock:
            self._loa = (msg.level, msg.initiator)

    def _on_odom(self, msg):
        v = msg.twist.twist.linear
        with self._lock:
            self._speed = (planar_speed(v.x, v.y), rospy.get_time())

    def _on_goal_status(self, msg):
        statuses = [(s.goal_id.stamp.to_sec(), s.status, s.text) for s in msg.status_list]
        with self._lock:
            self._goal = (self._goals.update(statuses), rospy.get_time())

    def _fresh(self, received, now):
        # Receipt times, not header stamps: a publisher with a bad clock must not make the
        # display claim that a live robot has no odometry.
        return received is not None and now - received[1] <= self.p.timeout

    def current_text(self):
        """The StatusText for what has been received so far."""
        now = rospy.get_time()
        with self._lock:
            loa, speed, goal = self._loa, self._speed, self._goal
        level, initiator = loa if loa is not None else (None, None)
        speed = speed[0] if self._fresh(speed, now) else None
        navigation = self._fresh(goal, now)
        status, text = goal[0] if navigation and goal[0] is not None else (None, "")
        return status_text(level, initiator, speed, status, text, navigation)

    def _tick(self, _event):
        stamp = rospy.Time.now()
        self._pub_status.publish(self._marker(self.current_text(), stamp))
        self._pub_footprint.publish(self._footprint(stamp))

    def _marker(self, status, stamp):
        p = self.p
        m = Marker()
        m.header.stamp = stamp
        m.header.frame_id = p.robot_frame
        m.ns = "operator_display"
        m.id = 0
        m.type = Marker.TEXT_VIEW_FACING
        m.action = Marker.ADD
        m.pose.position.z = p.text_z
        m.pose.orientation.w = 1.0
        m.scale.z = p.text_height
        m.color.r, m.color.g, m.color.b, m.color.a = status.colour
        # rviz centres a text marker on its position, which in the operator's top-down view
        # puts the text over the robot and hides its footprint. Empty lines below the text
        # move it up by half a line each: with as many as it has lines, plus three, its
        # bottom edge is 1.5 lines above the position, clear of the footprint at any yaw
        # for the default sizes; and on screen it stays above the robot as the robot turns.
        m.text = status.text + "\n" * (len(status.lines) + 3)
        # Frame-locked: rviz moves the text with the robot between our (slow) updates.
        m.frame_locked = True
        # A few periods of lifetime: the text disappears when this node dies instead of
        # showing a frozen LOA, but one late message does not make it flicker.
        m.lifetime = rospy.Duration(max(1.0, 3.0 / p.rate))
        return m

    def _footprint(self, stamp):
        msg = PolygonStamped()
        msg.header.stamp = stamp
        msg.header.frame_id = self.p.robot_frame
        msg.polygon.points = [Point32(x, y, 0.0) for x, y in self._corners]
        return msg


def main():
    """Run the operator display node until shutdown."""
    exit_on_help(__doc__)
    init_node("operator_display")
    OperatorDisplayNode()
    rospy.spin()
