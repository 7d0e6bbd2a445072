"""What a node knows about its ROS master, from polling it.

rospy registers with the master once, at init_node, and never again: when the master dies
the node's existing connections carry on but no new one can be made, and a master started
in its place knows nothing of the node. A node that polls the master (its pid, a cheap
XML-RPC call) can tell the three cases apart and act on them: lost (log, and on the robot's
mixer command zero), back (the same master answers again after a network outage) and
restarted (a new master, with a new pid, that the node must register with again).
"""
import enum


class MasterEvent(enum.Enum):
    """A change in what the node knows about its master."""

    LOST = "lost"
    BACK = "back"            # the same master answers again: registrations still stand
    RESTARTED = "restarted"  # a new master: register everything again


class MasterLink:
    """The state of the node's link to its master, fed one poll at a time."""

    def __init__(self, pid):
        """``pid``: the master's pid at start-up (the node has just registered with it)."""
        self.pid = pid
        self.lost = False

    def observe(self, pid):
        """Record one poll: the master's pid, or None when it did not answer in time.

        Return the :class:`MasterEvent` this poll brings, or None when nothing changed. A
        pid change without a failed poll in between is a restart too (a master that was
        replaced between two polls).
        """
        if pid is None:
            if self.lost:
                return None
            self.lost = True
            return MasterEvent.LOST
        event = None
        if pid != self.pid:
            event = MasterEvent.RESTARTED
        elif self.lost:
            event = MasterEvent.BACK
        self.pid, self.lost = pid, False
        return event

    def registration_failed(self):
        """Registering with a restarted master failed: the master counts as lost, and its
        next answer as a restart again."""
        self.pid, self.lost = None, True
