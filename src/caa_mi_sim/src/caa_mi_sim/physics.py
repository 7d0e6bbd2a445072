"""The pybullet simulation of an arena and a Husky-class robot, free of ROS.

Frames (REP 103/105): the world frame is ``map``; ``base_link`` is the robot's centre on
the floor, x forward; the laser and camera are fixed to it. The robot is a rigid box
driven by setting its planar velocity every physics step, so walls and debris stop it
and every contact is counted. Odometry integrates the body's measured velocity (the wheels
do not slip) with optional Gaussian noise.
"""
import math
import time
from dataclasses import dataclass

import numpy as np
import pybullet
import pybullet_data

from caa_mi_sim.drive import DifferentialDrive, DriveParameters

COLOURS = {"wall": (0.62, 0.62, 0.6, 1), "obstacle": (0.45, 0.33, 0.22, 1),
           "box": (0.76, 0.6, 0.36, 1)}


@dataclass
class LaserParameters:
    """A SICK LMS1xx: 270 degrees in 0.5 degree steps, 0.1 to 30 m, 20 Hz."""

    angle_min: float = -math.radians(135.0)
    angle_max: float = math.radians(135.0)
    angle_increment: float = math.radians(0.5)
    range_min: float = 0.1
    range_max: float = 30.0
    rate: float = 20.0
    x: float = 0.35   # mount on base_link (m)
    z: float = 0.40

    @property
    def beams(self):
        """Number of beams: 541 for the defaults."""
        return int(round((self.angle_max - self.angle_min) / self.angle_increment)) + 1


@dataclass
class CameraParameters:
    """The robot's forward RGB camera."""

    width: int = 320
    height: int = 240
    rate: float = 10.0
    fov: float = 60.0  # vertical, degrees
    x: float = 0.45
    z: float = 0.60
    near: float = 0.05
    far: float = 30.0


@dataclass
class RobotParameters:
    """A Husky-class body: 0.99 m x 0.67 m."""

    length: float = 0.99
    width: float = 0.67
    body_height: float = 0.25
    clearance: float = 0.075
    mass: float = 50.0


