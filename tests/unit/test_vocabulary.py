"""One vocabulary: event names, outcomes, controllers, operators, sessions and the
secondary task's numbers are caa_mi_msgs' constants, which the Python code reads from the
message definitions (caa_mi.message_constants) instead of writing them again."""
import ast
import glob
import os

import pytest

from caa_mi.availability import AvailabilityState
from caa_mi.loa import Initiator, Level
from caa_mi.message_constants import (MessageDefinitionError, constants_with_prefix,
                                      message_constants)
from caa_mi_experiment import trial
from caa_mi_experiment.secondary_task import MIRRORED, SAME, EventType

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MESSAGES = sorted(os.path.splitext(os.path.basename(p))[0]
                  for p in glob.glob(os.path.join(ROOT, "src", "caa_mi_msgs", "msg", "*.msg")))


def generated(message):
    """genpy's class of caa_mi_msgs/MESSAGE, or a skip where the workspace is not built."""
    try:
        import caa_mi_msgs.msg as msgs
    except ImportError:
        pytest.skip("caa_mi_msgs is not built: run scripts/setup.sh and source "
                    "devel/setup.bash")
    return getattr(msgs, message)


@pytest.mark.parametrize("message", MESSAGES)
def test_the_constants_read_are_genpys(message):
    cls = generated(message)
    constants = message_constants(message)
    assert constants == {name: getattr(cls, name) for name in constants}
    # Every constant genpy made is read: an upper-case class attribute of a plain value.
    made = {name for name, value in vars(cls).items()
            if name.isupper() and isinstance(value, (int, str))}
    assert made == set(constants)


def test_the_code_takes_its_names_from_the_messages():
    assert message_constants("TrialEvent")["TRIAL_START"] == trial.TRIAL_START == "trial_start"
    assert trial.CONTROLLERS == tuple(constants_with_prefix("TrialInfo", "CONTROLLER_")[k]
                                      for k in ("MI", "CAA_MI"))
    assert {e.name: e.value for e in EventType} == {
        k: v for k, v in message_constants("SecondaryTaskEvent").items() if isinstance(v, int)}
    assert (SAME, MIRRORED) == (0, 1)
    assert [s.name for s in AvailabilityState] == ["UNKNOWN", "AVAILABLE", "UNAVAILABLE"]
    assert [(m.name, m.value) for m in Level] == [("STOP", 0), ("TELEOP", 1), ("AUTONOMY", 2)]
    assert {m.name: m.value for m in Initiator} == constants_with_prefix("LoaState",
                                                                          "INITIATOR_")
    assert [m.name for m in Initiator] == ["SYSTEM", "OPERATOR", "AI"]


def test_a_missing_definition_is_named():
    with pytest.raises(MessageDefinitionError, match="NoSuchMessage.msg"):
        message_constants("NoSuchMessage")


#: Values that only the message definitions may spell: a literal of one of these in the
#: Python code is a second definition. ("timed_out" is also a metric's name, "baseline" and
#: "human" also labels in the outputs: those are left to the review.)
ONCE = (set(message_constants("TrialEvent").values())
        | {trial.COMPLETED, trial.INTERRUPTED, trial.MI, trial.OPERATOR_SIMULATED})


def test_no_python_file_spells_the_vocabulary_again():
    files = (glob.glob(os.path.join(ROOT, "src", "**", "*.py"), recursive=True)
             + glob.glob(os.path.join(ROOT, "src", "*", "nodes", "*"))
             + glob.glob(os.path.join(ROOT, "src", "*", "scripts", "*")))
    spelled = []
    for path in files:
        with open(path, encoding="utf-8") as stream:
            tree = ast.parse(stream.read(), path)
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and node.value in ONCE:
                spelled.append("%s:%d: %r" % (os.path.relpath(path, ROOT), node.lineno,
                                              node.value))
    assert spelled == []
