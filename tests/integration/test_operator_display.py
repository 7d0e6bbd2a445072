"""The operator's display as a person sees it: rviz with rviz/operator.rviz on a running trial.

Starts Xvfb (its own display number, from -displayfd) and one roslaunch with its own master on
a free port (caa_mi.own_master): launch/trial.launch for a person (real time, camera on,
rviz:=true, so display.launch with it; no joystick, no degradations). It then reads rviz's
window from screenshots: the map in rviz's "map" colours, the robot's footprint where the
world file puts the robot, the LOA text above it in teleoperation's colour, and, after a goal
is sent, the current goal and the plan. The last screenshot is kept as operator_display.png in the
test's tmp_path. Slow (a minute or two, rviz renders in software): run it on its own.
"""
import json
import math
import os
import select
import shutil
import subprocess
import sys
import time

import pytest
import yaml

from caa_mi.own_master import Grace, OwnMaster, start_group, stop_group

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RVIZ_CONFIG = os.path.join(ROOT, "rviz", "operator.rviz")
SCREEN = (1600, 1000)
START_TIMEOUT = 180.0  # s until rviz draws the map and the robot: software GL on 2 busy cores
GOAL_TIMEOUT = 60.0

# rviz's "map" colour scheme at the Map display's alpha 0.7 over the background 48 grey:
# free cells 0.7 * 255 + 0.3 * 48 = 193 and occupied ones 0.3 * 48 = 14 (grid lines over the
# free cells darken them a little, hence the ranges).
FREE = (178, 200)
OCCUPIED = (6, 24)

# ROS side of the check, run in a subprocess (rospy allows one node per process, and the
# test must not become a node of a master it is about to stop): the tf tree, the topics the
# displays need, the status text, and a goal sent as rviz's "2D Nav Goal" tool sends it.
PROBE = r"""
import json, math, sys, time
import rospy, tf2_ros
from geometry_msgs.msg import PoseStamped
from visualization_msgs.msg import Marker

goal_x, goal_y = float(sys.argv[1]), float(sys.argv[2])
fixed_frame, robot_frame = sys.argv[3], sys.argv[4]
rospy.init_node("operator_display_probe", anonymous=True)
out = {}
buffer = tf2_ros.Buffer()
listener = tf2_ros.TransformListener(buffer)
t = buffer.lookup_transform(fixed_frame, robot_frame, rospy.Time(0), rospy.Duration(30.0))
q = t.transform.rotation
out["pose"] = [t.transform.translation.x, t.transform.translation.y,
               math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))]
out["chain"] = buffer.all_frames_as_yaml()
out["topics"] = sorted(name for name, _ in rospy.get_published_topics())
texts = []
rospy.Subscriber("operator_display/status", Marker,
                 lambda m: texts.append((m.header.frame_id, m.text)))

def wait_text(word, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not rospy.is_shutdown():
        for frame, text in list(texts):
            if word in text:
                return frame, text
        time.sleep(0.1)
    return None, texts[-1][1] if texts else None

out["frame"], out["text_before_goal"] = wait_text("TELEOPERATION", 30.0)
pub = rospy.Publisher("move_base_simple/goal", PoseStamped, queue_size=1, latch=True)
goal = PoseStamped()
goal.header.frame_id = fixed_frame
goal.header.stamp = rospy.Time.now()
goal.pose.position.x, goal.pose.position.y = goal_x, goal_y
goal.pose.orientation.w = 1.0
pub.publish(goal)
_, out["text_after_goal"] = wait_text("goal active", 30.0)
print("PROBE " + json.dumps(out))
"""


def _missing():
    for tool, package in (("Xvfb", "xvfb"), ("rviz", "rviz"), ("import", "imagemagick")):
        if shutil.which(tool) is None:
            return "%s is not installed: apt-get install %s" % (tool, package)
    if shutil.which("roslaunch") is None:
        return "roslaunch is not installed: run scripts/setup.sh"
    found = subprocess.run(["rospack", "list-names"], capture_output=True, text=True).stdout
    if "caa_mi_sim" not in found.split():
        return "the workspace is not sourced: source devel/setup.bash"
    return None


