"""A session's nodes are required: a controller that ends on a bad configuration (here a
mistyped rule base) ends the whole launch with the reason, instead of leaving mixer and
teleop running a session without the AI."""
import os
import shutil
import signal
import subprocess
import time

import pytest

from caa_mi_sim.run_trial import (free_port, isolated_environment, kill_processes_of_master,
                                  launch_file, processes_of_master)


def test_a_fatal_controller_ends_its_launch(tmp_path):
    if shutil.which("roslaunch") is None:
        pytest.skip("roslaunch is not installed: run scripts/setup.sh")
    port = free_port()
    env = isolated_environment(port, str(tmp_path))
    launch = subprocess.Popen(["roslaunch", "-p", str(port), "--screen",
                               launch_file("controller.launch"), "rule_base:=no_such_rules",
                               "joystick:=false"], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True, start_new_session=True)
    leftovers = []
    try:
        output, _ = launch.communicate(timeout=90)
        time.sleep(0.5)
        leftovers = processes_of_master(env["ROS_MASTER_URI"])
    except subprocess.TimeoutExpired:
        os.killpg(launch.pid, signal.SIGINT)
        output, _ = launch.communicate(timeout=30)
        pytest.fail("the launch went on without its controller:\n" + output[-3000:])
    finally:
        kill_processes_of_master(env["ROS_MASTER_URI"])
    assert "unknown rule base 'no_such_rules'" in output
    assert "REQUIRED process [mi_controller" in output
    assert leftovers == [], "mixer or teleop outlived the launch"
