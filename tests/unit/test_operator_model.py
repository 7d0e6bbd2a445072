"""The simulated operator (caa_mi_sim.operator_model): its population, its profiles and its
behaviour, driven with hand-made observations in simulated time (no ROS)."""
import dataclasses
import math
import os

import pytest
import yaml

from caa_mi.loa import Level
from caa_mi.signals import GOAL_STATUS_ABORTED, GOAL_STATUS_ACTIVE
from caa_mi.teleop import apply_deadzone
from caa_mi_experiment.secondary_task import MIRRORED, SAME
from caa_mi_sim.operator_model import (CHANCE, Action, ActionKind, Observation, Phase,
                                       Question, SimulatedOperator, StickMapping,
                                       answer_accuracy, median_response_time)
from caa_mi_sim.operator_profile import (SHIPPED_POPULATIONS, OperatorProfile, PopulationError,
                                         check_profile, draw_profile, load_population,
                                         parse_population, population_path, profile_from_yaml,
                                         profile_to_yaml)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
POPULATION = os.path.join(ROOT, "src", "caa_mi_sim", "config", "operator_population.yaml")
#: Every population the package ships: the default (fitted) one and the named ones.
SHIPPED = [POPULATION] + [population_path(name) for name in SHIPPED_POPULATIONS]

RANGED = [f.name for f in dataclasses.fields(OperatorProfile)
          if f.name not in ("participant", "secondary_side")]
PROBABILITIES = ["autonomy_preference", "handover_probability", "takeover_probability",
                 "accuracy", "glance_probability", "attention_pull"]
NON_NEGATIVE = ["stick_noise", "answer_time_spread", "yaw_wander", "measurement_noise",
                "dropout_rate", "accuracy_loss"]
POSITIVE = [n for n in RANGED if n not in PROBABILITIES + NON_NEGATIVE + ["yaw_offset"]]

DT = 0.05  # s: the joystick's 20 Hz
DEADZONE = StickMapping().deadzone


def population():
    return load_population(POPULATION)


def raw_population():
    with open(POPULATION, encoding="utf-8") as stream:
        return yaml.safe_load(stream)


# --- the population ---------------------------------------------------------------------------

@pytest.mark.parametrize("path", SHIPPED, ids=os.path.basename)
def test_population_file_parses_with_a_range_for_every_parameter(path):
    ranges = load_population(path)
    assert set(ranges) == set(RANGED) | {"secondary_left"}
    for name in RANGED:
        low, high = ranges[name]
        assert low <= high, name
    assert 0 <= ranges["secondary_left"] <= 1


def test_a_shipped_population_is_found_by_its_name_and_a_path_as_it_is(tmp_path):
    assert population_path("") == POPULATION
    assert population_path("uncalibrated").endswith("operator_population_uncalibrated.yaml")
    assert os.path.isfile(population_path("uncalibrated"))
    assert population_path("mine.yaml") == "mine.yaml"
    # A file in the working directory named like a shipped population is that file.
    here = os.getcwd()
    try:
        os.chdir(tmp_path)
        (tmp_path / "uncalibrated").write_text("")
        assert population_path("uncalibrated") == "uncalibrated"
    finally:
        os.chdir(here)


def test_the_default_profile_is_a_member_of_the_uncalibrated_population():
    """OperatorProfile's defaults are a typical person of the hand-drawn ranges (the fitted
    default population moved some of them)."""
    ranges = load_population(population_path("uncalibrated"))
    default = OperatorProfile()
    for name in RANGED:
        low, high = ranges[name]
        assert low <= getattr(default, name) <= high, name


@pytest.mark.parametrize("path", SHIPPED, ids=os.path.basename)
@pytest.mark.parametrize("end", [0, 1])
def test_both_ends_of_every_range_are_valid_profiles(end, path):
    ranges = load_population(path)
    values = {name: ranges[name][end] for name in RANGED}
    check_profile(OperatorProfile(**values))


def test_population_rejects_an_unknown_parameter_by_name():
    data = raw_population()
    data["patience_of_a_saint"] = [1.0, 2.0]
    with pytest.raises(PopulationError, match="patience_of_a_saint"):
        parse_population(data, "pop.yaml")


@pytest.mark.parametrize("name", ["lookahead", "accuracy", "secondary_left"])
def test_population_rejects_a_missing_parameter_by_name(name):
    data = raw_population()
    del data[name]
    with pytest.raises(PopulationError, match=name):
        parse_population(data, "pop.yaml")


@pytest.mark.parametrize("value", [[2.0, 1.0], ["fast", 1.0], [1.0], [1.0, 2.0, 3.0], 1.5,
                                   None, [1.0, float("nan")], [0.0, float("inf")], "1, 2"])
def test_population_rejects_a_malformed_range_by_name(value):
    data = raw_population()
    data["count_time"] = value
    with pytest.raises(PopulationError, match="count_time") as error:
        parse_population(data, "pop.yaml")
    assert "pop.yaml" in str(error.value)


