"""The trial director's rules (caa_mi_experiment.director), without ROS: its states, when a
session starts, when the degradations fire, and how it ends."""
import pytest

from caa_mi_experiment.director import (BASELINE_STACK, TRIAL_STACK, Director, DirectorEvent,
                                        DirectorParameters, DirectorState, trial_info,
                                        trial_waypoints)
from caa_mi_experiment.trial import (COMPLETED, INTERRUPTED, LASER_NOISE_START,
                                     SECONDARY_TASK_START, TIMED_OUT, TRIAL_END, TRIAL_START,
                                     WAYPOINT_VISITED, ScheduleParameters, TrialSchedule,
                                     draw_schedule)

# Two waypoints 20 m apart: halfway between them the robot is on a leg.
WAYPOINTS = [("A", 0.0, 0.0), ("B", 20.0, 0.0)]
SCHEDULE = TrialSchedule(seed=1, secondary_start=40.0, secondary_duration=60.0,
                         noise_starts=[45.0], noise_period=15.0)


def director(session="trial", **overrides):
    parameters = DirectorParameters(session=session, **overrides).validate()
    waypoints = WAYPOINTS if session == "trial" else []
    return Director(parameters, SCHEDULE, waypoints)


def names(events):
    return [e.name for e in events]


def started(d, now=0.0):
    """Every component heard from, then the start delay: the trial starts at now + delay."""
    for component in TRIAL_STACK | BASELINE_STACK:
        d.saw(component)
    events = d.tick(now)
    if d.p.start_delay:
        assert events == [] and d.state is DirectorState.WAITING_FOR_START
        events = d.tick(now + d.p.start_delay)
    assert d.state is DirectorState.RUNNING and d.start == now + d.p.start_delay
    return events


def test_waits_for_every_component_then_the_start_delay():
    d = director()
    assert d.state is DirectorState.WAITING_FOR_STACK
    assert d.missing == sorted(TRIAL_STACK)
    for component in sorted(TRIAL_STACK)[:-1]:
        d.saw(component)
        assert d.tick(1.0) == []
    assert d.missing == [sorted(TRIAL_STACK)[-1]]
    d.saw(sorted(TRIAL_STACK)[-1])
    assert d.tick(10.0) == []
    assert d.tick(11.9) == []
    events = d.tick(12.0)
    assert names(events) == [TRIAL_START]
    assert "participant 1, controller caa_mi, seed 1" == events[0].detail
    assert d.start == 12.0


def test_a_start_on_request_waits_for_the_experimenter():
    d = director(start_on_request=True)
    for component in TRIAL_STACK:
        d.saw(component)
    assert d.tick(0.0) == [] and d.tick(100.0) == []
    assert d.state is DirectorState.WAITING_FOR_START
    assert d.request_start() is True
    assert d.request_start() is False  # once is enough
    assert names(d.tick(100.1)) == [TRIAL_START]


def test_waypoints_count_in_order_and_the_last_completes():
    d = director()
    started(d)
    assert d.pose(20.0, 0.0, 3.0) == []  # B before A does not count
    assert d.pose(0.2, 0.1, 4.0) == [DirectorEvent(WAYPOINT_VISITED, "A")]
    assert d.pose(19.5, 0.0, 30.0) == [DirectorEvent(WAYPOINT_VISITED, "B")]
    assert d.tick(30.1) == [DirectorEvent(TRIAL_END, COMPLETED)]
    assert d.state is DirectorState.FINISHED and d.outcome == COMPLETED
    assert d.tick(31.0) == [] and d.shutdown() == []
    progress = d.progress(31.0)
    assert (progress.waypoints_visited, progress.waypoints_total, progress.done) == (2, 2, True)


def test_the_secondary_task_waits_for_a_leg_and_the_noise_keeps_its_offset():
    d = director(start_delay=0.0)
    started(d)
    d.pose(0.0, 0.0, 1.0)  # at A: visited, but standing there
    assert d.tick(50.0) == []  # due at 40 s, but the robot is at a waypoint
    d.pose(10.0, 0.0, 51.0)
    assert d.tick(52.0) == [DirectorEvent(SECONDARY_TASK_START, "60 s")]
    # Drawn 5 s after the task's due time: 5 s after its actual start.
    assert d.tick(56.9) == []
    assert d.tick(57.0) == [DirectorEvent(LASER_NOISE_START, "15 s, window 1 of 1")]
    assert d.tick(80.0) == []  # each fires once


