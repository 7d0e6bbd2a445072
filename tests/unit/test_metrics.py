"""Trial metrics from a bag: every metric on a known synthetic trial, bad bags, the CLI and
the timeline plot."""
import json
import math
import os

import pytest

from caa_mi.availability import AvailabilityState
from caa_mi.loa import Initiator, Level
from caa_mi_experiment import metrics as m
from caa_mi_experiment import metrics_cli
from caa_mi_experiment.metrics import compute_metrics
from caa_mi_experiment.trial import ScheduleParameters, draw_schedule
from caa_mi_experiment.trial_bag import (BAG_TOPICS, GOAL_ACTIVE, AvailabilitySample,
                                         CollisionCount, DiagnosticsSample, Event,
                                         GoalActivity, LoaChange, NoiseSample, Position,
                                         TeleopCommand, TrialBagError, TrialRecord,
                                         read_trial_bag)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

T0 = 1000.0  # sim time of trial_start
OP, AI, SYS = Initiator.OPERATOR, Initiator.AI, Initiator.SYSTEM
STOP, TELEOP, AUTO = Level.STOP, Level.TELEOP, Level.AUTONOMY
WAYPOINTS = [("A", 2.0, 0.0), ("B", 2.0, 2.0), ("C", 0.0, 2.0)]

# (trial time, level, previous, initiator): the start-up state before the trial, six switches
# during it and one after its end.
LOA = [(-2.0, TELEOP, TELEOP, SYS), (10.0, AUTO, TELEOP, OP), (30.0, TELEOP, AUTO, AI),
       (40.0, AUTO, TELEOP, OP), (60.0, TELEOP, AUTO, AI), (70.0, STOP, TELEOP, SYS),
       (75.0, TELEOP, STOP, OP), (101.0, AUTO, TELEOP, OP)]
# (trial time, type, correct): one session from 45 s that ends after the trial does.
SECONDARY = [(45.0, m.EventType.START, False), (46.0, m.EventType.QUESTION, False),
             (48.0, m.EventType.ANSWER, True), (50.0, m.EventType.QUESTION, False),
             (52.0, m.EventType.ANSWER, False), (54.0, m.EventType.QUESTION, False),
             (60.0, m.EventType.MISSED, False), (62.0, m.EventType.QUESTION, False),
             (64.0, m.EventType.ANSWER, True), (105.0, m.EventType.END, False)]
NOISE = [(-1.0, False), (50.0, True), (65.0, False)]
COLLISIONS = [(-1.0, 2), (30.0, 3), (50.0, 4), (90.0, 6), (101.0, 8)]
VISITS = [(15.0, "A"), (35.0, "B"), (55.0, "C")]
# The protocol in the trial's info: recorded in the metrics as it is.
SCHEDULE_YAML = draw_schedule(42, ScheduleParameters(
    secondary_duration=45.0, noise_windows=2, overlap="independent",
    max_rotation=90.0)).to_yaml()
# (trial time, linear, angular) of the operator's stick, at 20 Hz from these times on.
STICK = [(-1.0, 0.0, 0.0), (25.0, 0.4, 0.0), (32.0, 0.0, 0.0)]


def position(t):
    """The robot's ground truth: 0.1 m/s along A, B, C from (0, 0), then at rest at C, a
    one-sample pose glitch at 80 s, and driving on after the trial (not counted)."""
    if t < 0:
        return 0.0, 0.0
    if t <= 20:
        return 0.1 * t, 0.0
    if t <= 40:
        return 2.0, 0.1 * (t - 20)
    if t <= 60:
        return 2.0 - 0.1 * (t - 40), 2.0
    if abs(t - 80.0) < 1e-6:
        return 10.0, 10.0
    if t <= 100:
        return 0.0, 2.0
    return 0.0, 2.0 + 0.1 * (t - 100)


def msgs_or_skip():
    pytest.importorskip("rosbag")
    return pytest.importorskip("caa_mi_msgs.msg", reason="caa_mi_msgs is not built: run "
                               "scripts/setup.sh and source devel/setup.bash")


