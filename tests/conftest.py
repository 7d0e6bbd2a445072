"""Shared pytest set-up: the core is importable from the source tree, built or not."""
import os
import sys
import warnings

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
for package in ("caa_mi", "caa_mi_experiment", "caa_mi_sim"):
    sys.path.insert(0, os.path.join(ROOT, "src", package, "src"))

# pyfuzzylite 8 converts 1-element arrays to floats, which numpy 1.25+ deprecates.
warnings.filterwarnings("ignore", category=DeprecationWarning, module="fuzzylite")


def pytest_collection_modifyitems(items):
    """Markers by where a test lives: tests/unit is ``unit`` (no ROS master, no processes of
    ROS); tests/integration is ``ros`` and ``slow`` (masters, launches, builds, trials).
    A unit module that starts processes or clusters marks itself ``slow``."""
    for item in items:
        parts = os.path.relpath(str(item.fspath), os.path.join(ROOT, "tests")).split(os.sep)
        if parts[0] == "unit":
            item.add_marker("unit")
        elif parts[0] == "integration":
            item.add_marker("ros")
            item.add_marker("slow")
