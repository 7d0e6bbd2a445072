"""A trial's bag as plain time series: the :class:`TrialRecord` that
caa_mi_experiment.metrics computes from, and :func:`read_trial_bag`, which fills one from a
bag recorded by the trial launch (``config/record.yaml``).

The bag is opened with :func:`caa_mi.bag_io.open_bag` (rosbag is imported only then), and
any bag that cannot be analysed raises one :class:`TrialBagError` that names the file and
what to do.
"""
from dataclasses import dataclass, field
from typing import List, NamedTuple, Optional, Tuple

from caa_mi.bag_io import damaged_bag, open_bag


class Event(NamedTuple):
    """A caa_mi_msgs/TrialEvent."""
    t: float
    name: str
    detail: str = ""


class LoaChange(NamedTuple):
    """A caa_mi_msgs/LoaState: level, previous_level and initiator as numbers."""
    t: float
    level: int
    previous: int
    initiator: int


class AvailabilitySample(NamedTuple):
    """A caa_mi_msgs/Availability: state, yaw and cognitive_availability (deg)."""
    t: float
    state: int
    yaw: float
    cognitive_availability: float


class DiagnosticsSample(NamedTuple):
    """The plotted fields of one caa_mi_msgs/ControllerDiagnostics tick."""
    t: float
    error: float
    error_average: float
    state: int


class NoiseSample(NamedTuple):
    """laser_noise/active (std_msgs/Bool)."""
    t: float
    active: bool


class SecondaryEvent(NamedTuple):
    """A caa_mi_msgs/SecondaryTaskEvent with its session's running counts."""
    t: float
    type: int
    correct: bool = False
    answers: int = 0
    correct_answers: int = 0
    missed: int = 0


class Position(NamedTuple):
    """The robot's ground-truth position in the map frame (m)."""
    t: float
    x: float
    y: float


class TeleopCommand(NamedTuple):
    """The teleop node's command (cmd_vel_teleop, geometry_msgs/Twist): what the operator's
    stick asks for, whether or not the mixer passes it on."""
    t: float
    linear: float
    angular: float


class CollisionCount(NamedTuple):
    """The simulator's cumulative collision count (std_msgs/UInt32)."""
    t: float
    count: int


class GoalActivity(NamedTuple):
    """A navigation's actionlib_msgs/GoalStatusArray: whether a goal was ACTIVE in it."""
    t: float
    active: bool


#: actionlib_msgs/GoalStatus.ACTIVE (the module stays free of ROS imports).
GOAL_ACTIVE = 1


@dataclass
class TrialRecord:
    """What a trial's bag holds, as plain time series (t in seconds of sim time).

    The info fields are caa_mi_msgs/TrialInfo's; waypoints are (name, x, y) in visiting
    order (names from the info, positions from the first poses of the ``waypoints``
    PoseArray), empty when the bag has no positions. start_time and end_time span the
    whole bag; info_time is when the info was stamped. Plain tuples work wherever the
    NamedTuples above are expected.
    """

    participant: str = ""
    controller: str = ""
    seed: int = 0
    operator: str = ""
    world: str = ""
    waypoint_names: List[str] = field(default_factory=list)
    waypoint_radius: float = 0.0
    timeout: float = 0.0
    schedule_yaml: str = ""
    participant_yaml: str = ""
    waypoints: List[Tuple[str, float, float]] = field(default_factory=list)
    info_time: Optional[float] = None
    start_time: float = 0.0
    end_time: float = 0.0
    events: List[Event] = field(default_factory=list)
    loa: List[LoaChange] = field(default_factory=list)
    availability: List[AvailabilitySample] = field(default_factory=list)
    diagnostics: List[DiagnosticsSample] = field(default_factory=list)
    noise: List[NoiseSample] = field(default_factory=list)
    secondary: List[SecondaryEvent] = field(default_factory=list)
    positions: List[Position] = field(default_factory=list)
    collisions: List[CollisionCount] = field(default_factory=list)
    teleop: List[TeleopCommand] = field(default_factory=list)
    # Each navigation's goal activity and the times of its velocity commands: the robot's
    # (move_base) and the expert's, whose rates in sim time show they kept up.
    navigation_status: List[GoalActivity] = field(default_factory=list)
    navigation_commands: List[float] = field(default_factory=list)
    expert_status: List[GoalActivity] = field(default_factory=list)
    expert_commands: List[float] = field(default_factory=list)


