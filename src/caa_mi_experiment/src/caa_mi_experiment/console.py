"""The experimenter's console, free of ROS and curses: what it shows and what each key does.

Keys: s start the trial, n trigger the laser noise, t start the secondary task, e end it,
k mark an event with a note, x stop the trial (after a y), q quit the console. Every key
press becomes an event in the bag. With a planned schedule (the trial's, as trial/info
carries it, or a YAML file with secondary_start, secondary_duration, noise_starts and
noise_period in s after the trial's start) the console prompts before each planned event
and says which key fires it; the experimenter fires it (e.g. once the robot is on a leg).
An area trial's noise windows are planned by place, not time: the console names the point
on a leg the robot must pass, and the leg's end, after the timed events.
"""
from dataclasses import dataclass
from typing import List, Optional

from caa_mi.availability import AvailabilityState
from caa_mi.loa import Initiator, Level
from caa_mi_experiment.trial import NESTED, PARTIAL, TrialSchedule, describe_area

#: key -> (action, what the console says it does)
KEYS = {
    "s": ("start_trial", "start the trial"),
    "n": ("trigger_noise", "trigger the laser noise"),
    "t": ("start_secondary", "start the secondary task"),
    "e": ("end_secondary", "end the secondary task"),
    "k": ("mark", "mark an event with a note"),
    "x": ("stop_trial", "stop the trial"),
    "q": ("quit", "quit the console"),
}
#: s before a planned event that the console starts prompting for it
PROMPT_AHEAD = 10.0


@dataclass
class PlannedEvent:
    """One event of the schedule: its time after the trial's start (None: when the robot
    enters a region, which ``what`` names) and its key."""

    at: Optional[float]
    key: str
    what: str
    duration: float = 0.0   # s of the secondary task it starts (key t)
    done: bool = False
    #: s after the secondary task's start, for an event tied to it (a nested or partial
    #: noise window, the task's end): it moves with the task's actual start, as the
    #: director's own windows do.
    offset: Optional[float] = None


def read_plan(text):
    """(the planned events, the protocol in words) of a schedule (YAML text as
    TrialInfo.schedule_yaml carries it); ValueError naming what is missing or wrong."""
    s = TrialSchedule.from_yaml(text)
    return _planned_events(s), s.describe()


def _planned_events(s):
    noise = "trigger the laser noise (%.0f s, window %%d of %d)" % (s.noise_period,
                                                                 s.noise_windows)
    tied = s.overlap in (NESTED, PARTIAL)
    events = [PlannedEvent(s.secondary_start, "t", "start the secondary task (%.0f s)"
                           % s.secondary_duration, s.secondary_duration),
              PlannedEvent(s.secondary_start + s.secondary_duration, "e",
                           "end the secondary task, if it still runs",
                           offset=s.secondary_duration)]
    events += [PlannedEvent(start, "n", noise % (k + 1),
                            offset=start - s.secondary_start if tied else None)
               for k, start in enumerate(s.noise_starts)]
    timed = sorted(events, key=lambda e: e.at)
    return timed + [PlannedEvent(None, "n", (noise % (k + 1)) + " when the robot passes "
                                 + describe_area(area))
                    for k, area in enumerate(s.noise_areas)]


def _availability_name(state):
    """The availability state's name in words, "?" for a number it does not know."""
    try:
        return AvailabilityState(state).name.lower()
    except ValueError:
        return "?"