def write_trial_bag(path, ns="", cut=None, visit=3):
    """The synthetic trial as the recorder would store it; messages after trial time ``cut``
    are left out (with the trial_end event: a trial killed at ``cut``). The trial visits
    the first ``visit`` of the simulator's three waypoints."""
    msgs = msgs_or_skip()
    import rosbag
    import rospy
    from geometry_msgs.msg import Pose, PoseArray
    from nav_msgs.msg import Odometry
    from std_msgs.msg import Bool, UInt32

    def stamped(msg, t):
        msg.header.stamp = rospy.Time.from_sec(T0 + t)
        return msg

    queue = []

    def write(topic, msg, t, header=True):
        if cut is None or t <= cut:
            queue.append((t, len(queue), ns + topic, stamped(msg, t) if header else msg))

    write("/trial/info", msgs.TrialInfo(
        participant="P07", controller="caa_mi", seed=42, operator="simulated",
        world="arena.yaml", waypoints=[w[0] for w in WAYPOINTS[:visit]], waypoint_radius=0.5,
        timeout=600.0, schedule_yaml=SCHEDULE_YAML, participant_yaml=""), -1.0)
    poses = PoseArray()
    for _, x, y in WAYPOINTS:
        pose = Pose()
        pose.position.x, pose.position.y = x, y
        poses.poses.append(pose)
    write("/waypoints", poses, -1.0)
    write("/trial/events", msgs.TrialEvent(name="trial_start"), 0.0)
    for t, name in VISITS[:visit]:
        write("/trial/events", msgs.TrialEvent(name="waypoint_visited", detail=name), t)
    write("/trial/events", msgs.TrialEvent(name="laser_noise_start"), 50.0)
    write("/trial/events", msgs.TrialEvent(name="secondary_task_start"), 45.0)
    write("/trial/events", msgs.TrialEvent(name="trial_end", detail="completed"), 100.0)
    for t, level, previous, initiator in LOA:
        write("/loa_state", msgs.LoaState(level=level, previous_level=previous,
                                          initiator=initiator), t)
    for k in range(-20, 1000):  # 10 Hz; unavailable in [55, 65) and before the trial
        t = k * 0.1
        state = 2 if (k < 0 or 550 <= k < 650) else 1
        yaw = -40.0 if state == 2 else 3.0 * math.sin(t)  # looking away to the right
        write("/availability", msgs.Availability(state=state, yaw=yaw,
                                                 cognitive_availability=abs(yaw)), t)
    for k in range(-10, 520):  # 5 Hz, before, during and after the trial
        t = k * 0.2
        write("/mi_controller/diagnostics", msgs.ControllerDiagnostics(
            state=2, error=0.05 + 0.04 * math.sin(t / 5), error_average=0.05), t)
    for t, active in NOISE:
        write("/laser_noise/active", Bool(active), t, header=False)
    for t, kind, correct in SECONDARY:
        write("/secondary_task/events",
              msgs.SecondaryTaskEvent(type=kind, session="trial", correct=correct), t)
    for k in range(-50, 5500):  # 50 Hz
        t = k * 0.02
        odom = Odometry()
        odom.pose.pose.position.x, odom.pose.pose.position.y = position(t)
        write("/ground_truth", odom, t)
    for t, count in COLLISIONS:
        write("/collisions", UInt32(count), t, header=False)
    from geometry_msgs.msg import Twist
    for k in range(-20, 2020):  # 20 Hz, as the teleop node publishes
        t = k * 0.05
        command = Twist()
        _, command.linear.x, command.angular.z = [c for c in STICK if c[0] <= t][-1]
        write("/cmd_vel_teleop", command, t, header=False)
    from actionlib_msgs.msg import GoalStatus, GoalStatusArray
    # Both navigations at their 5 Hz: a goal active from 0 to 60 s (status at 5 Hz, before,
    # during and after the trial), a command every 0.2 s while it is.
    for k in range(-10, 520):
        t = k * 0.2
        goals = [GoalStatus(status=GoalStatus.ACTIVE if 0 <= t < 60 else GoalStatus.SUCCEEDED)]
        for status, commands in (("/move_base/status", "/cmd_vel_nav"),
                                 ("/expert_move_base/status", "/cmd_vel_expert")):
            write(status, GoalStatusArray(status_list=goals), t)
            if 0 <= t < 60:
                write(commands, Twist(), t, header=False)
    # In time order, as the recorder writes: each lz4 chunk then holds one stretch of time,
    # so reading decompresses each chunk once.
    with rosbag.Bag(path, "w", compression="lz4") as bag:  # lz4, as record.yaml says
        for t, _, topic, msg in sorted(queue, key=lambda q: q[:2]):
            bag.write(topic, msg, rospy.Time.from_sec(T0 + t))


