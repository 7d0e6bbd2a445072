"""Child processes for the integration tests, their output collected line by line, and a
ROS master of a test's own."""
import contextlib
import glob
import os
import shutil
import signal
import subprocess
import threading
import time

import pytest

from caa_mi.own_master import Grace, OwnMaster, start_group, stop_group

# Wall seconds a test's process gets to end on SIGINT (a launch to stop its nodes), then SIGKILL.
STOP_GRACE = Grace(15.0)


def own_launch_files(root):
    """{package: its launch files' names}: each package's launch/ (the workspace's launch/
    links to them)."""
    owned = {}
    for path in sorted(glob.glob(os.path.join(root, "src", "*", "launch", "*.launch"))):
        package = os.path.basename(os.path.dirname(os.path.dirname(path)))
        owned.setdefault(package, []).append(os.path.basename(path))
    return owned


def installed_workspace(root):
    """Install the configured workspace at ``root`` into its install/ and return the path of
    install/setup.bash; skip the test when build/ is not configured."""
    build = os.path.join(root, "build")
    if not os.path.isfile(os.path.join(build, "CMakeCache.txt")):
        pytest.skip("the workspace is not configured: run scripts/setup.sh")
    # A fresh install: files that an earlier build installed and the sources no longer
    # have (a launch file that moved to another package) would otherwise stay.
    shutil.rmtree(os.path.join(root, "install"), ignore_errors=True)
    proc = subprocess.run(["cmake", "--build", build, "--target", "install"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    # The source space is the repository root: rospack must not find the installed copies
    # of the packages beside the sources (as build/ and devel/, install/ is ignored).
    open(os.path.join(root, "install", "CATKIN_IGNORE"), "a").close()
    return os.path.join(root, "install", "setup.bash")


def workspace_ready():
    """None when the workspace is built and sourced (rosrun finds its packages), else why
    not, for pytest.skip."""
    if shutil.which("rosrun") is None or shutil.which("roslaunch") is None:
        return "ROS is not installed: run scripts/setup.sh"
    packages = subprocess.run(["rospack", "list-names"], capture_output=True,
                              text=True).stdout.split()
    if "caa_mi_sim" not in packages:
        return "the workspace is not sourced: source devel/setup.bash (scripts/run_tests.sh does)"
    found = subprocess.run(["rospack", "find", "caa_mi_sim"], capture_output=True, text=True)
    if found.returncode != 0:
        return "caa_mi_sim is not built: run scripts/setup.sh"
    return None


def wait_until(predicate, timeout, what, shows=lambda: ""):
    """The first truthy value of ``predicate()`` within ``timeout`` s, else AssertionError
    saying ``what`` did not happen, with ``shows()`` (what there was to see)."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError("%s within %.0f s%s" % (what, timeout,
                                                 "; output:\n" + shows() if shows() else ""))


@contextlib.contextmanager
def own_master(home, launch=None):
    """A ROS master on a free port for this test (:class:`caa_mi.own_master.OwnMaster`):
    yields (environment for its processes, the list of started :class:`Process` es, the
    master's first: rosmaster, or with ``launch`` (a launch file and its name:=value
    arguments) roslaunch --screen, which starts the master); stops them all, the last
    first, and whatever else that master's clients started when done."""
    if shutil.which("rosmaster") is None:
        pytest.skip("ROS is not installed: run scripts/setup.sh")
    with OwnMaster(home) as master:
        first = master.core_command() if launch is None else \
            master.launch_command(launch, screen=True)
        started = [Process(first, master.env)]
        try:
            yield master.env, started
        finally:
            for process in started:
                if process.popen.poll() is None:
                    os.killpg(process.popen.pid, signal.SIGCONT)  # a test may have frozen one
            for process in reversed(started):
                process.stop()


class Process:
    """A child process whose output lines are collected as they come."""

    def __init__(self, args, env):
        env = dict(env, PYTHONUNBUFFERED="1")  # lines as they are printed, not at exit
        self.popen = start_group(args, env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                 text=True)
        self.lines = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.popen.stdout:
            self.lines.append(line.rstrip("\n"))

    def text(self):
        return "\n".join(self.lines)

    def received(self):
        """(wall time, value) of every line the process printed as two numbers."""
        samples = []
        for line in list(self.lines):
            parts = line.split()
            if len(parts) == 2:
                try:
                    samples.append((float(parts[0]), float(parts[1])))
                except ValueError:
                    pass
        return samples

    def wait_for(self, predicate, timeout, what):
        """:func:`wait_until`, showing this process's output when it fails."""
        return wait_until(predicate, timeout, what, lambda: self.text()[-3000:])

    def stop(self):
        """SIGINT to its process group, then SIGKILL (:func:`caa_mi.own_master.stop_group`)."""
        stop_group(self.popen, STOP_GRACE)
