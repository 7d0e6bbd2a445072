"""Runs every rostest suite under tests/rostest, each with its own master (rostest's), its
tests in reverse name order: rostest by hand and ``catkin_make run_tests`` run them in name
order, so a test that needs another to have run first fails one of the two."""
import glob
import os
import shutil
import subprocess

import pytest

from caa_mi.own_master import ros_environment

SUITE_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "rostest")
SUITES = sorted(glob.glob(os.path.join(SUITE_DIR, "*.test")))


def _ros_ready():
    if shutil.which("rostest") is None:
        return "rostest is not installed: run scripts/setup.sh"
    if "caa_mi_tests" not in subprocess.run(["rospack", "list-names"], capture_output=True,
                                            text=True).stdout:
        return "the workspace is not sourced: source devel/setup.bash (scripts/run_tests.sh does)"
    return None


@pytest.mark.parametrize("suite", SUITES, ids=[os.path.basename(s) for s in SUITES])
def test_rostest_suite(suite, tmp_path):
    reason = _ros_ready()
    if reason:
        pytest.skip(reason)
    env = ros_environment(str(tmp_path))  # no ROS_MASTER_URI: rostest starts its own master
    env["CAA_MI_TEST_ORDER"] = "reverse"  # tests/rostest/ros_helpers.py: run_suite
    # The timeout only guards against a hung suite; each <test> has its own time-limit.
    proc = subprocess.run(["rostest", suite], env=env, capture_output=True, text=True,
                          timeout=600)
    output = proc.stdout + proc.stderr
    assert proc.returncode == 0, "rostest %s failed:\n%s" % (os.path.basename(suite),
                                                             output[-6000:])
    assert "RESULT: SUCCESS" in output
