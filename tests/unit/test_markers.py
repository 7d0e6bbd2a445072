"""The markers that choose the quick subset: pytest -m "not slow" leaves out every test that
starts a ROS master, launches, builds or trials, and keeps the ROS-free core."""
import os
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow  # it collects the whole suite

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# A plugin for the collecting pytest: every test's id and markers, once collection is done
# (conftest.py adds the markers by where a test lives).
LIST_MARKERS = '''
def pytest_collection_finish(session):
    for item in session.items:
        names = sorted(m.name for m in item.iter_markers())
        print("MARKERS %s %s" % (item.nodeid, ",".join(names)))
'''


@pytest.fixture(scope="module")
def markers(tmp_path_factory):
    """{test id: its markers} of the whole suite, from one collection."""
    plugin = tmp_path_factory.mktemp("plugin")
    (plugin / "list_markers.py").write_text(LIST_MARKERS)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(plugin), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q",
                           "-p", "no:cacheprovider", "-p", "list_markers"], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    found = {}
    for line in proc.stdout.splitlines():
        if line.startswith("MARKERS "):
            _, test, names = (line.split(" ", 2) + [""])[:3]
            found[test] = set(filter(None, names.split(",")))
    return found


def test_not_slow_is_the_core_without_processes(markers):
    quick = [t for t, names in markers.items() if "slow" not in names]
    assert len(quick) > 500
    assert all(t.startswith("tests/unit/") for t in quick)
    assert not any(t.startswith(("tests/unit/test_experiment.py", "tests/unit/test_help.py"))
                   for t in quick)


def test_every_integration_test_is_ros_and_slow(markers):
    integration = {t: names for t, names in markers.items() if t.startswith("tests/integration/")}
    assert integration
    assert [t for t, names in integration.items() if not {"ros", "slow"} <= names] == []
    unit = {t: names for t, names in markers.items() if t.startswith("tests/unit/")}
    assert unit and [t for t, names in unit.items() if "unit" not in names] == []
    assert set(integration) | set(unit) == set(markers)
