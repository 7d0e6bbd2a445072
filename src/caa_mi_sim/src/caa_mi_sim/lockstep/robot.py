"""The robot's side of the lockstep trial, each node as its ROS node drives its core: the
map server, the simulation bridge (caa_mi_sim.physics), the laser noise
(caa_mi_sim.laser_noise) and both navigations (caa_mi_sim.move_base); and the baseline
session's clock without a robot (sim_clock)."""
from actionlib_msgs.msg import GoalID
from geometry_msgs.msg import PoseStamped, Quaternion, Twist
from move_base_msgs.msg import MoveBaseActionGoal
from nav_msgs.msg import OccupancyGrid, Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Bool, Empty, UInt32
from tf2_msgs.msg import TFMessage

from caa_mi.ros.images import rgb_image_message
from caa_mi_sim.bridge import BridgeParameters, Schedule
from caa_mi_sim.drive import DriveParameters
from caa_mi_sim.laser_noise import LaserNoise, LaserNoiseParameters
from caa_mi_sim.lockstep.action_server import STATUS_RATE, SimpleActionServer
from caa_mi_sim.lockstep.launch import Node
from caa_mi_sim.lockstep.transforms import TransformListener, compose
from caa_mi_sim.move_base import MoveBase, Request
from caa_mi_sim.navigation.costmap import CostmapParameters
from caa_mi_sim.navigation.local_planner import LocalPlannerParameters
from caa_mi_sim.navigation.navigator import GoalState, NavigatorParameters, goal_yaw
from caa_mi_sim.physics import CameraParameters, LaserParameters, Simulation
from caa_mi_sim.ros.convert import (camera_info_message, occupancy_grid_message,
                                    odometry_messages, path_message, scan_message,
                                    transform_message, waypoint_messages)
from caa_mi_sim.sim_clock import SimClockParameters
from caa_mi_sim.world import default_world_path, load_world, rasterize

# camera_link (x forward, z up) -> camera_optical_frame (z forward, x right, y down)
OPTICAL_ROTATION = Quaternion(-0.5, 0.5, -0.5, 0.5)


class MapServer(Node):
    """map_server with ~world: the static map, latched."""

    def __init__(self, *args):
        super().__init__("map_server", *args)
        grid = rasterize(load_world(self.param("world", "")),
                         include_unmapped=bool(self.param("ground_truth", False)))
        msg = occupancy_grid_message(grid, self.stamp(), self.param("frame_id", "map"))
        self.publish("map", msg, latch=True)
        self.publish("map_metadata", msg.info, latch=True)


class Bridge(Node):
    """sim_bridge: steps the physics; publishes the clock, odometry, ground truth, tf, the
    scan, the camera and collisions on its schedules, and the latched world."""

    def __init__(self, *args):
        super().__init__("sim_bridge", *args)
        p = self.p = self.parameters(BridgeParameters)
        p.world = p.world or default_world_path()
        self.world = load_world(p.world)
        self.sim = Simulation(self.world, p.physics_timestep,
                              laser=self.parameters(LaserParameters, prefix="laser_"),
                              camera=self.parameters(CameraParameters, prefix="camera_"),
                              drive=self.parameters(DriveParameters),
                              odometry_noise=p.odometry_noise)
        self.schedules = {"odom": Schedule(p.odometry_rate), "scan": Schedule(self.sim.laser.rate),
                          "clock": Schedule(p.clock_rate)}
        if p.camera:
            self.schedules["camera"] = Schedule(self.sim.camera.rate)
        self.tolerance = p.physics_timestep / 2
        self.subscribe("cmd_vel", Twist, self._on_cmd_vel)
        self._publish_static()
        self.log("INFO", "world %s (%d solids, %d waypoints), camera %s", self.world.name,
                 len(self.world.solids), len(self.world.waypoints), "on" if p.camera else "off")

    def close(self):
        """Let the simulation go."""
        self.sim.close()

    def _publish_static(self):
        stamp, p = self.stamp(), self.p
        laser, camera = self.sim.laser, self.sim.camera
        self.publish("/tf_static", TFMessage([
            transform_message(p.base_frame, p.laser_frame, laser.x, 0.0, 0.0, stamp, z=laser.z),
            transform_message(p.base_frame, p.camera_frame, camera.x, 0.0, 0.0, stamp,
                              z=camera.z),
            transform_message(p.camera_frame, p.camera_optical_frame, 0.0, 0.0, 0.0, stamp,
                              rotation=OPTICAL_ROTATION)]), latch=True)
        poses, markers = waypoint_messages(self.world, stamp, p.map_frame)
        self.publish("waypoints", poses, latch=True)
        self.publish("waypoint_markers", markers, latch=True)
        self.publish("collisions", UInt32(0), latch=True)
        truth = occupancy_grid_message(rasterize(self.world, include_unmapped=True), stamp,
                                       p.map_frame)
        self.publish("map_ground_truth", truth, latch=True)
        self.publish("map_ground_truth_metadata", truth.info, latch=True)

    def _on_cmd_vel(self, msg):
        # The wall stamp only times a resume after a pause, which a lockstep trial has none
        # of: the sim clock stands in for it, so no wall clock is read.
        reason = self.sim.drive.command(msg.linear.x, msg.angular.z, self.sim.time,
                                        wall=self.sim.time)
        if reason:
            self.log("WARN", "cmd_vel rejected, robot stopped: %s", reason)

    def step(self):
        """One physics step; True when the clock ticked (and the bus's clock moved)."""
        self.sim.step()
        if not self.schedules["clock"].due(self.sim.time):
            return False
        self.bus.now = self.sim.time
        self.publish("/clock", Clock(clock=self.stamp()))
        return True

    def publish_sensors(self):
        """What is due after this step, as the bridge's _publish_sensors."""
        sim, p, now = self.sim, self.p, self.sim.time
        stamp = self.stamp()
        if self.schedules["odom"].due(now):
            odom, truth, transforms = odometry_messages(sim, stamp, p.map_frame, p.odom_frame,
                                                        p.base_frame)
            self.publish("odom", odom)
            self.publish("ground_truth", truth)
            self.publish("/tf", TFMessage(transforms))
        if self.schedules["scan"].due(now):
            self.publish("scan", scan_message(sim.scan(), sim.laser, stamp, p.laser_frame))
        if p.camera and self.schedules["camera"].due(now):
            if self.bus.listened(self.names("camera/image_raw")):  # rendering is costly
                self.publish("camera/image_raw", rgb_image_message(sim.render(), stamp,
                                                                   p.camera_optical_frame))
            self.publish("camera/camera_info", camera_info_message(sim.camera, stamp,
                                                                   p.camera_optical_frame))
        if sim.new_contacts:
            self.publish("collisions", UInt32(sim.collisions), latch=True)
            self.log("WARN", "collision %d at t = %.2f s with %s", sim.collisions, now,
                     ", ".join(sim.new_contacts))


