"""The lockstep trial's pieces (caa_mi_sim.lockstep), without a master: the bus's delay,
copies and latching, timers on the clock's ticks, names, tf, the action server, and
trial.launch read as the ROS engine launches it, and the baseline session on its clock."""
import json
import math
from types import SimpleNamespace

import genpy
import pytest
from actionlib_msgs.msg import GoalID, GoalStatus, GoalStatusArray
from geometry_msgs.msg import Twist
from move_base_msgs.msg import MoveBaseActionGoal, MoveBaseActionResult
from sensor_msgs.msg import LaserScan
from tf2_msgs.msg import TFMessage

from caa_mi.mixer import MixerParameters
from caa_mi_sim.lockstep.action_server import ACCEPTED, REPLACED, SimpleActionServer
from caa_mi_sim.lockstep.bus import BagTime, Bus, Names, Timer
from caa_mi_sim.lockstep.launch import BASELINE_NODES, TRIAL_NODES, Node, TrialLaunch
from caa_mi_sim.lockstep.transforms import TransformListener
from caa_mi_sim.ros.convert import transform_message
from caa_mi_sim import run_trial
from caa_mi_sim.run_trial import launch_arguments, launch_file, parse_args


def twist(x):
    msg = Twist()
    msg.linear.x = x
    return msg


def test_a_message_reaches_its_subscribers_at_the_next_delivery_in_order():
    bus, got = Bus(), []
    bus.subscribe("/a", Twist, lambda m: got.append(("a", m.linear.x)))
    bus.subscribe("/b", Twist, lambda m: got.append(("b", m.linear.x)))
    bus.publish("/b", twist(1.0), "n")
    bus.publish("/a", twist(2.0), "n")
    assert got == []
    bus.deliver()
    assert got == [("b", 1.0), ("a", 2.0)]
    bus.deliver()
    assert len(got) == 2


def test_what_a_callback_publishes_arrives_one_delivery_later():
    bus, got = Bus(), []
    bus.subscribe("/in", Twist, lambda m: bus.publish("/out", m, "relay"))
    bus.subscribe("/out", Twist, lambda m: got.append(m.linear.x))
    bus.publish("/in", twist(3.0), "n")
    bus.deliver()
    assert got == []
    bus.deliver()
    assert got == [3.0]


def test_each_subscriber_gets_its_own_copy_as_it_travelled():
    bus, seen = Bus(), []

    def change(msg):
        msg.ranges = [0.0]
        seen.append(msg)
    bus.subscribe("/scan", LaserScan, change)
    bus.subscribe("/scan", LaserScan, seen.append)
    bus.publish("/scan", LaserScan(ranges=[0.1]), "bridge")
    bus.deliver()
    assert list(seen[1].ranges) == [pytest.approx(0.1)] and seen[1].ranges[0] != 0.1  # float32


def test_a_latched_message_reaches_a_later_subscriber_once():
    bus, got = Bus(), []
    bus.publish("/map", twist(1.0), "map_server", latch=True)
    bus.subscribe("/map", Twist, lambda m: got.append(m.linear.x))
    bus.deliver()
    bus.deliver()
    assert got == [1.0]


def test_a_timer_fires_on_the_first_tick_at_or_after_each_period():
    fired = []
    timer = Timer("/n", 5.0, lambda: fired.append(now), tolerance=0.005)
    for now in [0.05 * k for k in range(1, 21)]:
        timer.fire(now)
    assert fired == pytest.approx([0.2, 0.4, 0.6, 0.8, 1.0])
    sparse = Timer("/n", 20.0, lambda: fired.append(now), tolerance=0.005)
    fired.clear()
    for now in (0.1, 0.2):
        sparse.fire(now)
    assert fired == [0.1, 0.2]
    with pytest.raises(ValueError, match="/n: rate 0 Hz"):
        Timer("/n", 0, lambda: None, 0.0)


def test_bag_times_order_and_equal_as_genpy_times_do():
    times = [0.0, 0.01, 0.02, 1.0, 1.005, 12.34]
    ours, genpys = [BagTime.from_sec(t) for t in times], [genpy.Time.from_sec(t) for t in times]
    assert all(isinstance(t, BagTime) for t in ours)
    assert [(t.secs, t.nsecs) for t in ours] == [(t.secs, t.nsecs) for t in genpys]
    for i, (a, ga) in enumerate(zip(ours, genpys)):
        for b, gb in zip(ours, genpys):
            assert (a < b, a <= b, a > b, a >= b, a == b, a != b) == \
                (ga < gb, ga <= gb, ga > gb, ga >= gb, ga == gb, ga != gb)
            assert (a < gb, a == gb) == (ga < gb, ga == gb)  # against a plain genpy time
        assert hash(a) == hash(ga) and a != times[i]


def test_names_resolve_private_names_and_remappings():
    names = Names("move_base", [("scan", "scan_with_noise"), ("cmd_vel", "cmd_vel_nav")])
    assert names("scan") == "/scan_with_noise"
    assert names("cmd_vel") == "/cmd_vel_nav"
    assert names("~goal") == "/move_base/goal"
    assert names("/tf") == "/tf" and names("odom") == "/odom"


