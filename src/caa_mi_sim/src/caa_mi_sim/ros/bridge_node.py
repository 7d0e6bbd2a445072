"""The pybullet simulation bridge: the arena and a Husky-class robot, headless by default.

Subscribes: cmd_vel (geometry_msgs/Twist).
Publishes: /clock (at ~clock_rate); scan (sensor_msgs/LaserScan, 20 Hz); odom (nav_msgs/Odometry, 50 Hz,
odom -> base_link, twist in base_link); ground_truth (nav_msgs/Odometry, map -> base_link);
camera/image_raw (sensor_msgs/Image rgb8) and camera/camera_info (10 Hz, off with
~camera:=false); tf map -> odom -> base_link and static base_link -> laser, camera_link,
camera_optical_frame; waypoints (geometry_msgs/PoseArray, latched) and waypoint_markers
(visualization_msgs/MarkerArray, latched); collisions (std_msgs/UInt32, latched: contacts
of the robot with any solid so far); map_ground_truth (nav_msgs/OccupancyGrid, latched:
every solid, debris included) and map_ground_truth_metadata (nav_msgs/MapMetaData).
/diagnostics (diagnostic_msgs/DiagnosticArray, every wall second: real-time factor asked
and achieved, paused, collisions, command in force, camera).
Services: ~reset (std_srvs/Empty), ~pause (std_srvs/SetBool: true pauses, false resumes),
~set_pose (caa_mi_msgs/SetRobotPose), static_map_ground_truth (nav_msgs/GetMap).
Every stamp is simulation time. Parameters: see config/sim.yaml.
"""
import math
import threading
import time

import rospy
import tf2_ros
from caa_mi_msgs.srv import SetRobotPose, SetRobotPoseResponse
from geometry_msgs.msg import PoseArray, Quaternion, Twist
from nav_msgs.msg import MapMetaData, OccupancyGrid, Odometry
from nav_msgs.srv import GetMap, GetMapResponse
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, LaserScan
from std_msgs.msg import UInt32
from std_srvs.srv import Empty, EmptyResponse, SetBool, SetBoolResponse
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from caa_mi.ros.diagnostics import DiagnosticsPublisher
from caa_mi.ros.images import rgb_image_message
from caa_mi.ros.master_watch import init_node
from caa_mi.ros.params import exit_on_help, fatal, read_parameters
from caa_mi.ros.topics import direct_publisher, queued_publisher
from caa_mi_sim.bridge import BridgeParameters, Pacer, Schedule, bridge_report
from caa_mi_sim.drive import DriveParameters
from caa_mi_sim.physics import CameraParameters, LaserParameters, Simulation
from caa_mi_sim.ros.convert import (camera_info_message, occupancy_grid_message,
                                    odometry_messages, scan_message, transform_message,
                                    waypoint_messages)
from caa_mi_sim.world import OCCUPIED, WorldError, default_world_path, load_world, rasterize

#: wall s between two diagnostics reports
DIAGNOSTICS_PERIOD = 1.0

# camera_link (x forward, z up) -> camera_optical_frame (z forward, x right, y down)
OPTICAL_ROTATION = Quaternion(-0.5, 0.5, -0.5, 0.5)


