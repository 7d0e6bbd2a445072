"""A navigation node with move_base's interface (Debian packages no move_base).

Action: move_base_msgs/MoveBase on the node's namespace (~goal, ~cancel, ~status, ~result,
~feedback); the status text says why a goal was aborted. Subscribes: move_base_simple/goal
(geometry_msgs/PoseStamped, turned into an action goal as move_base does), map
(nav_msgs/OccupancyGrid), scan (sensor_msgs/LaserScan), odom (nav_msgs/Odometry; not
with ~window_from_command), tf.
Publishes: cmd_vel (geometry_msgs/Twist), ~plan (nav_msgs/Path), ~current_goal
(geometry_msgs/PoseStamped). Services: ~make_plan (nav_msgs/GetPlan), ~clear_costmaps
(std_srvs/Empty).
With ~follow set to another navigation's namespace (e.g. move_base) it also executes every
goal and cancel sent to that one: this is how the expert shadows the robot's navigation.
Parameters: see config/move_base.yaml.
"""
import math
import threading

import actionlib
import rospy
import tf2_geometry_msgs  # noqa: F401  (registers PoseStamped with tf2)
import tf2_ros
from actionlib_msgs.msg import GoalID
from geometry_msgs.msg import PoseStamped, Twist
from move_base_msgs.msg import (MoveBaseAction, MoveBaseActionGoal, MoveBaseFeedback,
                                MoveBaseResult)
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from nav_msgs.srv import GetPlan, GetPlanResponse
from sensor_msgs.msg import LaserScan
from std_srvs.srv import Empty, EmptyResponse

import numpy as np

from caa_mi.ros.master_watch import init_node
from caa_mi.ros.params import exit_on_help, private_param, read_parameters
from caa_mi_sim.navigation.costmap import Costmap, CostmapParameters
from caa_mi_sim.navigation.local_planner import LocalPlanner, LocalPlannerParameters
from caa_mi_sim.navigation.navigator import (GoalState, Navigator, NavigatorParameters,
                                             goal_yaw)
from caa_mi_sim.ros.convert import yaw_of, yaw_quaternion


