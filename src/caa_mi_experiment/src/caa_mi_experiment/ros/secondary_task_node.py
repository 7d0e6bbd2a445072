"""The mental-rotation secondary task: sessions of questions, answers and their outcomes.

Publishes:
  ~question (caa_mi_msgs/SecondaryTaskQuestion, latched): the current question; one with
      id 0 whenever none is current (between questions, outside a session), so that a
      presenter that connects late clears its screen.
  ~events (caa_mi_msgs/SecondaryTaskEvent): START, QUESTION, ANSWER, MISSED and END, each
      with the session's counts so far.
  ~active (std_msgs/Bool, latched): true while a session runs.
Subscribes:
  ~answer (caa_mi_msgs/SecondaryTaskAnswer): the operator's answer to the current question;
      any other answer (stale id, outside a session) is logged and ignored. A publisher
      whose connection dropped (rospy gives up on one after a message it cannot read) is
      connected again within a few seconds.
  ~start (std_msgs/Float32): starts a session of that many s (<= 0: ~duration).
  ~stop (std_msgs/Empty): ends the running session.
Services:
  ~start_session (std_srvs/Trigger): starts a session of ~duration s.
  ~stop_session (std_srvs/Trigger): ends the running session.
  Both answer success false, with the reason, when refused.
Parameters (defaults in config/secondary_task.yaml):
  ~duration (60.0 s), ~question_timeout (10.0 s), ~inter_question_interval (1.0 s),
  ~rotation_step (45.0 deg), ~max_rotation (180.0 deg), ~figures (16),
  ~seed (-1: random), ~session ("trial"), ~stimuli ("": figures, rotations and answers
  drawn freely; a stimulus set's folder from make_stimuli: questions drawn from its answer
  key, so that the presenter has a picture of each).

Times are ROS time (sim time under /use_sim_time); timeouts and the session's end are
checked at 10 Hz, and a response time runs from the question's stamp to the answer's receipt.
A session's last question, cut short by its end, is withdrawn: neither answered nor missed.
"""
import threading

import rospy
from std_msgs.msg import Bool, Float32
from std_msgs.msg import Empty as EmptyMsg
from std_srvs.srv import Trigger, TriggerResponse

from caa_mi.ros.master_watch import ReconnectingSubscription, init_node
from caa_mi.ros.params import exit_on_help, fatal, read_parameters
from caa_mi_experiment.secondary_task import (UPDATE_RATE, EventType, SecondaryTask,
                                              SecondaryTaskParameters, ShownQuestion,
                                              event_fields)
from caa_mi_experiment.stimuli import read_answer_key
from caa_mi_msgs.msg import SecondaryTaskAnswer, SecondaryTaskEvent, SecondaryTaskQuestion