EXPECTED = {
    "participant": "P07", "controller": "caa_mi", "seed": 42, "operator": "simulated",
    "protocol_overlap": "independent", "protocol_noise_windows": 2,
    "protocol_noise_period": 15.0, "protocol_secondary_duration": 45.0,
    "protocol_max_rotation": 90.0,
    "outcome": "completed", "complete": True, "timed_out": False, "completion_time_s": 100.0,
    "waypoints_total": 3, "waypoints_visited": 3, "waypoints_visited_events": 3,
    "loa_switches": 6, "operator_switches": 3, "ai_switches": 2, "system_switches": 1,
    "ai_switches_to_teleop_unavailable": 1, "ai_switches_to_teleop": 2,
    "ai_switches_to_autonomy": 0, "ai_switches_in_noise": 1, "ai_switches_operator_away": 0,
    "ai_switches_operator_driving": 0, "ai_switches_hands_off": 1,
    "time_stop_s": 5.0, "time_teleop_s": 55.0, "time_autonomy_s": 40.0,
    "collisions": 4, "path_length_m": 6.0,
    "secondary_answers": 3, "secondary_correct": 2, "secondary_missed": 1,
    "secondary_accuracy": 2 / 3, "time_unavailable_s": 10.0,
    "noise_windows": [[50.0, 65.0]], "secondary_windows": [[45.0, None]],
    "controller_tick_rate_hz": 5.0, "availability_max_age_s": 0.1,
    "navigation_rate_hz": 5.0, "expert_rate_hz": 5.0, "starved": False,
}


def assert_metrics(actual, expected):
    assert list(actual) == list(m.METRIC_KEYS)
    for key, value in expected.items():
        if isinstance(value, float):
            assert actual[key] == pytest.approx(value, abs=1e-5), key
        elif isinstance(value, list):  # the measured windows: [start, end] each
            assert len(actual[key]) == len(value), key
            for got, want in zip(actual[key], value):
                assert got[0] == pytest.approx(want[0], abs=1e-5), key
                assert (got[1] is None) == (want[1] is None), key
                if want[1] is not None:
                    assert got[1] == pytest.approx(want[1], abs=1e-5), key
        else:
            assert actual[key] == value and type(actual[key]) is type(value), key


@pytest.fixture(scope="module")
def trial_bag(tmp_path_factory):
    """The whole synthetic trial, written once for the tests that only read it."""
    path = str(tmp_path_factory.mktemp("bags") / "trial.bag")
    write_trial_bag(path)
    return path


def test_a_bag_without_a_readable_schedule_has_no_protocol():
    unknown = dict.fromkeys(("protocol_overlap", "protocol_noise_windows",
                             "protocol_noise_period", "protocol_secondary_duration",
                             "protocol_max_rotation"))
    assert m.protocol_metrics("") == unknown
    assert m.protocol_metrics("seed: 42\n") == unknown  # no times: not a schedule


def test_every_metric_of_a_known_trial(trial_bag):
    record = read_trial_bag(trial_bag)
    assert [w[0] for w in record.waypoints] == ["A", "B", "C"]
    assert (record.world, record.timeout, record.schedule_yaml) == \
        ("arena.yaml", 600.0, SCHEDULE_YAML)
    metrics = compute_metrics(record)
    assert_metrics(metrics, EXPECTED)
    json.dumps(metrics, allow_nan=False)


def test_trial_under_a_namespace_visiting_two_of_three_waypoints(tmp_path):
    path = str(tmp_path / "trial.bag")
    write_trial_bag(path, ns="/robot2", visit=2)
    record = read_trial_bag(path)
    assert record.waypoints == WAYPOINTS[:2]
    assert_metrics(compute_metrics(record), dict(
        EXPECTED, waypoints_total=2, waypoints_visited=2, waypoints_visited_events=2))


def test_interrupted_bag_is_analysed_as_far_as_it_goes(tmp_path):
    path = str(tmp_path / "trial.bag")
    write_trial_bag(path, cut=80.0)
    metrics = compute_metrics(read_trial_bag(path))
    # Ends at its last message (the ground truth at 80 s); C was reached at 55 s.
    assert_metrics(metrics, dict(
        EXPECTED, outcome="interrupted", complete=False, completion_time_s=80.0,
        time_teleop_s=35.0, collisions=2, path_length_m=6.0))


