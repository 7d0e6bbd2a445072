"""The trial director: starts the trial, fires its degradations on schedule, ends it.

What an experimenter does in the paper's trials, by the schedule drawn from ~seed
(caa_mi_sim.trial): once the robot, its navigation and the controller are up, it publishes
trial/info (latched) and trial_start; it starts the secondary task (secondary_task/start)
when it is due and the robot is on a leg (away from every waypoint, ~secondary_min_leg of
the leg ahead), and triggers the laser noise (laser_noise/trigger) at its drawn offset
after that, so the two overlap while the robot drives; it tracks the waypoints visited on the ground truth; and it ends the
trial when every waypoint is visited (completed) or at ~timeout s of sim time (timed_out).
It then exits, which ends a launch that marks it required. With ~session baseline (the
paper's secondary-task-only session, no robot) it starts the secondary task at once and
ends the session when the task ends. With a person at the controls and an experimenter at
the console (caa_mi's experimenter_console): ~start_on_request waits for trial/start before
trial_start, and ~experimenter_degradations leaves firing the schedule (still drawn and
published in trial/info) to the experimenter; trial/stop ends the trial as interrupted.
Subscribes: trial/start and trial/stop (std_msgs/Empty), ground_truth (nav_msgs/Odometry), loa_state (caa_mi_msgs/LoaState),
move_base/status and mi_controller/diagnostics (to know they are up).
Publishes: trial/info (caa_mi_msgs/TrialInfo, latched), trial/events (caa_mi_msgs/TrialEvent),
trial/status (caa_mi_msgs/TrialStatus, at ~status_rate), laser_noise/trigger
(std_msgs/Empty), secondary_task/start (std_msgs/Float32: the duration).
Parameters: see config/director.yaml (and the schedule's ranges there).
"""
import math
import threading
from dataclasses import dataclass

import rospy
from actionlib_msgs.msg import GoalStatusArray
from caa_mi_msgs.msg import ControllerDiagnostics, LoaState, TrialEvent, TrialInfo, TrialStatus
from nav_msgs.msg import Odometry
from std_msgs.msg import Bool, Empty, Float32

from caa_mi.csv_io import check_participant_id
from caa_mi.ros.master_watch import init_node
from caa_mi.ros.params import exit_on_help, fatal, read_parameters
from caa_mi.validation import require_at_least, require_positive
from caa_mi_sim.trial import (COMPLETED, INTERRUPTED, LASER_NOISE_START, SECONDARY_TASK_START,
                              TIMED_OUT, TRIAL_END, TRIAL_START, WAYPOINT_VISITED,
                              ScheduleParameters, WaypointTracker, draw_schedule)
from caa_mi_sim.world import WorldError, default_world_path, load_world


@dataclass
class DirectorParameters:
    """The director's own parameters, defaults as in config/director.yaml."""

    participant: str = "1"
    controller: str = "caa_mi"
    operator: str = "simulated"
    session: str = "trial"        # trial, or baseline: the secondary task only, no robot
    seed: int = 1
    world: str = ""
    participant_file: str = ""    # the simulated operator's participant.yaml, recorded in info
    waypoint_count: int = 0       # visit the first N waypoints; 0: all of them
    waypoint_radius: float = 1.0  # m
    secondary_min_leg: float = 5.0  # m of the leg ahead of the robot for the secondary task to start
    timeout: float = 600.0        # s of sim time; 0: none
    start_delay: float = 2.0      # s of sim time between everything up and trial_start
    degradations: bool = True     # false: no laser noise and no secondary task
    experimenter_degradations: bool = False  # the schedule is the experimenter's to fire
    start_on_request: bool = False  # trial_start waits for trial/start (the console's)
    rate: float = 10.0            # Hz of the director's checks
    status_rate: float = 1.0      # Hz of trial/status

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        require_positive(self, ("waypoint_radius", "rate", "status_rate"))
        require_at_least(self, ("secondary_min_leg", "waypoint_count", "timeout",
                                "start_delay"), 0)
        if self.session not in ("trial", "baseline"):
            raise ValueError("parameter session = %r: use trial or baseline" % self.session)
        if self.operator not in ("simulated", "human"):
            raise ValueError("parameter operator = %r: use simulated or human" % self.operator)
        try:
            check_participant_id(self.participant)
        except ValueError as error:
            raise ValueError("parameter participant: %s" % error) from None
        return self