# Wall seconds roslaunch gets to stop rviz and the trial's nodes, and Xvfb to end, on SIGINT;
# then SIGKILL, and that much again for it to take effect.
ROSLAUNCH_GRACE = Grace(40.0, kill=10.0)
XVFB_GRACE = Grace(5.0, kill=10.0)


def _start_xvfb(log):
    read_fd, write_fd = os.pipe()
    proc = start_group(["Xvfb", "-displayfd", str(write_fd), "-screen", "0",
                        "%dx%dx24" % SCREEN, "-nolisten", "tcp"], pass_fds=(write_fd,),
                       stdout=log, stderr=subprocess.STDOUT)
    os.close(write_fd)
    # Xvfb picks a free display itself and writes its number once it accepts clients.
    number = b""
    deadline = time.monotonic() + 30
    while not number.endswith(b"\n") and time.monotonic() < deadline:
        ready, _, _ = select.select([read_fd], [], [], 1.0)
        if ready:
            chunk = os.read(read_fd, 16)
            if not chunk:
                break
            number += chunk
    os.close(read_fd)
    if not number.strip().isdigit():
        stop_group(proc, XVFB_GRACE)
        raise RuntimeError("Xvfb did not report a display number")
    return proc, ":" + number.decode().strip()


def _screenshot(display, path):
    """The whole screen as an (H, W, 3) uint8 array, also written to ``path``."""
    import numpy as np
    from PIL import Image
    subprocess.run(["import", "-display", display, "-window", "root", path], check=True,
                   capture_output=True, timeout=30)
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"))


def _grey_between(img, low, high):
    rgb = img.astype(int)
    spread = rgb.max(axis=2) - rgb.min(axis=2)
    return (rgb.min(axis=2) >= low) & (rgb.max(axis=2) <= high) & (spread <= 6)


def _longest_run(flags, gap=3):
    """(first, last) index of the longest run of true flags, bridging up to ``gap`` false.

    rviz's grid is drawn over the map one pixel wide in other greys: those rows and columns
    are part of the map all the same.
    """
    best, start, last = (0, -1, -1), None, None
    for i, flag in enumerate(list(flags) + [False] * (gap + 1)):
        if flag:
            start = i if start is None else start
            last = i
        elif start is not None and i - last > gap:
            if last - start + 1 > best[0]:
                best = (last - start + 1, start, last)
            start = None
    return best[1], best[2]


def find_map(img):
    """The map's pixel box (x0, y0, x1, y1) and its free and occupied pixel counts, or None.

    The map is the longest run of rows and of columns that each hold at least 100 pixels in
    map colours; stray widget pixels of the same grey do not form such runs.
    """
    free = _grey_between(img, *FREE)
    occupied = _grey_between(img, *OCCUPIED)
    cells = free | occupied
    x0, x1 = _longest_run(cells.sum(axis=0) >= 100)
    y0, y1 = _longest_run(cells.sum(axis=1) >= 100)
    if x0 < 0 or y0 < 0:
        return None
    box = (x0, y0, x1, y1)
    inside = (slice(y0, y1 + 1), slice(x0, x1 + 1))
    return box, int(free[inside].sum()), int(occupied[inside].sum())


class View:
    """Map coordinates to screen pixels, from where the map's edges are on screen."""

    def __init__(self, box, bounds):
        self.x0, self.y0, self.x1, self.y1 = box
        self.bounds = bounds
        self.sx = (self.x1 - self.x0 + 1) / (bounds[2] - bounds[0])
        self.sy = (self.y1 - self.y0 + 1) / (bounds[3] - bounds[1])

    def pixel(self, x, y):
        """Screen (column, row) of map point (x, y): top-down, x right and y up."""
        return (self.x0 + (x - self.bounds[0]) * self.sx,
                self.y1 + 1 - (y - self.bounds[1]) * self.sy)


def _colour_mask(img, red, green, blue):
    rgb = img.astype(int)
    return ((rgb[:, :, 0] >= red[0]) & (rgb[:, :, 0] <= red[1]) & (rgb[:, :, 1] >= green[0])
            & (rgb[:, :, 1] <= green[1]) & (rgb[:, :, 2] >= blue[0]) & (rgb[:, :, 2] <= blue[1]))


