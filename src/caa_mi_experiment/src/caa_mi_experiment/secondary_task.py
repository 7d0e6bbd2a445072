"""The mental-rotation secondary task of the paper's experiment, driven by explicit time.

During a session the operator sees one question at a time: a pair of Shepard-Metzler
figures, the second rotated by ``rotation`` degrees, which are either the same object or
mirror images of each other. The operator answers SAME or MIRRORED within
``question_timeout`` seconds; the next question follows ``inter_question_interval`` seconds
after an answer or a miss. The first question is presented at the session's start.

Rules of a session:

- An answer counts only for the current question, before its deadline. Answers to any
  other question (a stale id, before the start, after the end, during the blank between
  questions) are rejected with a reason, never raised, so a node can log them.
- A question still unanswered at its deadline is MISSED.
- At the session's end (its duration elapsed, or stop()) the current question is
  withdrawn: it is neither answered nor missed, because the operator was cut short rather
  than failing to respond. END is emitted with the final counts.
- start() during a session is refused: restarting would silently discard its counts.

Every method takes ``now`` (seconds, any monotonic clock: the node passes ROS time, so sim
time works) and returns the events it caused, in order, as an :class:`Events` list; a
refused call returns one with ``rejected`` set to the reason. update() catches up in time
order however late it is called: a deadline that passed before the session's end still
gives MISSED before END.

Stimulus ids encode what a presenter must draw: ``sm-07-135-mirrored`` is figure 7
(0-based, of ``figures``), the second figure rotated by 135 degrees, mirrored
(``sm-07-135-same`` for the same object). caa_mi_experiment.stimuli's stimulus_id and
parse_stimulus_id convert both ways, and draw the pictures.
"""
import enum
import math
import random
from dataclasses import dataclass
from typing import Optional

from caa_mi.message_constants import message_constants
from caa_mi.validation import require_positive
from caa_mi_experiment.stimuli import stimulus_id
from caa_mi_experiment.trial import SESSION_TRIAL

# Answers: SecondaryTaskQuestion's SAME and MIRRORED.
SAME = message_constants("SecondaryTaskQuestion")["SAME"]
MIRRORED = message_constants("SecondaryTaskQuestion")["MIRRORED"]
ANSWER_NAMES = {SAME: "same", MIRRORED: "mirrored"}
#: Hz at which a node calls update(): the resolution of question timeouts and of a
#: session's end.
UPDATE_RATE = 10.0

#: What happened: SecondaryTaskEvent's type constants (START, END, QUESTION, ANSWER, MISSED).
EventType = enum.IntEnum("EventType", {name: value for name, value in
                                       message_constants("SecondaryTaskEvent").items()
                                       if isinstance(value, int)}, module=__name__)


@dataclass
class SecondaryTaskParameters:
    """The secondary task's parameters, defaults as in config/secondary_task.yaml."""

    duration: float = 60.0                # s of a session when start() is given none
    question_timeout: float = 10.0        # s to answer before a question is missed
    inter_question_interval: float = 1.0  # s of blank screen between questions
    rotation_step: float = 45.0           # deg: rotations are drawn from 0, step, ... max
    max_rotation: float = 180.0           # deg, at most 360
    figures: int = 16                     # distinct figures the stimuli are drawn from
    seed: int = -1                        # -1: different questions each run; else repeatable
    session: str = SESSION_TRIAL          # name carried by every event, e.g. "baseline"
    stimuli: str = ""                     # a stimulus set (make_stimuli) to draw from; "": free

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        require_positive(self, ("duration", "question_timeout", "rotation_step"))
        if not (0 <= self.inter_question_interval < math.inf):
            _out_of_range("inter_question_interval", self.inter_question_interval,
                          "it must be >= 0 and finite")
        if not (0 <= self.max_rotation <= 360):
            _out_of_range("max_rotation", self.max_rotation, "it must be in [0, 360]")
        if self.figures < 1:
            _out_of_range("figures", self.figures, "it must be >= 1")
        if self.seed < -1:
            _out_of_range("seed", self.seed, "it must be -1 (random) or >= 0")
        if not self.session.strip():
            _out_of_range("session", self.session, "it must not be empty")
        return self

    def rotations(self):
        """The rotations questions are drawn from, in degrees: 0, step, ... up to max."""
        count = int(math.floor(self.max_rotation / self.rotation_step + 1e-9)) + 1
        return [round(i * self.rotation_step, 6) for i in range(count)]


def _out_of_range(name, value, why):
    raise ValueError("parameter %s = %r is out of range: %s" % (name, value, why))


@dataclass(frozen=True)
class Question:
    """One question as presented to the operator."""

    id: int               # 1-based within the session
    stimulus_id: str
    figure: int           # 0-based figure index
    rotation: float       # deg between the two figures
    correct_answer: int   # SAME or MIRRORED
    presented: float      # time it was presented
    timeout: float        # s to answer

    @property
    def deadline(self):
        """Time after which the question is missed."""
        return self.presented + self.timeout