@pytest.mark.parametrize("value", [1.5, -0.1, [0.2, 0.8], "half"])
def test_population_rejects_a_secondary_left_that_is_not_a_probability(value):
    data = raw_population()
    data["secondary_left"] = value
    with pytest.raises(PopulationError, match="secondary_left"):
        parse_population(data, "pop.yaml")


def test_population_must_be_a_mapping():
    with pytest.raises(PopulationError, match="pop.yaml"):
        parse_population([[0.7, 1.0]], "pop.yaml")
    assert issubclass(PopulationError, ValueError)


def test_load_population_names_an_unreadable_or_invalid_file(tmp_path):
    missing = str(tmp_path / "nope.yaml")
    with pytest.raises(PopulationError, match="nope.yaml"):
        load_population(missing)
    bad = tmp_path / "bad.yaml"
    bad.write_text("drive_speed: [0.7, 1.0\n")
    with pytest.raises(PopulationError, match="bad.yaml"):
        load_population(str(bad))


# --- drawing participants -------------------------------------------------------------------

def test_draw_profile_is_repeatable():
    assert draw_profile(population(), 7, 3) == draw_profile(population(), 7, 3)


def test_different_participants_and_population_seeds_differ():
    ranges = population()
    first = draw_profile(ranges, 1)
    assert draw_profile(ranges, 2) != first
    assert draw_profile(ranges, 1, population_seed=1) != first
    # Not merely one field: the people are different people.
    other = dataclasses.asdict(draw_profile(ranges, 2))
    mine = dataclasses.asdict(first)
    assert sum(other[n] != mine[n] for n in RANGED) > len(RANGED) // 2


def test_drawn_values_lie_inside_their_ranges():
    ranges = population()
    sides = set()
    for participant in range(1, 41):
        profile = draw_profile(ranges, participant)
        assert profile.participant == participant
        for name in RANGED:
            low, high = ranges[name]
            assert low <= getattr(profile, name) <= high, (participant, name)
        sides.add(profile.secondary_side)
    assert sides == {-1.0, 1.0}  # secondary_left 0.5: both sides over 40 people


@pytest.mark.parametrize("left,side", [(1.0, 1.0), (0.0, -1.0)])
def test_secondary_left_decides_the_side(left, side):
    ranges = dict(population(), secondary_left=left)
    assert {draw_profile(ranges, p).secondary_side for p in range(1, 21)} == {side}


# --- profiles as YAML ----------------------------------------------------------------------------

@pytest.mark.parametrize("participant", [1, 2, 17])
def test_profile_yaml_round_trip(participant):
    profile = draw_profile(population(), participant)
    text = profile_to_yaml(profile)
    assert yaml.safe_load(text) == dataclasses.asdict(profile)
    assert profile_from_yaml(text) == profile


def test_profile_from_yaml_rejects_an_unknown_parameter_by_name():
    text = profile_to_yaml(OperatorProfile()) + "bravery: 0.9\n"
    with pytest.raises(ValueError, match="bravery"):
        profile_from_yaml(text, "participant.yaml")


@pytest.mark.parametrize("value", ["fast", "[1, 2]", "{a: 1}", "null"])
def test_profile_from_yaml_rejects_a_non_number(value):
    data = profile_to_yaml(OperatorProfile()).replace("drive_speed: 0.85",
                                                     "drive_speed: %s" % value)
    assert value in data
    with pytest.raises(ValueError, match="participant.yaml"):
        profile_from_yaml(data, "participant.yaml")


@pytest.mark.parametrize("text", ["- 1\n- 2\n", "just words", "drive_speed: [0.7\n"])
def test_profile_from_yaml_rejects_what_is_not_a_mapping(text):
    with pytest.raises(ValueError, match="participant.yaml"):
        profile_from_yaml(text, "participant.yaml")


def test_profile_from_yaml_checks_the_ranges():
    text = profile_to_yaml(dataclasses.replace(OperatorProfile(), accuracy=1.5))
    with pytest.raises(ValueError, match="accuracy"):
        profile_from_yaml(text)


# --- check_profile ---------------------------------------------------------------------------

def test_the_default_profile_is_valid():
    assert check_profile(OperatorProfile()) == OperatorProfile()


@pytest.mark.parametrize("name", PROBABILITIES)
@pytest.mark.parametrize("value", [-0.01, 1.01])
def test_check_profile_rejects_a_probability_outside_0_1(name, value):
    with pytest.raises(ValueError, match=name):
        check_profile(dataclasses.replace(OperatorProfile(), **{name: value}))
    check_profile(dataclasses.replace(OperatorProfile(), **{name: 0.0}))
    check_profile(dataclasses.replace(OperatorProfile(), **{name: 1.0}))


