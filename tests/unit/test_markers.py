"""The markers that choose the quick subset: pytest -m "not slow" leaves out every test that
starts a ROS master, launches, builds or trials, and keeps the ROS-free core."""
import os
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow  # it collects the whole suite

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def collected(*args):
    proc = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q",
                           "-p", "no:cacheprovider"] + list(args), cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return [line for line in proc.stdout.splitlines() if "::" in line]


def test_not_slow_is_the_core_without_processes():
    quick = collected("-m", "not slow")
    assert len(quick) > 500
    assert all(t.startswith("tests/unit/") for t in quick)
    assert not any(t.startswith(("tests/unit/test_experiment.py", "tests/unit/test_help.py"))
                   for t in quick)


def test_every_integration_test_is_ros_and_slow():
    integration = collected("tests/integration")
    assert integration and collected("tests/integration", "-m", "ros and slow") == integration
    assert collected("tests/unit", "-m", "unit") == collected("tests/unit")
