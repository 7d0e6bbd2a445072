"""Publishers for small, frequent messages."""
import warnings

import rospy
from rospy.impl.registration import get_topic_manager


def publish_from_timer(publisher, msg):
    """Publish from a timer or subscriber callback: at shutdown rospy closes the topic under
    the callback's feet, and the message is then dropped rather than raised as a traceback.
    rospy closes its topics in a pre-shutdown hook, before is_shutdown() turns true, so
    the test is whether a shutdown was requested."""
    try:
        publisher.publish(msg)
    except rospy.ROSException:
        if not rospy.core.is_shutdown_requested():
            raise


def direct_publisher(name, data_class, **kwargs):
    """A publisher that writes to its subscribers in the publishing thread.

    rospy's default (a queue_size) gives every subscriber connection a thread of its own
    that wakes on every message; for /clock at 90 messages a second to a dozen nodes that
    costs the publisher three times the CPU of writing directly (measured in the issue
    note). rospy asks for this with ``queue_size=None`` and warns that it may block: a
    write to a local subscriber does not block unless that subscriber has stopped reading
    for thousands of messages. A subscriber behind a network link that went down stops
    reading at once, and blocked the simulation for good: each connection's socket gets a
    write timeout, after which rospy drops that connection. That subscriber then receives
    nothing more from this publisher until it subscribes again (rospy and roscpp do not
    reconnect a dropped connection by themselves): one stuck subscriber lost instead of a
    simulation frozen for all.
    """
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "The publisher should be created with an explicit",
                                SyntaxWarning)
        publisher = rospy.Publisher(name, data_class, queue_size=None,
                                    subscriber_listener=_WriteTimeout(), **kwargs)
    return publisher


def queued_publisher(name, data_class, **kwargs):
    """rospy's queued publisher (a thread per subscriber connection; a full queue drops
    messages): for subscribers that may sit behind a network link."""
    return rospy.Publisher(name, data_class, queue_size=10, **kwargs)


#: s a direct publisher's write may wait for a subscriber that stopped reading.
DIRECT_WRITE_TIMEOUT = 1.0


class _WriteTimeout(rospy.SubscribeListener):
    """Gives every new subscriber connection of a publisher a socket write timeout."""

    def peer_subscribe(self, topic_name, topic_publish, peer_publish):
        publisher = get_topic_manager().get_publisher_impl(topic_name)
        for connection in publisher.connections if publisher is not None else ():
            sock = getattr(connection, "socket", None)
            if sock is not None and sock.gettimeout() is None:
                sock.settimeout(DIRECT_WRITE_TIMEOUT)
