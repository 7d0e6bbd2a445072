"""A dead ROS master stops the base: the mixer commands zero within 1 s while the teleop
command still arrives over its old connection, every node logs the loss, and once a new
master is up the nodes register with it again, so a node started after it reaches the mixer."""
import os
import signal
import sys
import time
import xmlrpc.client

from processes import Process, own_master, wait_until

CLIENT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "master_loss_client.py")


def test_a_lost_master_stops_the_base_and_a_new_one_is_joined(tmp_path):
    with own_master(str(tmp_path)) as (env, started):
        port = env["ROS_MASTER_URI"].rsplit(":", 1)[1]
        master = started[0]

        def start(args):
            started.append(Process(args, env))
            return started[-1]

        mixer = start(["rosrun", "caa_mi", "mixer", "_initial_level:=teleop"])
        teleop = start(["rosrun", "caa_mi", "teleop"])
        client = start([sys.executable, CLIENT, "0.4"])
        client.wait_for(lambda: any(x == 0.4 for _, x in client.received()), 60,
                        "the mixer never forwarded the teleop command")
        master_api = xmlrpc.client.ServerProxy(env["ROS_MASTER_URI"])
        wait_until(lambda: all(master_api.lookupNode("/test", name)[0] == 1
                               for name in ("/mixer", "/teleop")), 30,
                   "mixer and teleop registered")  # a node still starting cannot notice
        time.sleep(0.5)

        master.popen.send_signal(signal.SIGKILL)
        killed = time.time()
        time.sleep(3.0)
        after = [(t, x) for t, x in client.received() if t > killed + 1.0]
        assert after, "the mixer fell silent: the base keeps its last command"
        assert all(x == 0.0 for _, x in after), \
            "the mixer forwarded %s more than 1 s after the master died" % \
            sorted({x for _, x in after})
        for node in (mixer, teleop):  # teleop polls once a second
            node.wait_for(lambda n=node: "lost the ROS master" in n.text(), 5,
                          "no loss logged")

        start(["rosmaster", "--core", "-p", port])
        restarted = time.time()
        client.wait_for(lambda: any(x == 0.4 for t, x in client.received() if t > restarted),
                        20, "the mixer did not forward again after the master came back")
        late = start([sys.executable, CLIENT, "0.2"])
        late.wait_for(lambda: any(x == 0.2 for _, x in late.received()), 30,
                      "a node started after the restart cannot reach the mixer")
        for node in (mixer, teleop):
            node.wait_for(lambda n=node: "registered every topic" in n.text(), 10,
                          "no re-registration logged")
