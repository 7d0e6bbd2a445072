"""The secondary-task core: questions, answers, misses, sessions and their counts."""
import dataclasses
import math
import os

import pytest
import yaml
from yaml_defaults import check_documented

from caa_mi_experiment.secondary_task import (MIRRORED, SAME, EventType, SecondaryTask,
                                              SecondaryTaskParameters, ShownQuestion,
                                              event_fields, question_fields)
from caa_mi_experiment.stimuli import parse_stimulus_id, stimulus_id

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PACKAGE = os.path.join(ROOT, "src", "caa_mi_experiment")


def task(**overrides):
    overrides.setdefault("seed", 1)
    return SecondaryTask(SecondaryTaskParameters(**overrides))


def test_the_shown_question_changes_only_with_the_question_and_the_blank_is_stamped_now():
    t, shown = task(duration=100.0, inter_question_interval=1.0), ShownQuestion()
    assert shown.update(t, -0.5) == ({}, 0.0)  # the blank before the session, never < 0
    assert shown.update(t, 3.0) is None
    t.start(10.0)
    t.update(12.0)
    question = t.current
    fields, stamp = shown.update(t, 12.5)
    assert fields["id"] == question.id and stamp == question.presented
    assert shown.update(t, 13.0) is None  # the same question: nothing to publish
    t.answer(question.id, question.correct_answer, 13.5)
    assert t.current is None and shown.update(t, 13.5) == ({}, 13.5)


def types(events):
    return [e.type for e in events]


def wrong(question):
    return MIRRORED if question.correct_answer == SAME else SAME


def drawn_questions(seed, count, answer_every=1):
    """The first ``count`` questions of a seeded task; every ``answer_every``-th is answered,
    the others are left to time out."""
    t = task(seed=seed, duration=1e6, question_timeout=5.0, inter_question_interval=1.0)
    now = 0.0
    t.start(now)
    seen = []
    while len(seen) < count:
        q = t.current
        seen.append((q.id, q.figure, q.rotation, q.correct_answer, q.stimulus_id))
        if len(seen) % answer_every == 0:
            now += 0.5
            t.answer(q.id, SAME, now)
        else:
            now = q.deadline
            t.update(now)
        now += 1.0
        assert types(t.update(now)) == [EventType.QUESTION]
    return seen


def test_yaml_equals_code_defaults():
    with open(os.path.join(PACKAGE, "config", "secondary_task.yaml")) as stream:
        documented = yaml.safe_load(stream)
    check_documented(documented,
                     {f.name: f.default for f in dataclasses.fields(SecondaryTaskParameters)})
    SecondaryTaskParameters(**documented).validate()


def test_node_docstring_lists_every_parameter():
    with open(os.path.join(PACKAGE, "src", "caa_mi_experiment", "ros",
                           "secondary_task_node.py")) as f:
        source = f.read()
    for field in dataclasses.fields(SecondaryTaskParameters):
        assert "~" + field.name + " (" in source, field.name


def test_numbers_match_the_messages():
    msg = pytest.importorskip("caa_mi_msgs.msg", reason="caa_mi_msgs is not built: run "
                              "scripts/setup.sh and source devel/setup.bash")
    assert (SAME, MIRRORED) == (msg.SecondaryTaskQuestion.SAME, msg.SecondaryTaskQuestion.MIRRORED)
    for event_type in EventType:
        assert getattr(msg.SecondaryTaskEvent, event_type.name) == event_type.value


@pytest.mark.parametrize("name,value", [
    ("duration", 0.0), ("duration", math.inf), ("duration", math.nan),
    ("question_timeout", -1.0), ("inter_question_interval", -0.1),
    ("inter_question_interval", math.inf), ("rotation_step", 0.0), ("max_rotation", -45.0),
    ("max_rotation", 400.0), ("figures", 0), ("seed", -2), ("session", " "),
])
def test_bad_parameters_are_named(name, value):
    with pytest.raises(ValueError, match=r"parameter %s = .* is out of range" % name):
        SecondaryTaskParameters(**{name: value}).validate()
    with pytest.raises(ValueError, match=name):
        SecondaryTask(SecondaryTaskParameters(**{name: value}))


def test_rotations_from_step_and_max():
    assert SecondaryTaskParameters().rotations() == [0, 45, 90, 135, 180]
    assert SecondaryTaskParameters(rotation_step=50, max_rotation=180).rotations() == [0, 50, 100,
                                                                                     150]
    assert SecondaryTaskParameters(rotation_step=60, max_rotation=0).rotations() == [0]
    assert SecondaryTaskParameters(rotation_step=0.1, max_rotation=0.3).rotations() == [
        0, 0.1, 0.2, 0.3]


