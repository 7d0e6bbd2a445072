"""The mixer core: forwarding, timeouts, level changes and their counts."""
import pytest

from caa_mi.loa import Initiator, Level
from caa_mi.mixer import Mixer


def test_forwards_only_the_active_source():
    m = Mixer(initial_level=Level.TELEOP)
    assert m.on_command("teleop", "T1", 0.0) == "T1"
    assert m.on_command("navigation", "N1", 0.0) is None
    assert m.output(0.1) == "T1"
    m.request(Level.AUTONOMY, Initiator.OPERATOR)
    assert m.on_command("navigation", "N2", 0.2) == "N2"
    assert m.on_command("teleop", "T2", 0.2) is None
    assert m.output(0.3) == "N2"


def test_silent_source_gives_zero_never_a_replay():
    m = Mixer(teleop_timeout=0.5)
    m.on_command("teleop", "T", 1.0)
    assert m.output(1.5) == "T"
    assert m.output(1.51) is None
    assert m.output(10.0) is None


def test_stop_sends_zero():
    m = Mixer()
    m.request(Level.STOP, Initiator.OPERATOR)
    assert m.on_command("teleop", "T", 0.0) is None
    assert m.on_command("navigation", "N", 0.0) is None
    assert m.output(0.0) is None and m.active_source is None


def test_level_change_drops_old_commands_and_counts_initiators():
    m = Mixer()
    m.on_command("navigation", "N", 0.0)
    change = m.request(Level.AUTONOMY, Initiator.AI, "rule 1")
    assert (change.previous, change.level, change.initiator) == (Level.TELEOP, Level.AUTONOMY,
                                                                Initiator.AI)
    assert m.output(0.1) is None  # the navigation command sent before the switch is dropped
    assert m.request(Level.AUTONOMY, Initiator.OPERATOR) is None  # already there: not counted
    m.request(Level.TELEOP, Initiator.OPERATOR)
    m.request(Level.STOP, Initiator.OPERATOR)
    assert m.switch_counts == {Initiator.SYSTEM: 0, Initiator.OPERATOR: 2, Initiator.AI: 1}
    assert (m.level, m.previous_level, m.initiator) == (Level.STOP, Level.TELEOP,
                                                        Initiator.OPERATOR)


def test_bad_parameters():
    with pytest.raises(ValueError, match="teleop_timeout"):
        Mixer(teleop_timeout=0)
    with pytest.raises(ValueError):
        Mixer(initial_level=7)
