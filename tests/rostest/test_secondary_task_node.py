#!/usr/bin/env python3
"""rostest: a secondary-task session started on ~start presents latched questions, scores the
answers, ignores stale ones, withdraws its last question at the end and reports its counts;
the services start and stop a session and refuse a second start; a connection to ~answer
that a malformed message broke is made again, and the answers after it count."""
import re
import time
import unittest

import rospy
from rospy.exceptions import ROSSerializationException
from caa_mi_msgs.msg import SecondaryTaskAnswer, SecondaryTaskEvent, SecondaryTaskQuestion
from std_msgs.msg import Bool, Float32
from std_srvs.srv import Trigger

from ros_helpers import Recorder, run_suite, wait_for_subscribers

NODE = "secondary_task/"
SESSION = 8.0  # s: room for two answers on a loaded machine; the node's timer ends it
E = SecondaryTaskEvent
STIMULUS = re.compile(r"^sm-(\d\d)-(\d{3})-(same|mirrored)$")


def answer(question_id, value):
    msg = SecondaryTaskAnswer()
    msg.header.stamp = rospy.Time.now()
    msg.question_id = question_id
    msg.answer = value
    return msg


def other(value):
    return (SecondaryTaskQuestion.MIRRORED if value == SecondaryTaskQuestion.SAME
            else SecondaryTaskQuestion.SAME)


class SecondaryTaskTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_secondary_task")
        cls.questions = Recorder(NODE + "question", SecondaryTaskQuestion)
        cls.events = Recorder(NODE + "events", SecondaryTaskEvent)
        cls.active = Recorder(NODE + "active", Bool)
        cls.pub_start = rospy.Publisher(NODE + "start", Float32, queue_size=1)
        cls.pub_answer = rospy.Publisher(NODE + "answer", SecondaryTaskAnswer, queue_size=5)
        rospy.wait_for_service(NODE + "start_session", 30.0)
        cls.start_session = rospy.ServiceProxy(NODE + "start_session", Trigger)
        cls.stop_session = rospy.ServiceProxy(NODE + "stop_session", Trigger)
        assert wait_for_subscribers([cls.pub_start, cls.pub_answer], 30.0)
        # The event subscription must be up before a session starts: events are not latched.
        deadline = time.monotonic() + 30.0
        while cls.events.sub.get_num_connections() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)

    def setUp(self):
        """No session running: stop one a test may have left, and wait for the blank."""
        self.stop_session()
        self.assertTrue(self._screen_cleared(), "the question of a stopped session stays")

    def latest_question(self, predicate, since, timeout=20.0):
        return self.questions.wait_for(predicate, timeout, since=since)

    def event(self, predicate, since, timeout=20.0):
        return self.events.wait_for(predicate, timeout, since=since)

    def test_idle_until_started(self):
        # What a display starting now is sent (latched): the blank, and ~active false.
        start = time.monotonic()
        questions = Recorder(NODE + "question", SecondaryTaskQuestion)
        active = Recorder(NODE + "active", Bool)
        blank = questions.latest(20.0)
        self.assertIsNotNone(blank, "no latched question")
        self.assertEqual(blank.id, 0, "a question is shown without a session")
        self.assertIsNotNone(active.latest(20.0), "no latched ~active")
        self.assertFalse(active.latest().data)
        time.sleep(1.0)  # the stretch watched
        self.assertEqual(self.events.since(start), [])
        self.assertEqual([m.id for _, m in questions.since(start)], [0])

    def test_session_on_the_topic(self):
        started = time.monotonic()
        self.pub_start.publish(Float32(SESSION))
        q1 = self.latest_question(lambda m: m.id == 1, started)
        self.assertIsNotNone(q1, "the session's first question was not published")
        self.assertTrue(self.active.wait_for(lambda m: m.data, 10.0, since=started))
        match = STIMULUS.match(q1.stimulus_id)
        self.assertIsNotNone(match, q1.stimulus_id)
        self.assertEqual(int(match.group(2)), round(q1.rotation))
        self.assertEqual(match.group(3) == "mirrored",
                         q1.correct_answer == SecondaryTaskQuestion.MIRRORED)
        self.assertAlmostEqual(q1.timeout, 60.0)

        self.pub_answer.publish(answer(1, q1.correct_answer))
        a1 = self.event(lambda m: m.type == E.ANSWER and m.question_id == 1, started)
        self.assertIsNotNone(a1, "no ANSWER event for question 1")
        self.assertTrue(a1.correct)
        self.assertEqual((a1.answer, a1.answers, a1.correct_answers, a1.missed),
                         (q1.correct_answer, 1, 1, 0))
        self.assertGreaterEqual(a1.response_time, 0.0)
        self.assertLess(a1.response_time, SESSION)

        # A stale answer changes nothing; a wrong one counts, but not as correct.
        q2 = self.latest_question(lambda m: m.id == 2, started)
        self.assertIsNotNone(q2, "the second question was not published")
        self.pub_answer.publish(answer(1, q1.correct_answer))
        self.pub_answer.publish(answer(2, other(q2.correct_answer)))
        a2 = self.event(lambda m: m.type == E.ANSWER and m.question_id == 2, started)
        self.assertIsNotNone(a2, "no ANSWER event for question 2")
        self.assertFalse(a2.correct)
        self.assertEqual((a2.answer, a2.answers, a2.correct_answers, a2.missed),
                         (other(q2.correct_answer), 2, 1, 0))

        end = self.event(lambda m: m.type == E.END, started, timeout=SESSION + 30.0)
        self.assertIsNotNone(end, "the session did not end")
        self.assertEqual((end.session, end.question_id), ("rostest", 0))
        # The question current at the end is withdrawn, not missed.
        self.assertEqual((end.answers, end.correct_answers, end.missed), (2, 1, 0))
        self.assertAlmostEqual((end.header.stamp - self._start_stamp(started)).to_sec(),
                               SESSION, delta=0.01)
        self.assertIsNotNone(self.active.wait_for(lambda m: not m.data, 10.0, since=started),
                             "~active did not go false at the end")
        self.assertTrue(self._screen_cleared(), "a question is left on screen after the end")

        kinds = [m.type for _, m in self.events.since(started)]
        self.assertEqual(kinds[:5], [E.START, E.QUESTION, E.ANSWER, E.QUESTION, E.ANSWER])
        self.assertEqual(kinds[-1], E.END)
        self.assertNotIn(E.MISSED, kinds)
        self.assertEqual(kinds.count(E.ANSWER), 2)
        questions = [m for _, m in self.events.since(started) if m.type == E.QUESTION]
        self.assertEqual(questions[0].stimulus_id, q1.stimulus_id)
        self.assertEqual([m.question_id for m in questions], list(range(1, len(questions) + 1)))

    def _screen_cleared(self, timeout=10.0):
        """True once the latest question published is the blank (id 0)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.questions.messages and self.questions.messages[-1][1].id == 0:
                return True
            time.sleep(0.05)
        return False

    def _start_stamp(self, since):
        start = self.event(lambda m: m.type == E.START, since, timeout=1.0)
        self.assertIsNotNone(start)
        return start.header.stamp

    def test_services(self):
        started = time.monotonic()
        response = self.start_session()
        self.assertTrue(response.success, response.message)
        q1 = self.latest_question(lambda m: m.id == 1, started)
        self.assertIsNotNone(q1, "the service's session shows no question")
        again = self.start_session()
        self.assertFalse(again.success)
        self.assertIn("already running", again.message)
        stopped = self.stop_session()
        self.assertTrue(stopped.success, stopped.message)
        end = self.event(lambda m: m.type == E.END, started)
        self.assertIsNotNone(end)
        self.assertEqual((end.answers, end.missed), (0, 0))
        self.assertTrue(self._screen_cleared(), "a question is left on screen after the stop")
        self.assertFalse(self.stop_session().success)
        starts = [m for _, m in self.events.since(started) if m.type == E.START]
        self.assertEqual(len(starts), 1, "the refused start started a session")

    def test_a_broken_answer_connection_is_made_again(self):
        started = time.monotonic()
        self.assertTrue(self.start_session().success)
        q1 = self.latest_question(lambda m: m.id == 1, started)
        self.assertIsNotNone(q1)
        # rospy leaves a message that fails to serialize half written in the publisher's
        # buffer; the next one carries it, and the node's subscriber drops the connection.
        with self.assertRaises(ROSSerializationException):
            self.pub_answer.publish(answer(1099511627776, q1.correct_answer))
        self.pub_answer.publish(answer(1, q1.correct_answer))
        # Messages into the broken connection are lost; the node connects again on its own.
        deadline, a1 = time.monotonic() + 30.0, None
        while a1 is None and time.monotonic() < deadline:
            self.pub_answer.publish(answer(1, q1.correct_answer))
            a1 = self.event(lambda m: m.type == E.ANSWER and m.question_id == 1, started,
                            timeout=0.5)
        self.assertIsNotNone(a1, "no answer arrived after the broken message")
        self.assertTrue(a1.correct)
        q2 = self.latest_question(lambda m: m.id == 2, started)
        self.assertIsNotNone(q2)
        self.pub_answer.publish(answer(2, q2.correct_answer))
        a2 = self.event(lambda m: m.type == E.ANSWER and m.question_id == 2, started)
        self.assertIsNotNone(a2, "the answer after the reconnection did not arrive")
        self.assertEqual((a2.answers, a2.correct_answers), (2, 2))
        self.assertTrue(self.stop_session().success)


if __name__ == "__main__":
    run_suite("test_secondary_task", SecondaryTaskTest)
