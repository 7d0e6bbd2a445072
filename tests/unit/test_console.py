"""The experimenter console's model: keys, schedule prompts, the screen."""
import pytest

from caa_mi_experiment.console import ConsoleModel, read_plan

PLAN = "noise_period: 15.0\nnoise_start: 70.0\nseed: 3\nsecondary_duration: 60.0\n" \
       "secondary_start: 62.5\n"


def connected(model):
    model.listening = dict.fromkeys(model.listening, True)
    return model


def test_a_key_is_refused_while_nothing_listens_to_it():
    model = ConsoleModel()
    actions, what = model.key("s")
    assert actions == [] and "nothing listens yet" in what
    assert "director NO" in "\n".join(model.lines(0.0))


def test_keys_give_actions_and_stop_needs_a_confirmation():
    model = connected(ConsoleModel())
    assert model.key("s") == (["start_trial"], "start the trial")
    assert model.key("n")[0] == ["trigger_noise"]
    assert model.key("x") == ([], "stop the trial? press y to confirm")
    assert model.key("y") == ([], "nothing to stop: the trial has not started")
    model.trial_start = 2.3
    model.key("x")
    # Any other key cancels the stop, and still does what it does.
    assert model.key("n") == (["trigger_noise"], "stop cancelled; trigger the laser noise")
    model.key("x")
    assert model.key("y")[0] == ["stop_trial"]
    assert model.key("?")[0] == []
    assert model.key("q")[0] == ["quit"]


def test_every_noise_window_is_planned_and_an_area_window_by_its_region():
    from caa_mi_experiment.trial import ScheduleParameters, draw_schedule
    nested = draw_schedule(4, ScheduleParameters(noise_windows=3))
    planned = read_plan(nested.to_yaml())[0]
    assert [e.key for e in planned].count("n") == 3
    assert [e.at for e in planned] == sorted(e.at for e in planned)
    assert "window 3 of 3" in [e.what for e in planned if e.key == "n"][-1]
    route = [("A", 0.0, 0.0), ("B", 20.0, 0.0), ("C", 20.0, 20.0)]
    area = draw_schedule(4, ScheduleParameters(noise_windows=2, overlap="area"), route)
    model = connected(ConsoleModel(read_plan(area.to_yaml())[0]))
    model.trial_start = 0.0
    model.key("t")
    model.key("e")
    # The timed events done, the regions wait for the robot.
    x, y, end_x, end_y = area.noise_areas[0]
    assert model.next_prompt(500.0) == (
        ">>> trigger the laser noise (15 s, window 1 of 2) when the robot passes (%.1f, %.1f) "
        "on the way to (%.1f, %.1f): press n" % (x, y, end_x, end_y))
    model.key("n")
    assert "window 2 of 2" in model.next_prompt(500.0)


def test_the_schedule_is_prompted_before_each_event_and_marked_when_fired():
    model = connected(ConsoleModel(read_plan(PLAN)[0]))
    assert model.next_prompt(0.0).startswith("planned at 62 s: start the secondary task")
    model.trial_start = 100.0
    assert "in 62 s" in model.next_prompt(100.5)
    assert model.next_prompt(155.0).startswith(">>> in 8 s: start the secondary task")
    assert model.next_prompt(165.0).startswith(">>> NOW (2 s late)")
    assert model.secondary_task_duration() == 60.0
    model.key("t")
    assert "trigger the laser noise" in model.next_prompt(165.0)
    model.key("n")
    assert "end the secondary task" in model.next_prompt(170.0)


def test_a_nested_window_and_the_tasks_end_move_with_the_tasks_actual_start():
    model = connected(ConsoleModel(read_plan(PLAN)[0]))   # task planned at 62.5 s, noise 70
    model.trial_start = 100.0
    model.key("t", 100.0 + 80.0)   # the experimenter starts the task 17.5 s late
    assert model.next_prompt(180.0) == (">>> in 8 s: trigger the laser noise (15 s, window 1 "
                                        "of 1): press n")   # 7.5 s after the task, as planned
    model.key("n", 187.5)
    assert model.next_prompt(200.0).startswith("next at 140 s (in 40 s): end the secondary")


