#!/usr/bin/env bash
# Installs what the CAA-MI workspace needs and builds it; safe to run again, when it only
# verifies. Steps: the platform's ROS 1 packages, the virtual environment .venv with the
# pinned pip packages, MediaPipe's face models, the catkin build into build/ and devel/.
#
#   bash scripts/setup.sh [--dry-run] [--platform bookworm|noetic]
#
# Platforms: bookworm  Debian 12 and Debian's own ROS 1 packages (apt), requirements.txt;
#            noetic    Ubuntu 20.04 with ROS Noetic in /opt/ros/noetic: rosdep for the ROS
#                      keys of the package.xml files, requirements-noetic.txt (Python 3.8).
# The platform is found from /opt/ros/noetic and /etc/os-release unless given.
# --dry-run prints the commands a fresh machine of that platform would run, and runs none.
# Environment: CAA_MI_PLATFORM        the platform, as --platform;
#              CAA_MI_TORCH_INDEX_URL extra pip index for torch (e.g. a CPU-only index);
#              CAA_MI_MODEL_DIR       where the face models go (~/.cache/caa_mi/models).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
DRY_RUN=0
PLATFORM="${CAA_MI_PLATFORM:-}"
log() { echo "[setup] $*"; }
die() { echo "[setup] error: $*" >&2; exit 1; }

while [ $# -gt 0 ]; do
  case "$1" in
    --dry-run) DRY_RUN=1 ;;
    --platform) [ $# -ge 2 ] || die "--platform needs a value: bookworm or noetic"
                PLATFORM="$2"; shift ;;
    --platform=*) PLATFORM="${1#*=}" ;;
    -h|--help) sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown argument '$1' (try --help)" ;;
  esac
  shift
done

# A command of the set-up: run it, or with --dry-run print it.
run() {
  if [ $DRY_RUN -eq 1 ]; then
    printf '+'; printf ' %q' "$@"; printf '\n'
  else
    "$@"
  fi
}

detect_platform() {
  if [ -f /opt/ros/noetic/setup.bash ]; then echo noetic; return; fi
  local codename=""
  [ -r /etc/os-release ] && codename="$(. /etc/os-release && echo "${VERSION_CODENAME:-}")"
  case "$codename" in
    bookworm) echo bookworm ;;
    focal) die "Ubuntu 20.04 without ROS Noetic: install ros-noetic-ros-base (wiki.ros.org/noetic/Installation/Ubuntu), then run this again" ;;
    *) die "unsupported platform '${codename:-unknown}': this script knows Debian bookworm and Ubuntu 20.04 with ROS Noetic (try --platform bookworm or --platform noetic)" ;;
  esac
}
[ -n "$PLATFORM" ] || PLATFORM="$(detect_platform)"
case "$PLATFORM" in
  bookworm) REQUIREMENTS="$ROOT/requirements.txt" ;;
  noetic) REQUIREMENTS="$ROOT/requirements-noetic.txt" ;;
  *) die "unknown platform '$PLATFORM': bookworm or noetic" ;;
esac
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || [ $DRY_RUN -eq 1 ] \
    || die "not root and no sudo: run this as root"
  SUDO="sudo"
fi

# Debian bookworm: Debian's own ROS 1 packages (there is no rosdep for Debian), and what the
# tests drive (Xvfb for rviz, Chromium for the presenter, tmux for the console, catkin_tools
# for the lab-workspace test).
BOOKWORM_PACKAGES=(
  catkin catkin-tools cmake g++ make python3-venv python3-pip
  ros-base-dev python3-rospy python3-rosbag python3-rostest python3-roslaunch rosbash
  python3-tf2-ros python3-tf2-geometry-msgs python3-actionlib libactionlib-dev
  python3-actionlib-msgs ros-move-base-msgs libmove-base-msgs-dev python3-dynamic-reconfigure
  libdynamic-reconfigure-config-init-mutex-dev
  libstd-srvs-dev python3-std-srvs libsensor-msgs-dev python3-sensor-msgs
  libnav-msgs-dev python3-nav-msgs libgeometry-msgs-dev python3-geometry-msgs
  libvisualization-msgs-dev python3-visualization-msgs rviz fuzzylite python3-diagnostic-msgs
  xvfb imagemagick chromium chromium-driver tmux catkin-lint
)
# Ubuntu 20.04 with ROS Noetic: the tools only; rosdep installs the ROS keys of the
# package.xml files. The pip keys are skipped there: requirements-noetic.txt pins them.
NOETIC_PACKAGES=(python3-venv python3-pip python3-rosdep python3-catkin-tools cmake g++ make
                 xvfb tmux)
ROSDEP_PIP_KEYS="python3-pytorch-pip python3-pybullet-pip"

