"""The simulated operator node: a model of a person at the OCU (caa_mi_sim.operator_model).

It acts only through a person's interfaces and sees only what the display shows.
Subscribes: trial/info (caa_mi_msgs/TrialInfo: the waypoints to visit), trial/status
(caa_mi_msgs/TrialStatus: it starts when the trial runs and stops when it is done),
waypoints (geometry_msgs/PoseArray), tf (map -> base_link, the robot on the map), odom
(nav_msgs/Odometry: the robot's speed), loa_state (caa_mi_msgs/LoaState), move_base/plan
(nav_msgs/Path), move_base/status (actionlib_msgs/GoalStatusArray), scan
(sensor_msgs/LaserScan: obstacles close ahead), secondary_task/question
(caa_mi_msgs/SecondaryTaskQuestion), secondary_task/active (std_msgs/Bool).
Publishes: joy (sensor_msgs/Joy at ~joy_rate, with the teleop node's mapping: the same
~linear_axis, ~angular_axis, ~button_* parameters, loaded from caa_mi's teleop.yaml),
move_base_simple/goal (geometry_msgs/PoseStamped: the goal a person clicks), head_pose
(caa_mi_msgs/HeadPose at ~head_pose_rate: what the vision node would measure),
secondary_task/answer (caa_mi_msgs/SecondaryTaskAnswer).
Parameters: ~profile (participant.yaml written by run_trial; "" draws ~participant from
~population with ~population_seed), ~seed, and config/simulated_operator.yaml.
"""
import threading

import rospy
import tf2_ros
from actionlib_msgs.msg import GoalStatusArray
from caa_mi_msgs.msg import (HeadPose, LoaState, SecondaryTaskAnswer, SecondaryTaskQuestion,
                             TrialInfo, TrialStatus)
from geometry_msgs.msg import PoseArray, PoseStamped
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import Joy, LaserScan
from std_msgs.msg import Bool

from caa_mi.loa import Level
from caa_mi.ros.master_watch import init_node
from caa_mi.ros.params import exit_on_help, fatal, read_parameters
from caa_mi.ros.topics import direct_publisher, publish_from_timer
from caa_mi.teleop import TeleopParameters
from caa_mi_sim.operator_model import Observation, Question
from caa_mi_sim.operator_profile import PopulationError, describe_profile
from caa_mi_sim.operator_station import (Joystick, SimulatedOperatorParameters, head_pose_fields,
                                         load_profile, make_operator, observe_goal_status,
                                         observe_scan)
from caa_mi_sim.ros.convert import yaw_quaternion, yaw_of


