"""The operator station on a second machine: two network namespaces joined by a veth pair
stand for the robot and the operator's PC. The robot side runs the simulation with its own
move_base and robot.launch remote_station:=true (master, mixer, expert); the station side
runs operator_station.launch on the robot's master with ROS_IP of its own. A goal sent from
the station is completed across the link; with the robot driving to the next one, the link
goes down and the robot must be at rest within 1 s (the mixer on the robot hears no more
heartbeat from the station).

Needs root (ip netns): the namespaces, their addresses (which exist only inside them) and
every process are removed afterwards; no traffic leaves the machine.
"""
import os
import shutil
import subprocess
import sys
import time

import pytest
from processes import Process

from caa_mi.own_master import kill_processes_of_master, ros_environment

HERE = os.path.dirname(os.path.abspath(__file__))
CLIENT = os.path.join(HERE, "two_machines_client.py")
ROBOT_IP, STATION_IP = "10.231.0.1", "10.231.0.2"
MASTER_URI = "http://%s:11311" % ROBOT_IP


def ip(*args):
    return subprocess.run(["ip"] + list(args), capture_output=True, text=True)


@pytest.fixture
def namespaces():
    """Two namespaces, robot and station, joined by a veth pair; removed afterwards."""
    if os.geteuid() != 0 or shutil.which("ip") is None:
        pytest.skip("needs root and iproute2 for network namespaces")
    tag = str(os.getpid())
    robot, station = "caa_robot_" + tag, "caa_station_" + tag
    robot_if, station_if = "car" + tag, "cas" + tag
    created = []
    try:
        for ns in (robot, station):
            result = ip("netns", "add", ns)
            if result.returncode != 0:
                pytest.skip("cannot create a network namespace here: " + result.stderr.strip())
            created.append(ns)
        steps = [("link", "add", robot_if, "netns", robot, "type", "veth",
                  "peer", "name", station_if, "netns", station)]
        for ns, interface, address in ((robot, robot_if, ROBOT_IP),
                                       (station, station_if, STATION_IP)):
            steps += [("-n", ns, "link", "set", "lo", "up"),
                      ("-n", ns, "addr", "add", address + "/30", "dev", interface),
                      ("-n", ns, "link", "set", interface, "up")]
        for step in steps:
            result = ip(*step)
            assert result.returncode == 0, "ip %s: %s" % (" ".join(step), result.stderr)
        yield robot, station, station_if
    finally:
        for ns in created:
            for pid in ip("netns", "pids", ns).stdout.split():
                try:
                    os.kill(int(pid), 9)
                except (ProcessLookupError, ValueError):
                    pass
            ip("netns", "del", ns)


def test_losing_the_link_to_the_operator_station_stops_the_robot(namespaces, tmp_path):
    robot_ns, station_ns, station_if = namespaces
    robot_env = ros_environment(str(tmp_path / "robot"), MASTER_URI, ip=ROBOT_IP)
    station_env = ros_environment(str(tmp_path / "station"), MASTER_URI, ip=STATION_IP)
    started = []

    def start(ns, env, args):
        started.append(Process(["ip", "netns", "exec", ns] + args, env))
        return started[-1]

    try:
        robot = start(robot_ns, robot_env, ["roslaunch", "--screen",
                                            os.path.join(HERE, "stand_in_robot.launch")])
        speed = start(robot_ns, robot_env, [sys.executable, CLIENT, "robot"])
        station = start(station_ns, station_env, [
            "roslaunch", "--wait", "--screen", "caa_mi", "operator_station.launch",
            "webcam:=false", "rviz:=false", "joystick:=false"])
        client = start(station_ns, station_env, [sys.executable, CLIENT, "station"])

        client.wait_for(lambda: any(line.startswith("reached") for line in client.lines),
                        240, "the goal sent from the station did not end (station: %s)"
                        % station.text()[-2000:])
        reached = next(line for line in client.lines if line.startswith("reached"))
        assert reached.startswith("reached 3"), reached  # actionlib SUCCEEDED
        assert "operator station heard" in robot.text()
        client.wait_for(lambda: "sent" in client.lines, 30, "the second goal was not sent")
        speed.wait_for(lambda: any(v > 0.2 for t, v in speed.received()
                                   if t > time.time() - 1.0), 60,
                       "the robot did not drive to the second goal")

        result = ip("-n", station_ns, "link", "set", station_if, "down")
        assert result.returncode == 0, result.stderr
        down = time.time()
        time.sleep(3.0)
        after = [v for t, v in speed.received() if t > down + 1.0]
        assert after, "no ground truth after the link went down:\n%s\n%s" % (
            "\n".join(speed.lines[-5:]), robot.text()[-4000:])
        window = ["%+.2f s %.2f m/s" % (t - down, v) for t, v in speed.received()
                  if down - 0.3 < t < down + 1.5]
        assert max(after) < 0.02, "robot still moving at %.2f m/s more than 1 s after the " \
            "link went down:\n%s" % (max(after), "\n".join(window[::4]))
        assert "heartbeat is silent" in robot.text(), robot.text()[-3000:]
    finally:
        for process in reversed(started):
            process.stop()
        kill_processes_of_master(MASTER_URI)
