"""A direct publisher (no queue, written in the publishing thread) must not hang on a
subscriber that stopped reading (a dead link, a frozen process): that connection is dropped
after the write timeout and the other subscribers keep receiving."""
import os
import signal
import sys
import time

from processes import Process, own_master

CLIENT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "direct_publisher_client.py")


def test_a_subscriber_that_stops_reading_does_not_stall_the_others(tmp_path):
    with own_master(str(tmp_path)) as (env, started):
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
