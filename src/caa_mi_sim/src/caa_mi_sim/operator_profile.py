"""A simulated participant's parameters: the :class:`OperatorProfile` that
caa_mi_sim.operator_model's SimulatedOperator acts by, the population ranges each
participant is drawn from (config/operator_population.yaml), and the profile's YAML form
(participant.yaml, caa_mi_msgs/TrialInfo.participant_yaml)."""
import math
import os
import random
from dataclasses import asdict, dataclass, fields

import yaml

from caa_mi.yaml_file import read_yaml_file
from caa_mi_experiment.trial import fitted_conditions


class PopulationError(ValueError):
    """The population file is malformed; the message names the entry."""


@dataclass
class OperatorProfile:
    """One simulated participant: every parameter of the model (units in the comments)."""

    participant: int = 1
    drive_speed: float = 0.85          # fraction of full stick on a straight
    steering_gain: float = 1.5         # rad/s of turn per rad of heading error
    lookahead: float = 1.2             # m along the plan
    stick_noise: float = 0.05          # std of the noise on each axis (fraction of full)
    reaction_time: float = 0.7         # s from seeing to acting
    count_time: float = 4.0            # s spent counting boxes at each waypoint
    autonomy_preference: float = 0.5   # probability a leg is driven in autonomy
    handover_probability: float = 0.8  # hands over to autonomy for the secondary task
    takeover_probability: float = 0.6  # takes over in teleop when autonomy stalls
    stall_patience: float = 5.0        # s of a visible stall before deciding to take over
    answer_base_time: float = 3.0      # s, median response to a pair rotated by 0 deg
    rotation_rate: float = 60.0        # deg/s of mental rotation: each deg adds 1/rate s
    answer_time_spread: float = 0.3    # log-normal sigma of the response time
    accuracy: float = 0.95             # probability an answer to a 0 deg pair is right
    accuracy_loss: float = 0.2         # ... less this per 180 deg of rotation (floor 0.5)
    secondary_yaw: float = 50.0        # deg of head yaw on the secondary screen
    secondary_side: float = 1.0        # +1: the secondary screen is on the image's left
    yaw_offset: float = 0.0            # deg, straight ahead at the main screen
    yaw_wander: float = 3.0            # deg, std of the slow wander of the head
    measurement_noise: float = 1.5     # deg, std of the vision's yaw noise per frame
    head_turn_time: float = 0.3        # s, time constant of a head turn
    dropout_yaw: float = 65.0          # deg beyond which the camera loses the face
    dropout_rate: float = 1.0          # short face dropouts per minute
    glance_probability: float = 0.25   # glances back at the main screen after an answer
    glance_duration: float = 1.0       # s of a glance back
    attention_pull: float = 0.5        # an LOA change pulls attention back


_PROBABILITIES = ("autonomy_preference", "handover_probability", "takeover_probability",
                  "accuracy", "glance_probability", "attention_pull")
_NON_NEGATIVE = ("stick_noise", "answer_time_spread", "yaw_wander", "measurement_noise",
                 "dropout_rate", "accuracy_loss")


def check_profile(profile):
    """Raise ValueError naming the first parameter of ``profile`` out of range."""
    for f in fields(OperatorProfile):
        value = getattr(profile, f.name)
        if f.name == "participant":
            continue
        if not math.isfinite(value):
            raise ValueError("operator parameter %s = %r must be finite" % (f.name, value))
        if f.name in _PROBABILITIES and not 0 <= value <= 1:
            raise ValueError("operator parameter %s = %r must be in [0, 1]" % (f.name, value))
        if f.name in _NON_NEGATIVE and value < 0:
            raise ValueError("operator parameter %s = %r must be >= 0" % (f.name, value))
        if f.name not in _PROBABILITIES + _NON_NEGATIVE + ("secondary_side", "yaw_offset") \
                and value <= 0:
            raise ValueError("operator parameter %s = %r must be > 0" % (f.name, value))
    if profile.secondary_side not in (-1.0, 1.0):
        raise ValueError("operator parameter secondary_side must be -1 or 1")
    return profile


def describe_profile(profile):
    """The participant in a few words, for the first line a trial logs."""
    return ("participant %d (drive %.2f, autonomy preference %.2f, mental rotation %.1f s + "
            "1 s per %.0f deg, accuracy %.2f less %.2f per 180 deg)"
            % (profile.participant, profile.drive_speed, profile.autonomy_preference,
               profile.answer_base_time, profile.rotation_rate, profile.accuracy,
               profile.accuracy_loss))


#: The key of a population file that records where it came from (calibrate_population's
#: fit: its objective, data, seeds and commit), not a parameter.
PROVENANCE = "provenance"