def test_constants_match_the_messages():
    msgs = msgs_or_skip()
    assert tuple(AvailabilityState) == \
        (msgs.Availability.UNKNOWN, msgs.Availability.AVAILABLE, msgs.Availability.UNAVAILABLE)
    e = msgs.SecondaryTaskEvent
    assert (m.EventType.START, m.EventType.END, m.EventType.QUESTION, m.EventType.ANSWER,
            m.EventType.MISSED) == (e.START, e.END, e.QUESTION, e.ANSWER, e.MISSED)
    from actionlib_msgs.msg import GoalStatus
    assert GOAL_ACTIVE == GoalStatus.ACTIVE
    # The recorder records every topic the metrics read.
    import yaml
    with open(os.path.join(ROOT, "src", "caa_mi_experiment", "config", "record.yaml")) as stream:
        recorded = yaml.safe_load(stream)["topics"]
    assert [t for t, _ in BAG_TOPICS.values() if t not in recorded] == []


# ------------------------------------------------------------------ the pure computation

def record(**fields):
    base = dict(participant="P", waypoint_names=[], start_time=-5.0, end_time=20.0,
                events=[Event(0.0, "trial_start"), Event(10.0, "trial_end", "completed")])
    base.update(fields)
    return TrialRecord(**base)


def test_ai_switch_into_teleop_counts_as_unavailable_only_while_unavailable():
    availability = [AvailabilitySample(t / 10, 2 if t < 30 else 1, 40.0, 40.0)
                    for t in range(0, 60)]          # unavailable until 3 s, then available
    availability += [AvailabilitySample(7.0, 2, 45.0, 45.0)]  # last sample: goes stale
    loa = [LoaChange(-1.0, AUTO, AUTO, SYS),
           LoaChange(1.0, TELEOP, AUTO, AI),       # unavailable: counted
           LoaChange(2.0, AUTO, TELEOP, OP),
           LoaChange(4.0, TELEOP, AUTO, AI),       # available: not counted
           LoaChange(5.0, AUTO, TELEOP, AI),       # into autonomy: neither
           LoaChange(7.5, TELEOP, AUTO, AI),       # the unavailable sample is fresh
           LoaChange(8.0, AUTO, TELEOP, OP),
           LoaChange(9.0, TELEOP, AUTO, AI)]       # 2 s old: unknown, as the controller reads it
    metrics = compute_metrics(record(availability=availability, loa=loa))
    assert metrics["ai_switches"] == 5 and metrics["operator_switches"] == 2
    assert metrics["ai_switches_to_teleop"] == 4
    assert metrics["ai_switches_to_teleop_unavailable"] == 2
    # 0-3 s, then the 7 s sample holds for 1 s only: 4 s.
    assert metrics["time_unavailable_s"] == pytest.approx(4.0)
    assert metrics["time_autonomy_s"] + metrics["time_teleop_s"] == pytest.approx(10.0)


def test_ai_switches_by_direction_and_by_the_first_situation_that_held():
    """Each AI switch in one situation: noise first, then unavailability, then the operator's
    stick asking for motion as the switch leaves teleop (a fresh command only), else
    hands off. Without the teleop commands, driving and hands off are unknown."""
    noise = [NoiseSample(-1.0, False), NoiseSample(1.5, True), NoiseSample(2.5, False)]
    availability = [AvailabilitySample(t / 10, 2 if 15 <= t < 35 else 1, 0.0, 0.0)
                    for t in range(0, 100)]          # unavailable from 1.5 s to 3.5 s
    teleop = [TeleopCommand(t / 20, 0.3 if t / 20 < 1.0 or 2.8 <= t / 20 < 3.1 else 0.0,
                            0.0) for t in range(0, 85)]  # stick on until 1 s, at 2.8-3.1 s
    teleop[84] = TeleopCommand(4.2, 0.0, 0.5)            # the last command: a turn at 4.2 s
    loa = [LoaChange(-1.0, TELEOP, TELEOP, SYS),
           LoaChange(0.95, AUTO, TELEOP, AI),    # stick on: driving
           LoaChange(2.0, TELEOP, AUTO, AI),     # noise and unavailable: in noise
           LoaChange(3.0, AUTO, TELEOP, AI),     # unavailable, stick on: away
           LoaChange(3.5, TELEOP, AUTO, OP),     # the operator's: not counted
           LoaChange(4.0, AUTO, TELEOP, AI),     # available, stick off: hands off
           LoaChange(4.5, TELEOP, AUTO, AI),     # from autonomy: hands off
           LoaChange(5.0, AUTO, TELEOP, AI)]     # the turn is 0.8 s old: hands off
    metrics = compute_metrics(record(noise=noise, availability=availability, teleop=teleop,
                                     loa=loa))
    assert metrics["ai_switches"] == 6
    assert (metrics["ai_switches_to_teleop"], metrics["ai_switches_to_autonomy"]) == (2, 4)
    assert (metrics["ai_switches_in_noise"], metrics["ai_switches_operator_away"],
            metrics["ai_switches_operator_driving"], metrics["ai_switches_hands_off"]) == \
        (1, 1, 1, 3)
    unknown = compute_metrics(record(noise=noise, availability=availability, loa=loa))
    assert (unknown["ai_switches_in_noise"], unknown["ai_switches_operator_away"]) == (1, 1)
    assert unknown["ai_switches_operator_driving"] is None
    assert unknown["ai_switches_hands_off"] is None