@pytest.mark.parametrize("name", NON_NEGATIVE)
def test_check_profile_rejects_a_negative_spread(name):
    with pytest.raises(ValueError, match=name):
        check_profile(dataclasses.replace(OperatorProfile(), **{name: -0.1}))
    check_profile(dataclasses.replace(OperatorProfile(), **{name: 0.0}))


@pytest.mark.parametrize("name", POSITIVE)
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_check_profile_rejects_a_non_positive_quantity(name, value):
    with pytest.raises(ValueError, match=name):
        check_profile(dataclasses.replace(OperatorProfile(), **{name: value}))


@pytest.mark.parametrize("name", ["drive_speed", "yaw_offset", "accuracy", "stick_noise"])
@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_check_profile_rejects_a_non_finite_value(name, value):
    with pytest.raises(ValueError, match=name):
        check_profile(dataclasses.replace(OperatorProfile(), **{name: value}))


@pytest.mark.parametrize("side", [0.0, 0.5, 2.0, -2.0])
def test_check_profile_rejects_a_secondary_side_other_than_plus_minus_one(side):
    with pytest.raises(ValueError, match="secondary_side"):
        check_profile(dataclasses.replace(OperatorProfile(), secondary_side=side))


def test_the_operator_checks_its_profile():
    with pytest.raises(ValueError, match="reaction_time"):
        SimulatedOperator(dataclasses.replace(OperatorProfile(), reaction_time=0.0), [], 1.0)


# --- behaviour ---------------------------------------------------------------------------

def profile(**overrides):
    """A deterministic operator: no stick noise, no dropouts, a still head."""
    values = dict(stick_noise=0.0, dropout_rate=0.0, yaw_wander=0.0, measurement_noise=0.0,
                  yaw_offset=0.0, answer_time_spread=0.0, reaction_time=0.5,
                  glance_probability=0.0, attention_pull=0.0)
    values.update(overrides)
    return check_profile(dataclasses.replace(OperatorProfile(), **values))


def straight_plan(x0=0.0, y0=0.0, heading=0.0, length=10.0):
    return [(x0 + d * math.cos(heading), y0 + d * math.sin(heading))
            for d in [0.25 * i for i in range(int(length / 0.25) + 1)]]


class Harness:
    """Steps the operator at 20 Hz with what the display shows (``shown``, changed freely
    between runs), calling head_pose each step; ``follow`` makes the shown level follow
    the operator's button presses, as the mixer would."""

    def __init__(self, operator, follow=False, **shown):
        self.op = operator
        self.k = 0
        self.follow = follow
        self.shown = dict(started=True, pose=(0.0, 0.0, 0.0), level=Level.AUTONOMY,
                          goal_status=GOAL_STATUS_ACTIVE)
        self.shown.update(shown)
        self.log = []  # (t, action, (face_found, yaw))

    @property
    def t(self):
        return self.k * DT

    def run(self, duration):
        ticks = []
        for _ in range(int(round(duration / DT))):
            self.k += 1
            action = self.op.step(Observation(t=self.t, **self.shown))
            head = self.op.head_pose(self.t)
            if self.follow and action.button is not None:
                self.shown["level"] = action.button
            ticks.append((self.t, action, head))
        self.log += ticks
        return ticks


def goals(ticks):
    return [(t, a.goal) for t, a, _ in ticks if a.goal is not None]


def buttons(ticks):
    return [(t, a.button) for t, a, _ in ticks if a.button is not None]


def answers(ticks):
    return [(t, a.answer) for t, a, _ in ticks if a.answer is not None]


def operator(waypoints=(("A", 10.0, 0.0), ("B", 10.0, 8.0)), radius=1.0, seed=0, **overrides):
    return SimulatedOperator(profile(**overrides), list(waypoints), radius, seed=seed)


def test_nothing_happens_before_the_start():
    op = operator(autonomy_preference=0.0)
    h = Harness(op, started=False, level=Level.AUTONOMY, secondary_active=True,
                question=Question(1, SAME))
    ticks = h.run(10.0)
    assert all(a == Action() for _, a, _ in ticks)
    h.shown["started"] = True
    h.shown["secondary_active"] = False
    start = h.t
    ticks = h.run(3.0)
    clicks = goals(ticks)
    # The reaction counts from the start, not from the operator's creation.
    assert len(clicks) == 1 and clicks[0][0] >= start + op.profile.reaction_time


def test_at_the_start_it_clicks_the_first_waypoint_after_its_reaction_time():
    op = operator(reaction_time=0.8, autonomy_preference=1.0)
    h = Harness(op, pose=(0.0, 0.0, 0.0), level=Level.AUTONOMY)
    ticks = h.run(5.0)
    clicks = goals(ticks)
    assert len(clicks) == 1
    t, (x, y, yaw) = clicks[0]
    assert 0.8 <= t <= 0.8 + 2 * DT + 1e-9
    assert (x, y) == (10.0, 0.0)
    assert yaw == pytest.approx(0.0)
    # The goal's heading points from the robot at the waypoint.
    op = operator(waypoints=[("A", 0.0, 5.0)], autonomy_preference=1.0)
    (_, goal), = goals(Harness(op, level=Level.AUTONOMY).run(3.0))
    assert goal[2] == pytest.approx(math.pi / 2)