install_apt_packages() {
  local packages=("$@") missing=()
  if [ $DRY_RUN -eq 1 ]; then
    missing=("${packages[@]}")  # what a fresh machine lacks
  else
    for pkg in "${packages[@]}"; do
      dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" \
        || missing+=("$pkg")
    done
  fi
  if [ ${#missing[@]} -eq 0 ]; then
    log "system packages: all ${#packages[@]} present"
    return
  fi
  log "system packages: installing ${missing[*]}"
  run $SUDO apt-get update -qq
  run $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
    "${missing[@]}"
}

# ROS Noetic's environment for the rest of the set-up (rosdep, the venv's check, catkin).
source_noetic() {
  if [ $DRY_RUN -eq 1 ]; then
    run source /opt/ros/noetic/setup.bash
    return
  fi
  set +u
  # shellcheck disable=SC1091
  source /opt/ros/noetic/setup.bash
  set -u
}

install_rosdep_keys() {
  if [ $DRY_RUN -eq 1 ] || [ ! -f /etc/ros/rosdep/sources.list.d/20-default.list ]; then
    run $SUDO rosdep init
  fi
  run rosdep update --rosdistro noetic
  log "rosdep: the ROS keys of every package.xml (pip keys from requirements-noetic.txt)"
  run rosdep install --from-paths "$ROOT/src" "$ROOT/tests" --ignore-src --rosdistro noetic -y \
    --skip-keys "$ROSDEP_PIP_KEYS"
}

install_venv() {
  local stamp="$VENV/.caa_mi_requirements.sha256"
  local want name
  name="$(basename "$REQUIREMENTS")"
  want="$(sha256sum "$REQUIREMENTS" | cut -d' ' -f1)"
  if [ $DRY_RUN -eq 1 ] || [ ! -x "$VENV/bin/python3" ]; then
    log "virtual environment: creating $VENV"
    run /usr/bin/python3 -m venv --system-site-packages "$VENV"
  fi
  if [ $DRY_RUN -eq 0 ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
    log "virtual environment: $name unchanged"
  else
    log "virtual environment: installing $name"
    local extra=()
    [ -n "${CAA_MI_TORCH_INDEX_URL:-}" ] && extra=(--extra-index-url "$CAA_MI_TORCH_INDEX_URL")
    # Ubuntu 20.04's venv pip (20.0) cannot read every wheel's metadata: 24.3.1 is the
    # newest pip for Python 3.8.
    [ "$PLATFORM" = noetic ] && run "$VENV/bin/python3" -m pip install -q "pip==24.3.1"
    run "$VENV/bin/python3" -m pip install -q "${extra[@]}" -r "$REQUIREMENTS"
    [ $DRY_RUN -eq 1 ] || echo "$want" > "$stamp"
  fi
  # catkin crawls the source space, links included, for packages: not the venv.
  run touch "$VENV/CATKIN_IGNORE"
  # Verify: a broken or half-installed environment fails here, not in the middle of a trial.
  run "$VENV/bin/python3" -c "import numpy, fuzzylite, rospy, rosbag" \
    || die "$VENV is broken; delete it and run scripts/setup.sh again"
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
  if [ $missing -eq 0 ] && [ $DRY_RUN -eq 0 ]; then
    log "face models: present in $dir"
    return
  fi
  log "face models: fetching $MEDIAPIPE_WHEEL (no install) into $dir"
  if [ $DRY_RUN -eq 1 ]; then
    run "$VENV/bin/python3" -m pip download -q --no-deps --only-binary=:all: \
      --python-version 3.11 --platform manylinux_2_28_x86_64 -d TMP mediapipe==0.10.21
    return
  fi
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

# A logged step: its output goes to LOG, shown only when it fails.
run_logged() {
  local log_file="$1"; shift
  if [ $DRY_RUN -eq 1 ]; then
    run "$@"
    return
  fi
  "$@" > "$log_file" 2>&1 || { cat "$log_file" >&2; exit 1; }
}

build_workspace() {
  run mkdir -p "$ROOT/build" "$ROOT/devel" "$ROOT/install"
  # catkin crawls the whole source space (the repository root) for packages: skip these.
  run touch "$ROOT/build/CATKIN_IGNORE" "$ROOT/devel/CATKIN_IGNORE" "$ROOT/install/CATKIN_IGNORE"
  if [ $DRY_RUN -eq 1 ] || [ ! -f "$ROOT/build/CMakeCache.txt" ]; then
    log "catkin: configuring build/"
    run_logged "$ROOT/build/configure.log" cmake -S "$ROOT" -B "$ROOT/build" \
      -DCMAKE_BUILD_TYPE=Release -DPYTHON_EXECUTABLE="$VENV/bin/python3" \
      -DCATKIN_DEVEL_PREFIX="$ROOT/devel" -DCMAKE_INSTALL_PREFIX="$ROOT/install" \
      -DCATKIN_ENABLE_TESTING=OFF
  fi
  log "catkin: building"
  run_logged "$ROOT/build/build.log" cmake --build "$ROOT/build" -- -j"$(nproc)"
  log "done: source $ROOT/devel/setup.bash"
}

log "platform: $PLATFORM$([ $DRY_RUN -eq 1 ] && echo ' (dry run: nothing is run)')"
case "$PLATFORM" in
  bookworm)
    install_apt_packages "${BOOKWORM_PACKAGES[@]}"
    ;;
  noetic)
    install_apt_packages "${NOETIC_PACKAGES[@]}"
    source_noetic
    install_rosdep_keys
    ;;
esac
install_venv
install_face_models
build_workspace