class TrialBagError(ValueError):
    """A bag that cannot be analysed; the message names the file and what to do."""



#: What a trial bag must or may hold: key -> (topic relative to the trial's namespace, type).
BAG_TOPICS = {
    "info": ("trial/info", "caa_mi_msgs/TrialInfo"),
    "events": ("trial/events", "caa_mi_msgs/TrialEvent"),
    "loa": ("loa_state", "caa_mi_msgs/LoaState"),
    "availability": ("availability", "caa_mi_msgs/Availability"),
    "diagnostics": ("mi_controller/diagnostics", "caa_mi_msgs/ControllerDiagnostics"),
    "noise": ("laser_noise/active", "std_msgs/Bool"),
    "secondary": ("secondary_task/events", "caa_mi_msgs/SecondaryTaskEvent"),
    "positions": ("ground_truth", "nav_msgs/Odometry"),
    "collisions": ("collisions", "std_msgs/UInt32"),
    "waypoints": ("waypoints", "geometry_msgs/PoseArray"),
    "teleop": ("cmd_vel_teleop", "geometry_msgs/Twist"),
    "navigation_status": ("move_base/status", "actionlib_msgs/GoalStatusArray"),
    "navigation_commands": ("cmd_vel_nav", "geometry_msgs/Twist"),
    "expert_status": ("expert_move_base/status", "actionlib_msgs/GoalStatusArray"),
    "expert_commands": ("cmd_vel_expert", "geometry_msgs/Twist"),
}


def _resolve_topics(path, types):
    """Map each key of BAG_TOPICS to the topic it has in the bag (or None when absent).

    A trial under a namespace records its topics under it, so the namespace is taken from
    the one trial/info topic and every other topic is looked up under it. Raises
    TrialBagError when there is no trial/info, several, or a topic of the wrong type.
    """
    suffix = "/" + BAG_TOPICS["info"][0]
    infos = sorted(t for t in types if ("/" + t.lstrip("/")).endswith(suffix))
    if not infos:
        raise TrialBagError("%s: the bag has no %s topic (%s), so it is not a trial "
                            "recording; record trials with trial.launch record:=true "
                            "(it has: %s)" % (path, BAG_TOPICS["info"][0],
                                              BAG_TOPICS["info"][1],
                                              ", ".join(sorted(types)) or "nothing"))
    if len(infos) > 1:
        raise TrialBagError("%s: the bag holds several trials (%s); record one trial per bag"
                            % (path, ", ".join(infos)))
    namespace = infos[0][:-len(BAG_TOPICS["info"][0])]
    resolved = {}
    for key, (relative, expected) in BAG_TOPICS.items():
        candidates = [namespace + relative]
        if namespace.strip("/") == "":
            candidates += [relative, "/" + relative]
        topic = next((c for c in candidates if c in types), None)
        if topic is not None and types[topic] != expected:
            raise TrialBagError("%s: topic %s is %s, expected %s; this bag was not recorded "
                                "by this system" % (path, topic, types[topic], expected))
        resolved[key] = topic
    return resolved


def _stamp(message, received):
    """The message's header stamp, or when it was recorded when it has no (set) stamp."""
    header = getattr(message, "header", None)
    if header is not None and not header.stamp.is_zero():
        return header.stamp.to_sec()
    return received.to_sec()