def test_a_trial_starves_when_the_controller_or_availability_falls_behind_in_sim_time():
    """Below 4.9 ticks a second, or availability silent for over 1 s while its publisher
    lives on: starved. The silence after availability's last message, a baseline's missing
    controller and a bag without diagnostics are not."""
    def diagnostics(rate):
        return [DiagnosticsSample(k / rate, 0.0, 0.0, 0) for k in range(int(10 * rate))]

    def availability(times):
        return [AvailabilitySample(t, 1, 0.0, 0.0) for t in times]

    every_tenth = [k / 10 for k in range(-5, 101)]
    kept = compute_metrics(record(diagnostics=diagnostics(5.0), availability=availability(
        every_tenth)))
    assert (kept["starved"], kept["availability_max_age_s"]) == (False, pytest.approx(0.1))
    slow = compute_metrics(record(diagnostics=diagnostics(4.5),
                                  availability=availability(every_tenth)))
    assert slow["controller_tick_rate_hz"] == pytest.approx(4.5) and slow["starved"] is True
    gap = [t for t in every_tenth if not 4.0 < t < 5.5]  # 1.5 s silent, then alive again
    stale = compute_metrics(record(diagnostics=diagnostics(5.0),
                                   availability=availability(gap)))
    assert stale["availability_max_age_s"] == pytest.approx(1.5) and stale["starved"] is True
    ended = compute_metrics(record(diagnostics=diagnostics(5.0),
                                   availability=availability([t for t in every_tenth if t < 6])))
    assert ended["starved"] is False  # it stopped at 5.9 s: nothing after it to be late for
    late = compute_metrics(record(diagnostics=diagnostics(5.0), availability=availability(
        [t for t in every_tenth if t >= 1.5])))
    assert late["availability_max_age_s"] == pytest.approx(1.5) and late["starved"] is True
    baseline = compute_metrics(record(controller="baseline",
                                      availability=availability(every_tenth)))
    assert baseline["controller_tick_rate_hz"] == 0.0 and baseline["starved"] is False
    # A bag without the controller's diagnostics cannot say its rate (an older recording).
    assert compute_metrics(record(controller="mi"))["starved"] is False