def test_stimulus_ids_round_trip():
    assert stimulus_id(7, 135.0, True) == "sm-07-135-mirrored"
    assert stimulus_id(0, 0.0, False) == "sm-00-000-same"
    assert stimulus_id(3, 22.5, False) == "sm-03-022.5-same"
    for figure, rotation, mirrored in [(7, 135.0, True), (15, 0.0, False), (123, 22.5, True),
                                       (2, 7.125, False)]:
        assert parse_stimulus_id(stimulus_id(figure, rotation, mirrored)) == (figure, rotation,
                                                                             mirrored)
    for bad in ["", "sm-07-135", "sm-07-135-rotated", "xx-07-135-same", "sm-a-135-same"]:
        with pytest.raises(ValueError, match="not a stimulus id"):
            parse_stimulus_id(bad)


def test_a_stimulus_set_is_drawn_from_within_the_tasks_max_rotation_only():
    stimuli = [(f, r, m) for f in range(3) for r in (0.0, 45.0, 90.0, 135.0, 180.0)
               for m in (False, True)]
    t = SecondaryTask(SecondaryTaskParameters(seed=3, max_rotation=90.0, duration=1e6,
                                              inter_question_interval=0.0), stimuli)
    t.start(0.0)
    rotations = set()
    for k in range(200):
        rotations.add(t.current.rotation)
        t.answer(t.current.id, SAME, k + 0.5)
        t.update(k + 1.0)
    assert rotations == {0.0, 45.0, 90.0}
    with pytest.raises(ValueError, match="max_rotation = 30: the stimulus set has no pair "
                                         "rotated by at most that .its rotations: 45, 90"):
        SecondaryTask(SecondaryTaskParameters(max_rotation=30.0), [(0, 45.0, True),
                                                                   (1, 90.0, False)])


def test_questions_are_repeatable_from_a_seed_whatever_the_answers():
    first = drawn_questions(seed=42, count=30, answer_every=1)
    again = drawn_questions(seed=42, count=30, answer_every=3)  # other timing, misses too
    assert first == again
    assert [q[0] for q in first] == list(range(1, 31))
    assert [q[1:] for q in drawn_questions(seed=43, count=30)] != [q[1:] for q in first]


def test_questions_cover_figures_rotations_and_both_answers():
    questions = drawn_questions(seed=7, count=400)
    figures = {q[1] for q in questions}
    rotations = {q[2] for q in questions}
    mirrored = sum(q[3] == MIRRORED for q in questions)
    assert figures == set(range(16))
    assert rotations == {0, 45, 90, 135, 180}
    assert 0.42 < mirrored / len(questions) < 0.58  # 50/50 (binomial sd 0.025)
    for _, figure, rotation, answer, sid in questions:
        assert parse_stimulus_id(sid) == (figure, rotation, answer == MIRRORED)


def test_unseeded_tasks_differ():
    a, b = task(seed=-1, duration=1000.0), task(seed=-1, duration=1000.0)
    ids_a, ids_b = [], []
    for t, ids in ((a, ids_a), (b, ids_b)):
        t.start(0.0)
        for i in range(20):
            ids.append(t.current.stimulus_id)
            t.answer(t.current.id, SAME, 10.0 * i + 1.0)
            t.update(10.0 * i + 10.0)
    assert ids_a != ids_b


def test_start_presents_the_first_question():
    t = task(duration=30.0)
    events = t.start(5.0)
    assert not events.rejected and t.running
    assert types(events) == [EventType.START, EventType.QUESTION]
    assert (events[0].stamp, events[0].question_id, events[0].session) == (5.0, 0, "trial")
    q = t.current
    assert (q.id, q.presented, q.deadline) == (1, 5.0, 15.0)
    assert (events[1].question_id, events[1].stimulus_id, events[1].stamp) == (1, q.stimulus_id,
                                                                              5.0)
    assert t.session_end == 35.0


