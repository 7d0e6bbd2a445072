"""The master link's states from a sequence of polls."""
from caa_mi.master_link import MasterEvent, MasterLink
from caa_mi.mixer import Mixer
from caa_mi.loa import Level


def events(link, polls):
    return [link.observe(pid) for pid in polls]


def test_a_master_answering_with_its_pid_changes_nothing():
    assert events(MasterLink(41), [41, 41, 41]) == [None, None, None]


def test_lost_once_then_back_when_the_same_master_answers():
    link = MasterLink(41)
    assert events(link, [None, None, 41]) == [MasterEvent.LOST, None, MasterEvent.BACK]
    assert not link.lost


def test_a_new_pid_is_a_restart_even_without_a_failed_poll_between():
    link = MasterLink(41)
    assert events(link, [None, 77]) == [MasterEvent.LOST, MasterEvent.RESTARTED]
    assert events(MasterLink(41), [77, 77]) == [MasterEvent.RESTARTED, None]


def test_a_failed_registration_keeps_the_master_lost_and_retries_on_its_next_answer():
    link = MasterLink(41)
    link.observe(None)
    assert link.observe(77) == MasterEvent.RESTARTED
    link.registration_failed()
    assert link.lost
    assert link.observe(77) == MasterEvent.RESTARTED
    assert not link.lost


def test_the_mixer_forwards_nothing_while_the_master_is_lost():
    mixer = Mixer(initial_level=Level.TELEOP)
    assert mixer.on_command("teleop", "forward", 0.0) == "forward"
    mixer.master_lost = True
    assert mixer.on_command("teleop", "forward", 0.1) is None
    assert mixer.output(0.1) is None
    assert mixer.zero_due(0.1)
    mixer.master_lost = False
    assert mixer.on_command("teleop", "forward", 0.2) == "forward"