def test_a_simulated_trial_starves_when_a_navigation_falls_behind_its_rate_in_sim_time():
    """A navigation's commands are counted while its goal is active: under 4 a second
    (80% of its 5 Hz) starves a simulated trial, not a human one, whose time is real. A
    navigation that stops publishing altogether is caught too; under 5 s of active goal
    says nothing."""
    def status(active_until):
        return [GoalActivity(k * 0.2, k * 0.2 < active_until) for k in range(0, 60)]

    def commands(rate, until=10.0, gap=()):
        return [k / rate for k in range(int(until * rate))
                if not gap or not gap[0] <= k / rate < gap[1]]

    def metrics(operator="simulated", **fields):
        base = dict(operator=operator, navigation_status=status(10.0),
                    navigation_commands=commands(5.0), expert_status=status(10.0),
                    expert_commands=commands(5.0))
        return compute_metrics(record(**dict(base, **fields)))

    kept = metrics()
    assert (kept["navigation_rate_hz"], kept["expert_rate_hz"], kept["starved"]) == \
        (pytest.approx(5.0), pytest.approx(5.0), False)
    slow = metrics(navigation_commands=commands(3.2))
    assert slow["navigation_rate_hz"] == pytest.approx(3.2, abs=0.05) and slow["starved"]
    assert metrics(expert_commands=commands(3.6))["starved"] is True
    assert metrics(navigation_commands=commands(4.2))["starved"] is False
    # Frozen from 3 to 6 s: no status and no command then, the span from 3 s counts as active.
    frozen_status = [g for g in status(10.0) if not 3.0 < g.t < 6.0]
    frozen = metrics(navigation_status=frozen_status,
                     navigation_commands=commands(5.0, gap=(3.0, 6.0)))
    assert frozen["navigation_rate_hz"] == pytest.approx(3.5, abs=0.05) and frozen["starved"]
    # A person's trial keeps its robot's rate as data, not as a fault of the simulation.
    human = metrics("human", navigation_commands=commands(3.2))
    assert human["navigation_rate_hz"] == pytest.approx(3.2, abs=0.05)
    assert human["starved"] is False
    brief = metrics(navigation_status=status(4.0), navigation_commands=commands(1.0))
    assert brief["navigation_rate_hz"] is None and brief["starved"] is False
    assert compute_metrics(record(operator="simulated"))["navigation_rate_hz"] is None


def test_the_navigations_starve_below_80_percent_of_their_configured_rate():
    yaml = pytest.importorskip("yaml")
    with open(os.path.join(ROOT, "src", "caa_mi_sim", "config", "move_base.yaml")) as stream:
        rate = yaml.safe_load(stream)["controller_frequency"]
    assert m.STARVED_NAVIGATION_RATE_HZ == pytest.approx(0.8 * rate)


def test_level_before_the_first_state_is_its_previous_level():
    metrics = compute_metrics(record(loa=[LoaChange(4.0, AUTO, TELEOP, OP)]))
    assert (metrics["time_teleop_s"], metrics["time_autonomy_s"]) == (4.0, 6.0)
    assert compute_metrics(record())["time_teleop_s"] == 0.0  # no LOA at all: nowhere


def test_waypoints_count_only_in_order_and_only_during_the_trial():
    positions = [Position(-1.0, 2.0, 0.0),          # at A before the start: not counted
                 Position(1.0, 2.0, 2.0),           # B before A: not yet
                 Position(2.0, 2.0, 0.1),           # A
                 Position(3.0, 0.0, 2.0),           # C before B: no
                 Position(11.0, 2.0, 2.0)]          # B after the end
    metrics = compute_metrics(record(waypoint_names=["A", "B", "C"], waypoint_radius=0.5,
                                     waypoints=WAYPOINTS, positions=positions))
    assert (metrics["waypoints_total"], metrics["waypoints_visited"]) == (3, 1)
    # Without positions the count is unknown, not zero.
    assert compute_metrics(record(waypoint_names=["A"]))["waypoints_visited"] is None


def test_the_pose_that_reached_the_last_waypoint_counts_though_the_end_is_stamped_1_ns_before():
    """The director's trial_end goes through rospy.Time.from_sec, which truncates: a real
    ROS trial's end was stamped 217.649999998 for the ground-truth pose of 217.649999999
    that reached its last waypoint."""
    positions = [Position(2.0, 2.0, 0.1), Position(9.999999999, 2.0, 2.0)]
    events = [Event(0.0, "trial_start"), Event(9.999999998, "trial_end", "completed")]
    metrics = compute_metrics(record(waypoint_names=["A", "B"], waypoint_radius=0.5,
                                     waypoints=WAYPOINTS[:2], positions=positions,
                                     events=events))
    assert metrics["waypoints_visited"] == 2
    late = [Position(2.0, 2.0, 0.1), Position(10.001, 2.0, 2.0)]  # a millisecond after: not
    assert compute_metrics(record(waypoint_names=["A", "B"], waypoint_radius=0.5,
                                  waypoints=WAYPOINTS[:2], positions=late,
                                  events=events))["waypoints_visited"] == 1


