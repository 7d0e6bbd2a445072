"""The pybullet simulation: laser geometry, driving, odometry, bad commands, collisions."""
import math

import numpy as np
import pytest

from caa_mi_sim.drive import DifferentialDrive, DriveParameters
from caa_mi_sim.physics import LaserParameters, Simulation
from caa_mi_sim.world import parse_world

WALL_X = 5.0
THICKNESS = 0.2


def wall_world(start=(0.0, 0.0, 0.0)):
    return parse_world({"bounds": [-20, -20, 20, 20], "wall_thickness": THICKNESS,
                        "walls": [[WALL_X, -15, WALL_X, 15]],
                        "robot": {"start": list(start)}})


@pytest.fixture
def sim():
    simulation = Simulation(wall_world())
    yield simulation
    simulation.close()


def drive_for(sim, linear, angular, seconds):
    for _ in range(int(round(seconds / sim.timestep))):
        sim.drive.command(linear, angular, sim.time)
        sim.step()


def test_laser_has_541_beams_over_270_degrees():
    laser = LaserParameters()
    assert laser.beams == 541
    assert laser.angle_min + (laser.beams - 1) * laser.angle_increment == pytest.approx(
        laser.angle_max)


@pytest.mark.parametrize("degrees", [0.0, 10.0, -25.0, 45.0, -60.0, 70.0])
def test_laser_range_equals_distance_to_a_wall(sim, degrees):
    laser = sim.laser
    ranges = sim.scan()
    index = int(round((math.radians(degrees) - laser.angle_min) / laser.angle_increment))
    angle = laser.angle_min + index * laser.angle_increment
    expected = (WALL_X - THICKNESS / 2 - laser.x) / math.cos(angle)
    assert ranges[index] == pytest.approx(expected, abs=0.01)


def test_laser_misses_report_inf(sim):
    ranges = sim.scan()
    laser = sim.laser
    backward = [i for i in range(laser.beams)
                if abs(laser.angle_min + i * laser.angle_increment) > math.radians(100)]
    assert np.isposinf(ranges[backward]).all()


def test_five_metre_drive(sim):
    sim.set_pose(-10.0, 0.0, 0.0)
    start = sim.pose()
    odom_start = list(sim.odom_pose)
    drive_for(sim, 0.5, 0.0, 10.0)
    drive_for(sim, 0.0, 0.0, 1.0)
    assert sim.body_velocity()[0] == pytest.approx(0.0, abs=1e-6)
    truth = sim.pose()[0] - start[0]
    odom = sim.odom_pose[0] - odom_start[0]
    assert truth == pytest.approx(5.0, rel=0.02)
    assert odom == pytest.approx(5.0, rel=0.02)
    assert abs(sim.pose()[1] - start[1]) < 0.01


def test_turning_in_place(sim):
    drive_for(sim, 0.0, 0.5, math.pi / 0.5)
    drive_for(sim, 0.0, 0.0, 0.5)
    assert abs(math.remainder(sim.pose()[2] - math.pi, 2 * math.pi)) < 0.05
    assert abs(math.remainder(sim.odom_pose[2] - math.pi, 2 * math.pi)) < 0.05


@pytest.mark.parametrize("bad", [(math.nan, 0.0), (0.3, math.inf), (100.0, 0.0), (0.0, -50.0)])
def test_bad_command_stops_the_robot(sim, bad):
    drive_for(sim, 0.5, 0.0, 1.0)
    assert sim.body_velocity()[0] == pytest.approx(0.5, abs=1e-3)
    assert sim.drive.command(*bad, sim.time) is not None
    for _ in range(100):
        sim.step()
    assert sim.body_velocity()[0] == pytest.approx(0.0, abs=1e-6)


def test_stale_command_stops_the_robot(sim):
    drive_for(sim, 0.5, 0.0, 1.0)
    for _ in range(100):  # 1 s without a command
        sim.step()
    assert sim.body_velocity() == (pytest.approx(0.0, abs=1e-6), pytest.approx(0.0, abs=1e-6))


def test_driving_into_a_wall_is_stopped_and_counted():
    sim = Simulation(wall_world(start=(2.0, 0.0, 0.0)))
    try:
        drive_for(sim, 0.8, 0.0, 8.0)
        front = sim.pose()[0] + sim.robot_params.length / 2
        assert front < WALL_X - THICKNESS / 2 + 0.05  # it did not pass through
        assert sim.collisions == 1
        assert sim.touching() == ["wall_0"]
        drive_for(sim, -0.5, 0.0, 1.0)
        drive_for(sim, 0.5, 0.0, 2.0)
        assert sim.collisions == 2
        sim.reset()
        assert sim.collisions == 0 and sim.pose()[:2] == pytest.approx((2.0, 0.0))
    finally:
        sim.close()


def test_camera_image(sim):
    image = sim.render()
    assert image.shape == (240, 320, 3) and image.dtype == np.uint8
    # The grey wall fills the middle of the view.
    assert image[120, 160].tolist() == pytest.approx([158, 158, 153], abs=40)


def test_drive_limits_acceleration_and_speed():
    drive = DifferentialDrive(DriveParameters(linear_acceleration=1.0, max_linear=0.5))
    drive.command(2.0, 0.0, 0.0)
    assert drive.update(0.0, 0.1)[0] == pytest.approx(0.1)
    for k in range(1, 20):
        drive.command(2.0, 0.0, 0.1 * k)
        drive.update(0.1 * k, 0.1)
    assert drive.velocity[0] == pytest.approx(0.5)
    with pytest.raises(ValueError, match="command_timeout"):
        DriveParameters(command_timeout=0).validate()


def test_a_command_that_aged_during_a_pause_stops_the_robot():
    """Sim time stands still in a pause: only the wall clock shows the command is old."""
    drive = DifferentialDrive(DriveParameters(linear_acceleration=100.0))
    drive.command(0.5, 0.0, 10.0, wall=100.0)
    drive.resume(wall=100.2)  # a short pause: the command is still fresh
    assert drive.update(10.1, 0.1)[0] == pytest.approx(0.5)
    drive.command(0.5, 0.0, 10.1, wall=100.3)
    drive.resume(wall=101.3)  # paused for a second: older than the 0.5 s timeout
    assert drive.update(10.2, 0.1)[0] == pytest.approx(0.0)