@pytest.mark.parametrize("preference,shown,pressed", [
    (0.0, Level.AUTONOMY, Level.TELEOP),
    (1.0, Level.TELEOP, Level.AUTONOMY),
    (0.0, Level.TELEOP, None),
    (1.0, Level.AUTONOMY, None),
])
def test_at_the_start_it_presses_the_legs_level_when_another_is_shown(preference, shown,
                                                                         pressed):
    op = operator(autonomy_preference=preference, reaction_time=0.6)
    ticks = Harness(op, level=shown, plan=straight_plan()).run(5.0)
    presses = buttons(ticks)
    if pressed is None:
        assert presses == []
    else:
        assert [b for _, b in presses] == [pressed]
        assert 0.6 <= presses[0][0] <= 0.6 + 2 * DT + 1e-9


def teleop_axes(plan, front_clearance=math.inf, pose=(0.0, 0.0, 0.0), seconds=2.0):
    op = operator(autonomy_preference=0.0)
    h = Harness(op, level=Level.TELEOP, pose=pose, plan=plan, front_clearance=front_clearance)
    ticks = h.run(seconds)
    _, action, _ = ticks[-1]
    return action.linear_axis, action.angular_axis


def test_in_teleop_with_a_straight_plan_it_pushes_forward():
    linear, angular = teleop_axes(straight_plan())
    assert linear > DEADZONE + 0.3
    assert linear <= 1.0
    # Past the deadzone, the teleop node reads the profile's drive speed.
    assert apply_deadzone(linear, DEADZONE) == pytest.approx(OperatorProfile().drive_speed)
    assert abs(angular) < 1e-9


def test_in_teleop_it_steers_toward_a_target_on_its_left():
    linear, angular = teleop_axes(straight_plan(heading=math.pi / 4))
    assert angular > DEADZONE
    assert linear > DEADZONE  # a moderate turn: still moving
    linear, angular = teleop_axes(straight_plan(heading=-math.pi / 4))
    assert angular < -DEADZONE


def test_with_a_turn_behind_it_it_turns_on_the_spot():
    linear, angular = teleop_axes(straight_plan(heading=math.pi * 0.9))
    assert linear == 0.0
    assert angular > DEADZONE


def test_without_a_plan_it_drives_at_the_waypoint():
    linear, angular = teleop_axes(None, pose=(0.0, -3.0, 0.0))  # waypoint A on its left
    assert linear > DEADZONE
    assert angular > DEADZONE


def test_an_obstacle_close_ahead_stops_the_push_forward():
    open_linear, _ = teleop_axes(straight_plan())
    open_speed = apply_deadzone(open_linear, DEADZONE)
    near_linear, _ = teleop_axes(straight_plan(), front_clearance=0.5)
    # At 0.5 m the model only creeps (a ninth of its speed); at 0.45 m it pushes nothing;
    # closer, it backs off.
    assert apply_deadzone(near_linear, DEADZONE) < 0.15 * open_speed
    linear, _ = teleop_axes(straight_plan(), front_clearance=0.45)
    assert linear == 0.0
    linear, _ = teleop_axes(straight_plan(), front_clearance=0.3)
    assert apply_deadzone(linear, DEADZONE) < 0.0
    middle_linear, _ = teleop_axes(straight_plan(), front_clearance=0.7)
    assert apply_deadzone(near_linear, DEADZONE) < apply_deadzone(middle_linear, DEADZONE) \
        < open_speed


@pytest.mark.parametrize("left,right,sign", [(3.0, 0.8, 1.0), (0.8, 3.0, -1.0)])
def test_blocked_ahead_it_turns_toward_the_more_open_side(left, right, sign):
    op = operator(autonomy_preference=0.0)
    h = Harness(op, level=Level.TELEOP, plan=straight_plan(), front_clearance=0.5,
                left_clearance=left, right_clearance=right)
    _, action, _ = h.run(2.0)[-1]
    assert sign * action.angular_axis > DEADZONE
    # Not blocked (clear ahead), the same sides do not make it turn off its straight plan.
    h.shown["front_clearance"] = math.inf
    _, action, _ = h.run(1.0)[-1]
    assert action.angular_axis == 0.0