def test_a_partial_window_leading_the_task_brings_the_task_after_it_by_its_lead():
    plan = ("noise_period: 15.0\nnoise_starts: [55.0, 110.0]\nseed: 3\noverlap: partial\n"
            "secondary_duration: 60.0\nsecondary_start: 62.5\n")
    model = connected(ConsoleModel(read_plan(plan)[0]))
    model.trial_start = 0.0
    assert model.next_prompt(50.0).startswith(">>> in 5 s: trigger the laser noise")
    model.key("n", 65.0)   # the leading window, 10 s late
    assert model.next_prompt(65.0).startswith(">>> in 8 s: start the secondary task")
    model.key("t", 72.5)
    assert model.next_prompt(72.5).startswith("next at 120 s (in 48 s): trigger the laser")
    # An independent window keeps its time whatever the task does.
    plan = plan.replace("partial", "independent")
    model = connected(ConsoleModel(read_plan(plan)[0]))
    model.trial_start = 0.0
    model.key("n", 55.0)
    model.key("t", 90.0)
    assert model.next_prompt(90.0).startswith("next at 110 s (in 20 s): trigger the laser")


def test_the_screen_names_the_protocol():
    schedule, protocol = read_plan(PLAN)
    assert protocol == ("secondary task at 62 s for 60 s (rotations up to 180 deg), noise at "
                        "70 s for 15 s each (nested)")
    assert "Protocol:     " + protocol in ConsoleModel(schedule, protocol=protocol).lines(0.0)
    assert not any(line.startswith("Protocol:") for line in ConsoleModel(schedule).lines(0.0))


@pytest.mark.parametrize("text, message", [
    ("[1, 2]", "mapping"), ("secondary_start: 10\n", "secondary_duration"),
    (PLAN.replace("70.0", "-1"), "noise_start"), ("a: [", "not YAML")])
def test_a_bad_schedule_is_refused_with_the_reason(text, message):
    with pytest.raises(ValueError, match=message):
        read_plan(text)[0]


def test_the_screen_shows_what_the_experimenter_needs():
    model = ConsoleModel(read_plan(PLAN)[0])
    model.trial_start, model.level, model.initiator = 10.0, 2, 2
    model.availability, model.waypoints, model.next_waypoint = (2, 48.0), (2, 6), "C"
    model.secondary.update(active=True, answers=4, correct=3, missed=1)
    model.note("n: trigger the laser noise")
    text = "\n".join(model.lines(85.0))
    for shown in ("1:15.0 elapsed", "autonomy (last switch: ai)", "unavailable, yaw 48 deg",
                  "2 of 6 visited, next C", "running, 4 answered (3 correct), 1 missed",
                  "n: trigger the laser noise", ">>> NOW"):
        assert shown in text


@pytest.mark.parametrize("redirected", ["output", "input"])
def test_the_console_without_a_terminal_says_so_in_one_line(tmp_path, redirected):
    # As `experimenter_console > out.txt`, `| cat` or `< /dev/null`: curses needs both ends.
    pytest.importorskip("rospy")
    import os
    import pty
    import subprocess
    import sys

    from caa_mi.own_master import free_port, master_uri
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    # A master nobody runs: the check comes before any ROS.
    env = dict(os.environ, ROS_MASTER_URI=master_uri(free_port()), PYTHONPATH=os.pathsep.join(
        [os.path.join(root, "src", "caa_mi", "src"), os.environ.get("PYTHONPATH", "")]))
    master, slave = pty.openpty()
    out = open(str(tmp_path / "out.txt"), "w")
    terminal = os.fdopen(slave, "w")
    try:
        proc = subprocess.run(
            [sys.executable, "-c",
             "import sys; from caa_mi_experiment.ros.console_node import main; "
             "sys.exit(main())"], env=env, timeout=30, stderr=subprocess.PIPE, text=True,
            stdin=terminal if redirected == "output" else subprocess.DEVNULL,
            stdout=out if redirected == "output" else terminal)
    finally:
        out.close()
        terminal.close()
        os.close(master)
    assert proc.returncode == 2
    assert proc.stderr.strip() == (
        "experimenter_console: error: needs a terminal: its %s is not one (run it in a "
        "terminal, or in tmux, without redirecting it)" % redirected)
    assert (tmp_path / "out.txt").read_text() == ""
