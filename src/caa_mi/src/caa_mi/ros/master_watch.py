"""Every caa_mi and caa_mi_sim node watches its ROS master: it logs the master's loss, and
registers its topics and services again with a master restarted in its place (rospy does
neither by itself; the recorder's rosbag record and run_trial's client do not either).

The mixer also stops the base while the master is lost: see mixer_node. A
:class:`ReconnectingSubscription` connects a subscription again to a publisher whose
connection rospy dropped and gave up on.
"""
import threading
import time
import xmlrpc.client

import rosgraph
import rospy
from rospy.impl.registration import get_service_manager, get_topic_manager

from caa_mi.master_link import MasterEvent, MasterLink

#: s between polls of the master for a node that acts on its loss (the mixer), and how long
#: one poll may take: together under the 1 s in which the mixer must stop the base when the
#: master is gone (a refused connection, the usual case, fails at once; a master behind a
#: dead link takes the whole timeout).
SAFETY_POLL_PERIOD = 0.25
POLL_TIMEOUT = 0.5
#: s between polls for every other node, which only logs the loss and registers again: a
#: dozen nodes polling four times a second cost the master a few percent of a core.
POLL_PERIOD = 1.0


class _TimeoutTransport(xmlrpc.client.Transport):
    """XML-RPC over HTTP with a socket timeout (the standard transport waits for ever)."""

    def __init__(self, timeout):
        super().__init__()
        self._timeout = timeout

    def make_connection(self, host):
        connection = super().make_connection(host)
        connection.timeout = self._timeout
        return connection


def _proxy(uri, timeout=POLL_TIMEOUT):
    return xmlrpc.client.ServerProxy(uri, transport=_TimeoutTransport(timeout), allow_none=True)


def master_pid(master_uri, caller_id, timeout=POLL_TIMEOUT):
    """The pid of the master at ``master_uri``, or None when it does not answer in time
    (or answers what a master would not)."""
    try:
        code, _message, pid = _proxy(master_uri, timeout).getPid(caller_id)
    except Exception:  # refused, timed out, a broken reply: all mean no master here
        return None
    return pid if code == 1 else None


def knows_this_node(master_uri, caller_id):
    """Whether the master at ``master_uri`` has this node registered (a master restarted
    with the same pid, as in a container, answers like the old one but knows nothing)."""
    try:
        code, _message, _uri = _proxy(master_uri).lookupNode(caller_id, caller_id)
    except Exception:
        return False
    return code == 1


def register_again(master_uri):
    """Register every publication, subscription and service of this node with the master at
    ``master_uri`` (as rospy does once at init_node), and connect the subscriptions to the
    publishers it names. Raises OSError or xmlrpc.client.Error when the master stops
    answering part way."""
    caller_id, node_uri = rospy.get_caller_id(), rospy.core.get_node_uri()
    master = _proxy(master_uri, timeout=5.0)
    for name, data_type in get_topic_manager().get_publications():
        master.registerPublisher(caller_id, name, data_type, node_uri)
    for name, data_type in get_topic_manager().get_subscriptions():
        code, _message, publishers = master.registerSubscriber(caller_id, name, data_type,
                                                               node_uri)
        if code == 1:
            # The node's own slave API makes the connections, as when the master calls it.
            _proxy(node_uri, timeout=5.0).publisherUpdate("/master", name, publishers)
    for name, service_uri in get_service_manager().get_services():
        master.registerService(caller_id, name, service_uri, node_uri)


