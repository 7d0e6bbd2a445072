"""The lockstep trial's topics, names, timers and clock: publish and subscribe in one
process, each message reaching its subscribers one physics step after it was published,
and the recorded topics written to the bag as the trial's recorder writes them.

Every subscriber gets its own copy of a message, deserialized from the bytes that were
published, as over ROS: a node that changes a message it received (laser_noise does)
changes nobody else's, and a value reads as it travelled (a LaserScan's ranges as
float32).
"""
import io
import os

import genpy

from caa_mi_experiment.recorder import DISK_FULL, STOP_FREE_MB, DiskFull, free_mb

#: s of sim time between two checks of the bag's free disk space
FREE_SPACE_PERIOD = 1.0


def topic_name(name):
    """A topic's name as the bag records it: absolute (``/tf``, ``/trial/info``)."""
    return "/" + name.lstrip("/")


class Names:
    """How one node's topic names resolve: ``~x`` into its private namespace, any other
    name through the node's remappings (a launch file's <remap>), all in the root
    namespace, as the trial's nodes run."""

    def __init__(self, node, remaps=()):
        self.node = node.strip("/")
        self.remaps = {topic_name(a): topic_name(b) for a, b in remaps}

    def __call__(self, name):
        """The absolute topic ``name`` resolves to for this node."""
        if name.startswith("~"):
            return "/%s/%s" % (self.node, name[1:].lstrip("/"))
        name = topic_name(name)
        return self.remaps.get(name, name)


class BagTime(genpy.Time):
    """A message's time in the bag, compared as one integer of nanoseconds. rosbag keeps
    each connection's index sorted by insertion (bisect.insort: a dozen comparisons of
    times per message written), and genpy's comparisons of two times cost several calls
    each: a third of a trial's writing time. The bag's bytes are genpy's."""

    __slots__ = ("_nsec",)

    def __init__(self, secs=0, nsecs=0):
        super().__init__(secs, nsecs)
        self._nsec = self.secs * 1000000000 + self.nsecs

    def _key(self, other):
        return other._nsec if type(other) is BagTime else other.to_nsec()

    def __lt__(self, other):
        return self._nsec < self._key(other)

    def __le__(self, other):
        return self._nsec <= self._key(other)

    def __gt__(self, other):
        return self._nsec > self._key(other)

    def __ge__(self, other):
        return self._nsec >= self._key(other)

    def __eq__(self, other):
        return isinstance(other, genpy.Time) and self._nsec == self._key(other)

    def __ne__(self, other):
        return not self == other

    def __hash__(self):
        return genpy.Time.__hash__(self)


class Bag:
    """The trial's bag: the recorded ``topics`` (config/record.yaml's), each under the name
    the list gives it (rosbag record keeps a relative name relative), each message at the
    bus's clock (the recorder stamps what it receives with the sim clock), with the
    publisher's connection header. The bag is written as ``path``.active and renamed when
    closed, as rosbag record does; below STOP_FREE_MB free on its disk the trial stops with
    DiskFull, the bag closed."""

    def __init__(self, path, topics, compression):
        import rosbag
        self.path = path
        self.topics = {topic_name(t): t for t in topics}  # bus topic -> the bag's name
        self._bag = rosbag.Bag(path + ".active", "w", compression=compression)
        self._checked = None

    def write(self, topic, msg, data, node, latch, now):
        """Record ``msg`` (serialized as ``data``) on ``topic`` at ``now`` if recorded."""
        if topic not in self.topics:
            return
        if self._checked is None or now - self._checked >= FREE_SPACE_PERIOD:
            self._checked = now
            directory = os.path.dirname(os.path.abspath(self.path))
            free = free_mb(directory)
            if free < STOP_FREE_MB:
                raise DiskFull("%s: %.1f MB free in %s; the recording stopped at %.0f s of sim "
                               "time, its bag closed" % (DISK_FULL, free, directory, now))
        topic = self.topics[topic]
        header = {"topic": topic, "type": msg._type, "md5sum": msg._md5sum,
                  "message_definition": msg._full_text, "callerid": "/" + node}
        if latch:
            header["latching"] = "1"
        self._bag.write(topic, (msg._type, data, msg._md5sum, None, type(msg)),
                        BagTime.from_sec(now), raw=True, connection_header=header)

    def close(self):
        """Close the bag and give it its name."""
        self._bag.close()
        os.replace(self.path + ".active", self.path)


class Bus:
    """Topics in one process, with a clock.

    ``now`` is what every node reads as the time: the last /clock tick, as rospy's clock
    under /use_sim_time. A message published during one step is delivered, in the order it
    was published, at the next :meth:`deliver` (the next physics step); a latched one also
    reaches a later subscriber at its first delivery.
    """

    def __init__(self, bag=None):
        self.now = 0.0
        self.tolerance = 0.0  # s a tick may fall short of a timer's due time (see Timer)
        self.bag = bag
        self._subscribers = {}  # topic -> [(message class, callback)]
        self._latched = {}      # topic -> serialized message
        self._queue = []        # (data, subscribers when published) since the last delivery
        self._late = []         # (message class, callback, data): latched, to a new subscriber

    def subscribe(self, topic, msg_class, callback):
        """Call ``callback(message)`` with each message on the absolute ``topic``."""
        self._subscribers.setdefault(topic, []).append((msg_class, callback))
        if topic in self._latched:
            self._late.append((msg_class, callback, self._latched[topic]))

    def listened(self, topic):
        """Whether anything subscribes to the absolute ``topic`` or records it."""
        return topic in self._subscribers or (self.bag is not None and topic in self.bag.topics)

    def publish(self, topic, msg, node, latch=False):
        """Publish ``msg`` on the absolute ``topic`` from ``node`` (for the bag's header)."""
        if not (latch or self.listened(topic)):
            return  # nobody listens: nothing to serialize
        buffer = io.BytesIO()
        msg.serialize(buffer)
        data = buffer.getvalue()
        if latch:
            self._latched[topic] = data
        # Those who subscribe later get a latched message as latched, not from the queue.
        self._queue.append((data, list(self._subscribers.get(topic, ()))))
        if self.bag is not None:
            self.bag.write(topic, msg, data, node, latch, self.now)

    def deliver(self):
        """Deliver what was published since the last call, in order."""
        late, self._late = self._late, []
        queue, self._queue = self._queue, []
        for msg_class, callback, data in late:
            callback(msg_class().deserialize(data))
        for data, subscribers in queue:
            for msg_class, callback in subscribers:
                callback(msg_class().deserialize(data))


class Timer:
    """A node's timer: ``callback()`` on the first clock tick at or after each multiple of
    ``period`` s from the start (rospy's timers under /use_sim_time fire on the clock's
    ticks in the same way). ``tolerance``: how far a tick may fall short of the due time
    and still count as on it (sim time is a sum of float steps)."""

    def __init__(self, name, rate, callback, tolerance):
        if not rate > 0:
            raise ValueError("%s: rate %r Hz must be > 0" % (name, rate))
        self.name = name
        self.period = 1.0 / rate
        self.callback = callback
        self.tolerance = tolerance
        self.due = self.period

    def fire(self, now):
        """Run the callback if it is due at ``now``; the next due time follows."""
        if now + self.tolerance < self.due:
            return
        while self.due <= now + self.tolerance:
            self.due += self.period
        self.callback()