def test_arriving_it_stops_counts_then_clicks_the_next_waypoint():
    count_time, reaction = 4.0, 0.5
    op = operator(waypoints=[("A", 3.0, 0.0), ("B", 3.0, 6.0)], radius=1.0,
                  autonomy_preference=0.0, count_time=count_time, reaction_time=reaction)
    h = Harness(op, level=Level.TELEOP, pose=(0.0, 0.0, 0.0), plan=straight_plan(length=3.0))
    ticks = h.run(2.0)
    assert [g[:2] for _, g in goals(ticks)] == [(3.0, 0.0)]
    assert ticks[-1][1].linear_axis > DEADZONE
    h.shown["pose"] = (2.2, 0.0, 0.0)  # within the radius of A
    arrived = h.t
    ticks = h.run(count_time * 1.3 + reaction + 1.0)
    clicks = goals(ticks)
    assert len(clicks) == 1
    t, goal = clicks[0]
    assert goal[:2] == (3.0, 6.0)
    assert goal[2] == pytest.approx(math.atan2(6.0, 0.8))
    elapsed = t - arrived
    assert count_time * 0.7 + reaction - 1e-9 <= elapsed <= count_time * 1.3 + reaction + 2 * DT
    # Standing still while counting, though the plan ahead is still drawn.
    assert all(a.linear_axis == 0.0 and a.angular_axis == 0.0
               for tick, a, _ in ticks if tick < arrived + count_time * 0.7)
    # Then it drives to B (on its left).
    h.shown["plan"] = None
    _, action, _ = h.run(1.0)[-1]
    assert action.angular_axis > DEADZONE


def test_after_the_last_waypoint_it_is_done():
    op = operator(waypoints=[("A", 3.0, 0.0)], autonomy_preference=1.0, count_time=2.0)
    h = Harness(op, level=Level.AUTONOMY)
    h.run(2.0)
    h.shown["pose"] = (3.0, 0.2, 0.0)
    ticks = h.run(10.0)
    assert goals(ticks) == [] and buttons(ticks) == []
    h.shown.update(level=Level.TELEOP, pose=(0.0, 0.0, 0.0), plan=straight_plan())
    assert all(a == Action() for _, a, _ in h.run(3.0))


def test_the_phases_run_a_leg_and_a_count_per_waypoint_in_order_then_done():
    op = operator(waypoints=[("A", 3.0, 0.0), ("B", 3.0, 6.0)], autonomy_preference=1.0,
                  count_time=2.0)
    h = Harness(op, started=False, level=Level.AUTONOMY)
    phases = [op.phase]

    def run(seconds):
        for _ in range(int(round(seconds / DT))):
            h.run(DT)
            if op.phase is not phases[-1]:
                phases.append(op.phase)

    run(1.0)
    h.shown["started"] = True
    run(2.0)
    h.shown["pose"] = (3.0, 0.2, 0.0)  # at A
    run(4.0)
    h.shown["pose"] = (3.0, 5.8, 0.0)  # at B
    run(4.0)
    assert phases == [Phase.WAITING, Phase.LEG, Phase.COUNTING, Phase.LEG, Phase.COUNTING,
                      Phase.DONE]


def test_an_aborted_goal_is_clicked_again_at_most_every_five_seconds():
    op = operator(autonomy_preference=1.0, reaction_time=0.5)
    h = Harness(op, level=Level.AUTONOMY, goal_status=GOAL_STATUS_ABORTED)
    clicks = goals(h.run(23.0))
    assert len(clicks) >= 4
    assert all(g[:2] == (10.0, 0.0) for _, g in clicks)
    intervals = [b[0] - a[0] for a, b in zip(clicks, clicks[1:])]
    assert all(5.0 <= dt <= 5.0 + 0.5 + 3 * DT for dt in intervals), intervals
    # A goal that stays active is clicked only once.
    op = operator(autonomy_preference=1.0)
    assert len(goals(Harness(op, level=Level.AUTONOMY, goal_status=GOAL_STATUS_ACTIVE)
                     .run(23.0))) == 1


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_stalled_robot_in_autonomy_is_taken_over(seed):
    op = operator(autonomy_preference=1.0, takeover_probability=1.0, stall_patience=3.0,
                  reaction_time=0.5, seed=seed)
    h = Harness(op, level=Level.AUTONOMY, speed=0.0, goal_status=GOAL_STATUS_ACTIVE)
    presses = buttons(h.run(10.0))
    # The harness does not switch: a press that changes nothing is pressed again later.
    assert {b for _, b in presses} == {Level.TELEOP}
    assert 3.0 + 0.5 <= presses[0][0] <= 3.0 + 0.5 + 4 * DT


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_with_takeover_probability_zero_it_never_takes_over(seed):
    op = operator(autonomy_preference=1.0, takeover_probability=0.0, stall_patience=3.0,
                  seed=seed)
    h = Harness(op, level=Level.AUTONOMY, speed=0.0, goal_status=GOAL_STATUS_ACTIVE)
    assert buttons(h.run(40.0)) == []


def test_a_long_stall_makes_it_decide_again_until_it_takes_over():
    # Half a chance at each decision: over a minute's stall (12 decisions) it takes over.
    op = operator(autonomy_preference=1.0, takeover_probability=0.5, stall_patience=5.0,
                  seed=4)
    h = Harness(op, level=Level.AUTONOMY, speed=0.0, goal_status=GOAL_STATUS_ACTIVE)
    presses = buttons(h.run(60.0))
    assert presses and {b for _, b in presses} == {Level.TELEOP}
    assert presses[0][0] > 10.0  # seed 4 declines at the first decision, takes over later