def test_correct_and_incorrect_answers_with_response_times_and_counts():
    t = task(inter_question_interval=1.0)
    t.start(0.0)
    q1 = t.current
    events = t.answer(q1.id, q1.correct_answer, 2.5)
    assert not events.rejected
    (e,) = events
    assert e.type == EventType.ANSWER and e.correct and e.answer == q1.correct_answer
    assert (e.question_id, e.stimulus_id, e.stamp) == (1, q1.stimulus_id, 2.5)
    assert e.response_time == pytest.approx(2.5)
    assert (e.answers, e.correct_answers, e.missed) == (1, 1, 0)
    assert t.current is None

    assert t.update(3.4) == []  # the blank between questions
    (e,) = t.update(3.5)
    assert e.type == EventType.QUESTION and e.question_id == 2
    q2 = t.current
    assert q2.presented == 3.5
    (e,) = t.answer(q2.id, wrong(q2), 4.25)
    assert e.type == EventType.ANSWER and not e.correct and e.answer == wrong(q2)
    assert e.response_time == pytest.approx(0.75)
    assert (e.answers, e.correct_answers, e.missed) == (2, 1, 0)
    assert t.mean_response_time == pytest.approx((2.5 + 0.75) / 2)


def test_a_response_time_measured_by_the_presenter_counts_when_believable():
    t = task(inter_question_interval=0.0)
    t.start(0.0)
    (e,) = t.answer(t.current.id, t.current.correct_answer, 2.5, response_time=1.9)
    assert e.response_time == pytest.approx(1.9)  # the picture appeared late on the screen
    t.update(2.5)
    (e,) = t.answer(t.current.id, t.current.correct_answer, 3.0, response_time=40.0)
    assert e.response_time == pytest.approx(0.5)  # older than the question: ROS time counts


def test_late_update_presents_when_noticed():
    t = task(inter_question_interval=1.0)
    t.start(0.0)
    t.answer(1, t.current.correct_answer, 1.0)
    # Due at 2.0, noticed at 2.3: the operator could only see it from 2.3.
    (e,) = t.update(2.3)
    assert e.stamp == 2.3 and t.current.presented == 2.3


def test_answers_to_questions_not_current_are_rejected():
    t = task(duration=20.0, question_timeout=30.0, inter_question_interval=1.0)

    def rejected(question_id, answer, now, reason):
        before = (t.answers, t.correct_answers, t.missed, t.current)
        events = t.answer(question_id, answer, now)
        assert events == [] and events.rejected == reason
        assert (t.answers, t.correct_answers, t.missed, t.current) == before

    rejected(1, SAME, 0.0, "no session is running")  # before the start
    t.start(0.0)
    rejected(1, 7, 0.5, "answer 7 is neither SAME (0) nor MIRRORED (1)")
    rejected(2, SAME, 0.5, "question 2 is not current: it has not been asked")
    t.answer(1, SAME, 1.0)
    # During the blank: the answered question again, and the one not yet shown.
    rejected(1, SAME, 1.5, "question 1 is not current: no question is shown until 2.000")
    rejected(2, SAME, 1.5, "question 2 is not current: it has not been asked")
    t.update(2.0)
    rejected(1, MIRRORED, 2.5, "question 1 is not current: question 2 is")  # stale id
    assert types(t.update(20.0)) == [EventType.END]
    rejected(2, SAME, 20.5, "no session is running")  # after the end
    assert t.answers == 1


def test_unanswered_question_is_missed_and_the_next_follows_after_the_interval():
    t = task(question_timeout=10.0, inter_question_interval=1.0, duration=60.0)
    t.start(0.0)
    q1 = t.current
    assert t.update(9.99) == []
    events = t.update(10.05)
    assert types(events) == [EventType.MISSED]
    (e,) = events
    assert (e.question_id, e.stimulus_id, e.stamp) == (1, q1.stimulus_id, 10.0)  # its deadline
    assert (e.answers, e.correct_answers, e.missed) == (0, 0, 1)
    assert not e.correct and t.current is None
    assert t.update(10.95) == []
    (e,) = t.update(11.0)
    assert e.type == EventType.QUESTION and e.question_id == 2 and e.missed == 1


def test_an_answer_after_the_deadline_is_missed_then_rejected():
    t = task(question_timeout=10.0, inter_question_interval=1.0)
    t.start(0.0)
    events = t.answer(1, t.current.correct_answer, 10.5)
    assert types(events) == [EventType.MISSED]
    assert events.rejected == "question 1 is not current: no question is shown until 11.000"
    events = t.answer(1, SAME, 12.0)  # after the next question came up
    assert types(events) == [EventType.QUESTION] and events[0].question_id == 2
    assert events.rejected == "question 1 is not current: question 2 is"
    assert (t.answers, t.missed) == (0, 1)


