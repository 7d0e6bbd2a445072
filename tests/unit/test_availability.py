"""The availability filter: time-constant smoothing, no-face and no-frame states, calibration."""
import math
import os

import pytest
import yaml

from caa_mi.availability import AvailabilityFilter, AvailabilityParameters
from caa_mi.availability import AvailabilityState as State
from caa_mi.availability import calibration_from_yaws, load_calibration
from caa_mi.fuzzy import config_dir, load_rule_base


def feed(f, yaws, fps, start=0.0):
    t = start
    for yaw in yaws:
        f.update(t, yaw is not None, math.nan if yaw is None else yaw)
        t += 1.0 / fps
    return t - 1.0 / fps


def original_filter(yaws):
    """The original: mean of the first 25 frames, then EMA with alpha 0.03 per frame."""
    value = None
    for k, yaw in enumerate(yaws):
        if k < 25:
            value = sum(yaws[:k + 1]) / (k + 1)
        else:
            value = 0.03 * yaw + 0.97 * value
    return value


def test_equals_the_original_at_30_fps():
    yaws = [5.0] * 40 + [35.0] * 90
    f = AvailabilityFilter()
    t = feed(f, yaws, 30.0)
    assert f.estimate(t).yaw == pytest.approx(original_filter(yaws), abs=0.05)


def test_same_behaviour_at_any_frame_rate():
    values = []
    for fps in (10.0, 30.0, 60.0):
        f = AvailabilityFilter()
        t = feed(f, [0.0] * int(2 * fps) + [40.0] * int(3 * fps), fps)
        values.append(f.estimate(t).yaw)
    assert max(values) - min(values) < 1.5  # 3 s into a step of 40 degrees: about 37


def test_states():
    f = AvailabilityFilter()
    assert f.estimate(0.0).state == State.UNKNOWN
    t = feed(f, [3.0] * 30, 30.0)
    e = f.estimate(t)
    assert (e.state, e.cognitive_availability) == (State.AVAILABLE, pytest.approx(3.0))
    t = feed(f, [-45.0] * 150, 30.0, t + 1 / 30)
    e = f.estimate(t)
    assert e.state == State.UNAVAILABLE and e.yaw < -40 and e.cognitive_availability > 40
    # Frames keep coming but the face is gone: unavailable after 1.5 s, input 50.
    t2 = feed(f, [None] * 40, 30.0, t + 1 / 30)  # 1.3 s
    assert f.estimate(t2).state == State.UNAVAILABLE and f.estimate(t2).yaw < -40
    t3 = feed(f, [None] * 10, 30.0, t2 + 1 / 30)
    assert f.estimate(t3).cognitive_availability == 50.0
    # No frames at all: unknown after 1 s.
    assert f.estimate(t3 + 1.01).state == State.UNKNOWN
    assert math.isnan(f.estimate(t3 + 1.01).cognitive_availability)


def test_face_coming_back_restarts_the_average():
    f = AvailabilityFilter()
    t = feed(f, [40.0] * 60 + [None] * 60 + [2.0], 30.0)
    assert f.estimate(t).yaw == pytest.approx(2.0)


def test_offset_and_thresholds():
    f = AvailabilityFilter(AvailabilityParameters(yaw_offset=10.0, available_max=28.0,
                                                  unavailable_min=32.0))
    t = feed(f, [35.0] * 30, 30.0)
    e = f.estimate(t)
    assert e.cognitive_availability == pytest.approx(25.0) and e.state == State.AVAILABLE
    with pytest.raises(ValueError):
        AvailabilityParameters(available_max=30, unavailable_min=20).validate()
    with pytest.raises(ValueError, match="time_constant"):
        AvailabilityParameters(time_constant=0).validate()


def test_calibration(tmp_path):
    limits = calibration_from_yaws(centre=2.0, left=32.0, right=-26.0)
    assert limits == {"yaw_offset": 2.0, "available_max": 26.0, "unavailable_min": 30.0}
    with pytest.raises(ValueError, match="too small"):
        calibration_from_yaws(0.0, 1.0, -1.0)
    path = tmp_path / "attention.yaml"
    path.write_text("yaw_offset: 2\navailable_max: 26\nunavailable_min: 30\n")
    assert load_calibration(str(path)) == limits
    path.write_text("yaw_offset: 2\n")
    with pytest.raises(ValueError, match="must set"):
        load_calibration(str(path))
    with pytest.raises(ValueError, match="cannot read"):
        load_calibration(str(tmp_path / "absent.yaml"))


def test_calibrated_thresholds_move_the_rule_base():
    rb = load_rule_base("caa_mi")
    away = {"error": 0.02, "speed": 0.3, "current_loa": 1, "cognitive_availability": 25.0}
    assert rb.evaluate(away).rule == 1
    rb.set_availability_thresholds(26.0, 30.0)
    assert rb.evaluate(away).rule == 3  # 25 degrees is now still looking at the screen
    assert rb.evaluate(away).rule == rb.evaluate_reference(away).rule
    assert rb.evaluate(dict(away, cognitive_availability=31.0)).rule == 1


def test_the_node_crosses_over_where_the_rule_base_does():
    """18/22 degrees lives in caa_mi.fll, AvailabilityParameters and availability.yaml."""
    thresholds = load_rule_base("caa_mi").availability_thresholds()
    defaults = AvailabilityParameters()
    assert thresholds == (defaults.available_max, defaults.unavailable_min)
    with open(os.path.join(config_dir(), "availability.yaml"), encoding="utf-8") as stream:
        config = yaml.safe_load(stream)
    assert thresholds == (config["available_max"], config["unavailable_min"])
    assert load_rule_base("mi").availability_thresholds() is None


def test_thresholds_changed_while_running_change_the_state():
    f = AvailabilityFilter()
    t = feed(f, [21.0] * 60, 30.0)
    assert f.estimate(t).state == State.UNAVAILABLE  # above the 20 deg crossover
    f.set_parameters(AvailabilityParameters(available_max=24.0, unavailable_min=28.0))
    assert f.estimate(t).state == State.AVAILABLE
    with pytest.raises(ValueError):
        f.set_parameters(AvailabilityParameters(available_max=30.0, unavailable_min=28.0))
    assert f.p.available_max == 24.0


def test_a_new_yaw_offset_shifts_the_running_average_as_if_measured_against_it():
    yaws = [10.0] * 20 + [14.0] * 40  # through the initial window into the exponential filter
    shifted, fresh = AvailabilityFilter(), AvailabilityFilter(AvailabilityParameters(yaw_offset=4.0))
    feed(shifted, yaws[:10], 30.0)
    shifted.set_parameters(AvailabilityParameters(yaw_offset=4.0))
    t = feed(shifted, yaws[10:], 30.0, start=10 / 30.0)
    feed(fresh, yaws, 30.0)
    assert shifted.estimate(t).yaw == pytest.approx(fresh.estimate(t).yaw, abs=1e-9)