class MasterWatch:
    """Polls the master in a daemon thread; calls ``on_lost`` when it stops answering and
    ``on_back`` once it answers again and this node is registered with it."""

    def __init__(self, on_lost=(), on_back=(), period=POLL_PERIOD):
        self.master_uri = rosgraph.get_master_uri()
        self.period = period
        self.on_lost, self.on_back = list(on_lost), list(on_back)
        self._link = MasterLink(master_pid(self.master_uri, rospy.get_caller_id()))
        self._thread = threading.Thread(target=self._run, name="master_watch", daemon=True)
        self._thread.start()

    @property
    def lost(self):
        """Whether the master is lost now (as of the last poll)."""
        return self._link.lost

    def _run(self):
        caller_id = rospy.get_caller_id()
        while not rospy.is_shutdown():
            time.sleep(self.period)
            event = self._link.observe(master_pid(self.master_uri, caller_id))
            if event is MasterEvent.BACK and not knows_this_node(self.master_uri, caller_id):
                event = MasterEvent.RESTARTED
            if event is MasterEvent.LOST:
                rospy.logerr("%s: lost the ROS master at %s: carrying on with the connections "
                             "made; nothing new can connect until a master answers there",
                             rospy.get_name(), self.master_uri)
                self._call(self.on_lost)
            elif event is MasterEvent.RESTARTED:
                try:
                    register_again(self.master_uri)
                except Exception as error:  # the master went again part way, or answered oddly
                    rospy.logwarn("%s: a new ROS master at %s, but registering with it failed "
                                  "(%s): trying again", rospy.get_name(), self.master_uri, error)
                    self._link.registration_failed()
                    continue
                rospy.logwarn("%s: a new ROS master at %s: registered every topic and "
                              "service with it again", rospy.get_name(), self.master_uri)
                self._call(self.on_back)
            elif event is MasterEvent.BACK:
                rospy.logwarn("%s: the ROS master at %s answers again", rospy.get_name(),
                              self.master_uri)
                self._call(self.on_back)

    @staticmethod
    def _call(callbacks):
        # A failing callback must not end the watch: the mixer's safety depends on it.
        for callback in callbacks:
            try:
                callback()
            except Exception as error:
                rospy.logerr("%s: master watch callback %r failed: %s", rospy.get_name(),
                             callback, error)


class ReconnectingSubscription:
    """Connects ``subscriber`` (a rospy.Subscriber) again to each live publisher of its
    topic that it has lost the connection to, polling the master every ``period`` s.

    rospy drops a subscriber's connection on a message it cannot deserialize, then tries
    to connect again with the old connection's stale buffer, fails the handshake and gives
    up for good: while both nodes run, nothing more arrives from that publisher. A
    publisher that the master names, that still answers that it publishes the topic, but
    that has had no connection at two polls running (a new one connects well within a
    poll) is connected again through this node's own slave API, as when the master
    announces a new publisher.
    """

    def __init__(self, subscriber, period=2.0):
        self.subscriber, self.period = subscriber, period
        threading.Thread(target=self._run, name="reconnect " + subscriber.resolved_name,
                         daemon=True).start()

    def _run(self):
        master_uri, caller_id = rosgraph.get_master_uri(), rospy.get_caller_id()
        topic, data_type = self.subscriber.resolved_name, self.subscriber.type
        node_uri = rospy.core.get_node_uri()
        unconnected = set()
        while not rospy.is_shutdown():
            time.sleep(self.period)
            impl = get_topic_manager().get_subscriber_impl(topic)
            if impl is None:  # unsubscribed: registering it again would undo that
                return
            try:
                # Registering again changes nothing and answers the topic's publishers.
                code, _message, publishers = _proxy(master_uri).registerSubscriber(
                    caller_id, topic, data_type, node_uri)
            except Exception:  # the master is away: MasterWatch says so
                continue
            if code != 1:
                continue
            connected = {c.endpoint_id for c in impl.connections}
            missing = {uri for uri in publishers if uri not in connected}
            lost = [uri for uri in missing & unconnected if _publishes(uri, caller_id, topic)]
            unconnected = missing
            if not lost:
                continue
            # A publisher that keeps refusing (another message type) is named once a minute.
            rospy.logwarn_throttle_identical(
                60.0, "%s: no connection to %s on %s any more: connecting again"
                % (rospy.get_name(), ", ".join(sorted(lost)), topic))
            try:
                _proxy(node_uri, timeout=5.0).publisherUpdate("/master", topic, lost)
            except Exception as error:  # shutting down; else tried again at the next poll
                rospy.logdebug("%s: connecting %s again failed: %s", rospy.get_name(), topic,
                               error)


def _publishes(node_uri, caller_id, topic):
    """Whether the node at ``node_uri`` answers that it publishes ``topic`` (a node killed
    without unregistering stays on the master's list)."""
    try:
        code, _message, publications = _proxy(node_uri).getPublications(caller_id)
    except Exception:
        return False
    return code == 1 and any(name == topic for name, _type in publications)


def init_node(name, watch_period=POLL_PERIOD, **kwargs):
    """``rospy.init_node(name, **kwargs)``, then a :class:`MasterWatch` on this node's
    master polling every ``watch_period`` s, returned so that a node can act on the
    master's loss too."""
    rospy.init_node(name, **kwargs)
    return MasterWatch(period=watch_period)
