"""Offline replay: re-run the rule base or the whole controller on recorded data.

Three inputs:

* a fuzzy-only CSV with the header ``error,speed,current_loa,cognitive_availability``:
  each row is evaluated on its own;
* a 5 Hz time series CSV with the header ``t,v_expert,v_cmd,goal_active,loa,availability``
  (availability empty = unknown; goal_active 0/1): the tick logic runs over it;
* a rosbag recorded by this system: its commands, expert goal status, LOA and availability
  are sampled at the controller's rate, as the node samples them live.

The replay is counterfactual: it reports what the controller would have decided, while the
recorded LOA goes on as recorded.
"""
import math
from dataclasses import dataclass

from caa_mi.bag_io import damaged_bag, open_bag
from caa_mi.controller import MixedInitiativeController, TickInput
from caa_mi.csv_io import finite_number, read_csv
from caa_mi.loa import Level
from caa_mi.signals import SamplerTimeouts, TickSampler

FUZZY_COLUMNS = ("error", "speed", "current_loa", "cognitive_availability")
SERIES_COLUMNS = ("t", "v_expert", "v_cmd", "goal_active", "loa", "availability")
SERIES_OUTPUT_COLUMNS = ("t", "error", "error_average", "output", "rule", "switch", "lockout")
_WHAT = "mi_replay input"  # what an input CSV is, in read_csv's messages

#: Default topics read from a bag, relative as the nodes name them.
DEFAULT_BAG_TOPICS = {"v_expert": "cmd_vel_expert", "v_cmd": "cmd_vel",
                      "goal_status": "expert_move_base/status", "loa": "loa_state",
                      "availability": "availability"}
#: The message type each of those topics must carry.
BAG_TOPIC_TYPES = {"v_expert": "geometry_msgs/Twist", "v_cmd": "geometry_msgs/Twist",
                   "goal_status": "actionlib_msgs/GoalStatusArray",
                   "loa": "caa_mi_msgs/LoaState", "availability": "caa_mi_msgs/Availability"}


class ReplayInputError(ValueError):
    """The input file is malformed; the message names the line and column."""


def format_number(value):
    """Format a float for CSV output: up to 9 significant digits, 'nan' for NaN."""
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, int):
        return str(value)
    if math.isnan(value):
        return "nan"
    return format(value, ".9g")


def _number(path, line, column, text, allow_empty=False):
    if allow_empty and text == "":
        return None
    try:
        return finite_number(text)
    except ValueError as problem:
        raise ReplayInputError("%s: line %d, column %s: %s"
                               % (path, line, column, problem)) from None


def replay_fuzzy(path, rule_base, note=None):
    """Evaluate ``rule_base`` on every row of a fuzzy-only CSV.

    Columns the rule base does not read (availability, for MI) may be empty. Every value
    read must be a finite number and current_loa a level (0, 1 or 2), as in the time series
    CSV; a value beyond its variable's range is locked to it, as the live node does, and
    ``note`` (a callable taking a message) hears of the first such value of each column.
    Yields (row dict of the input strings, :class:`caa_mi.fuzzy.FuzzyResult`).
    """
    used = [c for c in FUZZY_COLUMNS if c in rule_base.input_names]
    noted = set()
    for line, row in read_csv(path, FUZZY_COLUMNS, _WHAT, ReplayInputError, need_rows=True):
        values = {c: _number(path, line, c, row[c]) for c in used}
        loa = values.get("current_loa")
        if loa is not None and loa not in tuple(Level):
            raise ReplayInputError("%s: line %d, column current_loa: %r must be 0 (stop), "
                                   "1 (teleop) or 2 (autonomy)"
                                   % (path, line, row["current_loa"].strip()))
        for column, value in values.items():
            low, high = rule_base.input_range(column)
            if not low <= value <= high and column not in noted and note is not None:
                noted.add(column)
                note("%s: line %d, column %s: %g is outside the rule base's range [%g, %g] and "
                     "is locked to it, as the live node does (later such values are not "
                     "reported)" % (path, line, column, value, low, high))
        yield row, rule_base.evaluate(values)


def read_series_csv(path):
    """Yield :class:`caa_mi.controller.TickInput` from a 5 Hz time series CSV."""
    previous_t = -math.inf
    for line, row in read_csv(path, SERIES_COLUMNS, _WHAT, ReplayInputError, need_rows=True):
        t = _number(path, line, "t", row["t"])
        if t < previous_t:
            raise ReplayInputError("%s: line %d, column t: time goes backwards (%s after %s)"
                                   % (path, line, format_number(t), format_number(previous_t)))
        previous_t = t
        goal = row["goal_active"].strip()
        if goal not in ("0", "1"):
            raise ReplayInputError("%s: line %d, column goal_active: %r must be 0 or 1"
                                   % (path, line, goal))
        loa = row["loa"].strip()
        if loa not in ("0", "1", "2"):
            raise ReplayInputError("%s: line %d, column loa: %r must be 0 (stop), 1 (teleop) "
                                   "or 2 (autonomy)" % (path, line, loa))
        yield TickInput(t=t, v_expert=_number(path, line, "v_expert", row["v_expert"]),
                        v_cmd=_number(path, line, "v_cmd", row["v_cmd"]),
                        goal_active=goal == "1", loa=int(loa),
                        availability=_number(path, line, "availability", row["availability"],
                                             allow_empty=True))


