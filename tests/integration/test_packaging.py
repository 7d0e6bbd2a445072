"""What a ROS user expects of the packages: every launch file by package name, from the
devel space and after an install, the rviz config by package, and nodes that find their
pip packages whichever Python starts them."""
import glob
import os
import shutil
import subprocess

import pytest

from processes import installed_workspace, own_launch_files

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LAUNCH_FILES = sorted(os.path.basename(p) for p in glob.glob(os.path.join(ROOT, "launch",
                                                                          "*.launch")))
OWN_LAUNCH_FILES = own_launch_files(ROOT)


def _sourced(setup):
    if shutil.which("roslaunch") is None:
        pytest.skip("roslaunch is not installed: run scripts/setup.sh")
    if not os.path.isfile(setup):
        pytest.skip("%s is missing: run scripts/setup.sh" % setup)


def _in(setup, command):
    """Run ``command`` in bash with ``setup`` sourced (a fresh ROS environment)."""
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("ROS_", "CMAKE_PREFIX", "PYTHONPATH", "LD_LIBRARY", "PKG_CONFIG"))}
    return subprocess.run(["bash", "-c", "source %s && %s" % (setup, command)], env=env,
                          capture_output=True, text=True, timeout=300)


def test_there_are_launch_files():
    assert "trial.launch" in LAUNCH_FILES and "sim.launch" in LAUNCH_FILES


def test_the_workspace_launch_folder_links_to_each_packages_own_files():
    """launch/ and rviz/ keep the layout: each file there is a link to the one package
    that owns it, and every package's launch file has its link."""
    linked = {}
    for name in LAUNCH_FILES:
        path = os.path.join(ROOT, "launch", name)
        assert os.path.islink(path), "launch/%s is not a link into a package" % name
        target = os.path.relpath(os.path.realpath(path), os.path.join(ROOT, "src"))
        package, folder, _ = target.split(os.sep)
        assert folder == "launch" and name in OWN_LAUNCH_FILES[package], target
        linked.setdefault(package, []).append(name)
    assert linked == OWN_LAUNCH_FILES
    assert os.path.realpath(os.path.join(ROOT, "rviz", "operator.rviz")) == \
        os.path.join(ROOT, "src", "caa_mi", "rviz", "operator.rviz")


@pytest.mark.parametrize("package", sorted(OWN_LAUNCH_FILES))
def test_every_launch_file_by_package_from_the_devel_space(package):
    setup = os.path.join(ROOT, "devel", "setup.bash")
    _sourced(setup)
    for name in OWN_LAUNCH_FILES[package]:
        proc = _in(setup, "roslaunch --files %s %s" % (package, name))
        assert proc.returncode == 0, "roslaunch %s %s: %s" % (package, name, proc.stderr)
        assert name in proc.stdout


def test_rviz_config_by_package():
    setup = os.path.join(ROOT, "devel", "setup.bash")
    _sourced(setup)
    proc = _in(setup, "ls $(rospack find caa_mi)/rviz/operator.rviz")
    assert proc.returncode == 0, proc.stderr


def test_a_node_started_by_the_system_python_finds_its_pip_packages():
    """A workspace built with the venv's Python or /usr/bin/python3: the env hook puts the
    venv's site-packages on PYTHONPATH, so numpy, OpenCV and pyfuzzylite import."""
    setup = os.path.join(ROOT, "devel", "setup.bash")
    _sourced(setup)
    for node in ("caa_mi/mi_controller", "caa_mi/head_pose", "caa_mi_sim/move_base"):
        proc = _in(setup, "/usr/bin/python3 %s --help"
                   % os.path.join(ROOT, "devel", "lib", node))
        assert proc.returncode == 0, "%s: %s" % (node, proc.stderr[-2000:])


def test_every_launch_file_by_package_after_install():
    setup = installed_workspace(ROOT)
    _sourced(setup)
    for package, names in OWN_LAUNCH_FILES.items():
        for name in names:
            proc = _in(setup, "roslaunch --files %s %s" % (package, name))
            assert proc.returncode == 0, "installed %s %s: %s" % (package, name, proc.stderr)
            assert os.path.join(ROOT, "install") in proc.stdout
    proc = _in(setup, "ls $(rospack find caa_mi)/rviz/operator.rviz")
    assert proc.returncode == 0, proc.stderr