class BridgeNode:
    """Steps the simulation, paces it and publishes what a real robot would."""

    def __init__(self):
        p = read_parameters(BridgeParameters)
        p.world = p.world or default_world_path()
        self.p = p
        laser = read_parameters(LaserParameters, prefix="laser_")
        camera = read_parameters(CameraParameters, prefix="camera_")
        drive = read_parameters(DriveParameters)
        try:
            self.world = load_world(p.world)
        except WorldError as error:
            fatal(str(error))
        self.ground_truth_grid = rasterize(self.world, include_unmapped=True)
        self.sim = Simulation(self.world, p.physics_timestep, laser=laser, camera=camera,
                              drive=drive, odometry_noise=p.odometry_noise, gui=p.gui)
        self._lock = threading.Lock()
        self._paused = False
        self._restart_pacing = True
        stream = direct_publisher if p.publish_direct else queued_publisher
        self.pub_clock = stream("/clock", Clock)
        self.pub_scan = stream("scan", LaserScan)
        self.pub_odom = stream("odom", Odometry)
        self.pub_truth = stream("ground_truth", Odometry)
        self.pub_collisions = rospy.Publisher("collisions", UInt32, queue_size=1, latch=True)
        if p.camera:
            self.pub_image = rospy.Publisher("camera/image_raw", Image, queue_size=2)
            self.pub_info = rospy.Publisher("camera/camera_info", CameraInfo, queue_size=2)
        self.pub_tf = stream("/tf", TFMessage)  # what tf2_ros's broadcaster sends
        self.static_tf = tf2_ros.StaticTransformBroadcaster()
        self._diagnostics = DiagnosticsPublisher("caa_mi_sim bridge")
        self._publish_static()
        rospy.Subscriber("cmd_vel", Twist, self._on_cmd_vel, queue_size=10)
        rospy.Service("~reset", Empty, self._on_reset)
        rospy.Service("~pause", SetBool, self._on_pause)
        rospy.Service("~set_pose", SetRobotPose, self._on_set_pose)
        self.schedules = {"odom": Schedule(p.odometry_rate), "scan": Schedule(laser.rate),
                          "clock": Schedule(p.clock_rate)}
        if p.camera:
            self.schedules["camera"] = Schedule(camera.rate)
        rospy.loginfo("%s: world %s (%d solids, %d waypoints), real-time factor %s, camera %s",
                      rospy.get_name(), self.world.name, len(self.world.solids),
                      len(self.world.waypoints), p.real_time_factor or "unlimited",
                      "on" if p.camera else "off")

    def _stamp(self):
        return rospy.Time.from_sec(self.sim.time)

    def _publish_static(self):
        stamp = self._stamp()
        laser, camera = self.sim.laser, self.sim.camera
        self.static_tf.sendTransform([
            transform_message(self.p.base_frame, self.p.laser_frame, laser.x, 0.0, 0.0, stamp,
                              z=laser.z),
            transform_message(self.p.base_frame, self.p.camera_frame, camera.x, 0.0, 0.0, stamp,
                              z=camera.z),
            transform_message(self.p.camera_frame, self.p.camera_optical_frame, 0.0, 0.0, 0.0,
                              stamp, rotation=OPTICAL_ROTATION)])
        poses, markers = waypoint_messages(self.world, stamp, self.p.map_frame)
        self.pub_waypoints = rospy.Publisher("waypoints", PoseArray, queue_size=1, latch=True)
        self.pub_markers = rospy.Publisher("waypoint_markers", MarkerArray, queue_size=1,
                                           latch=True)
        self.pub_waypoints.publish(poses)
        self.pub_markers.publish(markers)
        self.pub_collisions.publish(UInt32(0))
        # The ground truth (debris included) is the simulation's to know: served here, as
        # map_server serves a map, rather than by a process of its own.
        truth = occupancy_grid_message(self.ground_truth_grid, stamp, self.p.map_frame)
        self.pub_truth_map = rospy.Publisher("map_ground_truth", OccupancyGrid, queue_size=1,
                                             latch=True)
        self.pub_truth_meta = rospy.Publisher("map_ground_truth_metadata", MapMetaData,
                                              queue_size=1, latch=True)
        self.pub_truth_map.publish(truth)
        self.pub_truth_meta.publish(truth.info)
        rospy.Service("static_map_ground_truth", GetMap, lambda _request: GetMapResponse(truth))

    # --- callbacks ---------------------------------------------------------------------

    def _on_cmd_vel(self, msg):
        with self._lock:
            reason = self.sim.drive.command(msg.linear.x, msg.angular.z, self.sim.time)
        if reason:
            rospy.logwarn_throttle(2.0, "%s: cmd_vel rejected, robot stopped: %s"
                                   % (rospy.get_name(), reason))

    def _on_reset(self, _request):
        with self._lock:
            self.sim.reset()
            self.pub_collisions.publish(UInt32(0))
        rospy.loginfo("%s: world reset: robot at its start pose", rospy.get_name())
        return EmptyResponse()

    def _on_pause(self, request):
        with self._lock:
            if self._paused and not request.data:
                self.sim.drive.resume()
            self._paused = bool(request.data)
            self._restart_pacing = True
        state = "paused" if self._paused else "running"
        rospy.loginfo("%s: simulation %s at t = %.2f s", rospy.get_name(), state, self.sim.time)
        return SetBoolResponse(success=True, message=state)

    def _on_set_pose(self, request):
        x, y, yaw = request.pose.x, request.pose.y, request.pose.theta
        if not all(math.isfinite(v) for v in (x, y, yaw)):
            return SetRobotPoseResponse(False, "pose must be finite")
        row, col = self.ground_truth_grid.world_to_cell(x, y)
        grid = self.ground_truth_grid
        if not (0 <= row < grid.height and 0 <= col < grid.width):
            return SetRobotPoseResponse(False, "(%.2f, %.2f) is outside the world's bounds %s"
                                        % (x, y, list(self.world.bounds)))
        if grid.cells[row, col] == OCCUPIED:
            return SetRobotPoseResponse(False, "(%.2f, %.2f) is inside an obstacle" % (x, y))
        problem = grid.footprint_problem(x, y, yaw, self.sim.robot_params.length,
                                         self.sim.robot_params.width)
        if problem:
            return SetRobotPoseResponse(False, problem)
        with self._lock:
            self.sim.set_pose(x, y, yaw)
        return SetRobotPoseResponse(True, "robot at (%.2f, %.2f, %.2f)" % (x, y, yaw))

    # --- the loop ----------------------------------------------------------------------

    def _publish_sensors(self):
        sim, p, now = self.sim, self.p, self.sim.time
        stamp = self._stamp()
        if self.schedules["odom"].due(now):
            odom, truth, transforms = odometry_messages(sim, stamp, p.map_frame, p.odom_frame,
                                                        p.base_frame)
            self.pub_odom.publish(odom)
            self.pub_truth.publish(truth)
            self.pub_tf.publish(TFMessage(transforms))
        if self.schedules["scan"].due(now):
            self.pub_scan.publish(scan_message(sim.scan(), sim.laser, stamp, p.laser_frame))
        if p.camera and self.schedules["camera"].due(now):
            if self.pub_image.get_num_connections() > 0:  # rendering is the costly part
                self.pub_image.publish(rgb_image_message(sim.render(), stamp,
                                                         p.camera_optical_frame))
            self.pub_info.publish(camera_info_message(sim.camera, stamp, p.camera_optical_frame))
        if sim.new_contacts:
            self.pub_collisions.publish(UInt32(sim.collisions))
            rospy.logwarn("%s: collision %d at t = %.2f s with %s", rospy.get_name(),
                          sim.collisions, now, ", ".join(sim.new_contacts))

    def _diagnose(self, since):
        """Publish the bridge's report for the wall time since ``since`` = (sim, wall)."""
        wall = time.monotonic()
        with self._lock:
            sim_now, paused = self.sim.time, self._paused
            report = bridge_report(self.p.real_time_factor,
                                   (sim_now - since[0]) / max(wall - since[1], 1e-9), paused,
                                   self.sim.collisions, self.sim.drive.commanded(sim_now),
                                   self.p.camera)
        self._diagnostics.publish([report])
        return sim_now, wall

    def spin(self):
        """Run until shutdown."""
        pacer = Pacer(self.p.real_time_factor)
        reported = (self.sim.time, time.monotonic())
        while not rospy.is_shutdown():
            if time.monotonic() - reported[1] >= DIAGNOSTICS_PERIOD:
                reported = self._diagnose(reported)
            with self._lock:
                if self._restart_pacing:
                    pacer.restart()
                    self._restart_pacing = False
                paused = self._paused
                if not paused:
                    self.sim.step()
            if paused:
                time.sleep(0.05)
                continue
            # Every node subscribes to /clock: in Python each message costs every node a
            # little, so a trial publishes it at a lower rate than the physics steps.
            if self.schedules["clock"].due(self.sim.time):
                self.pub_clock.publish(Clock(clock=self._stamp()))
            with self._lock:
                self._publish_sensors()
            delay = pacer.delay(self.sim.time, time.monotonic())
            if delay > 0:
                time.sleep(delay)
        self.sim.close()


def main():
    """Run the bridge until shutdown."""
    exit_on_help(__doc__)
    init_node("sim_bridge")
    BridgeNode().spin()