def _window(mask, view, cx, cy, left, right, up, down):
    """(rows, cols) of mask pixels within metres of screen point (cx, cy)."""
    import numpy as np
    x0, x1 = int(cx - left * view.sx), int(cx + right * view.sx) + 1
    y0, y1 = int(cy - up * view.sy), int(cy + down * view.sy) + 1
    rows, cols = np.nonzero(mask[max(y0, 0):y1, max(x0, 0):x1])
    return rows + max(y0, 0), cols + max(x0, 0)


def footprint_pixels(img, view, x, y):
    """Pixels in the Footprint display's colour (255, 0, 255) within 1.5 m of (x, y)."""
    cx, cy = view.pixel(x, y)
    magenta = _colour_mask(img, (200, 255), (0, 80), (200, 255))
    return _window(magenta, view, cx, cy, 1.5, 1.5, 1.5, 1.5)


def _analyse(img, world):
    found = find_map(img)
    if found is None:
        return None
    view = View(found[0], world.bounds)
    return found, view, footprint_pixels(img, view, *world.robot_start[:2])


def _rviz_settings():
    with open(RVIZ_CONFIG) as stream:
        config = yaml.safe_load(stream)
    manager = config["Visualization Manager"]
    topics = set()
    for d in manager["Displays"]:
        if d.get("Enabled"):
            for key in ("Topic", "Marker Topic", "Image Topic"):
                if key in d:
                    topics.add("/" + d[key])
    return manager["Global Options"]["Fixed Frame"], topics