#: The populations the package ships, by name: config/operator_population_<name>.yaml,
#: and the default (fitted by calibrate_population) config/operator_population.yaml.
SHIPPED_POPULATIONS = ("uncalibrated",)
DEFAULT_POPULATION = "operator_population.yaml"


def population_path(name_or_path=""):
    """The population file of a shipped population's name (:data:`SHIPPED_POPULATIONS`),
    of a path (as it is), or of "" (the package's default, fitted one)."""
    from caa_mi_sim.paths import config_path
    if not name_or_path:
        return config_path(DEFAULT_POPULATION)
    if name_or_path in SHIPPED_POPULATIONS and not os.path.exists(name_or_path):
        return config_path("operator_population_%s.yaml" % name_or_path)
    return name_or_path


def load_population(path):
    """Read population ranges: ``name: [low, high]`` (uniform) for every profile parameter
    but participant and secondary_side (drawn as -1 or 1 with ``secondary_left``); an
    optional ``provenance`` mapping is not a parameter (:func:`population_provenance`)."""
    return parse_population(read_yaml_file(path, PopulationError), path)


def population_provenance(path):
    """The ``provenance`` mapping of the population file at ``path``, {} without one
    (caa_mi_experiment.trial.fitted_conditions reads which conditions it was fitted to)."""
    data = read_yaml_file(path, PopulationError)
    parse_population(data, path)
    return dict(data.get(PROVENANCE) or {})


def parse_population(data, source="population"):
    """Check a population mapping (see :func:`load_population`) and return its ranges."""
    if not isinstance(data, dict):
        raise PopulationError("%s: expected a mapping of parameter: [low, high]" % source)
    try:
        fitted_conditions(data.get(PROVENANCE), source)
    except ValueError as error:
        raise PopulationError(str(error)) from None
    data = {k: v for k, v in data.items() if k != PROVENANCE}
    wanted = {f.name for f in fields(OperatorProfile)} - {"participant", "secondary_side"}
    wanted.add("secondary_left")
    unknown = sorted(set(data) - wanted)
    missing = sorted(wanted - set(data))
    if unknown:
        raise PopulationError("%s: unknown parameter %s (known: %s)"
                              % (source, unknown[0], ", ".join(sorted(wanted))))
    if missing:
        raise PopulationError("%s: parameter %s has no range" % (source, missing[0]))
    ranges = {}
    for name in sorted(wanted):
        value = data[name]
        if name == "secondary_left":
            if not (isinstance(value, (int, float)) and 0 <= value <= 1):
                raise PopulationError("%s: secondary_left must be a probability in [0, 1]"
                                      % source)
            ranges[name] = float(value)
            continue
        if (not isinstance(value, list) or len(value) != 2
                or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in value)
                or value[0] > value[1]):
            raise PopulationError("%s: %s must be [low, high] with low <= high, not %r"
                                  % (source, name, value))
        ranges[name] = (float(value[0]), float(value[1]))
    return ranges


def draw_profile(population, participant, population_seed=0):
    """Draw participant ``participant`` from ``population`` (see :func:`parse_population`).

    The same participant and population seed always give the same person, whatever the
    trial's seed, so a participant is the same simulated person under both controllers.
    """
    rng = random.Random("participant-%d-%d" % (int(population_seed), int(participant)))
    values = {"participant": int(participant)}
    for f in fields(OperatorProfile):
        if f.name in ("participant", "secondary_side"):
            continue
        low, high = population[f.name]
        values[f.name] = round(rng.uniform(low, high), 4)
    values["secondary_side"] = 1.0 if rng.random() < population["secondary_left"] else -1.0
    return check_profile(OperatorProfile(**values))


def profile_to_yaml(profile):
    """The profile as YAML (participant.yaml, caa_mi_msgs/TrialInfo.participant_yaml)."""
    return yaml.safe_dump(asdict(profile), sort_keys=False)


def profile_from_yaml(text, source="participant"):
    """Read a profile written by :func:`profile_to_yaml`; ValueError names what is wrong."""
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise ValueError("%s: not valid YAML: %s" % (source, error)) from None
    if not isinstance(data, dict):
        raise ValueError("%s: expected a mapping of operator parameters" % source)
    known = {f.name: f for f in fields(OperatorProfile)}
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ValueError("%s: unknown operator parameter %s" % (source, unknown[0]))
    try:
        values = {k: (int(v) if k == "participant" else float(v)) for k, v in data.items()}
    except (TypeError, ValueError):
        raise ValueError("%s: every operator parameter must be a number" % source) from None
    return check_profile(OperatorProfile(**values))