@pytest.mark.parametrize("side", ["left", "right"])
def test_it_does_not_turn_into_a_side_that_is_right_there(side):
    op = operator(autonomy_preference=0.0)
    pose = (0.0, 3.0, 0.0) if side == "right" else (0.0, -3.0, 0.0)  # A at (3, 0)
    h = Harness(op, level=Level.TELEOP, pose=pose, plan=None,
                **{side + "_clearance": 0.3})
    _, action, _ = h.run(2.0)[-1]
    assert action.angular_axis == 0.0


def test_teleop_without_progress_hands_the_robot_to_autonomy():
    op = operator(autonomy_preference=0.0, stall_patience=3.0, reaction_time=0.5)
    h = Harness(op, level=Level.TELEOP, plan=straight_plan())  # the robot never gets closer
    presses = buttons(h.run(11.0))
    assert presses == []
    presses = buttons(h.run(3.0))
    assert [b for _, b in presses] == [Level.AUTONOMY]
    assert 12.0 + 0.5 <= presses[0][0] <= 12.0 + 0.5 + 8 * DT + 1.0


def test_handing_over_for_lack_of_progress_gives_autonomy_its_patience():
    op = operator(autonomy_preference=1.0, takeover_probability=1.0, stall_patience=3.0,
                  reaction_time=0.5)
    # A stall in autonomy first: it takes over...
    h = Harness(op, level=Level.AUTONOMY, plan=straight_plan(), goal_status=GOAL_STATUS_ACTIVE)
    assert [b for _, b in buttons(h.run(5.0))][:1] == [Level.TELEOP]
    h.shown["level"] = Level.TELEOP  # ...drives without getting closer, and hands back
    handed = buttons(h.run(14.0))
    assert [b for _, b in handed] == [Level.AUTONOMY]
    h.shown["level"] = Level.AUTONOMY  # the mixer switched; the robot still does not move
    back = buttons(h.run(10.0))
    assert back and back[0][1] == Level.TELEOP
    assert back[0][0] - handed[0][0] >= 3.0  # not at once: autonomy had stall_patience


def test_a_moving_robot_is_not_taken_over():
    op = operator(autonomy_preference=1.0, takeover_probability=1.0, stall_patience=3.0)
    h = Harness(op, level=Level.AUTONOMY, speed=0.5, goal_status=GOAL_STATUS_ACTIVE)
    assert buttons(h.run(20.0)) == []
    # Stalls shorter than the patience, each ended by motion, are not taken over either.
    for _ in range(4):
        h.shown["speed"] = 0.0
        assert buttons(h.run(2.5)) == []
        h.shown["speed"] = 0.5
        assert buttons(h.run(1.0)) == []


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_secondary_task_in_teleop_hands_over_then_looks_away(side):
    reaction = 0.5
    op = operator(autonomy_preference=0.0, handover_probability=1.0, reaction_time=reaction,
                  secondary_yaw=50.0, secondary_side=side, head_turn_time=0.3)
    h = Harness(op, follow=True, level=Level.TELEOP, plan=straight_plan())
    ticks = h.run(3.0)
    assert ticks[-1][1].linear_axis > DEADZONE
    assert all(found and abs(yaw) < 1.0 for _, _, (found, yaw) in ticks)
    h.shown["secondary_active"] = True
    began = h.t
    ticks = h.run(4.0)
    presses = buttons(ticks)
    assert [b for _, b in presses] == [Level.AUTONOMY]
    assert began + reaction <= presses[0][0] <= began + reaction + 2 * DT
    target = side * 50.0
    late = [(t, head) for t, _, head in ticks if t >= began + 2.5]
    assert late and all(found and abs(yaw - target) < 2.0 for _, (found, yaw) in late)
    away = [a for t, a, _ in ticks if t >= began + reaction + 0.5 + DT]
    assert away and all(a.linear_axis == 0.0 and a.angular_axis == 0.0 for a in away)
    # Looking away, it keeps its hands off the stick even if teleop is shown.
    h.follow = False
    h.shown["level"] = Level.TELEOP
    assert all(a.linear_axis == 0.0 and a.angular_axis == 0.0 for _, a, _ in h.run(2.0))


def test_at_the_secondary_tasks_start_it_decides_to_hand_over_before_it_looks_away():
    op = operator(autonomy_preference=0.0, handover_probability=1.0, reaction_time=0.5)
    h = Harness(op, level=Level.TELEOP, plan=straight_plan())
    h.run(2.0)
    assert op.pending == []  # the first goal clicked, nothing left to do
    h.shown["secondary_active"] = True
    h.run(DT)
    (press_at, *press), (look_at, *look) = op.pending
    assert press == [ActionKind.BUTTON, Level.AUTONOMY]
    assert look == [ActionKind.ATTEND_SECONDARY, None]
    assert press_at < look_at  # the press is seen to take before the eyes leave


