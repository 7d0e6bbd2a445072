"""What the presenter's page shows and what it sends back, free of HTTP and ROS.

:class:`PresenterState` holds the session, the current question and the counts, shared
between the ROS callbacks and the web server's threads, and takes each answer once
(:meth:`PresenterState.accept`), after :func:`parse_answer` has checked it against what a
SecondaryTaskAnswer can carry.
"""
import math
import threading
import uuid
from collections import deque

ANSWERS = ("same", "mirrored")
#: Answer ids remembered for de-duplication (far more than a session's answers).
_REMEMBERED = 4096
#: SecondaryTaskAnswer.question_id is a uint32; id 0 is the blank between questions.
MAX_QUESTION_ID = 2 ** 32 - 1
#: s: the longest response time taken (a question times out long before).
MAX_RESPONSE_TIME = 3600.0
#: Characters of an answer's client_id and session token (the page makes ~25 and 14).
MAX_ID_LENGTH = 64


class Unavailable(Exception):
    """Raised by the forward callback when nothing can receive an answer now (no
    secondary task connected): the page keeps the answer and sends it again."""


def shown(value):
    """``value`` for a reason: its repr, cut short (a reason is logged and shown)."""
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def parse_answer(answer):
    """(client_id, token, question_id, answer, response_time) of one answer from the page,
    each checked against what SecondaryTaskAnswer can carry (question_id a uint32 other than
    0, answer same or mirrored, a finite response time in s that float32 holds) and JSON's
    own types (no "3" for 3, no true for 1); ValueError with the reason otherwise. A value
    the message cannot hold must never reach the publisher: rospy would leave it half
    written in its buffer, and the subscriber would drop the connection on it."""
    if not isinstance(answer, dict):
        raise ValueError("an answer is a JSON object")
    missing = [k for k in ("client_id", "token", "question_id", "answer", "response_time")
               if k not in answer]
    if missing:
        raise ValueError("an answer needs %s" % ", ".join(missing))
    for name in ("client_id", "token"):
        value = answer[name]
        if not (isinstance(value, str) and 0 < len(value) <= MAX_ID_LENGTH
                and value.isascii() and value.isprintable()):
            raise ValueError("%s %s: 1 to %d printable ASCII characters"
                             % (name, shown(value), MAX_ID_LENGTH))
    question_id = answer["question_id"]
    if isinstance(question_id, bool) or not isinstance(question_id, int) \
            or not 1 <= question_id <= MAX_QUESTION_ID:
        raise ValueError("question_id %s: an integer 1 to %d" % (shown(question_id),
                                                                 MAX_QUESTION_ID))
    kind = answer["answer"]
    if kind not in ANSWERS:
        raise ValueError("answer %s: one of %s" % (shown(kind), ", ".join(ANSWERS)))
    response_time = answer["response_time"]
    if isinstance(response_time, bool) or not isinstance(response_time, (int, float)) \
            or not (math.isfinite(response_time) and 0.0 < response_time < MAX_RESPONSE_TIME):
        raise ValueError("response_time %s: s between 0 and %g"
                         % (shown(response_time), MAX_RESPONSE_TIME))
    return answer["client_id"], answer["token"], question_id, kind, float(response_time)


class PresenterState:
    """What the page shows, shared between the ROS callbacks and the web server's threads."""

    def __init__(self):
        self._lock = threading.Lock()
        self.active = False
        self.session = ""
        # Question ids restart in each session, and a page's storage outlives this process:
        # a token names the session in this server's run, so an old answer never counts.
        self.instance = uuid.uuid4().hex[:12]
        self._sessions = 0
        self.token = "%s:0" % self.instance
        self.question = None      # {"id", "stimulus_id", "timeout"} or None
        self.progress = {"answers": 0, "correct": 0, "missed": 0}
        self.link = ""            # why answers cannot reach the task now; "" when they can
        self._seen = deque(maxlen=_REMEMBERED)

    def session_started(self, session):
        """A session began: question ids start again."""
        with self._lock:
            self.active, self.session = True, session
            self._sessions += 1
            self.token = "%s:%d" % (self.instance, self._sessions)
            self.progress = {"answers": 0, "correct": 0, "missed": 0}

    def session_ended(self):
        """The session ended: the page asks the operator to attend to the robot."""
        with self._lock:
            self.active, self.question = False, None

    def counts(self, answers, correct, missed):
        """The session's counts so far (from the task's events)."""
        with self._lock:
            self.progress = {"answers": answers, "correct": correct, "missed": missed}

    def show(self, question_id, stimulus_id, timeout):
        """The current question (id 0: none, the blank between questions)."""
        with self._lock:
            self.question = None if question_id == 0 else {
                "id": question_id, "stimulus_id": stimulus_id, "timeout": timeout}

    def set_link(self, problem):
        """Why answers cannot reach the secondary task now ("": they can); the page shows it."""
        with self._lock:
            self.link = problem

    def snapshot(self):
        """The page's view of the state, as JSON-ready values."""
        with self._lock:
            question = dict(self.question) if self.question else None
            if question:
                question["image"] = "/stimulus/%s.png" % question["stimulus_id"]
            return {"active": self.active, "session": self.session, "token": self.token,
                    "instance": self.instance, "question": question,
                    "progress": dict(self.progress), "link": self.link}

    def accept(self, answer, forward):
        """Take one answer from the page: call ``forward(question_id, answer,
        response_time)`` unless it was received already or is from an earlier session, and
        return why (it is then acknowledged, not forwarded); ValueError for a malformed one
        (:func:`parse_answer`), checked before forward is called. An answer counts as
        received only once forward returned, so one whose forwarding failed (Unavailable)
        is taken again when the page resends it."""
        client_id, token, question_id, kind, response_time = parse_answer(answer)
        with self._lock:
            if client_id in self._seen:
                return "already received"
            if token != self.token:
                self._seen.append(client_id)
                return "from an earlier session"
            forward(question_id, kind, response_time)
            self._seen.append(client_id)
        return "forwarded"
