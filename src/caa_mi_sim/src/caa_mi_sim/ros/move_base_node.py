"""A navigation node with move_base's interface (Debian packages no move_base).

Action: move_base_msgs/MoveBase on the node's namespace (~goal, ~cancel, ~status, ~result,
~feedback); the status text says why a goal was aborted. Subscribes: move_base_simple/goal
(geometry_msgs/PoseStamped, turned into an action goal as move_base does), map
(nav_msgs/OccupancyGrid), scan (sensor_msgs/LaserScan; not with ~obstacle_layer false),
odom (nav_msgs/Odometry; not with ~window_from_command), tf.
Publishes: cmd_vel (geometry_msgs/Twist), ~plan (nav_msgs/Path), ~current_goal
(geometry_msgs/PoseStamped). Services: ~make_plan (nav_msgs/GetPlan), ~clear_costmaps
(std_srvs/Empty).
With ~follow set to another navigation's namespace (e.g. move_base) it also executes every
goal and cancel sent to that one: this is how the expert shadows the robot's navigation.
Parameters: see config/move_base.yaml.
"""
import threading

import actionlib
from actionlib.goal_id_generator import GoalIDGenerator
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

from caa_mi.ros.master_watch import init_node
from caa_mi.ros.params import exit_on_help, private_param, read_parameters
from caa_mi_sim.move_base import MoveBase, Request
from caa_mi_sim.navigation.costmap import CostmapParameters
from caa_mi_sim.navigation.local_planner import LocalPlannerParameters
from caa_mi_sim.navigation.navigator import GoalState, NavigatorParameters, goal_yaw
from caa_mi_sim.ros.convert import path_message, yaw_of, yaw_quaternion


