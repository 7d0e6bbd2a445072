"""The secondary-task presenter node: the mental-rotation pairs and the NASA-TLX form as a
local web page for the operator's second screen (caa_mi_experiment.presenter).

Subscribes: secondary_task/question (caa_mi_msgs/SecondaryTaskQuestion: what to show) and
secondary_task/events (caa_mi_msgs/SecondaryTaskEvent: session start, end and counts).
Publishes: secondary_task/answer (caa_mi_msgs/SecondaryTaskAnswer, with the response time
the browser measured), for the secondary_task node and so the bag; /diagnostics
(diagnostic_msgs/DiagnosticArray, 1 Hz: whether answers reach a secondary task, requests
refused). An answer is acknowledged to the page only once published to a connected
secondary task: with none connected (not yet, or the connection lost) the page keeps its
answers, says so, and sends them again; a malformed one is refused with the reason.
Parameters: ~bind (127.0.0.1: this machine only; a LAN address, or 0.0.0.0 for every
interface, to serve a tablet: then any program on that network can use the presenter, and
the node warns so), ~port (8080), ~allowed_hosts (the host names or addresses, each
with or without :port, that a browser may use besides the bound address, localhost and
127.0.0.1: e.g. [ocu.lab.local, 192.168.1.20] for a tablet; a YAML list or a
comma-separated string), ~allowed_origins (pages of other origins, http://host:port, that
may post to it; none by default), ~stimuli (the stimulus set of the secondary_task node,
from make_stimuli), ~tlx_file (~/caa_mi_trials/tlx.csv: a directory, an unwritable path or
a file that is not a TLX file ends the node at start), ~participant and ~controller (filled
into the TLX form), ~key_same (s), ~key_mirrored (m).
Requests from other sites' pages are refused (403): a Host or Origin header that names no
accepted host, a POST without the run's token (in the served pages only) or of another
content type. These checks stop a web page in a browser, not a program that reaches the
port: on loopback that is this machine's users only.
"""
import io
import ipaddress
import os
import threading
import time

import genpy
import rospy

from caa_mi.diagnostics import presenter_report
from caa_mi.ros.diagnostics import DiagnosticsPublisher
from caa_mi.ros.master_watch import init_node
from caa_mi.ros.params import exit_on_help, fatal, private_param
from caa_mi_experiment import tlx
from caa_mi_experiment.presenter import PresenterServer
from caa_mi_experiment.presenter_state import PresenterState, Unavailable
from caa_mi_experiment.stimuli import read_answer_key
from caa_mi_msgs.msg import SecondaryTaskAnswer, SecondaryTaskEvent, SecondaryTaskQuestion

_ANSWER_CODES = {"same": SecondaryTaskQuestion.SAME, "mirrored": SecondaryTaskQuestion.MIRRORED}
#: s between two logged refusals: a flood (a page retrying, a scan) must not bury the log.
_REFUSAL_LOG_PERIOD = 1.0


