"""experimenter_console: the experimenter's terminal during a human trial.

Shows the LOA and who switched last, the operator's availability, the waypoints visited,
the secondary task's progress and the trial's elapsed time; keys start the trial, trigger
the laser noise, start and end the secondary task, mark an event with a note and stop the
trial (caa_mi_experiment.console). Every key press is published on trial/events
(caa_mi_msgs/TrialEvent, name experimenter_key), so the bag holds it. With a schedule (the
trial's, from trial/info, or --schedule FILE) it prompts before each planned event.

Publishes: trial/start, trial/stop, laser_noise/trigger, secondary_task/stop (std_msgs/Empty),
secondary_task/start (std_msgs/Float32: s), trial/events. Subscribes: loa_state,
availability, trial/info, trial/status, trial/events, secondary_task/events,
secondary_task/active.
"""
import argparse
import curses
import sys
import threading

import rospy
from std_msgs.msg import Bool, Empty, Float32

from caa_mi.ros.master_watch import init_node
from caa_mi_experiment.console import ConsoleModel, read_plan
from caa_mi_experiment.trial import EXPERIMENTER_KEY, TRIAL_END, TRIAL_START
from caa_mi_msgs.msg import (Availability, LoaState, SecondaryTaskEvent, TrialEvent, TrialInfo,
                             TrialStatus)

REFRESH = 0.2  # s between screen updates


class ConsoleNode:
    """The console's ROS side: subscriptions into the model, actions onto topics."""

    def __init__(self, model):
        self.model = model
        self.lock = threading.Lock()
        self.pub_event = rospy.Publisher("trial/events", TrialEvent, queue_size=10)
        # action -> its topic (every message Empty, but the secondary task's duration)
        self.pub = {action: rospy.Publisher(topic, kind, queue_size=1) for action, topic, kind in (
            ("start_trial", "trial/start", Empty), ("stop_trial", "trial/stop", Empty),
            ("trigger_noise", "laser_noise/trigger", Empty),
            ("start_secondary", "secondary_task/start", Float32),
            ("end_secondary", "secondary_task/stop", Empty))}
        rospy.Subscriber("loa_state", LoaState, self._on_loa)
        rospy.Subscriber("availability", Availability, self._on_availability)
        rospy.Subscriber("trial/info", TrialInfo, self._on_info)
        rospy.Subscriber("trial/status", TrialStatus, self._on_status)
        rospy.Subscriber("trial/events", TrialEvent, self._on_trial_event)
        rospy.Subscriber("secondary_task/events", SecondaryTaskEvent, self._on_secondary)
        rospy.Subscriber("secondary_task/active", Bool, self._on_active)

    def _on_loa(self, msg):
        with self.lock:
            self.model.level, self.model.initiator = msg.level, msg.initiator

    def _on_availability(self, msg):
        with self.lock:
            self.model.availability = (msg.state, msg.yaw)

    def _on_info(self, msg):
        # Latched and stamped at the trial's start: a console started late learns it here.
        with self.lock:
            if self.model.trial_start is None and not msg.header.stamp.is_zero():
                self.model.trial_start = msg.header.stamp.to_sec()
        if not msg.schedule_yaml:
            return
        try:
            schedule, protocol = read_plan(msg.schedule_yaml)
        except ValueError as error:
            rospy.logwarn("%s: trial/info: %s", rospy.get_name(), error)
            return
        with self.lock:
            self.model.set_schedule(schedule, protocol)

    def _on_status(self, msg):
        with self.lock:
            self.model.waypoints = (msg.waypoints_visited, msg.waypoints_total)
            self.model.next_waypoint = msg.next_waypoint

    def _on_trial_event(self, msg):
        with self.lock:
            if msg.name == TRIAL_START:
                self.model.trial_start = msg.header.stamp.to_sec()
            elif msg.name == TRIAL_END:
                self.model.outcome = msg.detail
            if msg.name != EXPERIMENTER_KEY:
                self.model.note("%s %s" % (msg.name, msg.detail))

    def _on_secondary(self, msg):
        with self.lock:
            self.model.secondary.update(answers=msg.answers, correct=msg.correct_answers,
                                        missed=msg.missed)

    def _on_active(self, msg):
        with self.lock:
            self.model.secondary["active"] = msg.data

    def update_links(self):
        """Record which action topics have a subscriber now."""
        with self.lock:
            self.model.listening = {action: self.pub[action].get_num_connections() > 0
                                    for action in self.model.listening}

    def press(self, key, note=""):
        """Carry out ``key`` (and log it, with ``note`` for a mark); return the log line."""
        with self.lock:
            actions, what = self.model.key(key, rospy.get_time())
            duration = self.model.secondary_task_duration()
        detail = "%s: %s" % (key, what) + (": " + note if note else "")
        event = TrialEvent(name=EXPERIMENTER_KEY, detail=detail)
        event.header.stamp = rospy.Time.now()
        self.pub_event.publish(event)
        for action in actions:
            if action in self.pub:
                self.pub[action].publish(Float32(duration) if action == "start_secondary"
                                         else Empty())
        with self.lock:
            self.model.note(detail)
        return actions