class MoveBaseNode:
    """The MoveBase action server, tf and topics around the navigation core
    (caa_mi_sim.move_base.MoveBase)."""

    def __init__(self):
        self.nav_p = read_parameters(NavigatorParameters)
        self.global_frame = private_param("global_frame", "map")
        self.base_frame = private_param("robot_base_frame", "base_link")
        self._lock = threading.RLock()
        # The expert, which never drives, takes its own last command as its velocity.
        self.window_from_command = bool(private_param("window_from_command", False))
        self.core = MoveBase(self.nav_p, read_parameters(LocalPlannerParameters),
                             read_parameters(CostmapParameters), self.window_from_command)
        self.tf = tf2_ros.Buffer()
        self._tf_listener = tf2_ros.TransformListener(self.tf)
        self.pub_cmd = rospy.Publisher("cmd_vel", Twist, queue_size=5)
        self.pub_plan = rospy.Publisher("~plan", Path, queue_size=1, latch=True)
        self.pub_goal = rospy.Publisher("~current_goal", PoseStamped, queue_size=1, latch=True)
        self.pub_own_goal = rospy.Publisher("~goal", MoveBaseActionGoal, queue_size=5)
        self.server = actionlib.SimpleActionServer(rospy.get_name(), MoveBaseAction,
                                                   auto_start=False)
        # The server calls back with its own lock held: the callbacks only raise the core's
        # flags, and the control loop acts on them, so the two locks are never taken in both
        # orders.
        self.server.register_goal_callback(self.core.flag_goal)
        self.server.register_preempt_callback(self.core.flag_preempt)
        self._goal_ids = GoalIDGenerator(rospy.get_name())
        rospy.Subscriber("map", OccupancyGrid, self._on_map, queue_size=1)
        if self.core.costmap_parameters.obstacle_layer:
            rospy.Subscriber("scan", LaserScan, self._on_scan, queue_size=1)
        if not self.window_from_command:  # the expert has no use for 50 Hz odometry
            rospy.Subscriber("odom", Odometry, self._on_odom, queue_size=1)
        # Started before the goal sources below are subscribed: a goal handed to a server
        # not yet started is dropped (a latched goal arrives as soon as its topic connects).
        self.server.start()
        if private_param("subscribe_simple_goal", True):
            rospy.Subscriber("move_base_simple/goal", PoseStamped, self._on_simple_goal)
        follow = private_param("follow", "")
        if follow:
            # Straight to this node's server: republished on its own topics, they went over
            # its connection to itself, and were lost while rospy had not made it yet.
            rospy.Subscriber(follow + "/goal", MoveBaseActionGoal,
                             self.server.action_server.internal_goal_callback)
            rospy.Subscriber(follow + "/cancel", GoalID,
                             self.server.action_server.internal_cancel_callback)
        rospy.Service("~make_plan", GetPlan, self._on_make_plan)
        rospy.Service("~clear_costmaps", Empty, self._on_clear)
        self._timer = rospy.Timer(rospy.Duration(1.0 / self.nav_p.controller_frequency),
                                  self._control)
        rospy.loginfo("%s: waiting for %s", rospy.get_name(), rospy.resolve_name("map"))

    # --- inputs ------------------------------------------------------------------------

    def _on_map(self, msg):
        info = msg.info
        with self._lock:
            try:
                self.core.set_map(msg.data, info.width, info.height, info.resolution,
                                  (info.origin.position.x, info.origin.position.y),
                                  rospy.resolve_name("map"))
            except ValueError as error:
                # A bad map is rejected; the node goes on serving with the map it had (if any).
                rospy.logerr("%s: %s%s", rospy.get_name(), error,
                             "; keeping the previous map" if self.core.navigator else "")
                return
        rospy.loginfo("%s: map %dx%d at %.3f m", rospy.get_name(), info.width, info.height,
                      info.resolution)

    def _on_scan(self, msg):
        self.core.set_scan(msg)  # integrated at the controller's rate, newest first

    def _on_odom(self, msg):
        self.core.set_odometry(msg.twist.twist.linear.x, msg.twist.twist.angular.z)

    def _on_simple_goal(self, msg):
        """A simple goal becomes an action goal, as in move_base. It is handed to this
        node's own server directly: published alone, it would reach the server only over
        the node's connection to itself, which rospy makes a while after start-up, and a
        goal sent before that was lost. It is then published too, for the bag and for an
        expert following this navigation; the server ignores that copy by its goal id."""
        goal = MoveBaseActionGoal()
        goal.header.stamp = rospy.Time.now()
        goal.goal_id = self._goal_ids.generate_ID()
        goal.goal.target_pose = msg
        self.server.action_server.internal_goal_callback(goal)
        self.pub_own_goal.publish(goal)

    def _robot_pose(self):
        t = self.tf.lookup_transform(self.global_frame, self.base_frame, rospy.Time(0),
                                     rospy.Duration(0.2))
        tr = t.transform
        return tr.translation.x, tr.translation.y, yaw_of(tr.rotation)

    def _integrate_scan(self):
        scan = self.core.take_scan()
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
        self.core.integrate_scan(scan, (t.transform.translation.x, t.transform.translation.y,
                                        yaw_of(t.transform.rotation)))

    # --- the action --------------------------------------------------------------------

    def _start_goal(self):
        """Accept the pending goal and plan for it (called with self._lock held)."""
        goal = self.server.accept_new_goal().target_pose
        no_map = self.core.no_map_reason(rospy.resolve_name("map"))
        if no_map:
            self._abort(no_map)
            return
        q = goal.pose.orientation
        try:
            goal_yaw(q.x, q.y, q.z, q.w)  # checked before tf transforms a bad one
        except ValueError as error:
            self._abort(str(error))
            return
        try:
            if goal.header.frame_id not in ("", self.global_frame):
                goal = self.tf.transform(goal, self.global_frame, rospy.Duration(0.5))
            pose = self._robot_pose()
        except (tf2_ros.LookupException, tf2_ros.ExtrapolationException,
                tf2_ros.ConnectivityException) as error:
            self._abort("no transform: %s" % error)
            return
        p = goal.pose
        x, y = p.position.x, p.position.y
        q = p.orientation
        yaw = goal_yaw(q.x, q.y, q.z, q.w)
        step, problem = self.core.start_goal(x, y, yaw, pose, rospy.get_time())
        if step is None:
            self._abort(problem)
            return
        goal.header.frame_id = self.global_frame
        self.pub_goal.publish(goal)
        if step.status == GoalState.ABORTED:
            self._abort(step.reason, "goal (%.2f, %.2f)" % (x, y))
            return
        rospy.loginfo("%s: new goal (%.2f, %.2f, %.2f)", rospy.get_name(), x, y, yaw)
        self._publish_plan()

    def _abort(self, reason, goal="goal"):
        """Abort the current goal: the reason goes to the log and the result's status."""
        rospy.logwarn("%s: %s aborted: %s", rospy.get_name(), goal, reason)
        self.server.set_aborted(MoveBaseResult(), reason)

    def _preempt(self):
        self.core.cancel()
        self.server.set_preempted(MoveBaseResult(), "cancelled")
        self.pub_cmd.publish(Twist())

    def _path_message(self, points):
        return path_message(points, rospy.Time.now(), self.global_frame)

    def _publish_plan(self):
        self.pub_plan.publish(self._path_message(self.core.navigator.path or []))

    def _control(self, _event):
        with self._lock:
            request = self.core.take_request()
            if request is Request.GOAL:
                self._start_goal()
            elif request is Request.PREEMPT and self.server.is_active():
                self._preempt()
            if self.core.navigator is None:
                return
            self._integrate_scan()
            if not self.server.is_active():
                if self.core.idle():
                    self.pub_cmd.publish(Twist())
                return
            try:
                pose = self._robot_pose()
            except (tf2_ros.LookupException, tf2_ros.ExtrapolationException,
                    tf2_ros.ConnectivityException) as error:
                rospy.logwarn_throttle(5.0, "%s: no robot pose, stopping: %s"
                                       % (rospy.get_name(), error))
                self.pub_cmd.publish(Twist())
                return
            step, replanned = self.core.update(pose, rospy.get_time())
            if replanned:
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
                self._abort(step.reason)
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
            if self.core.navigator is None:
                return GetPlanResponse()
            start = (request.start.pose.position.x, request.start.pose.position.y)
            if request.start.header.frame_id == "" and start == (0.0, 0.0):
                start = self._robot_pose()[:2]
            goal = (request.goal.pose.position.x, request.goal.pose.position.y)
            navigator = self.core.navigator
            costmap = navigator.costmap.snapshot()
        # Planned outside the lock, on a copy: the control loop goes on meanwhile.
        result = navigator.make_plan(start, goal, costmap)
        if not result.ok:
            rospy.logwarn("%s: make_plan: %s", rospy.get_name(), result.reason)
        return GetPlanResponse(self._path_message(result.points))

    def _on_clear(self, _request):
        with self._lock:
            if self.core.navigator is not None:
                self.core.navigator.costmap.clear_obstacles()
        rospy.loginfo("%s: costmap cleared", rospy.get_name())
        return EmptyResponse()


def main():
    """Run the navigation node until shutdown."""
    exit_on_help(__doc__)
    init_node("move_base")
    MoveBaseNode()
    rospy.spin()
