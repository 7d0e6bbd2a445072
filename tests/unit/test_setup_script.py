"""scripts/setup.sh's plan for each platform, read from its dry run: on Ubuntu 20.04 with ROS
Noetic rosdep installs the ROS keys and pip the Noetic pins, with no Debian-bookworm
package name; on bookworm Debian's own ROS packages."""
import os
import re
import shlex
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SETUP = os.path.join(ROOT, "scripts", "setup.sh")
# Debian's own ROS packages and Debian-only names: none exists on Ubuntu 20.04 with Noetic.
BOOKWORM_ONLY = {"ros-base-dev", "python3-rospy", "python3-rosbag", "python3-rostest",
                 "libactionlib-dev", "ros-move-base-msgs", "libmove-base-msgs-dev",
                 "python3-dynamic-reconfigure", "rviz", "catkin", "catkin-tools", "chromium",
                 "chromium-driver", "fuzzylite"}


def dry_run(platform):
    """The commands the dry run prints (each split as the shell would), and its output."""
    proc = subprocess.run(["bash", SETUP, "--dry-run", "--platform", platform],
                          capture_output=True, text=True, timeout=60,
                          env=dict(os.environ, CAA_MI_PLATFORM=""))
    assert proc.returncode == 0, proc.stderr
    commands = [shlex.split(line[2:]) for line in proc.stdout.splitlines()
                if line.startswith("+ ")]
    return commands, proc.stdout


def installed_by_apt(commands):
    names = set()
    for command in commands:
        if "apt-get" in command and "install" in command:
            names.update(a for a in command[command.index("install") + 1:]
                         if not a.startswith("-"))
    return names


def test_noetic_uses_rosdep_and_the_noetic_pins():
    commands, output = dry_run("noetic")
    assert ["source", "/opt/ros/noetic/setup.bash"] in commands
    rosdep = [c for c in commands if c[:2] == ["rosdep", "install"]]
    assert len(rosdep) == 1, output
    assert "--from-paths" in rosdep[0] and os.path.join(ROOT, "src") in rosdep[0]
    assert rosdep[0][rosdep[0].index("--rosdistro") + 1] == "noetic"
    pip = [c for c in commands if "pip" in c and "-r" in c]
    assert [c[c.index("-r") + 1] for c in pip] == [os.path.join(ROOT, "requirements-noetic.txt")]
    assert "requirements.txt" not in output.replace("requirements-noetic.txt", "")


def test_noetic_installs_no_bookworm_package():
    commands, _ = dry_run("noetic")
    names = installed_by_apt(commands)
    assert "python3-rosdep" in names
    assert names & BOOKWORM_ONLY == set()


def test_noetic_skips_exactly_the_pip_keys_that_requirements_pin():
    """rosdep would install torch and pybullet unpinned (and torch as the CUDA build): the
    package.xml files declare them, rosdep skips them, requirements-noetic.txt pins them."""
    commands, _ = dry_run("noetic")
    rosdep = next(c for c in commands if c[:2] == ["rosdep", "install"])
    skipped = set(rosdep[rosdep.index("--skip-keys") + 1].split())
    declared = set()
    for package in ("caa_mi", "caa_mi_experiment", "caa_mi_sim"):
        with open(os.path.join(ROOT, "src", package, "package.xml"), encoding="utf-8") as f:
            declared.update(re.findall(r">(python3-[\w-]+-pip)<", f.read()))
    assert skipped == declared
    with open(os.path.join(ROOT, "requirements-noetic.txt"), encoding="utf-8") as f:
        pinned = {line.split("==")[0].strip() for line in f if "==" in line}
    assert {"torch", "pybullet"} <= pinned


def test_bookworm_installs_debians_ros_and_the_current_pins():
    commands, output = dry_run("bookworm")
    assert {"python3-rospy", "ros-base-dev", "catkin-tools"} <= installed_by_apt(commands)
    assert not any(c[:1] == ["rosdep"] for c in commands)
    pip = [c for c in commands if "pip" in c and "-r" in c]
    assert [c[c.index("-r") + 1] for c in pip] == [os.path.join(ROOT, "requirements.txt")]


@pytest.mark.parametrize("args", [["--platform", "windows"], ["--bogus"]])
def test_a_wrong_argument_is_one_clear_line(args):
    proc = subprocess.run(["bash", SETUP, "--dry-run"] + args, capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode != 0
    assert proc.stderr.startswith("[setup] error: ") and len(proc.stderr.splitlines()) == 1