def test_no_secondary_task_without_a_long_enough_leg_ahead():
    d = director(start_delay=0.0, secondary_min_leg=5.0)
    started(d)
    d.pose(0.0, 0.0, 1.0)
    d.pose(16.0, 0.0, 45.0)  # 4 m before B
    assert d.tick(45.0) == []


@pytest.mark.parametrize("overrides", [{"degradations": False},
                                       {"experimenter_degradations": True}])
def test_degradations_off_or_the_experimenters(overrides):
    d = director(start_delay=0.0, **overrides)
    started(d)
    d.pose(0.0, 0.0, 1.0)
    d.pose(10.0, 0.0, 2.0)
    assert d.tick(100.0) == []


def test_the_timeout_ends_the_trial():
    d = director(start_delay=0.0, timeout=60.0)
    started(d, now=5.0)
    assert d.tick(64.9) == []
    assert d.tick(65.0) == [DirectorEvent(TRIAL_END, TIMED_OUT)]


def test_a_stop_before_the_start_or_after_the_end_does_nothing():
    d = director()
    assert d.request_stop(1.0) == []
    started(d)
    assert d.request_stop(5.0) == [DirectorEvent(TRIAL_END, INTERRUPTED)]
    assert d.request_stop(6.0) == [] and d.outcome == INTERRUPTED


def test_a_shutdown_while_running_interrupts_once():
    d = director()
    assert d.shutdown() == []
    started(d)
    assert d.shutdown() == [DirectorEvent(TRIAL_END, INTERRUPTED)]
    assert d.shutdown() == []


def test_a_baseline_is_the_secondary_task_alone():
    d = director(session="baseline", start_delay=0.0)
    assert d.missing == sorted(BASELINE_STACK)
    d.secondary_active(False)
    assert names(d.tick(3.0)) == [TRIAL_START, SECONDARY_TASK_START]
    assert d.secondary_active(True) == []
    assert d.tick(30.0) == []  # no waypoints to complete
    assert d.secondary_active(False) == [DirectorEvent(TRIAL_END, COMPLETED)]


def test_the_parameters_name_what_is_out_of_range():
    with pytest.raises(ValueError, match="session"):
        DirectorParameters(session="practice").validate()
    with pytest.raises(ValueError, match="participant"):
        DirectorParameters(participant="../x").validate()
    with pytest.raises(ValueError, match="waypoint_radius"):
        DirectorParameters(waypoint_radius=0).validate()


def test_the_trial_visits_the_first_waypoints_of_its_world_and_a_baseline_none(tmp_path):
    world = tmp_path / "world.yaml"
    world.write_text("waypoints:\n  - {name: A, position: [1, 2]}\n"
                     "  - {name: B, position: [3, 4]}\n")
    p = DirectorParameters(world=str(world), waypoint_count=1)
    assert trial_waypoints(p) == [("A", 1.0, 2.0)]
    assert trial_waypoints(DirectorParameters(world=str(world))) == [("A", 1.0, 2.0),
                                                                     ("B", 3.0, 4.0)]
    assert trial_waypoints(DirectorParameters(session="baseline")) == []
    with pytest.raises(ValueError, match=r"parameter ~waypoint_count = 3 but the world has 2"):
        trial_waypoints(DirectorParameters(world=str(world), waypoint_count=3), "~")
    with pytest.raises(ValueError, match="parameter world is empty"):
        trial_waypoints(DirectorParameters())


def test_the_info_carries_the_schedule_and_the_participant_file(tmp_path):
    schedule = draw_schedule(3, ScheduleParameters())
    participant = tmp_path / "participant.yaml"
    participant.write_text("participant: 4\n")
    p = DirectorParameters(participant="4", seed=3, participant_file=str(participant))
    info = trial_info(p, schedule, [("A", 1.0, 2.0)])
    assert (info["waypoints"], info["participant_yaml"]) == (["A"], "participant: 4\n")
    assert info["schedule_yaml"] == schedule.to_yaml()
    assert trial_info(DirectorParameters(degradations=False), schedule, [])["schedule_yaml"] == ""
    missing = DirectorParameters(participant_file=str(tmp_path / "absent.yaml"))
    with pytest.raises(ValueError, match="parameter ~participant_file: .*absent.yaml"):
        trial_info(missing, schedule, [], "~")


