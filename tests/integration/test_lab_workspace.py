"""The clone dropped into a lab's own catkin workspace (``lab_ws/src/caa_mi_repo`` beside
another package) and built with each of catkin's tools, as a lab would: every node runs from
the devel space and from the install space, finding its pip packages through the clone's
virtual environment (scripts/setup.sh), or, on a robot without one, through the Python the
workspace was built for."""
import os
import shutil
import subprocess
from concurrent.futures import ThreadPoolExecutor

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
VENV = os.path.join(ROOT, ".venv")
# catkin_make run_tests: roslaunch-check of each package's launch/, and every rostest suite.
LAUNCH_PACKAGES = ("caa_mi", "caa_mi_experiment", "caa_mi_sim")
SUITES = sorted(name for name in os.listdir(os.path.join(ROOT, "tests", "rostest"))
                if name.endswith(".test"))
# One node of each kind: a core-heavy script (numpy, rosbag), a ROS-layer node of each
# package (caa_mi.ros, caa_mi_sim.ros) and one from a nested subpackage (navigation).
NODES = [("caa_mi", "mi_replay"), ("caa_mi", "mixer"), ("caa_mi", "mi_controller"),
         ("caa_mi_sim", "move_base"), ("caa_mi_sim", "run_trial")]
LAB_PACKAGE_XML = """<?xml version="1.0"?>
<package format="3">
  <name>lab_robot</name>
  <version>1.0.0</version>
  <description>The lab's own package, beside caa_mi in its workspace.</description>
  <maintainer email="lab@example.org">lab</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>caa_mi</exec_depend>
</package>
"""
LAB_CMAKELISTS = """cmake_minimum_required(VERSION 3.0.2)
project(lab_robot)
find_package(catkin REQUIRED)
catkin_package()
"""


def _clean_environment(python_bin="/usr/bin"):
    """The environment of a lab's shell that has sourced nothing: no ROS, and ``python3``
    on PATH from ``python_bin``, as on a robot (this machine's own PATH starts with another
    interpreter; installed nodes run ``/usr/bin/env python3``, as catkin writes them)."""
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("ROS_", "CMAKE_PREFIX", "PYTHONPATH", "LD_LIBRARY",
                                "PKG_CONFIG", "CATKIN", "VIRTUAL_ENV", "CAA_MI_VENV"))}
    env["PATH"] = ":".join([python_bin] + [p for p in env.get("PATH", "/bin").split(":")
                                           if not p.startswith(VENV)])
    # Only genpy: the lab's C++, Lisp and JavaScript messages change nothing tested here.
    env["ROS_LANG_DISABLE"] = "gencpp:geneus:genlisp:gennodejs"
    return env


def _run(command, cwd, env, timeout=900):
    proc = subprocess.run(["bash", "-c", command], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout)
    assert proc.returncode == 0, "%s in %s failed:\n%s\n%s" % (
        command, cwd, proc.stdout[-4000:], proc.stderr[-4000:])
    return proc


def _lab_workspace(tmp_path, with_venv=True):
    """lab_ws/src/{caa_mi_repo, lab_robot}: the clone's working tree (as git sees it) and a
    package of the lab's. The clone's .venv is this checkout's (made by scripts/setup.sh)."""
    if shutil.which("catkin_make") is None or not os.path.isfile(
            os.path.join(VENV, "bin", "python3")):
        pytest.skip("catkin or the virtual environment is missing: run scripts/setup.sh")
    lab = tmp_path / "lab_ws"
    clone = lab / "src" / "caa_mi_repo"
    files = subprocess.run(["git", "ls-files", "-z", "--cached", "--others",
                            "--exclude-standard"], cwd=ROOT, capture_output=True,
                           check=True).stdout.decode().split("\0")
    for name in filter(None, files):
        source = os.path.join(ROOT, name)
        if not os.path.lexists(source):
            continue  # deleted in the work tree, not yet committed
        target = clone / name
        target.parent.mkdir(parents=True, exist_ok=True)
        if os.path.islink(source):
            os.symlink(os.readlink(source), target)
        else:
            shutil.copy2(source, target)
    if with_venv:
        os.symlink(VENV, clone / ".venv")
    package = lab / "src" / "lab_robot"
    package.mkdir(parents=True)
    (package / "package.xml").write_text(LAB_PACKAGE_XML)
    (package / "CMakeLists.txt").write_text(LAB_CMAKELISTS)
    return lab