def test_without_handover_it_looks_away_in_teleop_without_pressing():
    reaction = 0.5
    op = operator(autonomy_preference=0.0, handover_probability=0.0, reaction_time=reaction)
    h = Harness(op, level=Level.TELEOP, plan=straight_plan())
    h.run(2.0)
    h.shown["secondary_active"] = True
    seen = h.t + DT
    ticks = h.run(4.0)
    assert buttons(ticks) == []
    assert ticks[-1][2][1] > 40.0
    # Driving until it turns away, its hands off the stick from that instant on.
    turned = seen + reaction - 1e-9
    assert all(a.linear_axis > DEADZONE for t, a, _ in ticks if t < turned)
    assert all(a.linear_axis == 0.0 and a.angular_axis == 0.0
               for t, a, _ in ticks if t >= turned)


def question_run(op, accuracy_questions, pose=(0.0, 0.0, 0.0), level=Level.AUTONOMY,
                 blank=1.0):
    """Show questions one after the other (each until answered, then a blank); return the
    times each was shown and answered, and the answers."""
    h = Harness(op, pose=pose, level=level)
    h.run(1.0)
    h.shown["secondary_active"] = True
    shown, answered = [], []
    for qid, correct, *rotation in accuracy_questions:
        h.shown["question"] = Question(qid, correct, *rotation)
        shown.append(h.t)
        for _ in range(int(30.0 / DT)):
            (t, action, _), = h.run(DT)
            if action.answer is not None:
                answered.append((t, action.answer))
                break
        h.shown["question"] = None if qid % 2 else Question(0, SAME)  # both blanks
        h.run(blank)
    return h, shown, answered


QUESTIONS = [(1, SAME), (2, MIRRORED), (3, MIRRORED), (4, SAME)]


@pytest.mark.parametrize("accuracy", [1.0, 0.0])
def test_it_answers_each_question_after_its_answer_time(accuracy):
    answer_time, reaction = 3.0, 0.5
    op = operator(autonomy_preference=1.0, accuracy=accuracy, answer_base_time=answer_time,
                  reaction_time=reaction)
    _, shown, answered = question_run(op, QUESTIONS)
    assert [a[0] for _, a in answered] == [q for q, _ in QUESTIONS]
    for (qid, correct), (_, (aid, answer)) in zip(QUESTIONS, answered):
        assert aid == qid
        assert answer == (correct if accuracy else (MIRRORED if correct == SAME else SAME))
    # The first waits for the turn to the secondary screen.
    assert answered[0][0] - shown[0] == pytest.approx(reaction + answer_time, abs=3 * DT)
    for start, (t, _) in zip(shown[1:], answered[1:]):
        assert t - start == pytest.approx(answer_time, abs=2 * DT)


def test_the_response_time_rises_linearly_with_the_rotation_angle():
    """Shepard and Metzler's line: base time plus angle over the rotation rate, the angle
    taken the shorter way round (270 deg is 90 deg)."""
    base, rate = 1.5, 60.0
    op = operator(autonomy_preference=1.0, answer_base_time=base, rotation_rate=rate)
    angles = [0.0, 45.0, 90.0, 180.0, 270.0, 135.0]
    questions = [(i + 1, SAME, angle) for i, angle in enumerate(angles)]
    h = Harness(op, level=Level.AUTONOMY)
    h.run(1.0)
    h.shown["secondary_active"] = True
    h.shown["question"] = Question(0, SAME)  # the turn to the secondary screen first
    h.run(2.0)
    delays = []
    for qid, correct, angle in questions:
        h.shown["question"] = Question(qid, correct, angle)
        start = h.t
        (t, _), = answers(h.run(base + 180.0 / rate + 1.0))
        delays.append(t - start)
        h.shown["question"] = Question(0, SAME)
        h.run(1.0)
    for angle, delay in zip(angles, delays):
        shortest = min(angle, 360.0 - angle)
        assert delay == pytest.approx(base + shortest / rate, abs=2 * DT)
        assert median_response_time(op.profile, angle) == pytest.approx(base + shortest / rate)


def test_accuracy_falls_with_the_rotation_angle_and_never_below_chance():
    p = profile(accuracy=0.95, accuracy_loss=0.3)
    assert [answer_accuracy(p, a) for a in (0.0, 90.0, 180.0, 270.0)] == pytest.approx(
        [0.95, 0.80, 0.65, 0.80])
    assert answer_accuracy(profile(accuracy=0.9, accuracy_loss=1.0), 180.0) == CHANCE
    # A person below chance (a test's accuracy 0) stays there rather than being raised.
    assert answer_accuracy(profile(accuracy=0.0, accuracy_loss=0.2), 90.0) == 0.0

    def right_fraction(angle, n=300):
        op = operator(autonomy_preference=1.0, accuracy=1.0, accuracy_loss=0.4,
                      answer_base_time=0.5, rotation_rate=1000.0)
        _, _, answered = question_run(
            op, [(i + 1, SAME, angle) for i in range(n)], blank=0.1)
        assert len(answered) == n
        return sum(answer == SAME for _, (_, answer) in answered) / n

    assert right_fraction(0.0) == 1.0
    assert 0.5 < right_fraction(180.0) < 0.7  # 0.6 expected; 0.028 its binomial SD


