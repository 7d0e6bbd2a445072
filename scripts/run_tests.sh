#!/usr/bin/env bash
# Runs every test of the workspace: installs and builds what is missing (scripts/setup.sh),
# then pytest over tests/ (unit tests of the ROS-free core, and the rostest suites, each
# with its own ROS master). Extra arguments go to pytest, e.g. -k mixer.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh"
set +u
# shellcheck disable=SC1091
source "$ROOT/devel/setup.bash"
set -u
export PATH="$ROOT/.venv/bin:$PATH"
cd "$ROOT"
exec python3 -m pytest "$@"
