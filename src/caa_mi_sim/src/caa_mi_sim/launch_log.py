"""What a trial's launch.log says about why its launch ended: the recorder's error line,
the nodes' FATAL lines, the required node that died (run_trial reports it)."""
import re
from collections import namedtuple

from caa_mi_experiment.recorder import ANSI_COLOUR, DISK_FULL, DISK_FULL_EXIT, ERROR_PREFIX

# roslaunch's and rospy's lines in launch.log that say why a launch ended.
FATAL_LINE = re.compile(r"\[FATAL\] \[[^\]]*\]: (.*)")
REQUIRED_DIED = re.compile(r"REQUIRED process \[(.+?)(?:-\d+)?\] has died")
EXIT_CODE = re.compile(r"process has died \[pid \d+, exit code (-?\d+)")


class LaunchFailure(namedtuple("LaunchFailure", "status reason recorder")):
    """Why a launch ended early: run_trial's exit status, the reason in words, and whether
    the recorder stopped (then the bag does not hold the whole trial)."""


def launch_failure(log_path):
    """The :class:`LaunchFailure` that launch.log shows, or None.

    In order: the recorder's error line (exit DISK_FULL_EXIT when the disk is full, else 1),
    the nodes' FATAL lines (2: a node refused its configuration), the required node that
    died (1).
    """
    try:
        with open(log_path, encoding="utf-8", errors="replace") as stream:
            lines = [ANSI_COLOUR.sub("", line).strip() for line in stream]
    except OSError:
        return None
    for line in lines:
        if ERROR_PREFIX in line:
            reason = line.split(ERROR_PREFIX, 1)[1]
            return LaunchFailure(DISK_FULL_EXIT if reason.startswith(DISK_FULL) else 1,
                                 reason, True)
    fatal = [m.group(1) for m in map(FATAL_LINE.search, lines) if m]
    if fatal:
        return LaunchFailure(2, "; ".join(dict.fromkeys(fatal)), False)  # each once, in order
    for number, line in enumerate(lines):
        died = REQUIRED_DIED.search(line)
        if died:
            code = EXIT_CODE.search(" ".join(lines[number:number + 2]))
            return LaunchFailure(1, "the required node %s died%s" % (
                died.group(1), " (exit code %s)" % code.group(1) if code else ""), False)
    return None