class SecondaryTaskNode:
    """Runs the core on ROS time and turns its events into messages."""

    def __init__(self):
        parameters = read_parameters(SecondaryTaskParameters)
        stimuli = None
        if parameters.stimuli:
            try:
                key = read_answer_key(parameters.stimuli)
            except ValueError as error:
                fatal(str(error))
            stimuli = [(e.figure, e.rotation, e.mirrored) for e in key]
            rospy.loginfo("%s: questions from the %d stimuli of %s", rospy.get_name(),
                          len(stimuli), parameters.stimuli)
        try:
            self.task = SecondaryTask(parameters, stimuli)
        except ValueError as error:  # no stimulus within ~max_rotation
            fatal(str(error))
        # Callbacks and the timer run in different threads; one lock keeps the core's state
        # and the order of published events consistent.
        self._lock = threading.Lock()
        self._shown = ShownQuestion()
        self.pub_question = rospy.Publisher("~question", SecondaryTaskQuestion, queue_size=1,
                                            latch=True)
        self.pub_events = rospy.Publisher("~events", SecondaryTaskEvent, queue_size=50)
        self.pub_active = rospy.Publisher("~active", Bool, queue_size=1, latch=True)
        with self._lock:
            self._publish_question(rospy.get_time())
            self.pub_active.publish(Bool(False))
        self._answers = ReconnectingSubscription(
            rospy.Subscriber("~answer", SecondaryTaskAnswer, self._on_answer, queue_size=10))
        rospy.Subscriber("~start", Float32, self._on_start_topic, queue_size=1)
        rospy.Subscriber("~stop", EmptyMsg, lambda _msg: self._stop(), queue_size=1)
        rospy.Service("~start_session", Trigger, lambda _req: TriggerResponse(*self._start(None)))
        rospy.Service("~stop_session", Trigger, lambda _req: TriggerResponse(*self._stop()))
        self.timer = rospy.Timer(rospy.Duration(1.0 / UPDATE_RATE), self._on_timer)

    def _on_start_topic(self, msg):
        # NaN is not <= 0: it reaches the core, which refuses it with a reason.
        self._start(None if msg.data <= 0 else float(msg.data))

    def _start(self, duration):
        with self._lock:
            events = self.task.start(rospy.get_time(), duration)
            self._handle(events)
        if events.rejected:
            rospy.logwarn("%s: start refused: %s", rospy.get_name(), events.rejected)
            return False, events.rejected
        task = self.task
        return True, "session %r started, %.1f s" % (task.parameters.session,
                                                     task.session_end - task.session_start)

    def _stop(self):
        with self._lock:
            events = self.task.stop(rospy.get_time())
            self._handle(events)
        if events.rejected:
            rospy.logwarn("%s: stop refused: %s", rospy.get_name(), events.rejected)
            return False, events.rejected
        return True, "session %r stopped" % self.task.parameters.session

    def _on_answer(self, msg):
        with self._lock:
            events = self.task.answer(msg.question_id, msg.answer, rospy.get_time(),
                                      msg.response_time if msg.response_time > 0 else None)
            self._handle(events)
        if events.rejected:
            rospy.logwarn("%s: answer %d to question %d rejected: %s", rospy.get_name(),
                          msg.answer, msg.question_id, events.rejected)

    def _on_timer(self, _event):
        with self._lock:
            self._handle(self.task.update(rospy.get_time()))

    def _handle(self, events):
        """Publish ``events`` and whatever they changed (question, active); lock held."""
        if not events:
            return
        for event in events:
            self.pub_events.publish(self._event_msg(event))
            if event.type == EventType.START:
                self._log_start(event)
            elif event.type == EventType.END:
                self._log_end(event)
        if any(e.type in (EventType.START, EventType.END) for e in events):
            self.pub_active.publish(Bool(self.task.running))
        self._publish_question(events[-1].stamp)

    def _publish_question(self, now):
        """Publish the current question, or the blank (id 0), when it changed."""
        shown = self._shown.update(self.task, now)
        if shown is not None:
            msg = SecondaryTaskQuestion(**shown[0])
            msg.header.stamp = rospy.Time.from_sec(shown[1])
            self.pub_question.publish(msg)

    @staticmethod
    def _event_msg(event):
        msg = SecondaryTaskEvent(**event_fields(event))
        msg.header.stamp = rospy.Time.from_sec(max(0.0, event.stamp))
        return msg

    def _log_start(self, event):
        task = self.task
        p = task.parameters
        rospy.loginfo("%s: session %r started at %.3f for %.1f s (answer within %.1f s, "
                      "%.1f s between questions)", rospy.get_name(), event.session, event.stamp,
                      task.session_end - task.session_start, p.question_timeout,
                      p.inter_question_interval)

    @staticmethod
    def _log_end(event):
        rospy.loginfo("%s: session %r ended at %.3f (%s): %s", rospy.get_name(), event.session,
                      event.stamp, event.reason, event.summary)


def main():
    """Run the secondary task node until shutdown."""
    exit_on_help(__doc__)
    init_node("secondary_task")
    SecondaryTaskNode()
    rospy.spin()
