"""The experimenter console in a real terminal (tmux) on sim_human_trial.launch, as an
experimenter uses it: the console shows the trial waiting and the planned schedule; the
key s starts the trial and n triggers the laser noise, and the screen and the topics
(trial/events, laser_noise/active) show both happened."""
import os
import shutil
import subprocess

import pytest
from processes import Process, own_master, wait_until

from caa_mi.own_master import free_port
from caa_mi_experiment.stimuli_cli import main as make_stimuli
from caa_mi_sim.run_trial import launch_file


def test_console_starts_the_trial_and_triggers_the_noise(tmp_path):
    if shutil.which("tmux") is None or shutil.which("roslaunch") is None:
        pytest.skip("tmux or ROS is not installed: run scripts/setup.sh")
    stimuli = str(tmp_path / "stimuli")
    make_stimuli(["--n", "8", "--out", stimuli])
    trial = [launch_file("sim_human_trial.launch"), "webcam:=false", "joystick:=false",
             "rviz:=false", "camera:=false", "record:=false", "stimuli:=" + stimuli,
             "tlx_file:=%s" % (tmp_path / "tlx.csv"), "port:=%d" % free_port()]
    socket = "caa_console_%d" % os.getpid()
    with own_master(str(tmp_path), trial) as (env, started):
        def tmux(*args):
            return subprocess.run(["tmux", "-L", socket] + list(args), env=env, text=True,
                                  capture_output=True, timeout=30)

        def screen():
            return tmux("capture-pane", "-p", "-t", "console").stdout

        def wait(predicate, timeout, what):
            wait_until(predicate, timeout, what, screen)

        launch = started[0]
        try:
            launch.wait_for(lambda: "waiting for trial/start" in launch.text(), 120,
                            "the trial was not ready")
            events = Process(["rostopic", "echo", "-p", "/trial/events"], env)
            noise = Process(["rostopic", "echo", "-p", "/laser_noise/active"], env)
            started += [events, noise]
            result = tmux("new-session", "-d", "-s", "console", "-x", "130", "-y", "40",
                          "rosrun caa_mi_experiment experimenter_console")
            assert result.returncode == 0, result.stderr
            wait(lambda: "waiting to start" in screen(), 60, "the console's first screen")
            wait(lambda: "director yes  laser noise yes  secondary task yes" in screen(), 30,
                 "the console connected to the trial's nodes")

            tmux("send-keys", "-t", "console", "s")
            events.wait_for(lambda: "trial_start" in events.text(), 60, "no trial_start")
            wait(lambda: "elapsed" in screen() and "trial_start" in screen(), 30,
                 "the running trial on the console")
            wait(lambda: "Schedule:     next at" in screen(), 30,
                 "the trial's schedule (from trial/info) on the console")

            tmux("send-keys", "-t", "console", "n")
            noise.wait_for(lambda: any(line.endswith(",1") for line in noise.lines), 30,
                           "the laser noise did not start")
            wait(lambda: "n: trigger the laser noise" in screen(), 10, "the key in the log")
            (tmp_path / "console.txt").write_text(screen())  # what the experimenter saw
            keys = [line for line in events.lines if "experimenter_key" in line]
            assert len(keys) == 2 and "s: start the trial" in keys[0], keys
            tmux("send-keys", "-t", "console", "q")
            wait(lambda: tmux("has-session", "-t", "console").returncode != 0, 20,
                 "the console did not quit on q")
        finally:
            tmux("kill-server")