def _convert(record, key, message, t):
    """Append ``message`` (of BAG_TOPICS[key]) to ``record``."""
    m = message
    if key == "info":
        if record.info_time is None:
            record.info_time = t
            record.participant, record.controller = m.participant, m.controller
            record.seed, record.operator, record.world = int(m.seed), m.operator, m.world
            record.waypoint_names = list(m.waypoints)
            record.waypoint_radius, record.timeout = float(m.waypoint_radius), float(m.timeout)
            record.schedule_yaml, record.participant_yaml = m.schedule_yaml, m.participant_yaml
    elif key == "events":
        record.events.append(Event(t, m.name, m.detail))
    elif key == "loa":
        record.loa.append(LoaChange(t, int(m.level), int(m.previous_level), int(m.initiator)))
    elif key == "availability":
        record.availability.append(AvailabilitySample(t, int(m.state), float(m.yaw),
                                                      float(m.cognitive_availability)))
    elif key == "diagnostics":
        record.diagnostics.append(DiagnosticsSample(t, float(m.error), float(m.error_average),
                                                    int(m.state)))
    elif key == "noise":
        record.noise.append(NoiseSample(t, bool(m.data)))
    elif key == "secondary":
        record.secondary.append(SecondaryEvent(t, int(m.type), bool(m.correct), int(m.answers),
                                               int(m.correct_answers), int(m.missed)))
    elif key == "positions":
        p = m.pose.pose.position
        record.positions.append(Position(t, float(p.x), float(p.y)))
    elif key == "collisions":
        record.collisions.append(CollisionCount(t, int(m.data)))
    elif key == "teleop":
        record.teleop.append(TeleopCommand(t, float(m.linear.x), float(m.angular.z)))
    elif key in ("navigation_status", "expert_status"):
        getattr(record, key).append(GoalActivity(t, any(g.status == GOAL_ACTIVE
                                                        for g in m.status_list)))
    elif key in ("navigation_commands", "expert_commands"):
        getattr(record, key).append(t)
    elif key == "waypoints":
        # Latched, so it may arrive again on a reconnect: the first one is the trial's.
        if not record.waypoints:
            record.waypoints = [(None, float(p.position.x), float(p.position.y))
                                for p in m.poses]


def read_trial_bag(path):
    """Read a trial's bag into a :class:`TrialRecord`.

    Reads only the topics of :data:`BAG_TOPICS`, under the namespace of its trial/info.
    A bag cut short (no trial_end event) is read as far as it goes. Raises
    :class:`TrialBagError`, naming the file and what to do, for a missing file, a file that
    is not a bag, an unindexed or truncated bag (``rosbag reindex`` recovers it), a bag
    that fails part-way, a bag without trial/info, or a topic of an unexpected type.
    """
    with open_bag(path, TrialBagError) as bag:
        types = {topic: info.msg_type
                 for topic, info in bag.get_type_and_topic_info().topics.items()}
        resolved = _resolve_topics(path, types)
        keys = {topic: key for key, topic in resolved.items() if topic is not None}
        record = TrialRecord()
        if bag.get_message_count() > 0:
            record.start_time, record.end_time = bag.get_start_time(), bag.get_end_time()
        messages = bag.read_messages(topics=list(keys))
        while True:
            try:
                topic, message, received = next(messages)
            except StopIteration:
                break
            except Exception as error:  # pylint: disable=broad-except
                # Whatever a damaged chunk raises (see damaged_bag). Only reading is
                # guarded, so a bug below still shows.
                raise damaged_bag(path, error, TrialBagError) from None
            try:
                _convert(record, keys[topic], message, _stamp(message, received))
            except AttributeError as error:
                # The bag carries its own message definitions; a field read here is absent
                # when the bag was recorded with another version of the project's messages.
                raise TrialBagError("%s: a message on %s lacks a field (%s): the bag was "
                                    "recorded with other message definitions than "
                                    "caa_mi_msgs has now" % (path, topic, error)) from None
    if record.info_time is None:
        raise TrialBagError("%s: the topic %s holds no message, so the trial is unknown; "
                            "record trials with trial.launch record:=true"
                            % (path, resolved["info"]))
    if record.waypoints:
        # The simulator publishes all of the world's waypoints in visiting order; a trial
        # may visit only the first N of them (the director's ~waypoint_count), which its
        # info names.
        if len(record.waypoints) < len(record.waypoint_names):
            raise TrialBagError("%s: %s has %d waypoints but the trial's info names %d; the "
                                "bag mixes two trials" % (path, resolved["waypoints"],
                                                          len(record.waypoints),
                                                          len(record.waypoint_names)))
        if not record.waypoint_radius > 0:
            raise TrialBagError("%s: the trial's info has waypoint_radius %r, which must be "
                                "> 0" % (path, record.waypoint_radius))
        record.waypoints = [(name, x, y) for name, (_, x, y)
                            in zip(record.waypoint_names, record.waypoints)]
    return record