def test_tf_chains_the_latest_transforms_in_the_plane():
    bus = Bus()
    tf = TransformListener(bus, Names("n"))
    stamp = genpy.Time(1)
    bus.publish("/tf_static", TFMessage([transform_message("base_link", "laser", 0.35, 0.0,
                                                           0.0, stamp, z=0.4)]), "b", True)
    bus.publish("/tf", TFMessage([transform_message("map", "odom", 1.0, 0.0, math.pi / 2,
                                                    stamp),
                                  transform_message("odom", "base_link", 2.0, 0.0, 0.0,
                                                    stamp)]), "b")
    bus.deliver()
    x, y, yaw = tf.lookup("map", "laser")
    assert (x, y, yaw) == pytest.approx((1.0, 2.35, math.pi / 2))
    with pytest.raises(LookupError, match="no transform from camera_link to map"):
        tf.lookup("map", "camera_link")


def server():
    bus, calls, statuses, results = Bus(), [], [], []
    srv = SimpleActionServer(bus, "move_base", lambda: calls.append("goal"),
                             lambda: calls.append("preempt"))
    bus.subscribe("/move_base/status", GoalStatusArray,
                  lambda m: statuses.append([(s.status, s.text) for s in m.status_list]))
    bus.subscribe("/move_base/result", MoveBaseActionResult,
                  lambda m: results.append((m.status.status, m.status.text)))
    return bus, srv, calls, statuses, results


def test_a_goal_is_accepted_then_succeeds_and_leaves_the_list_after_5_s():
    bus, srv, calls, statuses, results = server()
    bus.now = 1.0
    bus.publish("/move_base/goal", MoveBaseActionGoal(), "move_base")
    bus.deliver()
    assert calls == ["goal"] and not srv.is_active()
    srv.accept_new_goal()
    assert srv.is_active() and srv.current.status.goal_id.id == "/move_base-1-1.0"
    srv.set_succeeded("goal reached")
    bus.deliver()
    assert results == [(GoalStatus.SUCCEEDED, "goal reached")]
    assert statuses[-1] == [(GoalStatus.SUCCEEDED, "goal reached")]
    assert (GoalStatus.ACTIVE, ACCEPTED) in [s for status in statuses for s in status]
    bus.now = 6.0
    srv.publish_status()
    bus.now = 6.1
    srv.publish_status()
    bus.deliver()
    assert statuses[-2] == [(GoalStatus.SUCCEEDED, "goal reached")] and statuses[-1] == []


def test_a_new_goal_preempts_the_active_one_and_cancel_everything_preempts():
    bus, srv, calls, statuses, results = server()
    bus.publish("/move_base/goal", MoveBaseActionGoal(), "move_base")
    bus.deliver()
    srv.accept_new_goal()
    bus.publish("/move_base/goal", MoveBaseActionGoal(), "move_base")
    bus.deliver()
    assert calls == ["goal", "preempt", "goal"]
    srv.accept_new_goal()
    bus.deliver()
    assert results == [(GoalStatus.PREEMPTED, REPLACED)]
    bus.publish("/move_base/cancel", GoalID(), "mixer")
    bus.deliver()
    assert calls[-1] == "preempt" and srv.current.status.status == GoalStatus.PREEMPTING
    srv.set_preempted("cancelled")
    bus.deliver()
    assert results[-1] == (GoalStatus.PREEMPTED, "cancelled") and not srv.is_active()


def test_a_pending_goal_replaced_before_it_is_accepted_is_recalled():
    bus, srv, _calls, _statuses, results = server()
    bus.publish("/move_base/goal", MoveBaseActionGoal(), "move_base")
    bus.publish("/move_base/goal", MoveBaseActionGoal(), "move_base")
    bus.deliver()
    bus.deliver()
    assert results == [(GoalStatus.RECALLED, REPLACED)]
    srv.accept_new_goal()
    assert srv.current.status.goal_id.id.startswith("/move_base-2-")


@pytest.fixture(scope="module")
def launch(tmp_path_factory):
    pytest.importorskip("roslaunch")
    out = str(tmp_path_factory.mktemp("trial"))
    args = parse_args(["--engine", "lockstep", "--seed", "7", "--controller", "mi",
                       "--waypoints", "2", "--out", out])
    return TrialLaunch(launch_file("trial.launch"), launch_arguments(args, out))


