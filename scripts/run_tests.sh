#!/usr/bin/env bash
# Runs every test of the workspace: installs and builds what is missing (scripts/setup.sh),
# then pytest over tests/unit (the ROS-free core, on up to 4 cores: pytest-xdist), then over
# tests/integration (the rostest suites and integration tests, each with its own ROS master,
# one at a time: their simulations run against the clock and need the cores), then the
# Python 3.8 lane: the unit tests on ROS Noetic's Python with requirements-noetic.txt
# (scripts/test_python38.sh). With arguments, one pytest runs, with them alone (e.g.
# tests/unit, or -k mixer): the edit-test loop.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh"
set +u
# shellcheck disable=SC1091
source "$ROOT/devel/setup.bash"
set -u
export PATH="$ROOT/.venv/bin:$PATH"
cd "$ROOT"
if [ $# -gt 0 ]; then
  exec python3 -m pytest "$@"
fi
status=0
# One pytest worker per core, at most 4 (each Dask test starts a cluster of its own).
python3 -m pytest -n auto --maxprocesses 4 tests/unit || status=$?
python3 -m pytest tests/integration || status=$?
echo "[run_tests] the Python 3.8 lane (ROS Noetic's Python, requirements-noetic.txt)"
bash "$ROOT/scripts/test_python38.sh" || status=$?
exit $status
