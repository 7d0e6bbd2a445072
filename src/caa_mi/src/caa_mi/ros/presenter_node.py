"""The secondary-task presenter node: the mental-rotation pairs and the NASA-TLX form as a
local web page for the operator's second screen (caa_mi.presenter).

Subscribes: secondary_task/question (caa_mi_msgs/SecondaryTaskQuestion: what to show) and
secondary_task/events (caa_mi_msgs/SecondaryTaskEvent: session start, end and counts).
Publishes: secondary_task/answer (caa_mi_msgs/SecondaryTaskAnswer, with the response time
the browser measured), for the secondary_task node and so the bag.
Parameters: ~bind (127.0.0.1: this machine only; a LAN address to serve a tablet),
~port (8080), ~stimuli (the stimulus set of the secondary_task node, from make_stimuli),
~tlx_file (~/caa_mi_trials/tlx.csv), ~participant and ~controller (filled into the TLX
form), ~key_same (s), ~key_mirrored (m).
"""
import os

import rospy
from caa_mi_msgs.msg import SecondaryTaskAnswer, SecondaryTaskEvent, SecondaryTaskQuestion

from caa_mi.presenter import PresenterServer, PresenterState
from caa_mi.ros.master_watch import init_node
from caa_mi.ros.params import exit_on_help, fatal, private_param
from caa_mi.stimuli import read_answer_key

_ANSWER_CODES = {"same": SecondaryTaskQuestion.SAME, "mirrored": SecondaryTaskQuestion.MIRRORED}


class PresenterNode:
    """Topics in, web page out; answers from the page onto the topic."""

    def __init__(self):
        stimuli = os.path.expanduser(private_param("stimuli", ""))
        try:
            count = len(read_answer_key(stimuli))
        except ValueError as error:
            fatal("parameter ~stimuli: %s" % error)
        keys = tuple(str(private_param(k, d)).lower() for k, d in
                     (("key_same", "s"), ("key_mirrored", "m")))
        if any(len(k) != 1 for k in keys) or keys[0] == keys[1]:
            fatal("parameters ~key_same, ~key_mirrored = %r: two different single keys" % (keys,))
        port = private_param("port", 8080)
        if not isinstance(port, int) or not 0 <= port <= 65535:
            fatal("parameter ~port = %r: a TCP port 0-65535 (0: any free one)" % port)
        tlx_file = os.path.expanduser(private_param("tlx_file", "~/caa_mi_trials/tlx.csv"))
        bind = private_param("bind", "127.0.0.1")
        self.state = PresenterState()
        self._pub = rospy.Publisher("secondary_task/answer", SecondaryTaskAnswer, queue_size=10)
        try:
            self.server = PresenterServer(
                self.state, stimuli, self._forward, tlx_file, bind, port, keys,
                str(private_param("participant", "")), str(private_param("controller", "")))
        except OSError as error:
            fatal("cannot serve on %s:%s: %s (set ~port or ~bind)" % (bind, port, error.strerror))
        rospy.Subscriber("secondary_task/question", SecondaryTaskQuestion, self._on_question)
        rospy.Subscriber("secondary_task/events", SecondaryTaskEvent, self._on_event)
        self.server.start()
        rospy.on_shutdown(self.server.stop)
        rospy.loginfo("%s: presenter at %s, NASA-TLX at %stlx (%d stimuli from %s; TLX "
                      "ratings to %s)", rospy.get_name(), self.server.address,
                      self.server.address, count, stimuli, tlx_file)

    def _on_question(self, msg):
        self.state.show(msg.id, msg.stimulus_id, msg.timeout)

    def _on_event(self, msg):
        if msg.type == SecondaryTaskEvent.START:
            self.state.session_started(msg.session)
        elif msg.type == SecondaryTaskEvent.END:
            self.state.session_ended()
        self.state.counts(msg.answers, msg.correct_answers, msg.missed)

    def _forward(self, question_id, answer, response_time):
        msg = SecondaryTaskAnswer(question_id=question_id, answer=_ANSWER_CODES[answer],
                                  response_time=response_time)
        msg.header.stamp = rospy.Time.now()
        self._pub.publish(msg)


def main():
    """Run the presenter node until shutdown."""
    exit_on_help(__doc__)
    init_node("secondary_task_presenter")
    PresenterNode()
    rospy.spin()
