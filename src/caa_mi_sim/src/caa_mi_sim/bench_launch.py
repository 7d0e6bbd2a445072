"""What the benchmarks through ROS share: a launch file on a master of its own, and a
measuring client in a process of its own on that master (rospy.init_node works once per
process, and each benchmark setting gets a fresh master)."""
import contextlib
import json
import os
import subprocess
import sys

from caa_mi.own_master import Grace, OwnMaster
from caa_mi_sim.run_trial import launch_file

# Wall seconds roslaunch gets to stop its nodes before SIGKILL: a benchmark records nothing.
STOP_GRACE = Grace(20.0)


@contextlib.contextmanager
def launched(name, arguments, work):
    """Run launch/``name`` with ``arguments`` (name:=value strings) on a new master (its
    ROS_HOME ``work``); yield the environment of a client of that master. Everything
    started is stopped after."""
    os.makedirs(work, exist_ok=True)
    with OwnMaster(work) as master:
        master.launch([launch_file(name)] + arguments, grace=STOP_GRACE,
                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        yield master.env


def run_client(env, function, arguments, out, timeout):
    """Call ``function`` (module:name) with ``arguments`` and ``out`` in a new process on
    ``env``'s master; return the JSON it wrote to ``out``."""
    module, name = function.split(":")
    code = "import sys; from %s import %s; %s(*%r, %r)" % (module, name, name, tuple(arguments),
                                                           out)
    subprocess.run([sys.executable, "-c", code], env=env, check=True, timeout=timeout)
    with open(out, encoding="utf-8") as stream:
        return json.load(stream)
