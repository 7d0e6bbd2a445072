"""A direct publisher (no queue, written in the publishing thread) must not hang on a
subscriber that stopped reading (a dead link, a frozen process): that connection is dropped
after the write timeout and the other subscribers keep receiving."""
import os
import shutil
import signal
import sys
import time

import pytest
from processes import Process

from caa_mi_sim.run_trial import free_port, isolated_environment, kill_processes_of_master

CLIENT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "direct_publisher_client.py")


def test_a_subscriber_that_stops_reading_does_not_stall_the_others(tmp_path):
    if shutil.which("rosmaster") is None:
        pytest.skip("ROS is not installed: run scripts/setup.sh")
    port = free_port()
    env = isolated_environment(port, str(tmp_path))
    started = []
    try:
        started.append(Process(["rosmaster", "--core", "-p", str(port)], env))
        frozen = Process([sys.executable, CLIENT, "sub"], env)
        live = Process([sys.executable, CLIENT, "sub"], env)
        started += [frozen, live]
        started.append(Process([sys.executable, CLIENT, "pub"], env))
        for sub in (frozen, live):
            sub.wait_for(lambda s=sub: len(s.received()) > 5, 60, "no messages")
        os.kill(frozen.popen.pid, signal.SIGSTOP)  # the rospy process itself (no wrapper)
        stopped = time.time()
        time.sleep(6.0)
        late = [t for t, _ in live.received() if t > stopped + 3.0]
        assert len(late) > 10, "the live subscriber got %d messages in the 3 s after the " \
            "frozen one's buffers filled: the publisher hangs on it" % len(late)
    finally:
        for process in started:
            if process.popen.poll() is None:
                os.killpg(process.popen.pid, signal.SIGCONT)
        for process in reversed(started):
            process.stop()
        kill_processes_of_master(env["ROS_MASTER_URI"])
