"""Simulation state into standard ROS messages (no master needed: the benchmark uses it too)."""
import math

import numpy as np
from geometry_msgs.msg import Pose, PoseArray, PoseStamped, Quaternion, TransformStamped
from nav_msgs.msg import MapMetaData, OccupancyGrid, Odometry, Path
from sensor_msgs.msg import LaserScan
from visualization_msgs.msg import Marker, MarkerArray

from caa_mi.ros.images import pinhole_camera_info


def yaw_quaternion(yaw):
    """The quaternion of a rotation by ``yaw`` about z."""
    return Quaternion(0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def yaw_of(q):
    """The rotation about z of the quaternion ``q`` (any object with x, y, z, w)."""
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def scan_message(ranges, laser, stamp, frame_id):
    """A LaserScan of ``ranges`` taken by a :class:`caa_mi_sim.physics.LaserParameters`."""
    msg = LaserScan()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.angle_min, msg.angle_max = laser.angle_min, laser.angle_max
    msg.angle_increment = laser.angle_increment
    msg.scan_time = 1.0 / laser.rate
    msg.time_increment = 0.0  # every beam is cast at the same instant
    msg.range_min, msg.range_max = laser.range_min, laser.range_max
    msg.ranges = ranges.astype(np.float32).tolist()
    return msg


def odometry_message(pose, twist, stamp, frame_id, child_frame_id):
    """An Odometry at ``pose`` (x, y, yaw) with ``twist`` (v, w) in the child frame."""
    msg = Odometry()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    msg.pose.pose.position.x, msg.pose.pose.position.y = pose[0], pose[1]
    msg.pose.pose.orientation = yaw_quaternion(pose[2])
    msg.twist.twist.linear.x, msg.twist.twist.angular.z = twist
    return msg


def transform_message(parent, child, x, y, yaw, stamp, z=0.0, rotation=None):
    """A TransformStamped parent -> child."""
    msg = TransformStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = parent
    msg.child_frame_id = child
    msg.transform.translation.x, msg.transform.translation.y = x, y
    msg.transform.translation.z = z
    msg.transform.rotation = rotation or yaw_quaternion(yaw)
    return msg


def map_to_odom(ground_truth, odom):
    """(x, y, yaw) of map -> odom such that map->odom->base_link is the ground truth."""
    gx, gy, gyaw = ground_truth
    ox, oy, oyaw = odom
    yaw = gyaw - oyaw
    c, s = math.cos(yaw), math.sin(yaw)
    return gx - (c * ox - s * oy), gy - (s * ox + c * oy), math.atan2(math.sin(yaw),
                                                                     math.cos(yaw))


def path_message(points, stamp, frame_id):
    """A nav_msgs/Path through ``points`` (x, y), each pose stamped as the path, yaw 0."""
    path = Path()
    path.header.stamp = stamp
    path.header.frame_id = frame_id
    for x, y in points:
        pose = PoseStamped()
        pose.header = path.header
        pose.pose.position.x, pose.pose.position.y = x, y
        pose.pose.orientation.w = 1.0
        path.poses.append(pose)
    return path


def camera_info_message(camera, stamp, frame_id):
    """The pinhole CameraInfo of a :class:`caa_mi_sim.physics.CameraParameters`."""
    focal = (camera.height / 2.0) / math.tan(math.radians(camera.fov) / 2.0)  # fov: vertical
    return pinhole_camera_info(camera.width, camera.height, focal, stamp, frame_id)


def odometry_messages(sim, stamp, map_frame, odom_frame, base_frame):
    """What the bridge publishes at the odometry rate: (odom, ground truth, [map -> odom,
    odom -> base_link]), the map -> odom transform making the chain the ground truth."""
    truth, odom = sim.pose(), tuple(sim.odom_pose)
    mx, my, myaw = map_to_odom(truth, odom)
    return (odometry_message(odom, sim.odom_twist, stamp, odom_frame, base_frame),
            odometry_message(truth, sim.body_velocity(), stamp, map_frame, base_frame),
            [transform_message(map_frame, odom_frame, mx, my, myaw, stamp),
             transform_message(odom_frame, base_frame, odom[0], odom[1], odom[2], stamp)])


def occupancy_grid_message(grid, stamp, frame_id):
    """An OccupancyGrid of a :class:`caa_mi_sim.world.GridMap`."""
    msg = OccupancyGrid()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.info = MapMetaData(map_load_time=stamp, resolution=grid.resolution,
                           width=grid.width, height=grid.height)
    msg.info.origin.position.x, msg.info.origin.position.y = grid.origin[0], grid.origin[1]
    msg.info.origin.orientation = yaw_quaternion(grid.origin[2])
    msg.data = grid.cells.ravel().tolist()
    return msg


def waypoint_messages(world, stamp, frame_id):
    """The world's waypoints as a PoseArray (visiting order) and labelled MarkerArray."""
    poses = PoseArray()
    poses.header.stamp = stamp
    poses.header.frame_id = frame_id
    markers = MarkerArray()
    for i, wp in enumerate(world.waypoints):
        pose = Pose()
        pose.position.x, pose.position.y = wp.position
        pose.orientation.w = 1.0
        poses.poses.append(pose)
        for kind, offset in ((Marker.CYLINDER, 0), (Marker.TEXT_VIEW_FACING, 1)):
            marker = Marker()
            marker.header = poses.header
            marker.ns = "waypoints"
            marker.id = 2 * i + offset
            marker.type = kind
            marker.action = Marker.ADD
            marker.pose.position.x, marker.pose.position.y = wp.position
            marker.pose.position.z = 0.05 if kind == Marker.CYLINDER else 1.2
            marker.pose.orientation.w = 1.0
            if kind == Marker.CYLINDER:
                marker.scale.x = marker.scale.y = 0.6
                marker.scale.z = 0.1
                marker.color.r, marker.color.g, marker.color.b, marker.color.a = 1, 0.8, 0, 0.6
            else:
                marker.scale.z = 0.8
                marker.text = wp.name
                marker.color.r = marker.color.g = marker.color.b = marker.color.a = 1.0
            markers.markers.append(marker)
    return poses, markers