def _run(screen, node):
    curses.curs_set(0)
    screen.timeout(int(REFRESH * 1000))
    while not rospy.is_shutdown():
        node.update_links()
        with node.lock:
            lines = node.model.lines(rospy.get_time())
        screen.erase()
        height, width = screen.getmaxyx()
        for row, line in enumerate(lines[:height - 1]):
            screen.addnstr(row, 0, line, width - 1)
        screen.refresh()
        code = screen.getch()
        if code < 0:
            continue
        key = chr(code).lower() if 0 < code < 256 else ""
        note = ""
        if key == "k":
            note = _read_line(screen, "note: ")
        if "quit" in node.press(key, note):
            return


def _read_line(screen, prompt):
    """A line typed at the bottom of the screen (Enter ends it)."""
    height, _ = screen.getmaxyx()
    screen.timeout(-1)
    curses.echo()
    curses.curs_set(1)
    screen.addstr(height - 1, 0, prompt)
    screen.clrtoeol()
    text = screen.getstr(height - 1, len(prompt), 200).decode("utf-8", "replace")
    curses.noecho()
    curses.curs_set(0)
    screen.timeout(int(REFRESH * 1000))
    return text.strip()


def main(argv=None):
    """Run the console in this terminal until q (or Ctrl-C)."""
    argv = rospy.myargv(sys.argv if argv is None else argv)
    parser = argparse.ArgumentParser(prog="experimenter_console", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--schedule", help="YAML of the planned schedule (secondary_start, "
                        "secondary_duration, noise_start, noise_period in s after the start); "
                        "default: the trial's, from trial/info")
    parser.add_argument("--duration", type=float, default=60.0,
                        help="s of a secondary task started without a plan (default 60)")
    args = parser.parse_args(argv[1:])
    schedule, protocol = None, ""
    if args.schedule:
        try:
            with open(args.schedule, encoding="utf-8") as stream:
                schedule, protocol = read_plan(stream.read())
        except (OSError, ValueError) as error:
            parser.error("--schedule %s: %s" % (args.schedule, error))
    # curses draws on stdout and reads keys from stdin: redirected, it would fail later with
    # a traceback (or draw escape codes into a file).
    if not (sys.stdin.isatty() and sys.stdout.isatty()):
        print("experimenter_console: error: needs a terminal: %s is not one (run it in a "
              "terminal, or in tmux, without redirecting it)"
              % ("its input" if not sys.stdin.isatty() else "its output"), file=sys.stderr)
        return 2
    init_node("experimenter_console", disable_signals=True)
    node = ConsoleNode(ConsoleModel(schedule, args.duration, protocol))
    try:
        curses.wrapper(_run, node)
    except KeyboardInterrupt:
        pass
    rospy.signal_shutdown("console closed")
    return 0