def write_series_csv(path, inputs):
    """Write :class:`caa_mi.controller.TickInput` as the time series CSV that
    :func:`read_series_csv` reads (availability None as an empty cell)."""
    with open(path, "w", encoding="utf-8") as stream:
        stream.write(",".join(SERIES_COLUMNS) + "\n")
        for inp in inputs:
            stream.write(",".join([
                format_number(inp.t), format_number(inp.v_expert), format_number(inp.v_cmd),
                "1" if inp.goal_active else "0", str(int(inp.loa)),
                "" if inp.availability is None else format_number(inp.availability)]) + "\n")


def read_bag_series(path, rate=5.0, topics=None, timeouts=None):
    """Yield :class:`TickInput` sampled at ``rate`` Hz from a bag, t relative to its start.

    topics: overrides of :data:`DEFAULT_BAG_TOPICS`; a name matches with or without its
    leading slash. A bag that cannot be opened or read raises ReplayInputError
    (:func:`caa_mi.bag_io.open_bag`, :func:`caa_mi.bag_io.damaged_bag`).
    """
    wanted = dict(DEFAULT_BAG_TOPICS, **(topics or {}))
    with open_bag(path, ReplayInputError) as bag:
        present = bag.get_type_and_topic_info().topics
        resolved = {}
        for key, name in wanted.items():
            for candidate in (name, "/" + name.lstrip("/")):
                if candidate in present:
                    resolved[candidate] = key
                    if present[candidate].msg_type != BAG_TOPIC_TYPES[key]:
                        raise ReplayInputError(
                            "%s: topic %s holds %s; expected %s (name another topic with "
                            "--topic %s=TOPIC)" % (path, candidate, present[candidate].msg_type,
                                                   BAG_TOPIC_TYPES[key], key))
        needed = ("v_expert", "v_cmd", "goal_status", "loa")
        missing = [wanted[k] for k in needed if k not in resolved.values()]
        if missing:
            raise ReplayInputError("%s: the bag has no topic %s (it has: %s)"
                                   % (path, ", ".join(missing), ", ".join(sorted(present)) or
                                      "nothing"))
        try:
            yield from _sample_bag(bag, resolved, rate, timeouts)
        except ReplayInputError:
            raise
        except Exception as error:  # rosbag, genpy and struct errors on damaged records
            raise damaged_bag(path, error, ReplayInputError) from None


def _sample_bag(bag, resolved, rate, timeouts):
    """The TickInputs of ``bag``'s ``resolved`` topics (name -> key) at ``rate`` Hz."""
    sampler = TickSampler(timeouts or SamplerTimeouts())
    period = 1.0 / rate
    start = None
    next_tick = None
    for topic, message, stamp in bag.read_messages(topics=list(resolved)):
        now = stamp.to_sec()
        if start is None:
            start = next_tick = now
        while next_tick < now:
            yield _relative(sampler.sample(next_tick), start)
            next_tick += period
        key = resolved[topic]
        if key in ("v_expert", "v_cmd"):
            sampler.set_command(getattr(sampler, key), message.linear.x, now)
        elif key == "goal_status":
            sampler.set_goal_statuses([s.status for s in message.status_list], now)
        elif key == "loa":
            sampler.loa.set(int(message.level), now)
        else:
            sampler.set_availability(message.state, message.cognitive_availability, now)
    if start is not None:
        yield _relative(sampler.sample(next_tick), start)


def _relative(inp, start):
    inp.t -= start
    return inp


@dataclass
class SeriesRow:
    """One output row of a time-series replay."""

    t: float
    error: float
    error_average: float
    output: float
    rule: int
    switch: bool
    lockout: float

    def cells(self):
        """The row as CSV cells in :data:`SERIES_OUTPUT_COLUMNS` order."""
        return [format_number(getattr(self, c)) for c in SERIES_OUTPUT_COLUMNS]


def replay_series(inputs, rule_base, fallback, parameters=None):
    """Run the controller over ``inputs`` (TickInput); yield a :class:`SeriesRow` per tick."""
    controller = MixedInitiativeController(rule_base, fallback, parameters)
    for inp in inputs:
        r = controller.tick(inp)
        yield SeriesRow(t=r.t, error=r.error, error_average=r.error_average, output=r.output,
                        rule=r.rule, switch=r.switch, lockout=r.lockout_remaining)
