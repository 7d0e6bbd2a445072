"""actionlib's SimpleActionServer for MoveBase on the lockstep bus, as the move_base node
uses it: the goal, cancel, status and result topics, the goal states and their texts, the
status list at actionlib's 5 Hz (and at each change), a finished goal kept in it for 5 s.

What the trial never sends is left out: its goals carry no goal id and no stamp of their
own (move_base gives each an id and a stamp from its clock, so a newer goal is never
older than the current one), and its cancels are the mixer's cancel-everything.
"""
import genpy
from actionlib_msgs.msg import GoalID, GoalStatus, GoalStatusArray
from move_base_msgs.msg import MoveBaseActionGoal, MoveBaseActionResult


#: Hz of the status list, actionlib's default status_frequency
STATUS_RATE = 5.0
#: s a finished goal stays in the status list, actionlib's default status_list_timeout
STATUS_LIST_TIMEOUT = 5.0
#: SimpleActionServer's texts
ACCEPTED = "This goal has been accepted by the simple action server"
REPLACED = "This goal was canceled because another goal was received by the simple action server"


class _Goal:
    """One goal's status (a GoalStatus), the goal itself and when it finished."""

    def __init__(self, status, goal):
        self.status = status
        self.goal = goal
        self.finished = None


class SimpleActionServer:
    """The action server of the node ``node`` (its namespace, e.g. move_base), calling
    ``goal_callback()`` on a new goal and ``preempt_callback()`` on a cancel of the current
    one, as SimpleActionServer's registered callbacks."""

    def __init__(self, bus, node, goal_callback, preempt_callback):
        self.bus = bus
        self.node = node
        self.goal_callback = goal_callback
        self.preempt_callback = preempt_callback
        self._goals = []
        self.current = self.next = None
        self.preempt_request = self.new_goal_preempt_request = False
        self._count = 0
        bus.subscribe("/%s/goal" % node, MoveBaseActionGoal, self._on_goal)
        bus.subscribe("/%s/cancel" % node, GoalID, self._on_cancel)
        self.publish_status()

    # --- the topics ----------------------------------------------------------------------

    def _on_goal(self, msg):
        now = genpy.Time.from_sec(self.bus.now)
        self._count += 1
        goal_id = GoalID(stamp=now, id="/%s-%d-%d.%d" % (self.node, self._count, now.secs,
                                                         now.nsecs))
        goal = _Goal(GoalStatus(goal_id=goal_id, status=GoalStatus.PENDING), msg)
        self._goals.append(goal)
        if self.next is not None:
            self._cancel(self.next, REPLACED)
        self.next = goal
        self.new_goal_preempt_request = False
        if self.is_active():
            self.preempt_request = True
            self.preempt_callback()
        self.goal_callback()

    def _on_cancel(self, msg):
        everything = msg.id == "" and msg.stamp.is_zero()
        for goal in list(self._goals):
            gid = goal.status.goal_id
            if not (everything or msg.id == gid.id
                    or (not msg.stamp.is_zero() and gid.stamp <= msg.stamp)):
                continue
            state = goal.status.status
            if state not in (GoalStatus.PENDING, GoalStatus.ACTIVE):
                continue
            goal.status.status = (GoalStatus.RECALLING if state == GoalStatus.PENDING
                                  else GoalStatus.PREEMPTING)
            self.publish_status()
            if goal is self.current:
                self.preempt_request = True
                self.preempt_callback()
            elif goal is self.next:
                self.new_goal_preempt_request = True

    def publish_status(self):
        """The status list now (its 5 Hz timer, and each change), without the goals that
        finished more than STATUS_LIST_TIMEOUT ago."""
        now = self.bus.now
        self._goals = [g for g in self._goals
                       if g.finished is None or g.finished + STATUS_LIST_TIMEOUT >= now]
        msg = GoalStatusArray(status_list=[GoalStatus(goal_id=g.status.goal_id,
                                                      status=g.status.status,
                                                      text=g.status.text)
                                           for g in self._goals])
        msg.header.stamp = genpy.Time.from_sec(now)
        self.bus.publish("/%s/status" % self.node, msg, self.node, latch=True)

    def _finish(self, goal, state, text):
        goal.status.status, goal.status.text = state, text
        goal.finished = self.bus.now
        result = MoveBaseActionResult(status=GoalStatus(goal_id=goal.status.goal_id,
                                                        status=state, text=text))
        result.header.stamp = genpy.Time.from_sec(self.bus.now)
        self.bus.publish("/%s/result" % self.node, result, self.node)
        self.publish_status()

    def _cancel(self, goal, text):
        state = goal.status.status
        if state in (GoalStatus.PENDING, GoalStatus.RECALLING):
            self._finish(goal, GoalStatus.RECALLED, text)
        elif state in (GoalStatus.ACTIVE, GoalStatus.PREEMPTING):
            self._finish(goal, GoalStatus.PREEMPTED, text)

    # --- what the node calls -------------------------------------------------------------

    def is_active(self):
        """Whether the current goal is being pursued (ACTIVE or PREEMPTING)."""
        return self.current is not None and self.current.status.status in (
            GoalStatus.ACTIVE, GoalStatus.PREEMPTING)

    def accept_new_goal(self):
        """Make the newest goal the current one (the current, if active, is preempted) and
        return it (a MoveBaseGoal)."""
        if self.is_active():
            self._cancel(self.current, REPLACED)
        self.current, self.next = self.next, None
        self.preempt_request = self.new_goal_preempt_request
        self.new_goal_preempt_request = False
        state = self.current.status.status
        self.current.status.status = (GoalStatus.ACTIVE if state == GoalStatus.PENDING
                                      else GoalStatus.PREEMPTING)
        self.current.status.text = ACCEPTED
        self.publish_status()
        return self.current.goal.goal

    def set_succeeded(self, text):
        """The current goal succeeded."""
        self._finish(self.current, GoalStatus.SUCCEEDED, text)

    def set_aborted(self, text):
        """The current goal was aborted, ``text`` saying why."""
        self._finish(self.current, GoalStatus.ABORTED, text)

    def set_preempted(self, text):
        """The current goal was cancelled."""
        self._cancel(self.current, text)
