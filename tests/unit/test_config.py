"""config/*.yaml documents the defaults the code uses: they must not drift apart."""
import dataclasses
import os

import pytest
import yaml
from yaml_defaults import check_documented

from caa_mi.availability import AvailabilityParameters
from caa_mi.camera import CameraParameters
from caa_mi.controller import ControllerParameters
from caa_mi.fuzzy import config_dir
from caa_mi.joystick import JoystickParameters
from caa_mi.mixer import MixerParameters
from caa_mi.signals import SamplerTimeouts
from caa_mi.teleop import TeleopParameters

NODE_EXTRAS = {"controller.yaml": {"rule_base": "caa_mi", "fallback_rule_base": "mi",
                                   "attention_calibration": ""},
               "mixer.yaml": {"cancel_topics": ["move_base/cancel"]},
               "availability.yaml": {"attention_calibration": ""}}


@pytest.mark.parametrize("name,classes", [
    ("controller.yaml", (ControllerParameters, SamplerTimeouts)),
    ("mixer.yaml", (MixerParameters,)),
    ("teleop.yaml", (TeleopParameters,)),
    ("joystick.yaml", (JoystickParameters,)),
    ("availability.yaml", (AvailabilityParameters,)),
    ("camera.yaml", (CameraParameters,)),
])
def test_yaml_equals_code_defaults(name, classes):
    with open(os.path.join(config_dir(), name)) as stream:
        documented = yaml.safe_load(stream)
    defaults = dict(NODE_EXTRAS.get(name, {}))
    for cls in classes:
        defaults.update({f.name: f.default for f in dataclasses.fields(cls)})
        cls().validate()
    check_documented(documented, defaults)


def _sim_file(folder, name):
    """The path of a file of caa_mi_sim's package (config/, launch/)."""
    from caa_mi_sim.world import default_world_path
    return os.path.join(os.path.dirname(os.path.dirname(default_world_path())), folder, name)


def _sim_config(name):
    with open(_sim_file("config", name)) as stream:
        return yaml.safe_load(stream)


def test_move_base_yaml_equals_code_defaults():
    from caa_mi_sim.navigation.costmap import CostmapParameters
    from caa_mi_sim.navigation.local_planner import LocalPlannerParameters
    from caa_mi_sim.navigation.navigator import NavigatorParameters
    defaults = {"global_frame": "map", "robot_base_frame": "base_link",
                "subscribe_simple_goal": True, "follow": "", "window_from_command": False}
    for cls in (NavigatorParameters, LocalPlannerParameters, CostmapParameters):
        defaults.update({f.name: f.default for f in dataclasses.fields(cls)})
    check_documented(_sim_config("move_base.yaml"), defaults)


#: The lab's husky_navigation/config/planner.yaml (uob-erl/husky): DWAPlannerROS's values
#: and move_base's controller_frequency, under this project's names.
LAB_PLANNER = {"acc_lim_x": 2.5, "acc_lim_theta": 3.2, "max_vel_x": 0.5, "min_vel_x": 0.0,
               "min_trans_vel": 0.1, "max_rot_vel": 0.9, "min_rot_vel": 0.2, "sim_time": 2.0,
               "sim_granularity": 0.025, "vx_samples": 6, "vth_samples": 20,
               "xy_goal_tolerance": 0.2, "yaw_goal_tolerance": 0.1, "controller_frequency": 5.0,
               "recovery_behavior_enabled": True}


def test_both_navigations_run_on_the_labs_planner_values():
    """move_base.yaml, which both the robot's navigation and the expert load, holds the lab's
    values, and navigation.launch overrides none of them for the expert."""
    config = _sim_config("move_base.yaml")
    assert {name: config[name] for name in LAB_PLANNER} == LAB_PLANNER
    with open(_sim_file("launch", "navigation.launch")) as stream:
        text = stream.read()
    assert not [name for name in LAB_PLANNER if 'name="%s"' % name in text]


def test_laser_noise_yaml_equals_code_defaults():
    from caa_mi_sim.laser_noise import LaserNoiseParameters
    check_documented(_sim_config("laser_noise.yaml"),
                     {f.name: f.default for f in dataclasses.fields(LaserNoiseParameters)})
    LaserNoiseParameters().validate()


RECONFIGURABLE = [("caa_mi.cfg.MixerConfig", "caa_mi.mixer", "MixerParameters"),
                  ("caa_mi.cfg.AvailabilityConfig", "caa_mi.availability",
                   "AvailabilityParameters"),
                  ("caa_mi.cfg.ControllerConfig", "caa_mi.controller", "ControllerParameters"),
                  ("caa_mi_sim.cfg.LaserNoiseConfig", "caa_mi_sim.laser_noise",
                   "LaserNoiseParameters")]


@pytest.mark.parametrize("config,module,name", RECONFIGURABLE,
                         ids=[r[0].rsplit(".", 1)[1] for r in RECONFIGURABLE])
def test_reconfigure_defaults_equal_code_defaults_and_their_ranges_validate(config, module,
                                                                            name):
    """cfg/*.cfg (generated into <pkg>.cfg by the build) start where the node does, and
    every value in their ranges is one the parameters accept."""
    import importlib
    generated = pytest.importorskip(config, reason="not built: run scripts/setup.sh and "
                                    "source devel/setup.bash")
    cls = getattr(importlib.import_module(module), name)
    defaults = {f.name: f.default for f in dataclasses.fields(cls)}
    assert generated.defaults == {k: defaults[k] for k in generated.defaults}
    for bound in (generated.min, generated.max):
        values = {k: v for k, v in bound.items() if not isinstance(v, bool)}
        if name == "AvailabilityParameters":  # available_max <= unavailable_min is checked
            values["available_max"] = min(values["available_max"], values["unavailable_min"])
        dataclasses.replace(cls(), **values).validate()


def test_sim_yaml_equals_code_defaults():
    pytest.importorskip("caa_mi_msgs.srv", reason="caa_mi_msgs is not built: run "
                        "scripts/setup.sh and source devel/setup.bash")
    from caa_mi_sim.drive import DriveParameters
    from caa_mi_sim.physics import CameraParameters as SimCamera, LaserParameters
    from caa_mi_sim.bridge import BridgeParameters
    defaults = {f.name: f.default for f in dataclasses.fields(BridgeParameters)}
    del defaults["world"]  # the launch file passes it
    defaults.update({f.name: f.default for f in dataclasses.fields(DriveParameters)})
    defaults.update({"laser_" + f.name: f.default for f in dataclasses.fields(LaserParameters)})
    defaults.update({"camera_" + f.name: f.default for f in dataclasses.fields(SimCamera)})
    check_documented(_sim_config("sim.yaml"), defaults)
