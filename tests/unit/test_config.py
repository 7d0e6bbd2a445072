"""config/*.yaml documents the defaults the code uses: they must not drift apart."""
import dataclasses
import os

import pytest
import yaml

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
               "availability.yaml": {"rate": 10.0, "attention_calibration": ""}}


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
    assert set(documented) == set(defaults)
    for key, value in defaults.items():
        if isinstance(value, float):
            assert documented[key] == pytest.approx(value, rel=1e-6), key
        else:
            assert documented[key] == value, key