def _names(name):
    """The private parameter ``~name``: a list of strings, or one comma-separated string."""
    value = private_param(name, [])
    if isinstance(value, str):
        value = [v for v in value.split(",") if v.strip()]
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        fatal("parameter ~%s = %r: a list of names, or one string of them separated by commas"
              % (name, value))
    return value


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
        try:
            tlx.check_file(tlx_file)  # a participant must not be the first to find out
        except tlx.TlxError as error:
            fatal("parameter ~tlx_file: %s" % error)
        bind = private_param("bind", "127.0.0.1")
        allowed_hosts, allowed_origins = _names("allowed_hosts"), _names("allowed_origins")
        self.state = PresenterState()
        self._pub = rospy.Publisher("secondary_task/answer", SecondaryTaskAnswer, queue_size=10)
        self._link_lock = threading.Lock()
        self._had_subscriber = False
        self._log_lock = threading.Lock()
        self._logged_at, self._unlogged = -_REFUSAL_LOG_PERIOD, 0
        try:
            self.server = PresenterServer(
                self.state, stimuli, self._forward, tlx_file, bind, port, keys,
                str(private_param("participant", "")), str(private_param("controller", "")),
                allowed_hosts, allowed_origins, log=self._log_refusal)
        except ValueError as error:
            fatal("parameters ~allowed_hosts, ~allowed_origins: %s" % error)
        except OSError as error:
            fatal("cannot serve on %s:%s: %s (set ~port or ~bind)" % (bind, port, error.strerror))
        self._warn_if_exposed()
        self._check_link(log=False)
        rospy.Subscriber("secondary_task/question", SecondaryTaskQuestion, self._on_question)
        rospy.Subscriber("secondary_task/events", SecondaryTaskEvent, self._on_event)
        self._diagnostics = DiagnosticsPublisher("caa_mi presenter")
        self._diagnostics_timer = rospy.Timer(rospy.Duration(1.0), self._diagnose)
        self.server.start()
        rospy.on_shutdown(self.server.stop)
        rospy.loginfo("%s: presenter at %s, NASA-TLX at %stlx (%d stimuli from %s; TLX "
                      "ratings to %s)", rospy.get_name(), self.server.address,
                      self.server.address, count, stimuli, tlx_file)

    def _warn_if_exposed(self):
        address = self.server.httpd.server_address[0]
        if ipaddress.ip_address(address).is_loopback:
            return
        reach = ("every network this machine is on" if address == "0.0.0.0"
                 else "the network of %s" % address)
        rospy.logwarn("%s: serving on %s: any program on %s can post answers and TLX "
                      "ratings; a browser is answered only when it names one of %s (add the "
                      "name or address a tablet uses to ~allowed_hosts)", rospy.get_name(),
                      self.server.address, reach, ", ".join(sorted(self.server.hosts)))

    def _on_question(self, msg):
        self.state.show(msg.id, msg.stimulus_id, msg.timeout)

    def _on_event(self, msg):
        if msg.type == SecondaryTaskEvent.START:
            self.state.session_started(msg.session)
        elif msg.type == SecondaryTaskEvent.END:
            self.state.session_ended()
        self.state.counts(msg.answers, msg.correct_answers, msg.missed)

    def _link_problem(self, subscribers):
        """Why an answer published now reaches no secondary task ("": it reaches one)."""
        if subscribers:
            self._had_subscriber = True
            return ""
        if self._had_subscriber:
            return "lost the connection to the secondary task: answers wait in this page"
        return "no secondary task connected yet: answers wait in this page"

    def _check_link(self, log=True):
        """The number of secondary tasks an answer published now reaches; sets what the page
        and /diagnostics say when it is none, and logs each change."""
        subscribers = self._pub.get_num_connections()
        with self._link_lock:
            problem = self._link_problem(subscribers)
            changed = problem != self.state.link
            self.state.set_link(problem)
        if log and changed and problem:
            rospy.logwarn("%s: %s on %s", rospy.get_name(), problem, self._pub.resolved_name)
        elif log and changed:
            rospy.loginfo("%s: answers reach the secondary task on %s", rospy.get_name(),
                          self._pub.resolved_name)
        return subscribers

    def _forward(self, question_id, answer, response_time):
        # Called with the state's lock held: the page's status follows at the next check.
        subscribers = self._pub.get_num_connections()
        if not subscribers:
            raise Unavailable(self._link_problem(subscribers))
        msg = SecondaryTaskAnswer(question_id=question_id, answer=_ANSWER_CODES[answer],
                                  response_time=response_time)
        msg.header.stamp = rospy.Time.now()
        # rospy serializes into the topic's buffer and leaves a message that fails half
        # written there: the next one carries it to the secondary task, which then drops
        # the connection. So a message is serialized once on its own first.
        try:
            msg.serialize(io.BytesIO())
        except genpy.SerializationError as error:
            raise ValueError("not a SecondaryTaskAnswer: %s" % error) from None
        self._pub.publish(msg)

    def _log_refusal(self, message=None):
        """Log a refused request's ``message``, at most one a period; those left out are
        counted into the next line (None: only that count, when it is due)."""
        now = time.monotonic()
        with self._log_lock:
            if now - self._logged_at < _REFUSAL_LOG_PERIOD or (message is None
                                                               and not self._unlogged):
                self._unlogged += message is not None
                return
            self._logged_at, left_out, self._unlogged = now, self._unlogged, 0
        more = "%d more requests refused, not logged one by one" % left_out if left_out else ""
        rospy.logwarn("%s: %s", rospy.get_name(),
                      more if message is None else message + (" (%s)" % more if more else ""))

    def _diagnose(self, _event):
        self._log_refusal()  # the count of a flood that has stopped
        subscribers = self._check_link()
        self._diagnostics.publish([presenter_report(subscribers, self.state.link,
                                                    self.server.refused)])


def main():
    """Run the presenter node until shutdown."""
    exit_on_help(__doc__)
    init_node("secondary_task_presenter")
    PresenterNode()
    rospy.spin()
