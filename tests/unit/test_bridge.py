"""The bridge's schedules, pacing, parameter checks and report (caa_mi_sim.bridge)."""
import pytest

from caa_mi.diagnostics import Level
from caa_mi_sim.bridge import BridgeParameters, Pacer, Schedule, bridge_report


def fires(schedule, steps, dt):
    return [round(k * dt, 6) for k in range(steps) if schedule.due(k * dt)]


def test_schedule_fires_at_its_rate_on_the_physics_steps():
    times = fires(Schedule(30.0), 301, 0.01)  # 3 s of 10 ms steps
    assert len(times) == 91 and times[:4] == [0.0, 0.04, 0.07, 0.1]
    assert fires(Schedule(20.0), 101, 0.01) == [round(0.05 * k, 6) for k in range(21)]


def test_a_late_schedule_fires_once_and_skips_what_it_missed():
    schedule = Schedule(10.0)
    assert schedule.due(0.0)
    assert schedule.due(0.55)          # five slots late: one message, not five
    assert not schedule.due(0.58)
    assert schedule.due(0.6)


def test_pacer_holds_the_real_time_factor():
    pacer = Pacer(2.0)
    assert pacer.delay(0.0, 100.0) == 0.0                  # the origin
    assert pacer.delay(1.0, 100.2) == pytest.approx(0.3)   # 1 sim s = 0.5 wall s
    assert pacer.delay(2.0, 101.5) == 0.0                  # 0.5 s behind: no waiting
    assert pacer.delay(3.0, 103.0) == 0.0                  # 1.5 s behind: starts again
    assert pacer.delay(4.0, 103.0) == pytest.approx(0.5)   # counted from the restart
    pacer.restart()
    assert pacer.delay(10.0, 200.0) == 0.0
    assert pacer.delay(11.0, 200.0) == pytest.approx(0.5)
    assert Pacer(0.0).delay(5.0, 0.0) == 0.0               # unpaced


@pytest.mark.parametrize("name,value", [("real_time_factor", -1.0),
                                        ("real_time_factor", float("inf")),
                                        ("physics_timestep", 0.0), ("clock_rate", -5.0),
                                        ("odometry_rate", float("nan")),
                                        ("odometry_noise", 1.0)])
def test_bad_parameters_are_refused_by_name(name, value):
    with pytest.raises(ValueError, match=name):
        BridgeParameters(**{name: value}).validate()
    assert BridgeParameters().validate()


def test_bridge_report_names_a_slow_machine_and_a_pause():
    ok = bridge_report(2.0, 1.95, False, 3, True, False)
    assert ok.level == Level.OK and ok.values["collisions"] == "3"
    slow = bridge_report(2.0, 1.2, False, 0, False, True)
    assert slow.level == Level.WARN and "1.20x of the 2.00x" in slow.message
    assert "paused" in bridge_report(1.0, 0.0, True, 0, False, True).message
    assert bridge_report(0.0, 5.0, False, 0, False, True).level == Level.OK  # flat out