class Simulation:
    """One arena and one robot in a pybullet DIRECT (or GUI) client."""

    def __init__(self, world, timestep=0.01, robot=None, laser=None, camera=None, drive=None,
                 odometry_noise=0.0, gui=False, seed=0):
        self.world = world
        self.timestep = timestep
        self.robot_params = robot or RobotParameters()
        self.laser = laser or LaserParameters()
        self.camera = camera or CameraParameters()
        self.drive = DifferentialDrive(drive or DriveParameters())
        self.odometry_noise = odometry_noise
        self._rng = np.random.default_rng(seed)
        self.client = pybullet.connect(pybullet.GUI if gui else pybullet.DIRECT)
        self.time = 0.0
        self.collisions = 0
        self._touching = set()
        self._build()
        self.reset()
        angles = self.laser.angle_min + np.arange(self.laser.beams) * self.laser.angle_increment
        self._beam_cos, self._beam_sin = np.cos(angles), np.sin(angles)
        self.timings = {"physics": 0.0, "rays": 0.0, "render": 0.0}

    def _call(self, function, *args, **kwargs):
        return function(*args, physicsClientId=self.client, **kwargs)

    def _build(self):
        self._call(pybullet.setAdditionalSearchPath, pybullet_data.getDataPath())
        self._call(pybullet.setGravity, 0, 0, 0)  # the base is held on the floor by the drive
        self._call(pybullet.setTimeStep, self.timestep)
        self.floor = self._call(pybullet.loadURDF, "plane.urdf")
        self.solid_ids = {}
        for solid in self.world.solids:
            half = [solid.size[0] / 2, solid.size[1] / 2, solid.size[2] / 2]
            shape = self._call(pybullet.createCollisionShape, pybullet.GEOM_BOX, halfExtents=half)
            visual = self._call(pybullet.createVisualShape, pybullet.GEOM_BOX, halfExtents=half,
                                rgbaColor=COLOURS[solid.kind])
            body = self._call(pybullet.createMultiBody, 0, shape, visual,
                              [solid.center[0], solid.center[1], half[2]],
                              pybullet.getQuaternionFromEuler([0, 0, solid.yaw]))
            self.solid_ids[body] = solid.name
        r = self.robot_params
        half = [r.length / 2, r.width / 2, r.body_height / 2]
        self._body_z = r.clearance + half[2]
        shape = self._call(pybullet.createCollisionShape, pybullet.GEOM_BOX, halfExtents=half)
        visual = self._call(pybullet.createVisualShape, pybullet.GEOM_BOX, halfExtents=half,
                            rgbaColor=(0.95, 0.8, 0.1, 1))
        self.robot = self._call(pybullet.createMultiBody, r.mass, shape, visual,
                                [0, 0, self._body_z])
        self._call(pybullet.changeDynamics, self.robot, -1, lateralFriction=0.0,
                   linearDamping=0.0, angularDamping=0.0)

    def close(self):
        """Disconnect from pybullet."""
        if self.client is not None:
            pybullet.disconnect(physicsClientId=self.client)
            self.client = None

    # --- state -------------------------------------------------------------------------

    def reset(self):
        """Put the robot back at the world's start pose; odometry and collisions restart."""
        self.set_pose(*self.world.robot_start)
        self.collisions = 0
        self._touching = set()
        self.odom_pose = [0.0, 0.0, 0.0]
        self.odom_twist = (0.0, 0.0)

    def set_pose(self, x, y, yaw):
        """Teleport the robot (ground truth); it stops. Odometry is not touched."""
        self.drive.stop()
        self._call(pybullet.resetBasePositionAndOrientation, self.robot, [x, y, self._body_z],
                   pybullet.getQuaternionFromEuler([0, 0, yaw]))
        self._call(pybullet.resetBaseVelocity, self.robot, [0, 0, 0], [0, 0, 0])

    def pose(self):
        """Ground-truth (x, y, yaw) of base_link in the map frame."""
        position, orientation = self._call(pybullet.getBasePositionAndOrientation, self.robot)
        return position[0], position[1], pybullet.getEulerFromQuaternion(orientation)[2]

    def body_velocity(self):
        """Ground-truth (forward m/s, yaw rate rad/s) in base_link."""
        linear, angular = self._call(pybullet.getBaseVelocity, self.robot)
        yaw = self.pose()[2]
        return linear[0] * math.cos(yaw) + linear[1] * math.sin(yaw), angular[2]

    def touching(self):
        """Names of the solids the robot is in contact with now."""
        return sorted(self.solid_ids[b] for b in self._touching)

    # --- stepping ----------------------------------------------------------------------

    def step(self):
        """Advance one physics step."""
        start = time.perf_counter()
        linear, angular = self.drive.update(self.time, self.timestep)
        x, y, yaw = self.pose()
        self._call(pybullet.resetBaseVelocity, self.robot,
                   [linear * math.cos(yaw), linear * math.sin(yaw), 0.0], [0.0, 0.0, angular])
        self._call(pybullet.stepSimulation)
        self.time += self.timestep
        # Keep the body planar: contacts may tip or lift it a little.
        position, orientation = self._call(pybullet.getBasePositionAndOrientation, self.robot)
        roll, pitch, yaw = pybullet.getEulerFromQuaternion(orientation)
        if abs(roll) > 1e-4 or abs(pitch) > 1e-4 or abs(position[2] - self._body_z) > 1e-4:
            self._call(pybullet.resetBasePositionAndOrientation, self.robot,
                       [position[0], position[1], self._body_z],
                       pybullet.getQuaternionFromEuler([0, 0, yaw]))
        self._count_contacts()
        self._integrate_odometry()
        self.timings["physics"] += time.perf_counter() - start

    def _count_contacts(self):
        touching = {c[2] for c in self._call(pybullet.getContactPoints, bodyA=self.robot)
                    if c[2] in self.solid_ids}
        self.collisions += len(touching - self._touching)
        self.new_contacts = sorted(self.solid_ids[b] for b in touching - self._touching)
        self._touching = touching

    def _integrate_odometry(self):
        v, w = self.body_velocity()
        if self.odometry_noise > 0:
            v += self._rng.normal(0.0, self.odometry_noise * abs(v))
            w += self._rng.normal(0.0, self.odometry_noise * abs(w))
        x, y, yaw = self.odom_pose
        dt = self.timestep
        mid = yaw + 0.5 * w * dt
        self.odom_pose = [x + v * dt * math.cos(mid), y + v * dt * math.sin(mid),
                          math.atan2(math.sin(yaw + w * dt), math.cos(yaw + w * dt))]
        self.odom_twist = (v, w)

    # --- sensors -----------------------------------------------------------------------

    def laser_origin(self):
        """The laser's position in the map frame and its yaw."""
        x, y, yaw = self.pose()
        return (x + self.laser.x * math.cos(yaw), y + self.laser.x * math.sin(yaw),
                self.laser.z), yaw

    def scan(self):
        """Ranges of every beam (m): +inf where nothing is within range_max (REP 117)."""
        start = time.perf_counter()
        (ox, oy, oz), yaw = self.laser_origin()
        c, s = math.cos(yaw), math.sin(yaw)
        dx = c * self._beam_cos - s * self._beam_sin
        dy = s * self._beam_cos + c * self._beam_sin
        reach = self.laser.range_max
        origin = np.array([ox, oy, oz])
        starts = np.tile(origin, (len(dx), 1))
        ends = np.column_stack([ox + reach * dx, oy + reach * dy, np.full(len(dx), oz)])
        hits = self._call(pybullet.rayTestBatch, starts.tolist(), ends.tolist(), numThreads=0)
        fractions = np.array([h[2] if h[0] >= 0 else np.inf for h in hits])
        ranges = fractions * reach
        ranges[ranges < self.laser.range_min] = -np.inf
        self.timings["rays"] += time.perf_counter() - start
        return ranges

    def render(self):
        """An RGB image (height x width x 3, uint8) from the robot's camera."""
        start = time.perf_counter()
        cam = self.camera
        x, y, yaw = self.pose()
        eye = [x + cam.x * math.cos(yaw), y + cam.x * math.sin(yaw), cam.z]
        target = [eye[0] + math.cos(yaw), eye[1] + math.sin(yaw), cam.z]
        view = pybullet.computeViewMatrix(eye, target, [0, 0, 1])
        projection = pybullet.computeProjectionMatrixFOV(cam.fov, cam.width / cam.height,
                                                         cam.near, cam.far)
        _, _, rgba, _, _ = self._call(pybullet.getCameraImage, cam.width, cam.height, view,
                                      projection, renderer=pybullet.ER_TINY_RENDERER,
                                      flags=pybullet.ER_NO_SEGMENTATION_MASK)
        image = np.asarray(rgba, dtype=np.uint8).reshape(cam.height, cam.width, 4)[:, :, :3]
        self.timings["render"] += time.perf_counter() - start
        return np.ascontiguousarray(image)