def test_operator_display_draws_map_robot_and_status(tmp_path):
    reason = _missing()
    if reason:
        pytest.skip(reason)
    from caa_mi.display import OperatorDisplayParameters
    from caa_mi_sim.world import default_world_path, load_world
    world = load_world(default_world_path())
    params = OperatorDisplayParameters()  # as display.launch loads them
    fixed_frame, display_topics = _rviz_settings()
    assert fixed_frame == "map", "rviz's fixed frame must be the map frame (REP 105)"
    goal = world.waypoints[0].position

    # A running trial, as a lab starts it for a person (no joystick here: nobody drives).
    launch = ["%s/launch/trial.launch" % ROOT, "operator:=human", "joystick:=false",
              "rviz:=true", "real_time_factor:=1", "camera:=true", "degradations:=false"]
    log_path = tmp_path / "roslaunch.log"
    shot = str(tmp_path / "operator_display.png")
    xvfb = None
    with open(tmp_path / "xvfb.log", "wb") as xvfb_log, OwnMaster(str(tmp_path)) as master:
        try:
            xvfb, display = _start_xvfb(xvfb_log)
            # Xvfb has no GPU: Mesa's software renderer draws rviz's scene.
            screen = {"DISPLAY": display, "LIBGL_ALWAYS_SOFTWARE": "1", "QT_X11_NO_MITSHM": "1"}
            env = dict(master.env, **screen)
            roslaunch = master.launch(launch, grace=ROSLAUNCH_GRACE, log=str(log_path),
                                      env=screen)

            def fail(message):
                pytest.fail("%s (screenshot %s)\nroslaunch log:\n%s" % (
                    message, shot, log_path.read_text(errors="replace")[-4000:]))

            # 1. rviz is up once the map and the footprint are drawn.
            deadline = time.monotonic() + START_TIMEOUT
            result = None
            while time.monotonic() < deadline:
                if roslaunch.poll() is not None:
                    fail("roslaunch exited with %d" % roslaunch.returncode)
                time.sleep(3.0)
                img = _screenshot(display, shot)
                result = _analyse(img, world)
                if result is not None and len(result[2][0]) >= 20:
                    break
            else:
                fail("rviz did not draw the map and the robot's footprint in %.0f s"
                     % START_TIMEOUT)

            # 2. The ROS side: tf, topics, status text; then a goal, as rviz's tool sends it.
            probe = subprocess.run([sys.executable, "-c", PROBE, str(goal[0]), str(goal[1]),
                                    fixed_frame, "base_link"], env=env, capture_output=True,
                                   text=True, timeout=150)
            lines = [l for l in probe.stdout.splitlines() if l.startswith("PROBE ")]
            if probe.returncode != 0 or not lines:
                fail("probe failed:\n%s%s" % (probe.stdout[-2000:], probe.stderr[-3000:]))
            seen = json.loads(lines[-1][len("PROBE "):])

            # 3. The goal and the plan appear.
            cyan = green = None
            deadline = time.monotonic() + GOAL_TIMEOUT
            while time.monotonic() < deadline:
                time.sleep(2.0)
                img = _screenshot(display, shot)
                result = _analyse(img, world)
                if result is None:
                    continue
                view = result[1]
                gx, gy = view.pixel(*goal)
                cyan = _window(_colour_mask(img, (0, 80), (200, 255), (200, 255)), view,
                               gx, gy, 0.5, 1.5, 0.5, 0.5)
                x0, y0, x1, y1 = result[0][0]
                green = _colour_mask(img[y0:y1 + 1, x0:x1 + 1], (0, 80), (200, 255), (0, 80))
                if len(cyan[0]) >= 20 and green.sum() >= 100:
                    break
        finally:
            master.close()  # rviz before the display it draws on
            if xvfb is not None:
                stop_group(xvfb, XVFB_GRACE)

    assert result is not None, "the map vanished from rviz after the goal (%s)" % shot
    # The ROS side, as the probe saw it.
    x, y, yaw = world.robot_start
    assert seen["pose"][0] == pytest.approx(x, abs=0.1) and \
        seen["pose"][1] == pytest.approx(y, abs=0.1), \
        "tf %s -> base_link %r: the robot is not at its start pose %r" % (
            fixed_frame, seen["pose"], world.robot_start)
    chain = yaml.safe_load(seen["chain"])
    assert chain["base_link"]["parent"] == "odom" and chain["odom"]["parent"] == "map", \
        "tf tree is not map -> odom -> base_link: %r" % {k: v["parent"] for k, v in chain.items()}
    missing = display_topics - set(seen["topics"])
    assert not missing, "rviz displays topics nobody publishes: %s" % sorted(missing)
    assert seen["frame"] == "base_link"
    assert "TELEOPERATION (switched by system)" in (seen["text_before_goal"] or ""), seen
    assert "Navigation: goal active" in (seen["text_after_goal"] or ""), seen

    # (a) The map: a large area of free cells and the walls' occupied cells.
    (box, free, occupied), view, (rows, cols) = result
    width, height = box[2] - box[0] + 1, box[3] - box[1] + 1
    assert width >= 300 and height >= 300, "map only %d x %d px (%s)" % (width, height, shot)
    assert abs(view.sx - view.sy) <= 0.03 * view.sx, "map is not square on screen (%s)" % shot
    assert free >= 0.6 * width * height, "only %d free-cell pixels (%s)" % (free, shot)
    assert occupied >= 0.02 * width * height, "only %d wall pixels (%s)" % (occupied, shot)

    # (b) The robot: its footprint's outline centred on the start pose, of the right size
    # (the world's yaw turns the 0.99 m length along the screen's vertical at yaw pi/2).
    assert len(rows) >= 40, "footprint not drawn near the start pose (%s)" % shot
    cx, cy = view.pixel(x, y)
    assert (cols.min() + cols.max()) / 2 == pytest.approx(cx, abs=0.2 * view.sx), shot
    assert (rows.min() + rows.max()) / 2 == pytest.approx(cy, abs=0.2 * view.sy), shot
    length, width_m = params.footprint_length, params.footprint_width
    extent_x = abs(length * math.cos(yaw)) + abs(width_m * math.sin(yaw))
    extent_y = abs(length * math.sin(yaw)) + abs(width_m * math.cos(yaw))
    assert cols.max() - cols.min() + 1 == pytest.approx(extent_x * view.sx, abs=4), shot
    assert rows.max() - rows.min() + 1 == pytest.approx(extent_y * view.sy, abs=4), shot

    # The status text above the robot in teleoperation's colour (0, 0.25, 0.9).
    blue = _colour_mask(img, (0, 90), (20, 130), (150, 255))
    text_rows, _ = _window(blue, view, cx, cy, 5.0, 5.0, 3.0, 0.0)
    assert len(text_rows) >= 30, "no status text above the robot (%s)" % shot

    # The goal arrow (cyan, pointing along +x from the goal) and the plan (green).
    assert cyan is not None and len(cyan[0]) >= 20, "current goal not drawn (%s)" % shot
    assert green.sum() >= 100, "the robot's plan is not drawn (%s)" % shot
