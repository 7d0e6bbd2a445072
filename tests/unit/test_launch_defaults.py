"""A launch file's <arg> default that a node's parameter takes is the node's own default: a
value set in two places must not drift (issue 17). Where a launch file sets a parameter
from an argument with a plain default, that default equals the parameter struct's; where it
passes an argument on to a file it includes, the two defaults are equal."""
import dataclasses
import glob
import os
import re
import xml.etree.ElementTree as ElementTree

import pytest
import yaml

from caa_mi.availability import AvailabilityParameters
from caa_mi.camera import CameraParameters
from caa_mi.controller import ControllerParameters
from caa_mi.display import OperatorDisplayParameters
from caa_mi.joystick import JoystickParameters
from caa_mi.mixer import MixerParameters
from caa_mi.signals import SamplerTimeouts
from caa_mi.teleop import TeleopParameters
from caa_mi_experiment.director import DirectorParameters
from caa_mi_experiment.secondary_task import SecondaryTaskParameters
from caa_mi_experiment.trial import ScheduleParameters
from caa_mi_sim.laser_noise import LaserNoiseParameters

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LAUNCH_FILES = sorted(glob.glob(os.path.join(ROOT, "src", "*", "launch", "*.launch")))
#: (package, node type) -> the parameter structs the node reads as private parameters
NODE_PARAMETERS = {
    ("caa_mi", "mi_controller"): (ControllerParameters, SamplerTimeouts),
    ("caa_mi", "mixer"): (MixerParameters,),
    ("caa_mi", "teleop"): (TeleopParameters,),
    ("caa_mi", "joystick"): (JoystickParameters,),
    ("caa_mi", "availability"): (AvailabilityParameters,),
    ("caa_mi", "operator_camera"): (CameraParameters,),
    ("caa_mi", "operator_display"): (OperatorDisplayParameters,),
    ("caa_mi_experiment", "trial_director"): (DirectorParameters, ScheduleParameters),
    ("caa_mi_experiment", "secondary_task"): (SecondaryTaskParameters,),
    ("caa_mi_sim", "laser_noise"): (LaserNoiseParameters,),
}
#: What each launch file chooses for its own kind of session, not a tuned default: the
#: node's own default serves a bare rosrun (the trial director's operator is "simulated"
#: there, a human trial's launch says "human"; a person's baseline has the presenter, the
#: simulated one not; a human trial records by default, names its bag by controller, and has
#: the operator's webcam and display).
SESSION_CHOICES = {"participant", "controller", "operator", "seed", "participant_file", "world",
                   "presenter", "record", "bag", "stimuli", "session", "webcam", "rviz"}
ARG = re.compile(r"^\$\(arg ([A-Za-z0-9_]+)\)$")


def struct_defaults(classes):
    defaults = {}
    for cls in classes:
        defaults.update({f.name: f.default for f in dataclasses.fields(cls)})
    return defaults


def defaulted_parameters(path):
    """(node, parameter, argument, argument's default) for each <param value="$(arg A)"> of
    a known node whose argument has a plain default (no substitution)."""
    root = ElementTree.parse(path).getroot()
    args = {a.get("name"): a.get("default") for a in root.findall("arg")}  # not an include's
    found = []
    for node in root.iter("node"):
        key = (node.get("pkg"), node.get("type"))
        if key not in NODE_PARAMETERS:
            continue
        for param in node.iter("param"):
            match = ARG.match(param.get("value") or "")
            default = args.get(match.group(1)) if match else None
            if default is not None and "$(" not in default:
                found.append((key, param.get("name"), match.group(1), default))
    return found


def test_the_check_finds_parameters_set_from_arguments():
    found = [f for path in LAUNCH_FILES for f in defaulted_parameters(path)]
    assert (("caa_mi_experiment", "trial_director"), "timeout", "timeout", "600") in found
    assert len({f[0] for f in found}) >= 3


@pytest.mark.parametrize("path", LAUNCH_FILES, ids=os.path.basename)
def test_launch_argument_defaults_equal_the_nodes_defaults(path):
    drifted = []
    for key, name, arg, default in defaulted_parameters(path):
        defaults = struct_defaults(NODE_PARAMETERS[key])
        if name not in defaults or name in SESSION_CHOICES:
            continue  # a parameter the struct does not hold (a file, a topic list)
        # roslaunch types a <param value> as YAML does (true, 60, 1.5); a node reads a text
        # parameter as the text.
        expected = defaults[name]
        value = default if isinstance(expected, str) else yaml.safe_load(default)
        if isinstance(expected, float) and isinstance(value, (int, float)) \
                and not isinstance(value, bool):
            same = value == pytest.approx(expected, rel=1e-9)
        else:
            same = value == expected
        if not same:
            drifted.append("%s/%s ~%s = %r, but <arg %s> defaults to %r"
                           % (key[0], key[1], name, expected, arg, default))
    assert drifted == [], "\n".join(drifted)


def included_arguments(path):
    """(included file, its argument, this file's default) for each <include> of a launch
    file of the packages that passes an argument with a plain default on under its own
    name (<arg name="A" value="$(arg A)"/>)."""
    root = ElementTree.parse(path).getroot()
    args = {a.get("name"): a.get("default") for a in root.findall("arg")}
    found = []
    for include in root.iter("include"):
        match = re.match(r"^\$\(find ([a-z_]+)\)/launch/([a-z_]+\.launch)$", include.get("file"))
        if not match:
            continue
        inner = os.path.join(ROOT, "src", match.group(1), "launch", match.group(2))
        for arg in include.findall("arg"):
            passed = ARG.match(arg.get("value") or "")
            if not passed or passed.group(1) != arg.get("name"):
                continue  # a value of its own, or another argument's (a choice)
            default = args.get(arg.get("name"))
            if default is not None and "$(" not in default:
                found.append((inner, arg.get("name"), default))
    return found


def same_value(a, b):
    """Two launch defaults as roslaunch types them: 15 and 15.0 are the same number."""
    a, b = yaml.safe_load(a), yaml.safe_load(b)
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (a, b)):
        return a == pytest.approx(b, rel=1e-9)
    return a == b


def test_the_check_finds_arguments_passed_to_includes():
    found = [f for path in LAUNCH_FILES for f in included_arguments(path)]
    assert any(f[0].endswith("protocol.launch") and f[1] == "timeout" for f in found)


@pytest.mark.parametrize("path", LAUNCH_FILES, ids=os.path.basename)
def test_arguments_passed_to_an_include_keep_its_defaults(path):
    drifted = []
    for inner, name, default in included_arguments(path):
        if name in SESSION_CHOICES:
            continue
        inner_args = {a.get("name"): a.get("default")
                      for a in ElementTree.parse(inner).getroot().findall("arg")}
        theirs = inner_args.get(name)
        if theirs is None or "$(" in theirs:
            continue  # a required argument, or one its own file derives
        if not same_value(default, theirs):
            drifted.append("<arg %s> defaults to %r, but %s's to %r"
                           % (name, default, os.path.relpath(inner, ROOT), theirs))
    assert drifted == [], "\n".join(drifted)