class MoveBaseNode:
    """Costmap, planners and the MoveBase action server around the navigation core."""

    def __init__(self):
        self.nav_p = read_parameters(NavigatorParameters)
        self.local_p = read_parameters(LocalPlannerParameters)
        self.costmap_p = read_parameters(CostmapParameters)
        self.global_frame = private_param("global_frame", "map")
        self.base_frame = private_param("robot_base_frame", "base_link")
        self._lock = threading.RLock()
        self.navigator = None
        self._map_problem = None  # why the last map was rejected
        self._scan = None
        self._velocity = (0.0, 0.0)
        self._commanded = (0.0, 0.0)
        # The expert, which never drives, takes its own last command as its velocity: it
        # shows what an ideal robot would do, not a window around the real robot's stall.
        self.window_from_command = bool(private_param("window_from_command", False))
        self._was_active = False
        self.tf = tf2_ros.Buffer()
        self._tf_listener = tf2_ros.TransformListener(self.tf)
        self.pub_cmd = rospy.Publisher("cmd_vel", Twist, queue_size=5)
        self.pub_plan = rospy.Publisher("~plan", Path, queue_size=1, latch=True)
        self.pub_goal = rospy.Publisher("~current_goal", PoseStamped, queue_size=1, latch=True)
        self.pub_own_goal = rospy.Publisher("~goal", MoveBaseActionGoal, queue_size=5)
        self.pub_own_cancel = rospy.Publisher("~cancel", GoalID, queue_size=5)
        self.server = actionlib.SimpleActionServer(rospy.get_name(), MoveBaseAction,
                                                   auto_start=False)
        # The server calls back with its own lock held: the callbacks only raise flags, and
        # the control loop acts on them, so the two locks are never taken in both orders.
        self._goal_pending = False
        self._preempt_pending = False
        self.server.register_goal_callback(self._flag_goal)
        self.server.register_preempt_callback(self._flag_preempt)
        rospy.Subscriber("map", OccupancyGrid, self._on_map, queue_size=1)
        rospy.Subscriber("scan", LaserScan, self._on_scan, queue_size=1)
        if not self.window_from_command:  # the expert has no use for 50 Hz odometry
            rospy.Subscriber("odom", Odometry, self._on_odom, queue_size=1)
        if private_param("subscribe_simple_goal", True):
            rospy.Subscriber("move_base_simple/goal", PoseStamped, self._on_simple_goal)
        follow = private_param("follow", "")
        if follow:
            rospy.Subscriber(follow + "/goal", MoveBaseActionGoal, self.pub_own_goal.publish)
            rospy.Subscriber(follow + "/cancel", GoalID, self.pub_own_cancel.publish)
        rospy.Service("~make_plan", GetPlan, self._on_make_plan)
        rospy.Service("~clear_costmaps", Empty, self._on_clear)
        self.server.start()
        self._timer = rospy.Timer(rospy.Duration(1.0 / self.nav_p.controller_frequency),
                                  self._control)
        rospy.loginfo("%s: waiting for %s", rospy.get_name(), rospy.resolve_name("map"))

    # --- inputs ------------------------------------------------------------------------

    def _on_map(self, msg):
        info = msg.info
        try:
            if len(msg.data) != info.width * info.height:
                raise ValueError("%d cells for %d x %d" % (len(msg.data), info.width,
                                                            info.height))
            cells = np.asarray(msg.data, dtype=np.int16).reshape(info.height, info.width)
            origin = (info.origin.position.x, info.origin.position.y)
            costmap = Costmap(cells, info.resolution, origin, self.costmap_p)
        except ValueError as error:
            # A bad map is rejected; the node goes on serving with the map it had (if any).
            self._map_problem = "the map on %s was rejected: %s" % (rospy.resolve_name("map"),
                                                                    error)
            rospy.logerr("%s: %s%s", rospy.get_name(), self._map_problem,
                         "; keeping the previous map" if self.navigator else "")
            return
        with self._lock:
            self.navigator = Navigator(costmap, LocalPlanner(self.local_p), self.nav_p)
            self._map_problem = None
        rospy.loginfo("%s: map %dx%d at %.3f m", rospy.get_name(), info.width, info.height,
                      info.resolution)

    def _on_scan(self, msg):
        self._scan = msg  # integrated at the controller's rate, newest first

    def _on_odom(self, msg):
        self._velocity = (msg.twist.twist.linear.x, msg.twist.twist.angular.z)

    def _on_simple_goal(self, msg):
        goal = MoveBaseActionGoal()
        goal.header.stamp = rospy.Time.now()
        goal.goal.target_pose = msg
        self.pub_own_goal.publish(goal)

    def _robot_pose(self):
        t = self.tf.lookup_transform(self.global_frame, self.base_frame, rospy.Time(0),
                                     rospy.Duration(0.2))
        tr = t.transform
        return tr.translation.x, tr.translation.y, yaw_of(tr.rotation)

    def _integrate_scan(self):
        scan, self._scan = self._scan, None
        if scan is None:
            return
        try:
            t = self.tf.lookup_transform(self.global_frame, scan.header.frame_id, rospy.Time(0),
                                         rospy.Duration(0.1))
        except (tf2_ros.LookupException, tf2_ros.ExtrapolationException,
                tf2_ros.ConnectivityException) as error:
            rospy.logwarn_throttle(5.0, "%s: scan dropped, no transform: %s"
                                   % (rospy.get_name(), error))
            return
        yaw = yaw_of(t.transform.rotation)
        angles = scan.angle_min + np.arange(len(scan.ranges)) * scan.angle_increment + yaw
        self.navigator.costmap.update_from_scan(
            (t.transform.translation.x, t.transform.translation.y), angles, scan.ranges,
            scan.range_min, scan.range_max)

    # --- the action --------------------------------------------------------------------

    def _flag_goal(self):
        self._goal_pending = True

    def _flag_preempt(self):
        self._preempt_pending = True

    def _start_goal(self):
        """Accept the pending goal and plan for it (called with self._lock held)."""
        goal = self.server.accept_new_goal().target_pose
        if self.navigator is None:
            self.server.set_aborted(MoveBaseResult(), self._map_problem or "no map yet on %s"
                                    % rospy.resolve_name("map"))
            return
        q = goal.pose.orientation
        try:
            goal_yaw(q.x, q.y, q.z, q.w)  # checked before tf transforms a bad one
        except ValueError as error:
            rospy.logwarn("%s: goal aborted: %s", rospy.get_name(), error)
            self.server.set_aborted(MoveBaseResult(), str(error))
            return
        try:
            if goal.header.frame_id not in ("", self.global_frame):
                goal = self.tf.transform(goal, self.global_frame, rospy.Duration(0.5))
            pose = self._robot_pose()
        except (tf2_ros.LookupException, tf2_ros.ExtrapolationException,
                tf2_ros.ConnectivityException) as error:
            self.server.set_aborted(MoveBaseResult(), "no transform: %s" % error)
            return
        p = goal.pose
        x, y = p.position.x, p.position.y
        if not all(math.isfinite(v) for v in (x, y)):
            self.server.set_aborted(MoveBaseResult(), "the goal's position is not finite")
            return
        q = p.orientation
        yaw = goal_yaw(q.x, q.y, q.z, q.w)
        step = self.navigator.set_goal(x, y, yaw, pose, rospy.get_time())
        goal.header.frame_id = self.global_frame
        self.pub_goal.publish(goal)
        if step.status == GoalState.ABORTED:
            rospy.logwarn("%s: goal (%.2f, %.2f) aborted: %s", rospy.get_name(), x, y,
                          step.reason)
            self.server.set_aborted(MoveBaseResult(), step.reason)
            return
        rospy.loginfo("%s: new goal (%.2f, %.2f, %.2f)", rospy.get_name(), x, y, yaw)
        self._publish_plan()

    def _preempt(self):
        if self.navigator is not None:
            self.navigator.cancel()
        self.server.set_preempted(MoveBaseResult(), "cancelled")
        self.pub_cmd.publish(Twist())

    def _path_message(self, points):
        path = Path()
        path.header.stamp = rospy.Time.now()
        path.header.frame_id = self.global_frame
        for x, y in points:
            pose = PoseStamped()
            pose.header = path.header
            pose.pose.position.x, pose.pose.position.y = x, y
            pose.pose.orientation.w = 1.0
            path.poses.append(pose)
        return path

    def _publish_plan(self):
        self.pub_plan.publish(self._path_message(self.navigator.path or []))

    def _control(self, _event):
        with self._lock:
            if self._goal_pending:
                self._goal_pending = self._preempt_pending = False
                self._start_goal()
            elif self._preempt_pending:
                self._preempt_pending = False
                if self.server.is_active():
                    self._preempt()
            if self.navigator is None:
                return
            self._integrate_scan()
            if not self.server.is_active():
                if self._was_active:
                    self.pub_cmd.publish(Twist())
                self._was_active = False
                return
            self._was_active = True
            try:
                pose = self._robot_pose()
            except (tf2_ros.LookupException, tf2_ros.ExtrapolationException,
                    tf2_ros.ConnectivityException) as error:
                rospy.logwarn_throttle(5.0, "%s: no robot pose, stopping: %s"
                                       % (rospy.get_name(), error))
                self.pub_cmd.publish(Twist())
                return
            before = self.navigator.path
            velocity = self._commanded if self.window_from_command else self._velocity
            step = self.navigator.update(pose, velocity, rospy.get_time())
            self._commanded = (step.linear, step.angular)
            if self.navigator.path is not before:
                self._publish_plan()
            cmd = Twist()
            cmd.linear.x, cmd.angular.z = step.linear, step.angular
            self.pub_cmd.publish(cmd)
            if step.reason and step.status == GoalState.ACTIVE:
                rospy.loginfo_throttle(5.0, "%s: %s" % (rospy.get_name(), step.reason))
            if step.status == GoalState.SUCCEEDED:
                rospy.loginfo("%s: goal reached", rospy.get_name())
                self.server.set_succeeded(MoveBaseResult(), "goal reached")
            elif step.status == GoalState.ABORTED:
                rospy.logwarn("%s: goal aborted: %s", rospy.get_name(), step.reason)
                self.server.set_aborted(MoveBaseResult(), step.reason)
            else:
                feedback = MoveBaseFeedback()
                feedback.base_position.header.frame_id = self.global_frame
                feedback.base_position.header.stamp = rospy.Time.now()
                feedback.base_position.pose.position.x, feedback.base_position.pose.position.y \
                    = pose[0], pose[1]
                feedback.base_position.pose.orientation = yaw_quaternion(pose[2])
                self.server.publish_feedback(feedback)

    # --- services ----------------------------------------------------------------------

    def _on_make_plan(self, request):
        with self._lock:
            if self.navigator is None:
                return GetPlanResponse()
            start = (request.start.pose.position.x, request.start.pose.position.y)
            if request.start.header.frame_id == "" and start == (0.0, 0.0):
                start = self._robot_pose()[:2]
            goal = (request.goal.pose.position.x, request.goal.pose.position.y)
            navigator, costmap = self.navigator, self.navigator.costmap.snapshot()
        # Planned outside the lock, on a copy: the control loop goes on meanwhile.
        result = navigator.make_plan(start, goal, costmap)
        if not result.ok:
            rospy.logwarn("%s: make_plan: %s", rospy.get_name(), result.reason)
        return GetPlanResponse(self._path_message(result.points))

    def _on_clear(self, _request):
        with self._lock:
            if self.navigator is not None:
                self.navigator.costmap.clear_obstacles()
        rospy.loginfo("%s: costmap cleared", rospy.get_name())
        return EmptyResponse()


def main():
    """Run the navigation node until shutdown."""
    exit_on_help(__doc__)
    init_node("move_base")
    MoveBaseNode()
    rospy.spin()
