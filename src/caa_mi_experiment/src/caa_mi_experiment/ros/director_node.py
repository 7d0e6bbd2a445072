"""The trial director: starts the trial, fires its degradations on schedule, ends it.

What an experimenter does in the paper's trials, by the schedule drawn from ~seed
(caa_mi_experiment.trial): once the robot, its navigation and the controller are up, it
publishes trial/info (latched) and trial_start; it starts the secondary task
(secondary_task/start) when it is due and the robot is on a leg (away from every waypoint,
~secondary_min_leg of the leg ahead), and triggers each laser-noise window
(laser_noise/trigger) as ~overlap lays them out (nested by default: at its drawn offset
after the task's start, so the two overlap while the robot drives); it tracks the waypoints
visited on the ground truth; and it ends the trial when every waypoint is visited
(completed) or at ~timeout s of sim time (timed_out).
It then exits, which ends a launch that marks it required. With ~session baseline (the
paper's secondary-task-only session, no robot) it starts the secondary task at once and
ends the session when the task ends. With a person at the controls and an experimenter at
the console (experimenter_console): ~start_on_request waits for trial/start before
trial_start, and ~experimenter_degradations leaves firing the schedule (still drawn and
published in trial/info) to the experimenter; trial/stop ends the trial as interrupted.
Subscribes: trial/start and trial/stop (std_msgs/Empty), ground_truth (nav_msgs/Odometry),
loa_state (caa_mi_msgs/LoaState), move_base/status and mi_controller/diagnostics (to know
they are up).
Publishes: trial/info (caa_mi_msgs/TrialInfo, latched), trial/events (caa_mi_msgs/TrialEvent),
trial/status (caa_mi_msgs/TrialStatus, at ~status_rate), laser_noise/trigger
(std_msgs/Empty), secondary_task/start (std_msgs/Float32: the duration).
Parameters: see config/director.yaml (and the schedule's ranges there).
The rules are caa_mi_experiment.director's; this node feeds them and publishes.
"""
import threading

import rospy
from actionlib_msgs.msg import GoalStatusArray
from caa_mi_msgs.msg import ControllerDiagnostics, LoaState, TrialEvent, TrialInfo, TrialStatus
from nav_msgs.msg import Odometry
from std_msgs.msg import Bool, Empty, Float32

from caa_mi.ros.master_watch import init_node
from caa_mi.ros.params import exit_on_help, fatal, read_parameters
from caa_mi_experiment.director import (Director, DirectorParameters, DirectorState,
                                        trial_info, trial_waypoints)
from caa_mi_experiment.trial import (LASER_NOISE_START, SECONDARY_TASK_START, TRIAL_END,
                                     TRIAL_START, ScheduleParameters, draw_schedule)