def test_path_ignores_jumps_and_collisions_survive_a_counter_reset():
    positions = [Position(t, 0.5 * t, 0.0) for t in range(0, 5)]     # 2 m
    positions += [Position(5.0, 50.0, 0.0), Position(6.0, 50.0, 0.5)]  # reset, then 0.5 m
    collisions = [CollisionCount(-1.0, 5), CollisionCount(2.0, 7), CollisionCount(3.0, 0),
                  CollisionCount(4.0, 1)]
    metrics = compute_metrics(record(positions=positions, collisions=collisions))
    assert metrics["path_length_m"] == pytest.approx(2.5)
    assert metrics["collisions"] == 3


def test_timed_out_trial():
    metrics = compute_metrics(record(events=[Event(0.0, "trial_start"),
                                             Event(10.0, "trial_end", "timed_out")]))
    assert (metrics["outcome"], metrics["complete"], metrics["timed_out"]) == \
        ("timed_out", True, True)


def test_start_falls_back_to_the_info_and_unknown_end_is_interrupted():
    metrics = compute_metrics(record(info_time=2.0, events=[Event(12.0, "trial_end", "?")]))
    assert (metrics["outcome"], metrics["completion_time_s"]) == ("interrupted", 10.0)
    metrics = compute_metrics(record(events=[], end_time=20.0))
    assert (metrics["outcome"], metrics["complete"], metrics["completion_time_s"]) == \
        ("interrupted", False, 25.0)
    assert metrics["secondary_accuracy"] is None
    assert metrics["controller_tick_rate_hz"] == 0.0


# ------------------------------------------------------------------ bad bags

def test_missing_empty_and_garbage_files(tmp_path):
    msgs_or_skip()
    with pytest.raises(TrialBagError, match="absent.bag: no such file"):
        read_trial_bag(str(tmp_path / "absent.bag"))
    (tmp_path / "live.bag.active").write_bytes(b"#ROSBAG V2.0\n")
    with pytest.raises(TrialBagError, match=r"live.bag.active exists.*rosbag reindex "
                                            r".*live.bag.active`, rename it"):
        read_trial_bag(str(tmp_path / "live.bag"))
    (tmp_path / "empty.bag").write_bytes(b"")
    with pytest.raises(TrialBagError, match="empty.bag: the file is empty"):
        read_trial_bag(str(tmp_path / "empty.bag"))
    (tmp_path / "notes.bag").write_text("hello, this is not a bag\n" * 20)
    with pytest.raises(TrialBagError, match="notes.bag: not a rosbag"):
        read_trial_bag(str(tmp_path / "notes.bag"))
    (tmp_path / "noise.bag").write_bytes(b"#ROSBAG V2.0\n" + b"\x00garbage" * 10)
    with pytest.raises(TrialBagError, match="noise.bag: .*not a valid bag"):
        read_trial_bag(str(tmp_path / "noise.bag"))