@dataclass(frozen=True)
class Event:
    """Something that happened in a session, with the session's counts after it."""

    type: EventType
    stamp: float             # when it happened (a MISSED question: its deadline)
    session: str
    question_id: int = 0     # 0 for START and END
    stimulus_id: str = ""
    answer: int = SAME       # ANSWER: what was answered
    correct: bool = False    # ANSWER: whether it was right
    response_time: float = 0.0  # ANSWER: s from presentation to answer
    answers: int = 0
    correct_answers: int = 0
    missed: int = 0
    # END only, for logs (not in the message): why it ended, and the session in one line.
    reason: str = ""         # "duration elapsed" or "stopped"
    summary: str = ""


class Events(list):
    """The events a call caused, in order; ``rejected`` is the reason it was refused, or ""."""

    def __init__(self, events=(), rejected=""):
        super().__init__(events)
        self.rejected = rejected


class SecondaryTask:
    """Sessions of mental-rotation questions, their answers and their counts."""

    def __init__(self, parameters=None, stimuli=None):
        """``stimuli``: a stimulus set's (figure, rotation, mirrored) triples to draw the
        questions from (stimuli.read_answer_key), so that a presenter has a picture
        of every one, those rotated by at most max_rotation (ValueError if none is); None
        draws figure, rotation and answer freely from the parameters."""
        self.parameters = (parameters or SecondaryTaskParameters()).validate()
        p = self.parameters
        self._rotations = p.rotations()
        self._stimuli = None
        if stimuli:
            # max_rotation is the task's difficulty, a protocol's: a set's harder pairs go.
            stimuli = list(stimuli)
            self._stimuli = [s for s in stimuli if s[1] <= p.max_rotation + 1e-6]
            if not self._stimuli:
                raise ValueError(
                    "parameter max_rotation = %g: the stimulus set has no pair rotated by at "
                    "most that (its rotations: %s deg); raise max_rotation or make a set "
                    "with smaller rotations (make_stimuli)" % (p.max_rotation, ", ".join(
                        "%g" % r for r in sorted({s[1] for s in stimuli}))))
        # Draws depend only on the seed and the number of questions so far, never on timing,
        # so a seeded run asks the same questions whatever the operator does.
        self._rng = random.Random(None if p.seed < 0 else p.seed)
        self.running = False
        self.current: Optional[Question] = None
        self.session_start = math.nan
        self.session_end = math.nan   # when the running (or last) session ends
        self._next_id = 1
        self._next_due = math.nan     # when the next question is presented, while none is current
        self._reset_counts()

    def _reset_counts(self):
        self.questions = 0       # presented in this session
        self.answers = 0
        self.correct_answers = 0
        self.missed = 0
        self.withdrawn = 0       # current at the end: neither answered nor missed
        self.response_time_total = 0.0

    @property
    def mean_response_time(self):
        """Mean response time of this session's answers in s (NaN before the first)."""
        return self.response_time_total / self.answers if self.answers else math.nan

    def start(self, now, duration=None):
        """Start a session of ``duration`` s (None: the parameter's) and present a question.

        Refused while a session runs, or for a duration that is not a finite number > 0.
        """
        events = self.update(now)
        if self.running:
            events.rejected = ("a session is already running (started at %.3f, ends at %.3f)"
                               % (self.session_start, self.session_end))
            return events
        if duration is None:
            duration = self.parameters.duration
        if not (duration > 0 and math.isfinite(duration)):
            events.rejected = "duration %r is out of range: it must be > 0 and finite" % (duration,)
            return events
        self.running = True
        self.session_start = now
        self.session_end = now + duration
        self._next_id = 1
        self._reset_counts()
        events.append(self._event(EventType.START, now))
        events.append(self._present(now))
        return events

    def stop(self, now):
        """End the running session now; refused when none runs."""
        events = self.update(now)
        if not self.running:
            events.rejected = "no session is running"
            return events
        self.session_end = now
        events.append(self._end(now, "stopped"))
        return events

    def answer(self, question_id, answer, now, response_time=None):
        """The operator answered ``answer`` (SAME or MIRRORED) to question ``question_id``;
        ``response_time`` (s) as a presenter measured it on its screen, or None to count
        from the question's presentation to ``now``.

        Time first catches up (a deadline already passed gives MISSED, and the answer is then
        stale); an answer that is not for the current question is rejected with the reason.
        """
        events = self.update(now)
        if answer not in ANSWER_NAMES:
            events.rejected = "answer %r is neither SAME (%d) nor MIRRORED (%d)" % (
                answer, SAME, MIRRORED)
        elif not self.running:
            events.rejected = "no session is running"
        elif self.current is None or question_id != self.current.id:
            if question_id >= self._next_id:
                why = "it has not been asked"
            elif self.current is None:
                why = "no question is shown until %.3f" % self._next_due
            else:
                why = "question %d is" % self.current.id
            events.rejected = "question %d is not current: %s" % (question_id, why)
        if events.rejected:
            return events
        question = self.current
        correct = answer == question.correct_answer
        if response_time is None or not 0.0 < response_time <= now - question.presented + 1.0:
            # Unmeasured, or not believable (beyond the question's age plus a second of
            # clock difference): ROS time counts. A clock that jumped back (a restarted
            # simulation) must not give a negative time.
            response_time = max(0.0, now - question.presented)
        self.answers += 1
        self.correct_answers += int(correct)
        self.response_time_total += response_time
        self.current = None
        self._next_due = now + self.parameters.inter_question_interval
        events.append(self._event(EventType.ANSWER, now, question, answer=answer,
                                  correct=correct, response_time=response_time))
        return events

    def update(self, now):
        """Advance to ``now``: misses, the next questions and the session's end, in time order."""
        events = Events()
        while self.running:
            if self.current is not None:
                due = min(self.current.deadline, self.session_end)
            else:
                due = min(self._next_due, self.session_end)
            if due > now:
                break
            if self.current is not None and self.current.deadline <= self.session_end:
                question = self.current
                self.missed += 1
                self.current = None
                self._next_due = question.deadline + self.parameters.inter_question_interval
                events.append(self._event(EventType.MISSED, question.deadline, question))
            elif due >= self.session_end or now >= self.session_end:
                # The second case: called after the end, a question due before it would only
                # be shown after it; it is never shown.
                events.append(self._end(self.session_end, "duration elapsed"))
            else:
                # Presented when it is noticed, not when it was due: response times count
                # from what the operator could actually see.
                events.append(self._present(now))
        return events

    def _present(self, now):
        p = self.parameters
        if self._stimuli:
            figure, rotation, mirrored = self._rng.choice(self._stimuli)
            correct_answer = MIRRORED if mirrored else SAME
        else:
            figure = self._rng.randrange(p.figures)
            rotation = self._rng.choice(self._rotations)
            correct_answer = MIRRORED if self._rng.random() < 0.5 else SAME
            mirrored = correct_answer == MIRRORED
        question = Question(self._next_id, stimulus_id(figure, rotation, mirrored), figure,
                            rotation, correct_answer, now, p.question_timeout)
        self._next_id += 1
        self.questions += 1
        self.current = question
        return self._event(EventType.QUESTION, now, question)

    def _end(self, now, reason):
        if self.current is not None:
            self.withdrawn += 1
        self.current = None
        self.running = False
        mean = self.mean_response_time
        summary = ("questions %d: answered %d (correct %d), missed %d, withdrawn %d; "
                   "mean response time %s" % (self.questions, self.answers,
                                              self.correct_answers, self.missed, self.withdrawn,
                                              "-" if math.isnan(mean) else "%.2f s" % mean))
        return self._event(EventType.END, now, reason=reason, summary=summary)

    def _event(self, event_type, stamp, question=None, **fields):
        if question is not None:
            fields.update(question_id=question.id, stimulus_id=question.stimulus_id)
        return Event(event_type, stamp, self.parameters.session, answers=self.answers,
                     correct_answers=self.correct_answers, missed=self.missed, **fields)


