#!/usr/bin/env bash
# The Python 3.8 lane (ROS Noetic's Python): runs the ROS-free unit tests in .venv38, made
# from a CPython 3.8 with requirements-noetic.txt, the newest packages that exist for cp38.
# Tests that need ROS's Python modules or torch skip there. Safe to run again: it installs
# only when requirements-noetic.txt changed. Extra arguments go to pytest after tests/unit,
# e.g. -k fuzzy or tests/unit/test_fuzzy.py.
# Environment: CAA_MI_PYTHON38  the Python 3.8 to use (else pyenv's 3.8.18, found by pyenv or
#              in $PYENV_ROOT or ~/.pyenv, else python3.8 on PATH).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv38"
REQUIREMENTS="$ROOT/requirements-noetic.txt"
# What Noetic's apt gives a workspace that the unit tests import: PyYAML (focal has 5.3.1,
# which has no wheel; 5.4.1 is the nearest that has one).
APT_STAND_INS=(PyYAML==5.4.1)
log() { echo "[python38] $*"; }
# A sourced workspace's PYTHONPATH holds Python 3.11's packages (the main venv, Debian's
# dist-packages): pip would take them as installed and leave .venv38 without them.
unset PYTHONPATH PYTHONHOME

is_python38() {
  "$1" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 8))' 2>/dev/null
}

find_python38() {
  if [ -n "${CAA_MI_PYTHON38:-}" ]; then
    is_python38 "$CAA_MI_PYTHON38" && { echo "$CAA_MI_PYTHON38"; return; }
    echo "[python38] error: CAA_MI_PYTHON38=$CAA_MI_PYTHON38 is not a Python 3.8" >&2
    exit 2
  fi
  local candidates=()
  command -v pyenv >/dev/null && candidates+=("$(pyenv root)/versions/3.8.18/bin/python3")
  # pyenv's own folder when its shell set-up (.bashrc) was not read, as in CI.
  candidates+=("${PYENV_ROOT:-$HOME/.pyenv}/versions/3.8.18/bin/python3")
  command -v python3.8 >/dev/null && candidates+=("$(command -v python3.8)")
  for candidate in "${candidates[@]}"; do
    is_python38 "$candidate" && { echo "$candidate"; return; }
  done
  return 0
}

install_venv38() {
  local python="$1" stamp="$VENV/.caa_mi_requirements.sha256" want
  want="$({ cat "$REQUIREMENTS"; echo "${APT_STAND_INS[*]}"; } | sha256sum | cut -d' ' -f1)"
  if [ ! -x "$VENV/bin/python3" ]; then
    log "virtual environment: creating $VENV from $python"
    # No --system-site-packages: Debian's dist-packages are Python 3.11's.
    "$python" -m venv "$VENV"
  fi
  if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
    log "virtual environment: requirements-noetic.txt unchanged"
    return
  fi
  log "virtual environment: installing requirements-noetic.txt (without torch)"
  local filtered
  filtered="$(mktemp)"
  # torch's cp38 wheel on PyPI is the CUDA build (several GB with its nvidia packages);
  # the tests that need torch skip here.
  grep -vE '^torch([=<>!~; ]|$)' "$REQUIREMENTS" > "$filtered"
  "$VENV/bin/python3" -m pip install -q -r "$filtered" "${APT_STAND_INS[@]}"
  rm -f "$filtered"
  # The stamp only once the venv can run the tests on its own.
  if ! "$VENV/bin/python3" -c 'import pytest, numpy, scipy, fuzzylite, yaml' 2>/dev/null; then
    echo "[python38] error: $VENV lacks packages of requirements-noetic.txt after pip" \
         "install; remove it and run this script again" >&2
    exit 2
  fi
  echo "$want" > "$stamp"
}

PYTHON38="$(find_python38)"
if [ -z "$PYTHON38" ]; then
  log "skipped: no Python 3.8 found (set CAA_MI_PYTHON38, install pyenv's 3.8.18, or put" \
      "python3.8 on PATH)"
  exit 0
fi
install_venv38 "$PYTHON38"
cd "$ROOT"
# The packages' source spaces, for the tests' subprocesses too, in place of a sourced
# workspace's PYTHONPATH, which holds Python 3.11 packages.
export PYTHONPATH="$ROOT/src/caa_mi/src:$ROOT/src/caa_mi_experiment/src:$ROOT/src/caa_mi_sim/src"
# On up to 4 cores (pytest-xdist), as the main lane's unit tests.
exec "$VENV/bin/python3" -m pytest -p no:cacheprovider -n auto --maxprocesses 4 tests/unit "$@"
