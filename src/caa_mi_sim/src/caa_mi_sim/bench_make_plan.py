"""``rosrun caa_mi_sim bench_make_plan``: move_base's ~make_plan through the service.

Starts navigation.launch (simulation, both navigations, laser noise; camera off) on a master
of its own, once with the simulation at real-time factor 1 and once flat out (0), and calls
``move_base/make_plan`` from the robot's start to the waypoint farthest from it, as a client
would (a new connection per call). Prints the median and spread of the call, beside the
same plan computed in this process (the planner alone, the floor of the service).
"""
import argparse
import json
import math
import os
import statistics
import time

from caa_mi.bench_figures import add_json_option, write_figures
from caa_mi_sim.bench_launch import launched, run_client

START_TIMEOUT_S = 120.0


def _target(world):
    """(start, goal): the robot's start and the waypoint farthest from it."""
    sx, sy = world.robot_start[:2]
    goal = max((w.position for w in world.waypoints),
               key=lambda p: math.hypot(p[0] - sx, p[1] - sy))
    return (sx, sy), tuple(goal)


def measure_service(calls, out):
    """In a process of its own on the benchmark's master: time ``calls`` service calls."""
    import rospy
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.srv import GetPlan

    from caa_mi_sim.world import default_world_path, load_world
    rospy.init_node("bench_make_plan", anonymous=True, disable_signals=True)
    rospy.wait_for_service("move_base/make_plan", START_TIMEOUT_S)
    (sx, sy), (gx, gy) = _target(load_world(default_world_path()))
    start, goal = PoseStamped(), PoseStamped()
    for pose, (x, y) in ((start, (sx, sy)), (goal, (gx, gy))):
        pose.header.frame_id = "map"
        pose.pose.position.x, pose.pose.position.y = x, y
        pose.pose.orientation.w = 1.0
    time.sleep(3.0)  # the costmaps have seen scans; the simulation is running
    times, points = [], 0
    for _ in range(calls):
        began = time.perf_counter()
        response = rospy.ServiceProxy("move_base/make_plan", GetPlan)(start, goal, 0.25)
        times.append(time.perf_counter() - began)
        points = len(response.plan.poses)
    with open(out, "w", encoding="utf-8") as stream:
        json.dump({"times": times, "points": points}, stream)


def run_at(real_time_factor, calls, work):
    """Launch the navigation at ``real_time_factor`` and measure; return the measurement."""
    with launched("navigation.launch", ["real_time_factor:=%s" % real_time_factor,
                                        "camera:=false"], work) as env:
        return run_client(env, "caa_mi_sim.bench_make_plan:measure_service", (calls,),
                          os.path.join(work, "rtf_%s.json" % real_time_factor),
                          START_TIMEOUT_S + 60 + calls * 5)


def _in_process(calls):
    """The planner alone, in this process, on the static map: median seconds."""
    from caa_mi_sim.navigation.costmap import Costmap
    from caa_mi_sim.navigation.global_planner import plan
    from caa_mi_sim.world import default_world_path, load_world, rasterize
    world = load_world(default_world_path())
    grid = rasterize(world, include_unmapped=False)
    costmap = Costmap(grid.cells, grid.resolution, grid.origin)
    start, goal = _target(world)
    times = []
    for _ in range(calls):
        began = time.perf_counter()
        plan(costmap, start, goal)
        times.append(time.perf_counter() - began)
    return statistics.median(times)


def main(argv=None):
    """Entry point: print the service's median time at each real-time factor."""
    parser = argparse.ArgumentParser(prog="bench_make_plan",
                                     description=__doc__.splitlines()[0].strip("`: "))
    parser.add_argument("--calls", type=int, default=30, help="service calls per setting "
                        "(default 30)")
    parser.add_argument("--work", default="/tmp/caa_mi_bench_make_plan",
                        help="ROS home and logs of the benchmark's masters")
    add_json_option(parser)
    args = parser.parse_args(argv)
    if args.calls < 1:
        parser.error("--calls must be >= 1")
    os.makedirs(args.work, exist_ok=True)
    figures = {"calls": args.calls, "in_process_ms": 1e3 * _in_process(args.calls)}
    print("planner alone, in process: median %.1f ms over %d"
          % (figures["in_process_ms"], args.calls))
    for rtf, key, label in ((1.0, "real_time", "real-time factor 1"),
                            (0.0, "flat_out", "flat out (real-time factor 0)")):
        result = run_at(rtf, args.calls, args.work)
        times = sorted(result["times"])
        figures[key] = {"median_ms": 1e3 * statistics.median(times),
                        "p90_ms": 1e3 * times[int(0.9 * (len(times) - 1))]}
        print("make_plan through the service, %s: median %.1f ms, 90th percentile %.1f ms "
              "over %d calls (%d points)"
              % (label, figures[key]["median_ms"], figures[key]["p90_ms"], len(times),
                 result["points"]))
    write_figures(args.json, figures)
    return 0
