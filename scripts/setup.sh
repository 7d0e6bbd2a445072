#!/usr/bin/env bash
# Installs what the CAA-MI workspace needs and builds it; safe to run again, when it only
# verifies. Steps: Debian's ROS 1 packages (apt), the virtual environment .venv with the
# pinned pip packages of requirements.txt, the catkin build into build/ and devel/.
# Environment: CAA_MI_TORCH_INDEX_URL  extra pip index for torch (e.g. a CPU-only index);
#              CAA_MI_MODEL_DIR       where the face models go (~/.cache/caa_mi/models).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
log() { echo "[setup] $*"; }

APT_PACKAGES=(
  catkin cmake g++ make python3-venv python3-pip
  ros-base-dev python3-rospy python3-rosbag python3-rostest python3-roslaunch rosbash
  python3-tf2-ros python3-tf2-geometry-msgs python3-actionlib libactionlib-dev
  python3-actionlib-msgs ros-move-base-msgs libmove-base-msgs-dev python3-dynamic-reconfigure
  libstd-srvs-dev python3-std-srvs libsensor-msgs-dev python3-sensor-msgs
  libnav-msgs-dev python3-nav-msgs libgeometry-msgs-dev python3-geometry-msgs
  libvisualization-msgs-dev python3-visualization-msgs rviz fuzzylite python3-diagnostic-msgs
  xvfb imagemagick chromium chromium-driver tmux
)

install_apt_packages() {
  local missing=()
  for pkg in "${APT_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" \
      || missing+=("$pkg")
  done
  if [ ${#missing[@]} -eq 0 ]; then
    log "Debian packages: all ${#APT_PACKAGES[@]} present"
    return
  fi
  log "Debian packages: installing ${missing[*]}"
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "[setup] error: not root and no sudo; install as root: apt-get install ${missing[*]}" >&2; exit 1; }
    sudo="sudo"
  fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

install_venv() {
  local stamp="$VENV/.caa_mi_requirements.sha256"
  local want
  want="$(sha256sum "$ROOT/requirements.txt" | cut -d' ' -f1)"
  if [ ! -x "$VENV/bin/python3" ]; then
    log "virtual environment: creating $VENV"
    /usr/bin/python3 -m venv --system-site-packages "$VENV"
  fi
  if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
    log "virtual environment: requirements.txt unchanged"
  else
    log "virtual environment: installing requirements.txt"
    local extra=()
    [ -n "${CAA_MI_TORCH_INDEX_URL:-}" ] && extra=(--extra-index-url "$CAA_MI_TORCH_INDEX_URL")
    "$VENV/bin/python3" -m pip install -q "${extra[@]}" -r "$ROOT/requirements.txt"
    echo "$want" > "$stamp"
  fi
  # Verify: a broken or half-installed environment fails here, not in the middle of a trial.
  "$VENV/bin/python3" -c "import numpy, fuzzylite, rospy, rosbag" \
    || { echo "[setup] error: $VENV is broken; delete it and run scripts/setup.sh again" >&2; exit 1; }
}

# MediaPipe's Apache-2.0 face models ship inside this one wheel (later releases dropped
# them). It is downloaded, never installed: only the two model files are extracted.
MEDIAPIPE_WHEEL=mediapipe-0.10.21-cp311-cp311-manylinux_2_28_x86_64.whl
MEDIAPIPE_SHA256=05dc4a9e593655a79558d05d6227d31018c2537a4bd3362b51e230cf22aecfe3
MODELS=(mediapipe/modules/face_detection/face_detection_short_range.tflite
        mediapipe/modules/face_landmark/face_landmark.tflite)

install_face_models() {
  local dir="${CAA_MI_MODEL_DIR:-$HOME/.cache/caa_mi/models}"
  local missing=0
  for model in "${MODELS[@]}"; do [ -s "$dir/$(basename "$model")" ] || missing=1; done
  if [ $missing -eq 0 ]; then
    log "face models: present in $dir"
    return
  fi
  log "face models: fetching $MEDIAPIPE_WHEEL (no install) into $dir"
  local tmp
  tmp="$(mktemp -d)"
  "$VENV/bin/python3" -m pip download -q --no-deps --only-binary=:all: --python-version 3.11 \
    --platform manylinux_2_28_x86_64 -d "$tmp" mediapipe==0.10.21
  echo "$MEDIAPIPE_SHA256  $tmp/$MEDIAPIPE_WHEEL" | sha256sum -c --quiet - \
    || { echo "[setup] error: $MEDIAPIPE_WHEEL does not have the expected SHA-256" >&2; exit 1; }
  mkdir -p "$dir"
  "$VENV/bin/python3" - "$tmp/$MEDIAPIPE_WHEEL" "$dir" "${MODELS[@]}" <<'PY'
import os, sys, zipfile
wheel, target, members = sys.argv[1], sys.argv[2], sys.argv[3:]
with zipfile.ZipFile(wheel) as archive:
    for member in members:
        with archive.open(member) as source, open(os.path.join(target, os.path.basename(member)), "wb") as out:
            out.write(source.read())
PY
  rm -rf "$tmp"
}

build_workspace() {
  mkdir -p "$ROOT/build" "$ROOT/devel" "$ROOT/install"
  # catkin crawls the whole source space (the repository root) for packages: skip these.
  touch "$ROOT/build/CATKIN_IGNORE" "$ROOT/devel/CATKIN_IGNORE" "$ROOT/install/CATKIN_IGNORE"
  if [ ! -f "$ROOT/build/CMakeCache.txt" ]; then
    log "catkin: configuring build/"
    cmake -S "$ROOT" -B "$ROOT/build" -DCMAKE_BUILD_TYPE=Release \
      -DPYTHON_EXECUTABLE="$VENV/bin/python3" -DCATKIN_DEVEL_PREFIX="$ROOT/devel" \
      -DCMAKE_INSTALL_PREFIX="$ROOT/install" -DCATKIN_ENABLE_TESTING=OFF > "$ROOT/build/configure.log" \
      || { cat "$ROOT/build/configure.log" >&2; exit 1; }
  fi
  log "catkin: building"
  cmake --build "$ROOT/build" -- -j"$(nproc)" > "$ROOT/build/build.log" \
    || { cat "$ROOT/build/build.log" >&2; exit 1; }
  log "done: source $ROOT/devel/setup.bash"
}

install_apt_packages
install_venv
install_face_models
build_workspace
