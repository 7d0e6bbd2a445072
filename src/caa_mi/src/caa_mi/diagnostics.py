"""Status reports for the lab's tools (rqt_robot_monitor, the diagnostic aggregator), free
of ROS: each component's state in, (level, message, values) out. The nodes publish them as
diagnostic_msgs/DiagnosticArray on /diagnostics; their own detailed topics stay."""
import enum
from dataclasses import dataclass, field
from typing import Dict


class Level(enum.IntEnum):
    """diagnostic_msgs/DiagnosticStatus levels."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


@dataclass
class Report:
    """One component's status."""

    name: str
    level: Level
    message: str
    values: Dict[str, str] = field(default_factory=dict)


def _text(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "%.3g" % value
    return str(value)


def report(name, problems, summary, **values):
    """A Report: WARN with the problems joined when there are any, else OK with
    ``summary``; ``values`` become its key-value pairs."""
    level = Level.WARN if problems else Level.OK
    return Report(name, level, "; ".join(problems) if problems else summary,
                  {k: _text(v) for k, v in values.items()})


def controller_report(rule_base, uses_availability, availability_reason, expert_silent,
                      loa_known, lockout_remaining):
    """The MI / CAA-MI controller: rule base in use, availability known, expert present,
    lockout."""
    problems = []
    if not loa_known:
        problems.append("no LOA from the mixer: no decisions")
    if expert_silent:
        problems.append("no status from the expert: no decisions")
    if uses_availability and availability_reason:
        problems.append("availability unknown (%s): MI rules in use" % availability_reason)
    return report("caa_mi: controller", problems, "deciding with %s" % rule_base,
                  rule_base=rule_base, availability_known=not availability_reason,
                  expert_present=not expert_silent, lockout_remaining_s=lockout_remaining)


def mixer_report(level, sources_fresh, locked, station_silent=False):
    """The mixer: level, which sources are fresh, the e-stop lock, the operator station."""
    problems = ["e-stop engaged: zero velocity"] if locked else []
    if station_silent:
        problems.append("operator station silent: zero velocity")
    return report("caa_mi: mixer", problems, "level %s" % level, level=level, e_stop=locked,
                  operator_station_silent=station_silent,
                  **{"%s_fresh" % name: fresh for name, fresh in sources_fresh.items()})


def availability_report(state, frames_arriving, face_seen):
    """The availability pipeline: camera frames arriving, face found, the state."""
    problems = []
    if not frames_arriving:
        problems.append("no head-pose frames: is the camera connected?")
    elif not face_seen:
        problems.append("no face in the frames")
    return report("caa_mi: availability", problems, "operator %s" % state, state=state,
                  camera_connected=frames_arriving, face_found=face_seen)


def presenter_report(subscribers, link, refused):
    """The secondary-task presenter: whether its answers reach a secondary task
    (``subscribers`` of its answer topic, ``link`` the reason when they cannot, as the page
    shows it) and how many requests it refused (cross-site, malformed, oversized)."""
    return report("caa_mi: presenter", [link] if link else [], "answers reach the secondary task",
                  subscribers=subscribers, requests_refused=refused)