def test_session_end_withdraws_the_current_question():
    t = task(duration=5.0, question_timeout=10.0, inter_question_interval=1.0)
    t.start(0.0)
    t.answer(1, t.current.correct_answer, 1.0)
    t.update(2.0)
    assert t.current.id == 2
    assert t.update(4.99) == []
    events = t.update(5.02)
    assert types(events) == [EventType.END]
    (e,) = events
    assert (e.stamp, e.question_id, e.reason) == (5.0, 0, "duration elapsed")
    assert (e.answers, e.correct_answers, e.missed) == (1, 1, 0)  # question 2 is not missed
    assert e.summary == ("questions 2: answered 1 (correct 1), missed 0, withdrawn 1; "
                         "mean response time 1.00 s")
    assert not t.running and t.current is None and t.withdrawn == 1
    assert t.update(100.0) == []


def test_a_deadline_at_the_end_is_missed_before_the_end():
    t = task(duration=10.0, question_timeout=10.0)
    t.start(0.0)
    assert types(t.update(10.0)) == [EventType.MISSED, EventType.END]
    assert (t.missed, t.withdrawn) == (1, 0)


def test_a_late_update_catches_up_in_time_order():
    t = task(duration=25.0, question_timeout=4.0, inter_question_interval=1.0)
    t.start(0.0)
    # Question 1 was missed at 4; question 2, due at 5, would only be shown at 100, after
    # the end, so it never is.
    events = t.update(100.0)
    assert types(events) == [EventType.MISSED, EventType.END]
    assert [e.stamp for e in events] == [4.0, 25.0]
    assert events[-1].missed == 1 and events[-1].summary.startswith("questions 1: answered 0")


def test_no_question_after_the_end_is_shown_when_the_blank_reaches_it():
    t = task(duration=10.0, question_timeout=5.0, inter_question_interval=1.0)
    t.start(0.0)
    t.update(5.0)   # q1 missed; q2 due at 6
    t.update(6.0)   # q2 shown, deadline 11 > end
    t.answer(2, SAME, 9.5)  # the next is due at 10.5, after the end
    assert types(t.update(10.5)) == [EventType.END]
    assert (t.questions, t.answers, t.missed, t.withdrawn) == (2, 1, 1, 0)


def test_start_while_running_is_refused_and_a_new_session_resets():
    t = task(duration=10.0, question_timeout=3.0, inter_question_interval=1.0)
    t.start(0.0)
    current = t.current
    refused = t.start(1.0)
    assert refused == [] and refused.rejected.startswith("a session is already running")
    assert t.current is current and t.session_end == 10.0
    t.answer(current.id, current.correct_answer, 1.0)
    # Started after the old session's end: the old one ends first, in the same call.
    events = t.start(12.0, duration=4.0)
    assert not events.rejected
    assert types(events) == [EventType.END, EventType.START, EventType.QUESTION]
    assert events[0].stamp == 10.0 and events[0].answers == 1
    assert (events[1].answers, events[1].correct_answers, events[1].missed) == (0, 0, 0)
    assert events[2].question_id == 1 and t.session_end == 16.0


@pytest.mark.parametrize("duration", [0.0, -1.0, math.nan, math.inf])
def test_bad_durations_are_refused(duration):
    t = task()
    events = t.start(0.0, duration)
    assert events == [] and "out of range" in events.rejected and not t.running


def test_stop_ends_and_withdraws_and_is_refused_when_idle():
    t = task()
    refused = t.stop(0.0)
    assert refused == [] and refused.rejected == "no session is running"
    t.start(0.0)
    events = t.stop(3.0)
    assert not events.rejected
    (e,) = events
    assert (e.type, e.stamp, e.reason, e.missed) == (EventType.END, 3.0, "stopped", 0)
    assert not t.running and t.current is None and t.withdrawn == 1 and t.session_end == 3.0
    assert t.stop(4.0).rejected == "no session is running"


def test_the_messages_fields_of_an_event_and_of_the_question_shown():
    task = SecondaryTask(SecondaryTaskParameters(seed=1))
    _start, question_event = task.start(5.0, 30.0)
    fields = event_fields(question_event)
    assert fields["type"] == int(EventType.QUESTION) and fields["question_id"] == 1
    assert fields["stimulus_id"] == task.current.stimulus_id
    shown = question_fields(task.current)
    assert (shown["id"], shown["timeout"]) == (1, task.current.timeout)
    assert question_fields(None) == {}