def _run_on_the_leg(schedule, until=200.0, step=0.5, pose=(10.0, 0.0)):
    """A started trial with ``schedule``, the robot on the leg at ``pose``: {event name:
    [elapsed s]} of the degradations fired over [0, until]."""
    d = Director(DirectorParameters(start_delay=0.0).validate(), schedule, WAYPOINTS)
    started(d)
    fired = {}
    t = 0.0
    while t <= until:
        d.pose(pose[0], pose[1], t)
        for event in d.tick(t):
            fired.setdefault(event.name, []).append(t)
        t = round(t + step, 6)
    return fired


def test_nested_windows_each_fire_at_their_offset_from_the_tasks_start():
    schedule = TrialSchedule(seed=1, secondary_start=40.0, secondary_duration=60.0,
                             noise_starts=[45.0, 65.0, 85.0], noise_period=15.0)
    fired = _run_on_the_leg(schedule)
    assert fired[SECONDARY_TASK_START] == [40.0]
    assert fired[LASER_NOISE_START] == [45.0, 65.0, 85.0]


def test_a_partial_window_across_the_start_leads_the_task_by_its_drawn_lead():
    schedule = TrialSchedule(seed=1, secondary_start=40.0, secondary_duration=60.0,
                             noise_starts=[92.5, 32.5], noise_period=15.0, overlap="partial")
    fired = _run_on_the_leg(schedule)
    # Due at 40 s less the 7.5 s lead: the noise first, the task 7.5 s later.
    assert fired[LASER_NOISE_START] == [32.5, 92.5]
    assert fired[SECONDARY_TASK_START] == [40.0]


def test_independent_windows_fire_at_their_times_whatever_the_task_does():
    schedule = TrialSchedule(seed=1, secondary_start=40.0, secondary_duration=60.0,
                             noise_starts=[12.0, 150.0], noise_period=15.0,
                             overlap="independent")
    # The robot stands at waypoint A: the task never starts, the noise still fires.
    fired = _run_on_the_leg(schedule, pose=(0.0, 0.0))
    assert SECONDARY_TASK_START not in fired
    assert fired[LASER_NOISE_START] == [12.0, 150.0]


def _area_noise(route, areas, poses):
    """(s, detail) of each laser-noise start of an area trial whose robot starts at the
    route's first waypoint, then is at each of ``poses`` (x, y) in turn, one a second."""
    schedule = TrialSchedule(seed=1, secondary_start=40.0, secondary_duration=60.0,
                             noise_period=15.0, overlap="area", noise_areas=areas)
    d = Director(DirectorParameters(start_delay=0.0).validate(), schedule, route)
    started(d)
    fired = []
    for t, (x, y) in enumerate([route[0][1:]] + poses):
        d.pose(x, y, float(t))
        fired += [(t, e.detail) for e in d.tick(float(t)) if e.name == LASER_NOISE_START]
    return fired


def test_area_windows_fire_once_as_the_robot_passes_their_point_even_metres_to_one_side():
    # Driving from A towards B at 0.5 m/s, 2.5 m off the leg (round an obstacle): a disc
    # round each point would have missed both.
    fired = _area_noise(WAYPOINTS, [[10.0, 0.0, 20.0, 0.0], [15.0, 0.0, 20.0, 0.0]],
                        [(0.5 * t, 2.5) for t in range(1, 40)])
    assert fired == [(20, "15 s, window 1 of 2"), (30, "15 s, window 2 of 2")]


def test_an_area_window_waits_for_the_robot_to_drive_its_own_leg():
    route = [("A", 0.0, 0.0), ("B", 20.0, 0.0), ("C", 20.0, 20.0)]
    # Towards B the robot is beyond the line across the leg B-C at (20, 10), but not on it.
    to_b = [(0.5 * t, 12.0 if t < 30 else 0.0) for t in range(1, 41)]
    to_c = [(20.0, 0.5 * t) for t in range(1, 41)]
    fired = _area_noise(route, [[20.0, 10.0, 20.0, 20.0]], to_b + to_c)
    assert fired == [(len(to_b) + 20, "15 s, window 1 of 1")]
