"""Status reports for the lab's diagnostics tools."""
from caa_mi.diagnostics import (Level, availability_report, controller_report,
                                mixer_report, presenter_report)


def test_controller_report_names_what_stops_the_ai():
    ok = controller_report("caa_mi", True, None, False, True, 0.0)
    assert ok.level == Level.OK and "caa_mi" in ok.message
    assert ok.values["expert_present"] == "true" and ok.values["availability_known"] == "true"
    bad = controller_report("mi", True, "nothing on /availability for 1.0 s", True, True, 4.0)
    assert bad.level == Level.WARN
    assert "no status from the expert" in bad.message and "MI rules in use" in bad.message
    assert bad.values["lockout_remaining_s"] == "4"
    # MI does not read availability: its absence is no problem.
    assert controller_report("mi", False, "no frames", False, True, 0.0).level == Level.OK


def test_mixer_and_availability_reports():
    assert mixer_report("teleop", {"teleop": True, "navigation": False}, False).values == \
        {"level": "teleop", "e_stop": "false", "operator_station_silent": "false",
         "teleop_fresh": "true", "navigation_fresh": "false"}
    assert mixer_report("stop", {}, True).level == Level.WARN
    assert "operator station" in mixer_report("autonomy", {}, False, True).message
    assert "camera" in availability_report("unknown", False, False).message
    assert "no face" in availability_report("unavailable", True, False).message
    assert availability_report("available", True, True).level == Level.OK


def test_presenter_report_says_when_answers_reach_no_secondary_task():
    ok = presenter_report(1, "", 0)
    assert ok.level == Level.OK and ok.values == {"subscribers": "1", "requests_refused": "0"}
    lost = presenter_report(0, "lost the connection to the secondary task: answers wait", 3)
    assert lost.level == Level.WARN and "lost the connection" in lost.message
    assert lost.values["requests_refused"] == "3"