class DirectorNode:
    """Runs one trial from start to end."""

    def __init__(self):
        p = self.p = read_parameters(DirectorParameters)
        schedule_parameters = read_parameters(ScheduleParameters)
        try:
            waypoints = trial_waypoints(p, "~")
            schedule = draw_schedule(p.seed, schedule_parameters, waypoints)
            self.info = TrialInfo(**trial_info(p, schedule, waypoints, "~"))
        except ValueError as error:
            fatal(str(error))
        self.director = Director(p, schedule, waypoints)
        self._lock = threading.Lock()
        self._level = 0
        self.pub_info = rospy.Publisher("trial/info", TrialInfo, queue_size=1, latch=True)
        self.pub_event = rospy.Publisher("trial/events", TrialEvent, queue_size=10)
        self.pub_status = rospy.Publisher("trial/status", TrialStatus, queue_size=2)
        self.pub_noise = rospy.Publisher("laser_noise/trigger", Empty, queue_size=1)
        self.pub_secondary = rospy.Publisher("secondary_task/start", Float32, queue_size=1)
        rospy.Subscriber("ground_truth", Odometry, self._on_truth, queue_size=50)
        rospy.Subscriber("loa_state", LoaState, self._on_loa)
        rospy.Subscriber("move_base/status", GoalStatusArray,
                         lambda _m: self._saw("navigation"), queue_size=1)
        rospy.Subscriber("mi_controller/diagnostics", ControllerDiagnostics,
                         lambda _m: self._saw("controller"), queue_size=1)
        rospy.Subscriber("secondary_task/active", Bool, self._on_secondary_active)
        rospy.Subscriber("trial/start", Empty, self._on_start_request)
        rospy.Subscriber("trial/stop", Empty, self._on_stop_request)
        rospy.on_shutdown(self._on_shutdown)
        self._timer = rospy.Timer(rospy.Duration(1.0 / p.rate), self._tick)
        self._status_timer = rospy.Timer(rospy.Duration(1.0 / p.status_rate), self._status)
        rospy.loginfo("%s: participant %s, controller %s, seed %d, %d waypoints; schedule: %s",
                      rospy.get_name(), p.participant, p.controller, p.seed,
                      len(waypoints), schedule.describe() if p.degradations
                      else "no degradations")

    def _saw(self, component):
        with self._lock:
            self.director.saw(component)

    def _on_truth(self, msg):
        # Every ground-truth sample is tracked, as the bag's metrics track them, so the
        # live count and the analysis agree.
        position = msg.pose.pose.position
        with self._lock:
            self._emit(self.director.pose(position.x, position.y, msg.header.stamp.to_sec()))

    def _on_secondary_active(self, msg):
        with self._lock:
            self._emit(self.director.secondary_active(msg.data))

    def _on_start_request(self, _msg):
        with self._lock:
            if self.director.request_start():
                rospy.loginfo("%s: start requested", rospy.get_name())

    def _on_stop_request(self, _msg):
        with self._lock:
            if self.director.start is None:
                rospy.logwarn("%s: trial/stop before the trial started: nothing to stop",
                              rospy.get_name())
                return
            events = self.director.request_stop(rospy.get_time())
            if events:
                rospy.logwarn("%s: stopped by the experimenter", rospy.get_name())
            self._emit(events)

    def _on_loa(self, msg):
        with self._lock:
            self.director.saw("mixer")
            self._level = msg.level

    def _tick(self, _event):
        with self._lock:
            before = self.director.state
            self._emit(self.director.tick(rospy.get_time()))
            state = self.director.state
        if state is DirectorState.WAITING_FOR_STACK:
            rospy.loginfo_throttle(10.0, "%s: waiting for %s"
                                   % (rospy.get_name(), ", ".join(self.director.missing)))
        elif state is DirectorState.WAITING_FOR_START and before is not state and \
                not self.director.start_requested:
            rospy.loginfo("%s: ready; waiting for trial/start (the experimenter's console)",
                          rospy.get_name())

    def _emit(self, events):
        """Publish the director's events and do what they stand for (lock held)."""
        for event in events:
            now = rospy.get_time()
            if event.name == TRIAL_START:
                self.info.header.stamp = rospy.Time.from_sec(now)
                self.pub_info.publish(self.info)
            elif event.name == SECONDARY_TASK_START:
                self.pub_secondary.publish(Float32(self.director.schedule.secondary_duration))
            elif event.name == LASER_NOISE_START:
                self.pub_noise.publish(Empty())
            message = TrialEvent(name=event.name, detail=event.detail)
            message.header.stamp = rospy.Time.from_sec(now)
            self.pub_event.publish(message)
            rospy.loginfo("%s: %.1f s: %s %s", rospy.get_name(), now - self.director.start,
                          event.name, event.detail)
            if event.name == TRIAL_END and not rospy.is_shutdown():
                self.pub_status.publish(self._status_message(now))
                # Let the recorder write the end before this required node's exit ends the
                # launch (wall seconds: a loaded machine delays the recorder, not the sim
                # clock alone).
                threading.Timer(2.0, rospy.signal_shutdown,
                                args=("trial %s" % event.detail,)).start()

    def _status_message(self, now):
        """trial/status now (called with the lock held)."""
        progress = self.director.progress(now)
        msg = TrialStatus(elapsed=progress.elapsed, waypoints_visited=progress.waypoints_visited,
                          waypoints_total=progress.waypoints_total,
                          next_waypoint=progress.next_waypoint, level=self._level,
                          done=progress.done, outcome=progress.outcome)
        msg.header.stamp = rospy.Time.from_sec(now)
        return msg

    def _status(self, _event):
        with self._lock:
            if self.director.start is None:
                return
            msg = self._status_message(rospy.get_time())
        self.pub_status.publish(msg)

    def _on_shutdown(self):
        with self._lock:
            self._emit(self.director.shutdown())


def main():
    """Run the director until the trial ends."""
    exit_on_help(__doc__)
    init_node("trial_director")
    DirectorNode()
    rospy.spin()
