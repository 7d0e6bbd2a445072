"""Every command of the workspace (nodes and scripts) answers --help, with exit status 0."""
import glob
import os
import re
import subprocess
import sys

import pytest

# A Python process per command.
pytestmark = pytest.mark.slow

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
COMMANDS = sorted(glob.glob(os.path.join(ROOT, "src", "*", "nodes", "*"))
                  + glob.glob(os.path.join(ROOT, "src", "*", "scripts", "*")))


def workspace_built():
    """Whether the built workspace's messages (so ROS's Python) can be imported."""
    try:
        import caa_mi_msgs.msg  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.mark.parametrize("path", COMMANDS, ids=[os.path.basename(c) for c in COMMANDS])
def test_help(path):
    assert os.access(path, os.X_OK), "%s is not executable" % path
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [os.path.join(ROOT, "src", p, "src") for p in ("caa_mi", "caa_mi_experiment", "caa_mi_sim")]
        + [os.environ.get("PYTHONPATH", "")]))
    done = subprocess.run([sys.executable, path, "--help"], env=env, capture_output=True,
                          text=True, timeout=120, check=False)
    missing = re.search(r"ModuleNotFoundError: No module named '(\w+)'", done.stderr)
    if done.returncode != 0 and missing and not workspace_built():
        # Without ROS (the Python 3.8 lane) only the commands that need none can run: one
        # that lacks a top-level module (rospy, torch...) is skipped, naming it.
        pytest.skip("needs %s: caa_mi_msgs is not built here (run scripts/setup.sh and "
                    "source devel/setup.bash)" % missing.group(1))
    assert done.returncode == 0, done.stderr[-2000:]
    assert len(done.stdout.strip().splitlines()) >= 2, done.stdout


@pytest.mark.parametrize("path", COMMANDS, ids=[os.path.basename(c) for c in COMMANDS])
def test_a_command_that_starts_dask_workers_runs_only_as_the_main_program(path):
    """Dask's local workers are spawned processes that import the command's file again: a
    command whose module connects to a cluster must run main() only under __main__, or each
    worker runs the whole command again and the cluster never starts."""
    with open(path, encoding="utf-8") as stream:
        text = stream.read()
    module = re.search(r"^from (\S+) import main$", text, re.MULTILINE)
    if module is None:
        return
    source = os.path.join(ROOT, "src", module.group(1).split(".")[0], "src",
                          *module.group(1).split(".")) + ".py"
    with open(source, encoding="utf-8") as stream:
        starts_workers = re.search(r"^from caa_mi_sim\.cluster import .*\bconnect\b|"
                                   r"run_experiment\.main\(", stream.read(), re.MULTILINE)
    if starts_workers:
        assert 'if __name__ == "__main__":' in text, path
