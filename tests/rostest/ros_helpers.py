"""What the rostest nodes share: waiting for messages that satisfy a condition, the operator's
LOA requests, goals for the robot's move_base once its navigation is ready, and the runner
that puts a suite's tests in the order asked for."""
import os
import threading
import time
import unittest

import actionlib
import rosgraph
import rospy
import rostest
from caa_mi_msgs.msg import LoaRequest, LoaState
from geometry_msgs.msg import PoseArray, Twist
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal

#: The environment variable that orders a suite's tests: unset or "name" runs them in name
#: order (unittest's), "reverse" in reverse name order. tests/integration runs every suite
#: reversed: a test that only passes after another one it sorts behind then fails.
ORDER_VARIABLE = "CAA_MI_TEST_ORDER"


class Recorder:
    """Keeps every message of one topic with its receipt (wall) time."""

    def __init__(self, topic, msg_type):
        self.messages = []
        self._cond = threading.Condition()
        self.sub = rospy.Subscriber(topic, msg_type, self._on_msg)

    def _on_msg(self, msg):
        with self._cond:
            self.messages.append((time.monotonic(), msg))
            self._cond.notify_all()

    def wait_for(self, predicate, timeout, since=0.0):
        """Return the first message received after ``since`` that satisfies ``predicate``."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while True:
                for stamp, msg in self.messages:
                    if stamp >= since and predicate(msg):
                        return msg
                remaining = deadline - time.monotonic()
                if remaining <= 0 or rospy.is_shutdown():
                    return None
                self._cond.wait(min(remaining, 0.1))

    def since(self, start):
        """Messages received at or after ``start``, as (time, message)."""
        with self._cond:
            return [(t, m) for t, m in self.messages if t >= start]

    def latest(self, timeout=10.0):
        """The newest message (waiting up to ``timeout`` for a first one), or None."""
        if self.wait_for(lambda m: True, timeout) is None:
            return None
        with self._cond:
            return self.messages[-1][1]

    def wait_quiet(self, quiet, timeout):
        """Wait until nothing has arrived for ``quiet`` seconds from now or later; False if
        that did not happen within ``timeout``."""
        called = time.monotonic()
        deadline = called + timeout
        while time.monotonic() < deadline:
            with self._cond:
                last = max(self.messages[-1][0], called) if self.messages else called
            if time.monotonic() - last >= quiet:
                return True
            time.sleep(0.05)
        return False


class Repeater:
    """Publishes ``msg`` at a fixed rate in a thread while it is not None."""

    def __init__(self, publisher, rate):
        self.publisher = publisher
        self.period = 1.0 / rate
        self.msg = None
        self.last_sent = None
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        while not rospy.is_shutdown():
            with self._lock:
                if self.msg is not None:
                    self.publisher.publish(self.msg)
                    self.last_sent = time.monotonic()
            time.sleep(self.period)

    def stop(self):
        """Stop sending; returns the time of the last message sent (None if none was): none
        follows it, since sending holds the same lock."""
        with self._lock:
            self.msg = None
            return self.last_sent


class LoaClient:
    """The operator's side of the mixer: the LOA in force (loa_state, published on a change
    only) and requests for a level (loa_request, latched, so a late subscriber gets it)."""

    def __init__(self):
        self.states = Recorder("loa_state", LoaState)
        self.publisher = rospy.Publisher("loa_request", LoaRequest, queue_size=1, latch=True)

    def current(self, timeout=10.0):
        """The LoaState in force; raises AssertionError if none arrived in ``timeout``."""
        state = self.states.latest(timeout)
        assert state is not None, "no loa_state in %.0f s" % timeout
        return state

    def request(self, level, timeout=10.0):
        """Bring the mixer to ``level`` as the operator, unless it is there already; returns
        the LoaState that shows the level, raises AssertionError if none did in time."""
        if self.current().level == level:
            return self.current()
        since = time.monotonic()
        self.publisher.publish(LoaRequest(level=level, initiator=LoaState.INITIATOR_OPERATOR,
                                          reason="test"))
        state = self.states.wait_for(lambda m: m.level == level, timeout, since=since)
        assert state is not None, "loa_state never showed level %d" % level
        return state


def wait_for_subscribers(publishers, timeout=10.0):
    """Wait until every publisher has a subscriber, so no early message is lost."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if all(p.get_num_connections() > 0 for p in publishers):
            return True
        time.sleep(0.05)
    return False