def _nodes_run(lab, setup, env):
    """Every node's --help from a fresh shell that sourced only ``setup``."""
    for package, node in NODES:
        proc = subprocess.run(["bash", "-c", "source %s && rosrun %s %s --help"
                               % (lab / setup, package, node)], cwd=str(lab), env=env,
                              capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0, "%s: rosrun %s %s --help:\n%s" % (
            setup, package, node, proc.stderr[-3000:])
        assert proc.stdout.strip(), "rosrun %s %s --help printed nothing" % (package, node)
        assert "has no site-packages" not in proc.stderr, proc.stderr


def _installed_copy(lab, install, env):
    """The installed caa_mi package is the one imported from the install space, with every
    subpackage (setup.py installs them all)."""
    probe = ("import caa_mi.ros.mixer_node, caa_mi_sim.ros.move_base_node, "
             "caa_mi_sim.navigation.navigator, caa_mi; print(caa_mi.__file__)")
    proc = _run("source %s/setup.bash && python3 -c '%s'" % (install, probe), str(lab), env)
    assert str(lab / install) in proc.stdout, proc.stdout


def _catkin_run_tests(lab, env):
    """catkin_make run_tests has a target for every rostest suite and for roslaunch-check of
    each package's launch files; the checks and one suite run through it and pass."""
    targets = _run("make -C build help", str(lab), env).stdout
    for suite in SUITES:
        assert "run_tests_caa_mi_tests_rostest_rostest_%s" % suite in targets, \
            "tests/CMakeLists.txt has no add_rostest for rostest/%s" % suite
    checks = ["run_tests_%s_roslaunch-check_launch" % p for p in LAUNCH_PACKAGES]
    _run("source devel/setup.bash && catkin_make %s "
         "run_tests_caa_mi_tests_rostest_rostest_reconfigure.test && "
         "catkin_test_results --verbose build/test_results" % " ".join(checks), str(lab), env)
    # catkin_test_results passed on what ran (a check that never ran would leave a
    # MISSING-*.xml failure); each ran.
    results = lab / "build" / "test_results"
    for name in ["%s/roslaunch-check_launch.xml" % p for p in LAUNCH_PACKAGES] + [
            "caa_mi_tests/rostest-rostest_reconfigure.xml"]:
        assert (results / name).is_file(), "catkin_make run_tests wrote no %s" % name


# Each lab build: (its commands, whether the clone has its .venv, where python3 comes from).
LAB_BUILDS = {
    "catkin_make": ("catkin_make -DPYTHON_EXECUTABLE=/usr/bin/python3 && catkin_make install",
                    True, "/usr/bin"),
    "catkin_make_isolated": ("catkin_make_isolated --install "
                             "-DPYTHON_EXECUTABLE=/usr/bin/python3", True, "/usr/bin"),
    "catkin_build": ("catkin init && catkin config --install --cmake-args "
                     "-DPYTHON_EXECUTABLE=/usr/bin/python3 && "
                     "catkin build --no-status --no-notify", True, "/usr/bin"),
    "without_venv": ("catkin_make -DPYTHON_EXECUTABLE=%s/bin/python3 && catkin_make install"
                     % VENV, False, os.path.join(VENV, "bin")),
}
# The lab build each test checks.
BUILD_OF_TEST = {
    "test_catkin_make_devel_and_install": "catkin_make",
    "test_catkin_make_isolated_install": "catkin_make_isolated",
    "test_catkin_build_devel_and_install": "catkin_build",
    "test_a_robot_without_a_venv_uses_the_python_it_was_built_for": "without_venv",
    "test_catkin_make_run_tests": "catkin_make",
}


def _build(name, tmp_path):
    command, with_venv, python_bin = LAB_BUILDS[name]
    tool = command.split()[0]  # catkin_make, catkin_make_isolated or catkin (catkin_tools)
    if shutil.which(tool) is None:
        pytest.skip("%s is missing: run scripts/setup.sh" % tool)
    lab = _lab_workspace(tmp_path, with_venv=with_venv)
    env = _clean_environment(python_bin)
    _run(command, str(lab), env)
    return lab, env


@pytest.fixture(scope="module")
def lab_builds(request, tmp_path_factory):
    """The lab builds the selected tests check, started together and run two at a time: a
    build is mostly cmake configuring, one core's work. {name: future of (lab, env)}; a
    failed build fails, and a skip inside one skips, the test that waits for it."""
    wanted = sorted({BUILD_OF_TEST[item.originalname] for item in request.session.items
                     if item.module.__name__ == __name__ and item.originalname in BUILD_OF_TEST})
    with ThreadPoolExecutor(max_workers=max(1, min(2, os.cpu_count() or 1))) as pool:
        yield {name: pool.submit(_build, name, tmp_path_factory.mktemp(name))
               for name in wanted}


def _built(lab_builds, name):
    """The lab workspace of build ``name`` and its environment, once built (re-raising the
    build's failure or skip in the test that asks)."""
    return lab_builds[name].result()


def test_catkin_make_devel_and_install(lab_builds):
    lab, env = _built(lab_builds, "catkin_make")
    _nodes_run(lab, "devel/setup.bash", env)
    _nodes_run(lab, "install/setup.bash", env)
    _installed_copy(lab, "install", env)


def test_catkin_make_isolated_install(lab_builds):
    lab, env = _built(lab_builds, "catkin_make_isolated")
    _nodes_run(lab, "devel_isolated/setup.bash", env)
    _nodes_run(lab, "install_isolated/setup.bash", env)
    _installed_copy(lab, "install_isolated", env)


def test_catkin_build_devel_and_install(lab_builds):
    lab, env = _built(lab_builds, "catkin_build")
    _nodes_run(lab, "devel/setup.bash", env)
    _nodes_run(lab, "install/setup.bash", env)
    _installed_copy(lab, "install", env)


def test_a_robot_without_a_venv_uses_the_python_it_was_built_for(lab_builds):
    """pip against the system's Python: a python3 that has the packages in its own
    site-packages (the venv's interpreter stands for it here), and no .venv in the clone."""
    lab, env = _built(lab_builds, "without_venv")
    _nodes_run(lab, "devel/setup.bash", env)
    _nodes_run(lab, "install/setup.bash", env)


def test_catkin_make_run_tests(lab_builds):
    """After the other builds (a rostest suite runs here, and wants the cores to itself)."""
    for future in lab_builds.values():
        future.exception()  # finished, whatever its outcome (its own test reports it)
    lab, env = _built(lab_builds, "catkin_make")
    _catkin_run_tests(lab, env)
