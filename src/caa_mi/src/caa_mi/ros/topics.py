"""Publishers for small, frequent messages."""
import warnings

import rospy


def publish_from_timer(publisher, msg):
    """Publish from a timer callback: at shutdown rospy closes the topic under the timer's
    feet, and the message is then dropped rather than raised as a traceback."""
    try:
        publisher.publish(msg)
    except rospy.ROSException:
        if not rospy.is_shutdown():
            raise


def direct_publisher(name, data_class, **kwargs):
    """A publisher that writes to its subscribers in the publishing thread.

    rospy's default (a queue_size) gives every subscriber connection a thread of its own
    that wakes on every message; for /clock at 90 messages a second to a dozen nodes that
    costs the publisher three times the CPU of writing directly (measured in the issue
    note). rospy asks for this with ``queue_size=None`` and warns that it may block: a
    write to a local subscriber does not block unless that subscriber has stopped reading
    for thousands of messages, and then the trial is broken anyway.
    """
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "The publisher should be created with an explicit",
                                SyntaxWarning)
        return rospy.Publisher(name, data_class, queue_size=None, **kwargs)