def twist(linear_x):
    """A Twist moving straight at ``linear_x`` m/s."""
    msg = Twist()
    msg.linear.x = linear_x
    return msg


def goal_at(x, y):
    """A move_base goal at (x, y) in the map frame, facing yaw 0, stamped now."""
    goal = MoveBaseGoal()
    goal.target_pose.header.frame_id = "map"
    goal.target_pose.header.stamp = rospy.Time.now()
    goal.target_pose.pose.position.x, goal.target_pose.pose.position.y = x, y
    goal.target_pose.pose.orientation.w = 1.0
    return goal


#: The navigation nodes of navigation.launch: the robot's and the expert's.
NAVIGATION_NODES = ("move_base", "expert_move_base")
#: Scans each navigation node must have been sent before it counts as ready.
READY_SCANS = 3


def _scan_topics(nodes, deadline):
    """The LaserScan topics each of ``nodes`` subscribes to, per the master, once every
    node subscribes to one; {} if that did not happen by ``deadline``."""
    master = rosgraph.Master(rospy.get_name())
    wanted = {rospy.resolve_name(n) for n in nodes}
    while time.monotonic() < deadline and not rospy.is_shutdown():
        scans = {t for t, kind in master.getTopicTypes() if kind == "sensor_msgs/LaserScan"}
        subscribed = {}
        for topic, subscribers in master.getSystemState()[1]:
            for node in wanted.intersection(subscribers):
                if topic in scans:
                    subscribed.setdefault(node, set()).add(topic)
        if set(subscribed) == wanted:
            return subscribed
        time.sleep(0.1)
    return {}


def wait_for_navigation(nodes=NAVIGATION_NODES, timeout=60.0):
    """Wait until every navigation node serves its action, each whose costmap takes a scan
    (~obstacle_layer, true unless set) subscribes to its scan, and that scan has carried
    :data:`READY_SCANS` messages since: its costmap has seen obstacles. Returns {node: its
    connected action client}."""
    deadline = time.monotonic() + timeout
    clients = {}
    for node in nodes:
        clients[node] = actionlib.SimpleActionClient(node, MoveBaseAction)
        assert clients[node].wait_for_server(
            rospy.Duration(max(0.1, deadline - time.monotonic()))), "no %s action server" % node
    scanning = [n for n in nodes if rospy.get_param(n + "/obstacle_layer", True)]
    topics = _scan_topics(scanning, deadline) if scanning else {}
    assert topics or not scanning, \
        "not every one of %s subscribed to a LaserScan topic" % ", ".join(scanning)
    for topic in sorted(set().union(*topics.values())):
        scans = Recorder(topic, rospy.AnyMsg)
        got = scans.wait_for(lambda _: len(scans.messages) >= READY_SCANS,
                             max(0.1, deadline - time.monotonic()))
        scans.sub.unregister()
        assert got is not None, "%s carried fewer than %d scans" % (topic, READY_SCANS)
    return clients


def navigation_client(timeout=60.0):
    """move_base's action client once the navigation is ready (:func:`wait_for_navigation`),
    and the world's waypoints."""
    client = wait_for_navigation(timeout=timeout)["move_base"]
    return client, rospy.wait_for_message("waypoints", PoseArray, 30.0)


def run_suite(name, test_case):
    """Run ``test_case`` as rostest's test ``name`` of caa_mi_tests, its tests in the order
    :data:`ORDER_VARIABLE` asks for."""
    order = os.environ.get(ORDER_VARIABLE, "name")
    if order not in ("name", "reverse"):
        raise SystemExit("%s=%r: use name or reverse" % (ORDER_VARIABLE, order))
    if order == "reverse":
        # rostest.rosrun loads the tests with a default TestLoader, which sorts by this.
        unittest.TestLoader.sortTestMethodsUsing = staticmethod(lambda a, b: (a < b) - (a > b))
    rostest.rosrun("caa_mi_tests", name, test_case)