class SimClock(Node):
    """sim_clock: the baseline's clock, no simulation. Each step is one tick of 1 / ~rate
    s of sim time, so a message is one tick late (the engine's one step); ~real_time_factor
    is the ROS node's pacing, which an unpaced lockstep run has none of."""

    def __init__(self, *args):
        super().__init__("sim_clock", *args)
        self.p = self.parameters(SimClockParameters)
        self.period = 1.0 / self.p.rate
        self.tolerance = self.period / 2
        self._ticks = 0
        self.log("INFO", "%.0f Hz", self.p.rate)

    def step(self):
        """One tick: the clock moves and /clock is published; always True."""
        self._ticks += 1
        self.bus.now = self._ticks * self.period
        self.publish("/clock", Clock(clock=self.stamp()))
        return True

    def publish_sensors(self):
        """No sensors without a robot."""

    def close(self):
        """Nothing to let go."""


class LaserNoiseNode(Node):
    """laser_noise: scan in, scan_with_noise out, noisy for noise_period after a trigger."""

    def __init__(self, *args):
        super().__init__("laser_noise", *args)
        p = self.parameters(LaserNoiseParameters)
        self.noise = LaserNoise(p.sigma_fraction, p.noise_period, None if p.seed < 0 else p.seed)
        self._was_active = None
        self.subscribe("scan", LaserScan, self._on_scan)
        self.subscribe("~trigger", Empty, lambda _msg: self._trigger())
        self._report(self.now())

    def _trigger(self):
        self.noise.trigger(self.now())
        self.log("INFO", "laser noise on for %.1f s", self.noise.noise_period)
        self._report(self.now())

    def _report(self, now):
        active = self.noise.active(now)
        if active != self._was_active:
            self._was_active = active
            self.publish("~active", Bool(active), latch=True)

    def _on_scan(self, msg):
        now = msg.header.stamp.to_sec() or self.now()
        if self.noise.active(now):
            msg.ranges = self.noise.apply(msg.ranges, msg.range_min, msg.range_max,
                                          now).astype("float32").tolist()
        self._report(now)
        self.publish("scan_with_noise", msg)


