#!/usr/bin/env bash
# Runs every test of the workspace: installs and builds what is missing (scripts/setup.sh),
# then pytest over tests/ (unit tests of the ROS-free core, and the rostest suites and
# integration tests, each with its own ROS master), then the Python 3.8 lane: the ROS-free
# unit tests on ROS Noetic's Python with requirements-noetic.txt (scripts/test_python38.sh).
# With arguments, only the first pytest runs, with them (e.g. tests/unit, or -k mixer): the
# edit-test loop.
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
python3 -m pytest || status=$?
echo "[run_tests] the Python 3.8 lane (ROS Noetic's Python, requirements-noetic.txt)"
bash "$ROOT/scripts/test_python38.sh" || status=$?
exit $status
