"""A session's nodes are required: a controller that ends on a bad configuration (here a
mistyped rule base) ends the whole launch with the reason, instead of leaving mixer and
teleop running a session without the AI."""
import shutil
import subprocess
import time

import pytest

from caa_mi.own_master import Grace, OwnMaster, processes_of_master
from caa_mi_sim.run_trial import launch_file


def test_a_fatal_controller_ends_its_launch(tmp_path):
    if shutil.which("roslaunch") is None:
        pytest.skip("roslaunch is not installed: run scripts/setup.sh")
    with OwnMaster(str(tmp_path)) as master:
        launch = master.launch([launch_file("controller.launch"), "rule_base:=no_such_rules",
                                "joystick:=false"], screen=True, grace=Grace(30.0),
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        try:
            output, _ = launch.communicate(timeout=90)
        except subprocess.TimeoutExpired:
            master.close()  # every node too: they hold the output open
            output, _ = launch.communicate(timeout=30)
            pytest.fail("the launch went on without its controller:\n" + output[-3000:])
        time.sleep(0.5)
        leftovers = processes_of_master(master.uri)
    assert "unknown rule base 'no_such_rules'" in output
    assert "REQUIRED process [mi_controller" in output
    assert leftovers == [], "mixer or teleop outlived the launch"