class SimulatedOperatorNode:
    """Feeds the operator model what the display shows and sends what it does."""

    def __init__(self):
        self.p = read_parameters(SimulatedOperatorParameters)
        self.mapping = read_parameters(TeleopParameters)
        try:
            self.profile = load_profile(self.p)
        except (ValueError, PopulationError) as error:
            fatal(str(error))
        self.model = None
        self._lock = threading.Lock()
        self._obs = Observation(t=0.0, started=False)
        self._info = None
        self._waypoint_poses = None
        self.tf = tf2_ros.Buffer()
        self._tf_listener = tf2_ros.TransformListener(self.tf)
        self.joystick = Joystick(self.mapping)
        self._joy = Joy(axes=self.joystick.axes, buttons=self.joystick.buttons)
        self.pub_joy = direct_publisher("joy", Joy)
        self.pub_goal = rospy.Publisher("move_base_simple/goal", PoseStamped, queue_size=1)
        self.pub_head = direct_publisher("head_pose", HeadPose)
        self.pub_answer = rospy.Publisher("secondary_task/answer", SecondaryTaskAnswer,
                                          queue_size=5)
        rospy.Subscriber("trial/info", TrialInfo, self._on_info)
        rospy.Subscriber("trial/status", TrialStatus, self._on_status_of_trial)
        rospy.Subscriber("waypoints", PoseArray, self._on_waypoints)
        rospy.Subscriber("odom", Odometry, self._on_odom, queue_size=1)
        rospy.Subscriber("loa_state", LoaState, self._on_loa)
        rospy.Subscriber("move_base/plan", Path, self._on_plan, queue_size=1)
        rospy.Subscriber("move_base/status", GoalStatusArray, self._on_status, queue_size=1)
        rospy.Subscriber("scan", LaserScan, self._on_scan, queue_size=1)
        rospy.Subscriber("secondary_task/question", SecondaryTaskQuestion, self._on_question)
        rospy.Subscriber("secondary_task/active", Bool, self._on_secondary_active)
        self._joy_timer = rospy.Timer(rospy.Duration(1.0 / self.p.joy_rate), self._tick)
        self._head_timer = rospy.Timer(rospy.Duration(1.0 / self.p.head_pose_rate), self._head)
        rospy.loginfo("%s: %s, the secondary screen at %+.0f deg: waiting for the trial to "
                      "start", rospy.get_name(), describe_profile(self.profile),
                      self.profile.secondary_side * self.profile.secondary_yaw)

    # --- what the display shows ------------------------------------------------------------

    def _on_info(self, msg):
        with self._lock:
            self._info = msg
            self._make_model()

    def _on_waypoints(self, msg):
        with self._lock:
            self._waypoint_poses = [(q.position.x, q.position.y) for q in msg.poses]
            self._make_model()

    def _make_model(self):
        if self.model is not None or self._info is None:
            return
        try:
            self.model = make_operator(self.profile, self._info.waypoints, self._waypoint_poses,
                                       self._info.waypoint_radius, self.mapping, self.p.seed,
                                       rospy.resolve_name("waypoints"))
        except ValueError as error:
            fatal(str(error))

    def _on_status_of_trial(self, msg):
        running = not msg.done
        if running != self._obs.started:
            self._obs.started = running
            rospy.loginfo("%s: trial %s", rospy.get_name(), "running" if running else "over")

    def _on_odom(self, msg):
        self._obs.speed = abs(msg.twist.twist.linear.x)

    def _on_loa(self, msg):
        self._obs.level = Level(msg.level) if msg.level in (0, 1, 2) else None

    def _on_plan(self, msg):
        self._obs.plan = [(q.pose.position.x, q.pose.position.y) for q in msg.poses]

    def _on_status(self, msg):
        observe_goal_status(self._obs, msg)

    def _on_scan(self, msg):
        observe_scan(self._obs, msg, self.p.front_sector)

    def _on_question(self, msg):
        self._obs.question = (Question(msg.id, msg.correct_answer, msg.rotation) if msg.id
                              else None)

    def _on_secondary_active(self, msg):
        self._obs.secondary_active = bool(msg.data)

    def _pose(self):
        try:
            t = self.tf.lookup_transform(self.p.map_frame, self.p.base_frame, rospy.Time(0))
        except (tf2_ros.LookupException, tf2_ros.ExtrapolationException,
                tf2_ros.ConnectivityException):
            return None
        tr = t.transform
        return tr.translation.x, tr.translation.y, yaw_of(tr.rotation)

    # --- what the operator does ------------------------------------------------------------

    def _tick(self, _event):
        now = rospy.get_time()
        with self._lock:
            if self.model is None:
                return
            self._obs.t = now
            self._obs.pose = self._pose()
            action = self.model.step(self._obs)
        pressed = self.joystick.apply(action, now)  # the Joy message holds its axes and buttons
        if pressed is not None:
            rospy.loginfo("%s: presses %s", rospy.get_name(), pressed.name.lower())
        self._joy.header.stamp = rospy.Time.from_sec(now)
        publish_from_timer(self.pub_joy, self._joy)
        if action.goal is not None:
            goal = PoseStamped()
            goal.header.stamp = rospy.Time.from_sec(now)
            goal.header.frame_id = self.p.map_frame
            goal.pose.position.x, goal.pose.position.y = action.goal[0], action.goal[1]
            goal.pose.orientation = yaw_quaternion(action.goal[2])
            self.pub_goal.publish(goal)
            rospy.loginfo("%s: clicks goal (%.2f, %.2f)", rospy.get_name(), *action.goal[:2])
        if action.answer is not None:
            answer = SecondaryTaskAnswer(question_id=action.answer[0], answer=action.answer[1])
            answer.header.stamp = rospy.Time.from_sec(now)
            self.pub_answer.publish(answer)

    def _head(self, _event):
        now = rospy.get_time()
        with self._lock:
            if self.model is None:
                return
            found, yaw = self.model.head_pose(now)
        msg = HeadPose(**head_pose_fields(found, yaw))
        msg.header.stamp = rospy.Time.from_sec(now)
        publish_from_timer(self.pub_head, msg)


def main():
    """Run the simulated operator until shutdown."""
    exit_on_help(__doc__)
    init_node("simulated_operator")
    SimulatedOperatorNode()
    rospy.spin()
