"""A short lockstep trial (run_trial --engine lockstep), run twice: in this process, and in
a process of its own with another hash seed. The same seed gives the same metrics (but for
the wall clock's run block) and the same bag, message for message; the bag holds what the
metrics read, under the recorder's topic names."""
import json
import os
import subprocess
import sys

import pytest

from caa_mi_experiment.recorder import recorded_topics
from caa_mi_experiment.trial_bag import BAG_TOPICS
from caa_mi_sim import run_trial

rosbag = pytest.importorskip("rosbag")
pytest.importorskip("roslaunch")

# Two short trials of about 20 s of sim time each.
pytestmark = pytest.mark.slow

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
#: The secondary task, then the noise, start within the trial's 20 s.
ARGS = ["--engine", "lockstep", "--seed", "5", "--waypoints", "1", "--timeout", "20",
        "--secondary-start", "4", "4", "--secondary-duration", "10", "--noise-period", "4",
        "--quiet"]


def read(out):
    """The metrics, the bag's messages (topic, bytes, time) in order, and its topics' types."""
    with open(out / "metrics.json", encoding="utf-8") as stream:
        metrics = json.load(stream)
    with rosbag.Bag(str(out / "trial.bag")) as bag:
        messages = [(topic, raw[1], t.to_nsec())
                    for topic, raw, t in bag.read_messages(raw=True)]
        types = {topic: info.msg_type
                 for topic, info in bag.get_type_and_topic_info().topics.items()}
    return metrics, messages, types


def run_here(out):
    assert run_trial.main(ARGS + ["--out", str(out)]) == 0
    return read(out)


def run_apart(out):
    """In a process of its own, its sets and dicts hashed with another seed."""
    env = dict(os.environ, PYTHONHASHSEED="12345", PYTHONPATH=os.pathsep.join(
        [os.path.join(ROOT, "src", p, "src") for p in ("caa_mi", "caa_mi_experiment",
                                                        "caa_mi_sim")]
        + [os.environ.get("PYTHONPATH", "")]))
    script = os.path.join(ROOT, "src", "caa_mi_sim", "scripts", "run_trial")
    done = subprocess.run([sys.executable, script] + ARGS + ["--out", str(out)], env=env,
                          capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    return read(out)


def test_the_same_seed_gives_the_same_metrics_and_bag(tmp_path):
    first, messages, types = run_here(tmp_path / "a")
    second, again, _ = run_apart(tmp_path / "b")
    assert first.pop("run")["engine"] == "lockstep"
    second.pop("run")
    assert first == second
    assert messages == again
    assert first["outcome"] == "timed_out" and first["secondary_windows"] \
        and first["noise_windows"] and first["path_length_m"] > 1.0
    recorded, _ = recorded_topics()
    assert set(types) <= set(recorded)  # under the names the recorder gives them
    for topic in ("/clock", "tf", "tf_static", "scan", "scan_with_noise", "odom", "joy",
                  "cmd_vel", "move_base/status", "move_base/goal", "secondary_task/events"):
        assert topic in types
    for topic, msg_type in BAG_TOPICS.values():
        assert types[topic] == msg_type
    assert sorted(p.name for p in tmp_path.joinpath("a").iterdir()) == [
        "lockstep.log", "metrics.json", "participant.yaml", "timeline.png", "trial.bag"]