class DirectorNode:
    """Runs one trial from start to end."""

    def __init__(self):
        p = self.p = read_parameters(DirectorParameters)
        schedule_p = read_parameters(ScheduleParameters)
        try:
            world = load_world(p.world or default_world_path())
        except WorldError as error:
            fatal(str(error))
        waypoints = world.waypoints[:p.waypoint_count or None] if p.session == "trial" else []
        if p.waypoint_count > len(world.waypoints):
            fatal("parameter ~waypoint_count = %d but the world has %d waypoints"
                  % (p.waypoint_count, len(world.waypoints)))
        self.tracker = WaypointTracker([(w.name, *w.position) for w in waypoints],
                                       p.waypoint_radius)
        self.schedule = draw_schedule(p.seed, schedule_p)
        participant_yaml = ""
        if p.participant_file:
            try:
                with open(p.participant_file, encoding="utf-8") as stream:
                    participant_yaml = stream.read()
            except OSError as error:
                fatal("parameter ~participant_file: %s: %s" % (p.participant_file,
                                                               error.strerror))
        self.info = TrialInfo(participant=p.participant, controller=p.controller, seed=p.seed,
                              operator=p.operator, world=p.world or default_world_path(),
                              waypoints=[w.name for w in waypoints],
                              waypoint_radius=p.waypoint_radius, timeout=p.timeout,
                              schedule_yaml=self.schedule.to_yaml() if p.degradations else "",
                              participant_yaml=participant_yaml)
        self._lock = threading.Lock()
        self._seen = set()
        self._pose = None
        self._level = 0
        self.start = None
        self._ready_at = None
        self.outcome = ""
        self._fired = set()
        self._secondary_started_at = None
        self._secondary_active = False
        self.pub_info = rospy.Publisher("trial/info", TrialInfo, queue_size=1, latch=True)
        self.pub_event = rospy.Publisher("trial/events", TrialEvent, queue_size=10)
        self.pub_status = rospy.Publisher("trial/status", TrialStatus, queue_size=2)
        self.pub_noise = rospy.Publisher("laser_noise/trigger", Empty, queue_size=1)
        self.pub_secondary = rospy.Publisher("secondary_task/start", Float32, queue_size=1)
        rospy.Subscriber("ground_truth", Odometry, self._on_truth, queue_size=50)
        rospy.Subscriber("loa_state", LoaState, self._on_loa)
        rospy.Subscriber("move_base/status", GoalStatusArray,
                         lambda _m: self._seen.add("navigation"), queue_size=1)
        rospy.Subscriber("mi_controller/diagnostics", ControllerDiagnostics,
                         lambda _m: self._seen.add("controller"), queue_size=1)
        rospy.Subscriber("secondary_task/active", Bool, self._on_secondary_active)
        self._start_requested = not p.start_on_request
        rospy.Subscriber("trial/start", Empty, self._on_start_request)
        rospy.Subscriber("trial/stop", Empty, self._on_stop_request)
        rospy.on_shutdown(self._on_shutdown)
        self._timer = rospy.Timer(rospy.Duration(1.0 / p.rate), self._tick)
        self._status_timer = rospy.Timer(rospy.Duration(1.0 / p.status_rate), self._status)
        rospy.loginfo("%s: participant %s, controller %s, seed %d, %d waypoints; schedule: %s",
                      rospy.get_name(), p.participant, p.controller, p.seed,
                      len(waypoints), "secondary task at %.0f s for %.0f s, noise at %.0f s "
                      "for %.0f s" % (self.schedule.secondary_start,
                                      self.schedule.secondary_duration,
                                      self.schedule.noise_start, self.schedule.noise_period)
                      if p.degradations else "no degradations")

    def _on_truth(self, msg):
        # Every ground-truth sample is tracked, as the bag's metrics track them, so the
        # live count and the analysis agree.
        x, y = msg.pose.pose.position.x, msg.pose.pose.position.y
        with self._lock:
            self._seen.add("simulation")
            self._pose = (x, y)
            if self.start is not None and not self.outcome:
                reached = self.tracker.update(x, y, msg.header.stamp.to_sec() - self.start)
                if reached:
                    self._event(WAYPOINT_VISITED, reached)

    def _on_secondary_active(self, msg):
        with self._lock:
            self._seen.add("secondary_task")
            if self._secondary_active and not msg.data and self.p.session == "baseline" \
                    and self.start is not None and not self.outcome:
                self._finish(COMPLETED)  # the baseline session is the secondary task
            self._secondary_active = bool(msg.data)

    def _on_start_request(self, _msg):
        with self._lock:
            if self.start is None:
                self._start_requested = True
                rospy.loginfo("%s: start requested", rospy.get_name())

    def _on_stop_request(self, _msg):
        with self._lock:
            if self.start is None:
                rospy.logwarn("%s: trial/stop before the trial started: nothing to stop",
                              rospy.get_name())
            elif not self.outcome:
                rospy.logwarn("%s: stopped by the experimenter", rospy.get_name())
                self._finish(INTERRUPTED)

    def _on_loa(self, msg):
        self._seen.add("mixer")
        self._level = msg.level

    def _event(self, name, detail=""):
        event = TrialEvent(name=name, detail=detail)
        event.header.stamp = rospy.Time.now()
        self.pub_event.publish(event)
        elapsed = rospy.get_time() - self.start if self.start is not None else 0.0
        rospy.loginfo("%s: %.1f s: %s %s", rospy.get_name(), elapsed, name, detail)

    def _tick(self, _event):
        now = rospy.get_time()
        with self._lock:
            if self.outcome:
                return
            if self.start is None:
                self._wait_for_start(now)
                return
            elapsed = now - self.start
            if self._pose is not None and self.p.degradations and \
                    not self.p.experimenter_degradations:
                self._degrade(elapsed)
            if self.p.session == "trial" and self.tracker.done:
                self._finish(COMPLETED)
            elif self.p.timeout and elapsed >= self.p.timeout:
                self._finish(TIMED_OUT)

    def _wait_for_start(self, now):
        needed = {"simulation", "mixer", "navigation", "controller", "secondary_task"} \
            if self.p.session == "trial" else {"secondary_task"}
        missing = needed - self._seen
        if missing:
            rospy.loginfo_throttle(10.0, "%s: waiting for %s" % (rospy.get_name(),
                                                                 ", ".join(sorted(missing))))
            self._ready_at = None
            return
        if self._ready_at is None:
            self._ready_at = now
            if not self._start_requested:
                rospy.loginfo("%s: ready; waiting for trial/start (the experimenter's "
                              "console)", rospy.get_name())
        if now - self._ready_at >= self.p.start_delay and self._start_requested:
            self.start = now
            self.info.header.stamp = rospy.Time.from_sec(now)
            self.pub_info.publish(self.info)
            self._event(TRIAL_START, "participant %s, controller %s, seed %d"
                        % (self.p.participant, self.p.controller, self.p.seed))
            if self.p.session == "baseline":
                self._secondary_started_at = 0.0
                self._fired.add(SECONDARY_TASK_START)
                self.pub_secondary.publish(Float32(self.schedule.secondary_duration))
                self._event(SECONDARY_TASK_START, "%.0f s" % self.schedule.secondary_duration)

    def _on_a_leg(self):
        """True while the robot is away from every waypoint with a leg ahead of it."""
        target = self.tracker.next_waypoint
        x, y = self._pose
        return (target is not None and not self.tracker.near_any(x, y)
                and math.hypot(target[1] - x, target[2] - y) >= self.p.secondary_min_leg)

    def _degrade(self, elapsed):
        """Start the secondary task when due and the robot is on a leg; the noise follows."""
        s = self.schedule
        if SECONDARY_TASK_START not in self._fired and elapsed >= s.secondary_start \
                and self._on_a_leg():
            self._fired.add(SECONDARY_TASK_START)
            self._secondary_started_at = elapsed
            self.pub_secondary.publish(Float32(s.secondary_duration))
            self._event(SECONDARY_TASK_START, "%.0f s" % s.secondary_duration)
        # The noise keeps its drawn offset from the secondary task's actual start, so the
        # two windows overlap even when the start waited for the robot to be on a leg.
        if (LASER_NOISE_START not in self._fired and self._secondary_started_at is not None
                and elapsed >= self._secondary_started_at + s.noise_start - s.secondary_start):
            self._fired.add(LASER_NOISE_START)
            self.pub_noise.publish(Empty())
            self._event(LASER_NOISE_START, "%.0f s" % s.noise_period)

    def _finish(self, outcome):
        self.outcome = outcome
        self._event(TRIAL_END, outcome)
        self.pub_status.publish(self._status_message(rospy.get_time()))
        # Let the recorder write the end before this required node's exit ends the launch
        # (wall seconds: a loaded machine delays the recorder, not the sim clock alone).
        threading.Timer(2.0, rospy.signal_shutdown, args=("trial %s" % outcome,)).start()

    def _status_message(self, now):
        """trial/status now (called with the lock held)."""
        next_waypoint = self.tracker.next_waypoint
        msg = TrialStatus(elapsed=now - self.start, waypoints_visited=len(self.tracker.visited),
                          waypoints_total=len(self.tracker.waypoints),
                          next_waypoint=next_waypoint[0] if next_waypoint else "",
                          level=self._level, done=bool(self.outcome), outcome=self.outcome)
        msg.header.stamp = rospy.Time.from_sec(now)
        return msg

    def _status(self, _event):
        with self._lock:
            if self.start is None:
                return
            msg = self._status_message(rospy.get_time())
        self.pub_status.publish(msg)

    def _on_shutdown(self):
        with self._lock:
            if self.start is not None and not self.outcome:
                self.outcome = INTERRUPTED
                self._event(TRIAL_END, INTERRUPTED)


def main():
    """Run the director until the trial ends."""
    exit_on_help(__doc__)
    init_node("trial_director")
    DirectorNode()
    rospy.spin()