def test_trial_launch_gives_each_node_the_launchs_parameters_and_remappings(launch):
    assert set(launch.nodes) == set(TRIAL_NODES)
    expert = launch.params("expert_move_base")
    # navigation.launch's overrides of move_base.yaml for the expert
    assert (expert["follow"], expert["subscribe_simple_goal"], expert["oscillation_timeout"],
            expert["window_from_command"]) == ("move_base", False, 0.0, True)
    assert launch.params("move_base")["oscillation_timeout"] == 10.0
    assert dict(launch.remaps("move_base")) == {"scan": "scan_with_noise",
                                                "cmd_vel": "cmd_vel_nav"}
    assert launch.params("mi_controller")["rule_base"] == "mi"
    assert (launch.params("laser_noise")["seed"], launch.params("trial_director")["seed"],
            launch.params("simulated_operator")["seed"]) == (7, 7, 7)
    assert launch.params("trial_director")["waypoint_count"] == 2
    assert launch.params("sim_bridge")["clock_rate"] == 20.0  # trial_sim.yaml over sim.yaml
    assert launch.option("trial_recorder", "--camera") == "false"


@pytest.mark.parametrize("baseline", [False, True])
def test_the_protocol_variants_reach_the_director_and_the_secondary_task(tmp_path, baseline):
    pytest.importorskip("roslaunch")
    argv = ["--engine", "lockstep", "--noise-windows", "2", "--overlap", "independent",
            "--max-rotation", "90", "--secondary-duration", "45", "--out", str(tmp_path)]
    args = parse_args(argv + (["--baseline"] if baseline else []))
    session = TrialLaunch(launch_file("sim_baseline.launch" if baseline else "trial.launch"),
                          launch_arguments(args, str(tmp_path)),
                          BASELINE_NODES if baseline else TRIAL_NODES)
    director = session.params("trial_director")
    secondary = session.params("secondary_task")
    assert (director["max_rotation"], secondary["max_rotation"]) == (90.0, 90.0)
    assert (director["secondary_duration"], secondary["duration"]) == (45.0, 45.0)
    if baseline:  # no robot, no laser noise: the director's schedule keeps its defaults
        assert "noise_windows" not in director or director["noise_windows"] == 1
    else:
        assert (director["noise_windows"], director["overlap"]) == (2, "independent")


def test_the_expert_takes_no_scan_and_the_robots_navigation_takes_the_noisy_one(launch):
    """navigation.launch gives the expert the ground-truth map alone (obstacle_layer false):
    built from the trial's launch, it subscribes to no scan; the robot's move_base does."""
    from caa_mi_sim.lockstep.robot import MoveBaseNode
    assert launch.params("expert_move_base")["obstacle_layer"] is False
    # Its costs never change: no way round to hold, and its replans stay tracebacks.
    assert launch.params("expert_move_base")["plan_hysteresis"] == 0.0
    assert launch.params("move_base")["plan_hysteresis"] == 0.3
    for name, scans in (("expert_move_base", set()), ("move_base", {"/scan_with_noise"})):
        bus = Bus()
        MoveBaseNode(name, launch, bus, lambda level, text: None)
        assert {topic for topic in bus._subscribers if "scan" in topic} == scans


def test_a_node_names_itself_and_the_parameter_it_refuses():
    launch = SimpleNamespace(params=lambda node: {"rate": -1.0}, remaps=lambda node: [])
    node = Node("mixer", launch, Bus(), lambda level, text: None)
    with pytest.raises(ValueError, match=r"^/mixer: parameter ~rate = -1.0 is out of range"):
        node.parameters(MixerParameters)


def test_the_baseline_session_runs_on_its_clock_alone_and_the_same_seed_repeats_it(tmp_path):
    pytest.importorskip("roslaunch")
    rosbag = pytest.importorskip("rosbag")
    args = ["--engine", "lockstep", "--baseline", "--participant", "3", "--seed", "4",
            "--secondary-duration", "20", "--quiet"]
    runs = []
    for name in ("a", "b"):
        out = tmp_path / name
        assert run_trial.main(args + ["--out", str(out)]) == 0
        metrics = json.loads((out / "metrics.json").read_text())
        metrics.pop("run")
        with rosbag.Bag(str(out / "trial.bag")) as bag:
            topics = set(bag.get_type_and_topic_info().topics)
            runs.append((metrics, [(t, raw[1]) for t, raw, _ in bag.read_messages(raw=True)]))
    (metrics, messages), again = runs
    assert again == (metrics, messages)
    assert metrics["controller"] == "baseline" and metrics["outcome"] == "completed"
    assert 19.0 < metrics["completion_time_s"] < 21.0 and metrics["secondary_answers"] > 0
    assert {"/clock", "secondary_task/question", "secondary_task/events",
            "trial/events"} <= topics
    assert not topics & {"scan", "odom", "cmd_vel"}  # no robot
    log = (tmp_path / "a" / "lockstep.log").read_text()
    assert "/sim_clock: 30 Hz" in log and "/sim_bridge" not in log


def test_a_node_refusing_its_configuration_ends_the_run_with_2_naming_it(tmp_path, capsys):
    pytest.importorskip("roslaunch")
    missing = str(tmp_path / "absent.fll")
    assert run_trial.main(["--engine", "lockstep", "--controller", missing, "--quiet",
                           "--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err
    assert error.startswith("run_trial: error: /mi_controller: ") and missing in error
    assert "[FATAL]" in (tmp_path / "out" / "lockstep.log").read_text()
