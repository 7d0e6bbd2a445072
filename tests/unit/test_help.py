"""Every command of the workspace (nodes and scripts) answers --help, with exit status 0."""
import glob
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
COMMANDS = sorted(glob.glob(os.path.join(ROOT, "src", "*", "nodes", "*"))
                  + glob.glob(os.path.join(ROOT, "src", "*", "scripts", "*")))


@pytest.mark.parametrize("path", COMMANDS, ids=[os.path.basename(c) for c in COMMANDS])
def test_help(path):
    pytest.importorskip("caa_mi_msgs.msg", reason="caa_mi_msgs is not built: run "
                        "scripts/setup.sh and source devel/setup.bash")
    assert os.access(path, os.X_OK), "%s is not executable" % path
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [os.path.join(ROOT, "src", p, "src") for p in ("caa_mi", "caa_mi_sim")]
        + [os.environ.get("PYTHONPATH", "")]))
    done = subprocess.run([sys.executable, path, "--help"], env=env, capture_output=True,
                          text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    assert len(done.stdout.strip().splitlines()) >= 2, done.stdout
