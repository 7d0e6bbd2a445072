#!/usr/bin/env bash
# The main job: one simulated trial, headless, printing its metrics. Installs and builds
# what is missing exactly as the test command does (scripts/setup.sh), then runs
# `rosrun caa_mi_sim run_trial ARGS` (default: CAA-MI, participant 1, seed 1, out
# trials/latest). Try --help, or e.g. --controller mi.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh" >&2
set +u
# shellcheck disable=SC1091
source "$ROOT/devel/setup.bash"
set -u
export PATH="$ROOT/.venv/bin:$PATH"
cd "$ROOT"
exec rosrun caa_mi_sim run_trial "$@"