class ConsoleModel:
    """The console's state, fed by the node's subscriptions, and its key handling."""

    def __init__(self, schedule: Optional[List[PlannedEvent]] = None, duration=60.0,
                 protocol=""):
        self.schedule = schedule or []
        self.protocol = protocol    # the schedule in words (TrialSchedule.describe)
        self.secondary_duration = duration
        self.trial_start = None     # ROS time of trial_start
        self.outcome = ""
        self.level = None           # LOA, and who switched last
        self.initiator = None
        self.availability = None    # (state, yaw)
        self.waypoints = (0, 0)
        self.next_waypoint = ""
        self.secondary = {"active": False, "answers": 0, "correct": 0, "missed": 0}
        self.log: List[str] = []
        self.pending = None         # an action waiting for y (stop)
        # Whether anyone subscribes to each action's topic: a key pressed before the trial's
        # nodes have connected would be lost, so the console says and refuses it.
        self.listening = {"start_trial": False, "trigger_noise": False,
                          "start_secondary": False}

    def set_schedule(self, schedule, protocol=""):
        """Plan ``schedule`` (from trial/info; ``protocol``, it in words) unless one was
        given already."""
        if not self.schedule:
            self.schedule, self.protocol = schedule, protocol

    def secondary_task_duration(self):
        """s for the secondary task that key t starts: the plan's, or the default."""
        return next((e.duration for e in self.schedule if e.key == "t" and e.duration > 0),
                    self.secondary_duration)

    def elapsed(self, now):
        """s since the trial's start, or None before it."""
        return None if self.trial_start is None else now - self.trial_start

    def key(self, key, now=None):
        """Handle a key press at ROS time ``now`` (None: unknown): the actions to carry out
        (names of KEYS' actions; stop_trial only after x then y) and the line logged for
        the bag. The planned event it fires is the earliest pending one of that key; the
        secondary task's actual start (key t, or a window planned to lead it) re-times the
        events tied to it."""
        if self.pending == "stop_trial":
            self.pending = None
            if key == "y":
                if self.trial_start is None:
                    return [], "nothing to stop: the trial has not started"
                return ["stop_trial"], "stop the trial (confirmed)"
            if key not in KEYS:
                return [], "stop cancelled"
            actions, what = self.key(key, now)  # cancelled by another key, which counts
            return actions, "stop cancelled; " + what
        if key not in KEYS:
            return [], "key %r does nothing (s n t e k x q)" % key
        action, what = KEYS[key]
        if not self.listening.get(action, True):
            return [], "%s: nothing listens yet (is the trial's launch running?)" % what
        if action == "stop_trial":
            self.pending = "stop_trial"
            return [], "stop the trial? press y to confirm"
        fired = next(iter(self._pending(key)), None)
        if fired is not None:
            fired.done = True
            elapsed = None if now is None else self.elapsed(now)
            if elapsed is not None and key == "t":
                self._retime(elapsed)
            elif elapsed is not None and fired.offset is not None and fired.offset < 0 and \
                    self._pending("t"):
                self._retime(elapsed - fired.offset)
        return [action], what

    def _pending(self, key=None):
        """The planned events not yet fired (of ``key``), the earliest first, a region's
        window (no time) last."""
        return sorted((e for e in self.schedule if not e.done and (key is None or e.key == key)),
                      key=lambda e: (e.at is None, e.at or 0.0))

    def _retime(self, task_start):
        """The secondary task starts (or is due) at ``task_start`` s after the trial's start:
        the pending events tied to it move with it."""
        for planned in self._pending():
            if planned.key == "t":
                planned.at = task_start
            elif planned.offset is not None:
                planned.at = task_start + planned.offset

    def note(self, line):
        """Keep ``line`` in the console's log (the last few are shown)."""
        self.log = (self.log + [line])[-6:]

    def next_prompt(self, now):
        """The next planned event not yet fired, as a line, or ""."""
        elapsed = self.elapsed(now)
        # Timed events first: a region's window waits for the robot, not the clock.
        for planned in self._pending()[:1]:
            if planned.at is None:
                return ">>> %s: press %s" % (planned.what, planned.key)
            if elapsed is None:
                return "planned at %.0f s: %s [%s]" % (planned.at, planned.what, planned.key)
            due = planned.at - elapsed
            if due > PROMPT_AHEAD:
                return "next at %.0f s (in %.0f s): %s [%s]" % (planned.at, due, planned.what,
                                                               planned.key)
            if due > 0:
                return ">>> in %.0f s: %s: press %s" % (due, planned.what, planned.key)
            return ">>> NOW (%.0f s late): %s: press %s" % (-due, planned.what, planned.key)
        return ""

    def lines(self, now):
        """The screen, one string per line."""
        elapsed = self.elapsed(now)
        if elapsed is None:
            clock = "waiting to start (press s)"
        else:
            clock = "%d:%04.1f elapsed" % (elapsed // 60, elapsed % 60)
        if self.outcome:
            clock += ", trial ended: %s" % self.outcome
        level = "?" if self.level is None else Level(self.level).name.lower()
        who = "" if self.initiator is None else " (last switch: %s)" % \
            Initiator(self.initiator).name.lower()
        if self.availability is None:
            available = "no availability"
        else:
            available = "%s, yaw %.0f deg" % (_availability_name(self.availability[0]),
                                             self.availability[1])
        s = self.secondary
        secondary = ("running" if s["active"] else "idle") + \
            ", %d answered (%d correct), %d missed" % (s["answers"], s["correct"], s["missed"])
        links = "  ".join("%s %s" % (name, "yes" if self.listening[action] else "NO")
                          for action, name in (("start_trial", "director"),
                                               ("trigger_noise", "laser noise"),
                                               ("start_secondary", "secondary task")))
        out = ["CAA-MI experimenter console", "",
               "Connected:    " + links,
               "Trial:        " + clock,
               "LOA:          " + level + who,
               "Operator:     " + available,
               "Waypoints:    %d of %d visited%s" % (self.waypoints + (
                   ", next " + self.next_waypoint if self.next_waypoint else "",)),
               "Secondary:    " + secondary]
        out += ["Protocol:     " + self.protocol, ""] if self.protocol else [""]
        prompt = self.next_prompt(now)
        if prompt:
            out += ["Schedule:     " + prompt, ""]
        keys = ["%s %s" % (k, w) for k, (_, w) in KEYS.items()]
        out += ["Keys: " + "  ".join(keys[:4]), "      " + "  ".join(keys[4:])]
        out += [""] + self.log
        return out