def test_each_question_is_answered_once():
    op = operator(autonomy_preference=1.0, answer_base_time=2.0)
    h = Harness(op, level=Level.AUTONOMY)
    h.run(1.0)
    h.shown.update(secondary_active=True, question=Question(5, SAME))
    # Still shown long after the answer (the presenter has not blanked it yet): not again.
    assert [a for _, a in answers(h.run(12.0))] == [(5, SAME)]
    h.shown["question"] = Question(6, MIRRORED)
    assert [a for _, a in answers(h.run(4.0))] == [(6, MIRRORED)]


def test_only_time_looking_at_the_secondary_screen_counts():
    answer_time, reaction = 4.0, 0.5

    def answer_delay(pull):
        op = operator(waypoints=[], autonomy_preference=1.0, answer_base_time=answer_time,
                      reaction_time=reaction, attention_pull=pull, handover_probability=0.0)
        h = Harness(op, pose=None, level=Level.AUTONOMY)
        h.run(1.0)
        h.shown.update(secondary_active=True, question=Question(1, SAME))
        h.run(reaction + 2 * DT)  # now on the secondary screen
        start = h.t
        h.run(1.0)
        h.shown["level"] = Level.TELEOP  # the display changes colour
        pulled = h.run(1.0)
        ticks = h.run(answer_time + reaction + 3.0)
        (t, answer), = answers(pulled + ticks)
        assert answer == (1, SAME)
        return t - start, pulled

    plain, pulled = answer_delay(0.0)
    assert plain == pytest.approx(answer_time, abs=2 * DT)
    delayed, pulled = answer_delay(1.0)
    # Pulled back to the main screen for reaction_time + 1 s: those seconds do not count.
    assert delayed - plain == pytest.approx(reaction + 1.0, abs=2 * DT)
    assert abs(pulled[-1][2][1]) < 5.0  # the head turned back to the main screen


def test_the_face_is_lost_beyond_dropout_yaw():
    op = operator(waypoints=[], secondary_yaw=60.0, dropout_yaw=45.0)
    h = Harness(op, pose=None, level=None)
    ticks = h.run(2.0)
    assert all(found and yaw == pytest.approx(0.0) for _, _, (found, yaw) in ticks)
    h.shown["secondary_active"] = True
    ticks = h.run(3.0)
    late = [head for t, _, head in ticks if t > ticks[0][0] + 1.5]
    assert late and all(not found and math.isnan(yaw) for found, yaw in late)
    # Back at the main screen when the task ends: the face is found again.
    h.shown["secondary_active"] = False
    ticks = h.run(2.0)
    assert ticks[-1][2][0] and abs(ticks[-1][2][1]) < 1.0


def test_dropouts_happen_at_about_their_rate():
    op = operator(waypoints=[], dropout_rate=30.0)  # one every two seconds
    h = Harness(op, pose=None, level=None)
    ticks = h.run(120.0)
    starts = sum(1 for (_, _, a), (_, _, b) in zip(ticks, ticks[1:]) if a[0] and not b[0])
    assert 30 <= starts <= 90
    quiet = operator(waypoints=[], dropout_rate=0.0)
    assert all(head[0] for _, _, head in Harness(quiet, pose=None, level=None).run(120.0))


def test_a_secondary_task_only_operator_answers_without_any_pose():
    answer_time = 2.5
    op = operator(waypoints=[], answer_base_time=answer_time, accuracy=1.0)
    h, shown, answered = question_run(op, QUESTIONS, pose=None, level=None)
    assert [a for _, a in answered] == QUESTIONS
    for start, (t, _) in zip(shown[1:], answered[1:]):
        assert t - start == pytest.approx(answer_time, abs=2 * DT)
    assert all(a.goal is None and a.button is None and a.linear_axis == 0.0
               for _, a, _ in h.log)
    assert op.phase is Phase.WAITING  # no primary task to begin


def test_the_same_seed_gives_the_same_operator():
    def trace(seed):
        op = SimulatedOperator(dataclasses.replace(OperatorProfile(), reaction_time=0.5),
                               [("A", 10.0, 0.0)], 1.0, seed=seed)
        h = Harness(op, level=Level.TELEOP, plan=straight_plan())
        return [(a.linear_axis, a.angular_axis, a.button, head) for _, a, head in h.run(5.0)]

    assert trace(3) == trace(3)
    assert trace(3) != trace(4)