class MoveBaseNode(Node):
    """move_base (or, with ~follow, the expert): the MoveBase action, its control cycle at
    controller_frequency over the core, tf for the robot's and the scan's pose."""

    def __init__(self, name, *args):
        super().__init__(name, *args)
        nav_p = self.parameters(NavigatorParameters)
        self.global_frame = self.param("global_frame", "map")
        self.base_frame = self.param("robot_base_frame", "base_link")
        window_from_command = bool(self.param("window_from_command", False))
        self.core = MoveBase(nav_p, self.parameters(LocalPlannerParameters),
                             self.parameters(CostmapParameters), window_from_command)
        self.tf = TransformListener(self.bus, self.names)
        self.server = SimpleActionServer(self.bus, name, self.core.flag_goal,
                                         self.core.flag_preempt)
        self.subscribe("map", OccupancyGrid, self._on_map)
        if self.core.costmap_parameters.obstacle_layer:
            self.subscribe("scan", LaserScan, self.core.set_scan)
        if not window_from_command:  # the expert has no use for odometry
            self.subscribe("odom", Odometry, lambda m: self.core.set_odometry(
                m.twist.twist.linear.x, m.twist.twist.angular.z))
        if self.param("subscribe_simple_goal", True):
            self.subscribe("move_base_simple/goal", PoseStamped, self._on_simple_goal)
        follow = self.param("follow", "")
        if follow:
            self.subscribe(follow + "/goal", MoveBaseActionGoal,
                           lambda m: self.publish("~goal", m))
            self.subscribe(follow + "/cancel", GoalID, lambda m: self.publish("~cancel", m))
        # The action server's status timer starts before the control loop's, as in the node.
        self.timer(STATUS_RATE, self.server.publish_status)
        self.timer(nav_p.controller_frequency, self._control)

    def _on_map(self, msg):
        info = msg.info
        try:
            self.core.set_map(msg.data, info.width, info.height, info.resolution,
                              (info.origin.position.x, info.origin.position.y),
                              self.names("map"))
        except ValueError as error:
            self.log("ERROR", "%s", error)
            return
        self.log("INFO", "map %dx%d at %.3f m", info.width, info.height, info.resolution)

    def _on_simple_goal(self, msg):
        goal = MoveBaseActionGoal()
        goal.header.stamp = self.stamp()
        goal.goal.target_pose = msg
        self.publish("~goal", goal)

    def _plan(self):
        self.publish("~plan", path_message(self.core.navigator.path or [], self.stamp(),
                                           self.global_frame), latch=True)

    def _start_goal(self):
        goal = self.server.accept_new_goal().target_pose
        no_map = self.core.no_map_reason(self.names("map"))
        if no_map:
            self.server.set_aborted(no_map)
            return
        q = goal.pose.orientation
        try:
            yaw = goal_yaw(q.x, q.y, q.z, q.w)
        except ValueError as error:
            self.log("WARN", "goal aborted: %s", error)
            self.server.set_aborted(str(error))
            return
        x, y = goal.pose.position.x, goal.pose.position.y
        try:
            if goal.header.frame_id not in ("", self.global_frame):
                x, y, yaw = compose(self.tf.lookup(self.global_frame, goal.header.frame_id),
                                    (x, y, yaw))
            pose = self.tf.lookup(self.global_frame, self.base_frame)
        except LookupError as error:
            self.server.set_aborted("no transform: %s" % error)
            return
        step, problem = self.core.start_goal(x, y, yaw, pose, self.now())
        if step is None:
            self.server.set_aborted(problem)
            return
        goal.header.frame_id = self.global_frame
        self.publish("~current_goal", goal, latch=True)
        if step.status == GoalState.ABORTED:
            self.log("WARN", "goal (%.2f, %.2f) aborted: %s", x, y, step.reason)
            self.server.set_aborted(step.reason)
            return
        self.log("INFO", "new goal (%.2f, %.2f, %.2f)", x, y, yaw)
        self._plan()

    def _control(self):
        request = self.core.take_request()
        if request is Request.GOAL:
            self._start_goal()
        elif request is Request.PREEMPT and self.server.is_active():
            self.core.cancel()
            self.server.set_preempted("cancelled")
            self.publish("cmd_vel", Twist())
        if self.core.navigator is None:
            return
        scan = self.core.take_scan()
        if scan is not None:
            try:
                self.core.integrate_scan(scan, self.tf.lookup(self.global_frame,
                                                              scan.header.frame_id))
            except LookupError as error:
                self.log("WARN", "scan dropped, no transform: %s", error)
        if not self.server.is_active():
            if self.core.idle():
                self.publish("cmd_vel", Twist())
            return
        try:
            pose = self.tf.lookup(self.global_frame, self.base_frame)
        except LookupError as error:
            self.log("WARN", "no robot pose, stopping: %s", error)
            self.publish("cmd_vel", Twist())
            return
        step, replanned = self.core.update(pose, self.now())
        if replanned:
            self._plan()
        cmd = Twist()
        cmd.linear.x, cmd.angular.z = step.linear, step.angular
        self.publish("cmd_vel", cmd)
        if step.status == GoalState.SUCCEEDED:
            self.log("INFO", "goal reached")
            self.server.set_succeeded("goal reached")
        elif step.status == GoalState.ABORTED:
            self.log("WARN", "goal aborted: %s", step.reason)
            self.server.set_aborted(step.reason)