def event_fields(event):
    """caa_mi_msgs/SecondaryTaskEvent's fields (its stamp aside) for an :class:`Event`."""
    return dict(type=int(event.type), session=event.session, question_id=event.question_id,
                stimulus_id=event.stimulus_id, answer=event.answer, correct=event.correct,
                response_time=event.response_time, answers=event.answers,
                correct_answers=event.correct_answers, missed=event.missed)


class ShownQuestion:
    """What the task's ~question topic shows: the current question, or the blank (id 0)
    when there is none, published (latched) only when it changes."""

    def __init__(self):
        self._shown_id = None

    def update(self, task, now):
        """(the message's fields, its stamp in s) when the question shown changes at ``now``
        (a :class:`SecondaryTask`'s current one), else None. The stamp is when the question
        was presented, or ``now`` (at least 0) for the blank."""
        question = task.current
        shown_id = 0 if question is None else question.id
        if shown_id == self._shown_id:
            return None
        self._shown_id = shown_id
        return question_fields(question), (max(0.0, now) if question is None
                                           else question.presented)


def question_fields(question):
    """caa_mi_msgs/SecondaryTaskQuestion's fields (its stamp aside) for the current
    :class:`Question`; None (no question shown) is the blank, id 0."""
    if question is None:
        return {}
    return dict(id=question.id, stimulus_id=question.stimulus_id, rotation=question.rotation,
                correct_answer=question.correct_answer, timeout=question.timeout)
