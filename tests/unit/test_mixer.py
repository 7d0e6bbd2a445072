"""The mixer core: forwarding, timeouts, level changes and their counts."""
import pytest

from caa_mi.loa import Initiator, Level
from caa_mi.mixer import Mixer, MixerParameters, finite_command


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


def test_an_engaged_lock_forces_zero_and_a_released_one_lets_commands_through():
    m = Mixer(initial_level=Level.TELEOP)
    assert not m.locked(0.0)  # never heard: no lock
    m.set_lock(True, 0.0)
    assert m.on_command("teleop", "go", 0.1) is None and m.output(0.1) is None
    assert m.zero_due(0.1)
    m.set_lock(False, 0.2)
    assert m.on_command("teleop", "go", 0.3) == "go" and not m.zero_due(0.35)


def test_a_lock_that_falls_silent_engages_when_it_has_a_timeout():
    m = Mixer(lock_timeout=0.5)
    m.set_lock(False, 0.0)
    assert m.on_command("teleop", "go", 0.2) == "go"
    assert m.locked(0.6) and m.on_command("teleop", "go", 0.6) is None
    assert not Mixer().locked(100.0)


def test_a_silent_operator_station_stops_the_base_until_its_heartbeat_is_heard():
    wall = [0.0]  # the heartbeat's own clock, apart from the commands' (simulated) time
    m = Mixer(initial_level=Level.AUTONOMY, heartbeat_timeout=0.5,
              heartbeat_clock=lambda: wall[0])
    assert m.station_silent() and m.on_command("navigation", "go", 0.0) is None
    wall[0] = 0.1
    m.beat()
    assert m.on_command("navigation", "go", 0.2) == "go" and m.output(0.3) == "go"
    wall[0] = 0.7  # 0.6 s since the last beat, whatever the simulated clock says
    assert m.on_command("navigation", "go", 0.25) is None
    assert m.zero_due(0.25) and m.output(0.25) is None
    m.beat()
    assert m.on_command("navigation", "go", 0.3) == "go"
    assert not Mixer().station_silent()  # no heartbeat expected


def test_quiet_when_idle_sends_a_few_zeros_then_nothing():
    loud, quiet = Mixer(), Mixer(quiet_when_idle=True)
    assert all(loud.zero_due(0.1 * k) for k in range(10))
    assert [quiet.zero_due(0.1 * k) for k in range(6)] == [True] * 3 + [False] * 3
    quiet.on_command("teleop", "go", 1.0)
    assert not quiet.zero_due(1.1)
    assert [quiet.zero_due(2.0 + 0.1 * k) for k in range(5)] == [True] * 3 + [False] * 2
    quiet.set_lock(True, 3.0)
    assert all(quiet.zero_due(3.0 + 0.1 * k) for k in range(10))  # an e-stop is never quiet


def test_joystick_override_of_autonomy():
    m = Mixer(initial_level=Level.AUTONOMY, joystick_override=True)
    assert m.override(False) is None and m.level == Level.AUTONOMY
    change = m.override(True)
    assert change.level == Level.TELEOP and change.initiator == Initiator.OPERATOR
    assert m.override(True) is None  # already in teleop
    assert Mixer(initial_level=Level.AUTONOMY).override(True) is None  # off by default


def test_timeouts_changed_while_running():
    m = Mixer(teleop_timeout=0.5)
    m.on_command("teleop", "T", 1.0)
    m.set_timeouts(2.0, 0.5, 0.0)
    assert m.output(2.5) == "T"  # stale under the old 0.5 s
    m.set_timeouts(0.2, 0.5, 0.0)
    assert m.output(2.5) is None
    with pytest.raises(ValueError, match="teleop_timeout"):
        m.set_timeouts(0.0, 0.5, 0.0)
    with pytest.raises(ValueError, match="lock_timeout"):
        m.set_timeouts(0.5, 0.5, -1.0)


def test_a_lock_timeout_set_while_running_engages_a_silent_lock():
    m = Mixer()
    m.set_lock(False, 0.0)
    m.on_command("teleop", "T", 5.0)
    assert m.output(5.0) == "T"
    m.set_timeouts(0.5, 0.5, 1.0)
    assert m.output(5.0) is None


def test_the_mixer_of_its_parameters_reports_its_state_as_loa_state_does():
    mixer = Mixer.from_parameters(MixerParameters(initial_level="autonomy", teleop_timeout=0.2))
    assert mixer.level == Level.AUTONOMY and mixer.teleop_timeout == 0.2
    mixer.request(Level.TELEOP, Initiator.AI, "rule 3")
    assert mixer.state_fields() == {"level": int(Level.TELEOP),
                                    "previous_level": int(Level.AUTONOMY),
                                    "initiator": int(Initiator.AI), "reason": "rule 3",
                                    "operator_switches": 0, "ai_switches": 1,
                                    "system_switches": 0}
    with pytest.raises(ValueError, match="unknown level of autonomy"):
        Mixer.from_parameters(MixerParameters(initial_level="fast"))


def test_a_command_with_any_nan_or_inf_is_not_finite():
    assert finite_command((0.5, 0.0, 0.0, 0.0, 0.0, -0.3))
    assert not finite_command((0.5, 0.0, 0.0, 0.0, float("nan"), 0.0))
    assert not finite_command((float("inf"),))
