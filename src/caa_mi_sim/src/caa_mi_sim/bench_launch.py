"""What the benchmarks through ROS share: a launch file on a master of its own, and a
measuring client in a process of its own on that master (rospy.init_node works once per
process, and each benchmark setting gets a fresh master)."""
import contextlib
import json
import os
import signal
import subprocess
import sys

from caa_mi_sim.run_trial import (free_port, isolated_environment, kill_processes_of_master,
                                  launch_file)


@contextlib.contextmanager
def launched(name, arguments, work):
    """Run launch/``name`` with ``arguments`` (name:=value strings) on a new master; yield
    the environment of a client of that master. Everything started is stopped after."""
    os.makedirs(work, exist_ok=True)
    port = free_port()
    env = isolated_environment(port, work)
    launch = subprocess.Popen(["roslaunch", "-p", str(port), launch_file(name)] + arguments,
                              env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True)
    try:
        yield env
    finally:
        os.killpg(launch.pid, signal.SIGINT)
        try:
            launch.wait(20)
        except subprocess.TimeoutExpired:
            os.killpg(launch.pid, signal.SIGKILL)
        kill_processes_of_master(env["ROS_MASTER_URI"])


def run_client(env, function, arguments, out, timeout):
    """Call ``function`` (module:name) with ``arguments`` and ``out`` in a new process on
    ``env``'s master; return the JSON it wrote to ``out``."""
    module, name = function.split(":")
    code = "import sys; from %s import %s; %s(*%r, %r)" % (module, name, name, tuple(arguments),
                                                           out)
    subprocess.run([sys.executable, "-c", code], env=env, check=True, timeout=timeout)
    with open(out, encoding="utf-8") as stream:
        return json.load(stream)