def test_unindexed_and_truncated_bags_suggest_reindex(tmp_path):
    msgs = msgs_or_skip()
    import rosbag
    import rospy
    full = str(tmp_path / "full.bag")
    write_trial_bag(full, cut=30.0)
    data = open(full, "rb").read()
    truncated = tmp_path / "truncated.bag"
    truncated.write_bytes(data[:len(data) // 2])
    with pytest.raises(TrialBagError) as error:
        read_trial_bag(str(truncated))
    assert "truncated.bag: the bag is truncated" in str(error.value)
    assert "rosbag reindex %s" % truncated in str(error.value)

    # A recorder killed mid-trial leaves a bag whose header has no index yet.
    killed = str(tmp_path / "killed.bag")
    bag = rosbag.Bag(killed, "w", chunk_threshold=1)  # each message its own chunk on disk
    bag.write("/trial/info", msgs.TrialInfo(participant="P", waypoints=[]),
              rospy.Time.from_sec(T0))
    bag.write("/trial/events", msgs.TrialEvent(name="trial_start"), rospy.Time.from_sec(T0))
    bag.write("/trial/events", msgs.TrialEvent(name="laser_noise_start"),
              rospy.Time.from_sec(T0 + 7))
    bag._file.flush()  # pylint: disable=protected-access
    snapshot = open(killed, "rb").read()
    bag.close()
    with open(killed, "wb") as stream:
        stream.write(snapshot)
    with pytest.raises(TrialBagError, match=r"killed.bag: the bag is unindexed.*"
                                            r"run `rosbag reindex .*killed.bag`"):
        read_trial_bag(killed)
    # What the message says to do works, and the trial reads as interrupted.
    with rosbag.Bag(killed, "a", allow_unindexed=True) as bag:
        for _ in bag.reindex():
            pass
    metrics = compute_metrics(read_trial_bag(killed))
    assert (metrics["outcome"], metrics["complete"]) == ("interrupted", False)
    assert metrics["completion_time_s"] == pytest.approx(7.0)


def test_damaged_chunk(trial_bag, tmp_path):
    import rosbag
    # Inside one chunk's lz4 data, past its record header: where the chunks lie depends on
    # the messages' definitions, which a bag carries, so a fixed offset could hit the index.
    with rosbag.Bag(trial_bag) as bag:
        chunk = bag._chunks[len(bag._chunks) // 2]
        end = bag._chunks[len(bag._chunks) // 2 + 1].pos if len(bag._chunks) > 1 \
            else bag._index_data_pos
    data = bytearray(open(trial_bag, "rb").read())
    start = chunk.pos + 256
    assert end - start > 600, "the chunk is too small to damage inside"
    for k in range(start, start + 500):
        data[k] ^= 0x5A
    damaged = tmp_path / "damaged.bag"
    damaged.write_bytes(bytes(data))
    with pytest.raises(TrialBagError, match="damaged.bag: the bag is damaged .*rosbag reindex"):
        read_trial_bag(str(damaged))


def test_bag_without_trial_info_or_of_wrong_types(tmp_path):
    msgs = msgs_or_skip()
    import rosbag
    import rospy
    from std_msgs.msg import String
    path = str(tmp_path / "controller_only.bag")
    with rosbag.Bag(path, "w") as bag:
        bag.write("/loa_state", msgs.LoaState(level=1), rospy.Time.from_sec(T0))
    with pytest.raises(TrialBagError, match=r"controller_only.bag: the bag has no trial/info "
                                            r"topic .* \(it has: /loa_state\)"):
        read_trial_bag(path)
    path = str(tmp_path / "strings.bag")
    with rosbag.Bag(path, "w") as bag:
        bag.write("/trial/info", msgs.TrialInfo(), rospy.Time.from_sec(T0))
        bag.write("/loa_state", String("teleop"), rospy.Time.from_sec(T0))
    with pytest.raises(TrialBagError, match="topic /loa_state is std_msgs/String, expected "
                                            "caa_mi_msgs/LoaState"):
        read_trial_bag(path)


# ------------------------------------------------------------------ CLI and timeline

def run_cli(capsys, *argv):
    status = metrics_cli.main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_cli_prints_and_writes_json_and_the_timeline(trial_bag, tmp_path, capsys):
    bag = trial_bag
    out_json, png = tmp_path / "metrics.json", tmp_path / "timeline.png"
    status, out, err = run_cli(capsys, bag, "--out", str(out_json), "--timeline", str(png))
    assert status == 0 and err == ""
    printed = json.loads(out)
    assert printed == json.loads(out_json.read_text())
    assert_metrics(printed, EXPECTED)

    import matplotlib.image
    image = matplotlib.image.imread(str(png))
    assert image.shape[0] >= 600 and image.shape[1] >= 1000
    colours = {tuple(p) for p in (image[::4, ::4, :3] * 255).astype(int).reshape(-1, 3)}
    assert len(colours) > 50  # curves, shaded windows, the state strip: not a blank figure


def test_cli_errors_are_one_line_and_exit_2(tmp_path, capsys):
    msgs_or_skip()
    (tmp_path / "bad.bag").write_bytes(b"not a bag")
    status, out, err = run_cli(capsys, str(tmp_path / "bad.bag"))
    assert status == 2 and out == ""
    assert err.startswith("trial_metrics: error: ") and err.count("\n") == 1
    bag = str(tmp_path / "trial.bag")
    write_trial_bag(bag, cut=20.0)
    status, _, err = run_cli(capsys, bag, "--out", str(tmp_path / "no" / "dir.json"))
    assert status == 2 and "cannot write" in err and err.count("\n") == 1


def test_timeline_of_an_empty_trial_still_plots(tmp_path):
    pytest.importorskip("matplotlib")
    from caa_mi_experiment.timeline import plot_timeline
    png = tmp_path / "empty.png"
    plot_timeline(record(), str(png))
    assert png.stat().st_size > 1000

