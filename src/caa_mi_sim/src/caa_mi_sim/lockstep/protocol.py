"""The experiment's protocol in the lockstep trial, each node as its ROS node drives its
core: the secondary task (caa_mi_experiment.secondary_task) and the trial director
(caa_mi_experiment.director)."""
import genpy
from actionlib_msgs.msg import GoalStatusArray
from caa_mi_msgs.msg import (ControllerDiagnostics, LoaState, SecondaryTaskAnswer,
                             SecondaryTaskEvent, SecondaryTaskQuestion, TrialEvent, TrialInfo,
                             TrialStatus)
from nav_msgs.msg import Odometry
from std_msgs.msg import Bool, Empty, Float32

from caa_mi_experiment.director import (Director, DirectorParameters, trial_info,
                                        trial_waypoints)
from caa_mi_experiment.secondary_task import (UPDATE_RATE, EventType, SecondaryTask,
                                              SecondaryTaskParameters, ShownQuestion,
                                              event_fields)
from caa_mi_experiment.stimuli import read_answer_key
from caa_mi_experiment.trial import (LASER_NOISE_START, SECONDARY_TASK_START, TRIAL_END,
                                     TRIAL_START, ScheduleParameters, draw_schedule)
from caa_mi_sim.lockstep.launch import Node


class SecondaryTaskNode(Node):
    """secondary_task: sessions started on ~start, updated at UPDATE_RATE, answered on
    ~answer; its question and active state latched, its events as they happen."""

    def __init__(self, *args):
        super().__init__("secondary_task", *args)
        parameters = self.parameters(SecondaryTaskParameters)
        stimuli = None
        if parameters.stimuli:
            stimuli = [(e.figure, e.rotation, e.mirrored)
                       for e in read_answer_key(parameters.stimuli)]
        self.task = SecondaryTask(parameters, stimuli)
        self._shown = ShownQuestion()
        self._publish_question(self.now())
        self.publish("~active", Bool(False), latch=True)
        self.subscribe("~answer", SecondaryTaskAnswer, self._on_answer)
        # NaN is not <= 0: it reaches the core, which refuses it with a reason.
        self.subscribe("~start", Float32, lambda m: self._refusable("start", self.task.start(
            self.now(), None if m.data <= 0 else float(m.data))))
        self.subscribe("~stop", Empty,
                       lambda _m: self._refusable("stop", self.task.stop(self.now())))
        self.timer(UPDATE_RATE, lambda: self._handle(self.task.update(self.now())))

    def _refusable(self, what, events):
        self._handle(events)
        if events.rejected:
            self.log("WARN", "%s refused: %s", what, events.rejected)

    def _on_answer(self, msg):
        events = self.task.answer(msg.question_id, msg.answer, self.now(),
                                  msg.response_time if msg.response_time > 0 else None)
        self._handle(events)
        if events.rejected:
            self.log("WARN", "answer %d to question %d rejected: %s", msg.answer,
                     msg.question_id, events.rejected)

    def _handle(self, events):
        if not events:
            return
        for event in events:
            msg = SecondaryTaskEvent(**event_fields(event))
            msg.header.stamp = genpy.Time.from_sec(max(0.0, event.stamp))
            self.publish("~events", msg)
            if event.type == EventType.START:
                self.log("INFO", "session %r started at %.3f for %.1f s", event.session,
                         event.stamp, self.task.session_end - self.task.session_start)
            elif event.type == EventType.END:
                self.log("INFO", "session %r ended at %.3f (%s): %s", event.session,
                         event.stamp, event.reason, event.summary)
        if any(e.type in (EventType.START, EventType.END) for e in events):
            self.publish("~active", Bool(self.task.running), latch=True)
        self._publish_question(events[-1].stamp)

    def _publish_question(self, now):
        shown = self._shown.update(self.task, now)
        if shown is not None:
            msg = SecondaryTaskQuestion(**shown[0])
            msg.header.stamp = genpy.Time.from_sec(shown[1])
            self.publish("~question", msg, latch=True)


class DirectorNode(Node):
    """trial_director: starts the trial once the stack is up, fires the degradations on
    schedule, tracks the waypoints on the ground truth and ends the trial; ``ended`` is set
    then, and the engine stops."""

    def __init__(self, *args):
        super().__init__("trial_director", *args)
        p = self.p = self.parameters(DirectorParameters)
        waypoints = trial_waypoints(p, "~")
        schedule = draw_schedule(p.seed, self.parameters(ScheduleParameters), waypoints)
        self.info = TrialInfo(**trial_info(p, schedule, waypoints, "~"))
        self.director = Director(p, schedule, waypoints)
        self.ended = False
        self._level = 0
        self.on_status = None  # called with each trial/status published (run_trial's progress)
        self.subscribe("ground_truth", Odometry, self._on_truth)
        self.subscribe("loa_state", LoaState, self._on_loa)
        self.subscribe("move_base/status", GoalStatusArray,
                       lambda _m: self.director.saw("navigation"))
        self.subscribe("mi_controller/diagnostics", ControllerDiagnostics,
                       lambda _m: self.director.saw("controller"))
        self.subscribe("secondary_task/active", Bool,
                       lambda m: self._emit(self.director.secondary_active(m.data)))
        self.timer(p.rate, lambda: self._emit(self.director.tick(self.now())))
        self.timer(p.status_rate, self._status)
        self.log("INFO", "participant %s, controller %s, seed %d, %d waypoints; schedule: %s",
                 p.participant, p.controller, p.seed, len(waypoints),
                 schedule.describe() if p.degradations else "no degradations")

    def _on_truth(self, msg):
        position = msg.pose.pose.position
        self._emit(self.director.pose(position.x, position.y, msg.header.stamp.to_sec()))

    def _on_loa(self, msg):
        self.director.saw("mixer")
        self._level = msg.level

    def shutdown(self):
        """The run is interrupted: a running trial ends as interrupted."""
        self._emit(self.director.shutdown())

    def _emit(self, events):
        for event in events:
            if event.name == TRIAL_START:
                self.info.header.stamp = self.stamp()
                self.publish("trial/info", self.info, latch=True)
            elif event.name == SECONDARY_TASK_START:
                self.publish("secondary_task/start",
                             Float32(self.director.schedule.secondary_duration))
            elif event.name == LASER_NOISE_START:
                self.publish("laser_noise/trigger", Empty())
            message = TrialEvent(name=event.name, detail=event.detail)
            message.header.stamp = self.stamp()
            self.publish("trial/events", message)
            self.log("INFO", "%.1f s: %s %s", self.now() - self.director.start, event.name,
                     event.detail)
            if event.name == TRIAL_END:
                self._publish_status()
                self.ended = True

    def _publish_status(self):
        progress = self.director.progress(self.now())
        msg = TrialStatus(elapsed=progress.elapsed, waypoints_visited=progress.waypoints_visited,
                          waypoints_total=progress.waypoints_total,
                          next_waypoint=progress.next_waypoint, level=self._level,
                          done=progress.done, outcome=progress.outcome)
        msg.header.stamp = self.stamp()
        self.publish("trial/status", msg)
        if self.on_status is not None:
            self.on_status(msg)

    def _status(self):
        if self.director.start is not None:
            self._publish_status()
