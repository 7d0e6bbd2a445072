"""``rosrun caa_mi_sim bench_nav``: global plan, local planner cycle and costmap update times,
and each stage's cost a controller cycle while the robot's navigation drives legs of the
arena in process, beside the simulation's own cost for the same cycles."""
import argparse
import statistics
import time

import numpy as np

from caa_mi.bench_figures import add_json_option, write_figures
from caa_mi_sim.navigation.costmap import Costmap
from caa_mi_sim.navigation.global_planner import plan
from caa_mi_sim.navigation.local_planner import LocalPlanner
from caa_mi_sim.navigation.navigator import GoalState, Navigator
from caa_mi_sim.physics import Simulation
from caa_mi_sim.world import default_world_path, load_world, rasterize


def _median_ms(function, runs):
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def main(argv=None):
    """Entry point: print median milliseconds of each navigation stage."""
    parser = argparse.ArgumentParser(prog="bench_nav", description=__doc__.splitlines()[0])
    parser.add_argument("--world", default=default_world_path(), help="world YAML")
    parser.add_argument("--runs", type=int, default=20, help="repetitions (default 20)")
    parser.add_argument("--legs", type=int, default=3,
                        help="waypoint legs driven in process for the per-cycle costs "
                             "(default 3; 0: none)")
    add_json_option(parser)
    args = parser.parse_args(argv)
    world = load_world(args.world)
    grid = rasterize(world, include_unmapped=True)
    costmap = Costmap(grid.cells, grid.resolution, grid.origin)
    x0, y0, x1, y1 = world.bounds
    start, goal = (x0 + 1.0, y0 + 1.0), (x1 - 1.0, y1 - 1.0)  # opposite corners
    result = plan(costmap, start, goal)
    print("grid %d x %d at %.2f m; corner-to-corner plan: %d points, %s"
          % (grid.width, grid.height, grid.resolution, len(result.points),
             "ok" if result.ok else result.reason))
    figures = {"runs": args.runs, "grid": [grid.width, grid.height],
               "plan_ms": _median_ms(lambda: plan(costmap, start, goal), args.runs),
               "plan_whole_grid_ms": _median_ms(
                   lambda: plan(costmap, start, goal, coarse_factor=1), args.runs)}
    print("global plan, coarse 3 x 3 then a 1 m corridor: median %.1f ms over %d"
          % (figures["plan_ms"], args.runs))
    print("global plan, whole fine grid (baseline): median %.1f ms over %d"
          % (figures["plan_whole_grid_ms"], args.runs))
    points = [world.robot_start[:2]] + [w.position for w in world.waypoints]
    legs = list(zip(points[:-1], points[1:]))
    if legs:  # what a trial plans: one leg at a time
        figures["leg_plan_ms"] = _median_ms(lambda: [plan(costmap, a, b) for a, b in legs],
                                            args.runs) / len(legs)
        print("global plan, each of the %d waypoint legs: median %.1f ms over %d"
              % (len(legs), figures["leg_plan_ms"], args.runs))
    local = LocalPlanner()
    local.set_path(costmap, result.points)
    pose = (start[0], start[1], 0.7)
    figures["local_cycle_ms"] = _median_ms(lambda: local.compute(costmap, pose, (0.3, 0.0), 0.2),
                                           args.runs * 5)
    print("local planner cycle (%d x %d samples, %.1f s rollouts): median %.2f ms"
          % (local.p.vx_samples + 1, local.p.vth_samples, local.p.sim_time,
             figures["local_cycle_ms"]))
    # Scans from two poses half a metre apart, in turn: each changes cells the other
    # marked, as a moving robot's do; then one scan again, which changes nothing.
    sim = Simulation(world)
    laser = sim.laser
    scans = []
    for shift in (0.0, 0.5):
        x, y, heading = world.robot_start
        sim.set_pose(x + shift * np.cos(heading), y + shift * np.sin(heading), heading)
        (ox, oy, _), yaw = sim.laser_origin()
        scans.append(((ox, oy), laser.angle_min + np.arange(laser.beams) * laser.angle_increment
                      + yaw, sim.scan()))
    sim.close()
    mapped = rasterize(world, include_unmapped=False)
    robot_costmap = Costmap(mapped.cells, mapped.resolution, mapped.origin)
    turn = [0]

    def next_scan():
        origin, angles, ranges = scans[turn[0] % 2]
        turn[0] += 1
        robot_costmap.update_from_scan(origin, angles, ranges, laser.range_min,
                                       laser.range_max)
    figures["costmap_update_ms"] = _median_ms(next_scan, args.runs)
    origin, angles, ranges = scans[0]
    figures["costmap_update_unchanged_ms"] = _median_ms(
        lambda: robot_costmap.update_from_scan(origin, angles, ranges, laser.range_min,
                                               laser.range_max), args.runs)
    print("costmap update (541-beam scan, mark, clear, inflate where it changed): median "
          "%.1f ms; a scan that changes nothing: %.1f ms"
          % (figures["costmap_update_ms"], figures["costmap_update_unchanged_ms"]))
    if args.legs:
        figures["drive"] = drive_legs(world, args.legs)
        drive = figures["drive"]
        print("the robot's navigation in process over %d legs (%.0f s of sim time, %d cycles), "
              "ms a cycle: scan %.2f, navigator %.2f (of which plans %.2f), against the "
              "simulation's %.2f (physics and laser): navigation / simulation %.2f"
              % (args.legs, drive["sim_s"], drive["cycles"], drive["scan_ms"],
                 drive["navigator_ms"], drive["plan_ms"], drive["simulation_ms"],
                 (drive["scan_ms"] + drive["navigator_ms"]) / drive["simulation_ms"]))
    write_figures(args.json, figures)
    return 0


def drive_legs(world, legs):
    """Drive the robot's navigation (static map, clean laser) in process over the first
    ``legs`` waypoint legs, one scan per controller cycle as the node integrates them;
    mean ms a cycle of each stage, and of the simulation that produced the cycle."""
    sim = Simulation(world)
    grid = rasterize(world, include_unmapped=False)
    navigator = Navigator(Costmap(grid.cells, grid.resolution, grid.origin), LocalPlanner())
    laser = sim.laser
    beams = laser.angle_min + np.arange(laser.beams) * laser.angle_increment
    steps = int(round(1.0 / (navigator.p.controller_frequency * sim.timestep)))
    spent = {"scan": 0.0, "navigator": 0.0, "plan": 0.0, "simulation": 0.0}
    plan_calls = navigator._plan

    def timed_plan(*args, **kwargs):
        began = time.perf_counter()
        try:
            return plan_calls(*args, **kwargs)
        finally:
            spent["plan"] += time.perf_counter() - began
    navigator._plan = timed_plan
    cycles = 0
    try:
        for waypoint in world.waypoints[:legs]:
            x, y = waypoint.position
            navigator.set_goal(x, y, 0.0, sim.pose(), sim.time)
            while navigator.status == GoalState.ACTIVE and sim.time < 600.0 * legs:
                t0 = time.perf_counter()
                ranges = sim.scan()
                (ox, oy, _), yaw = sim.laser_origin()
                t1 = time.perf_counter()
                navigator.costmap.update_from_scan((ox, oy), beams + yaw, ranges,
                                                   laser.range_min, laser.range_max)
                t2 = time.perf_counter()
                step = navigator.update(sim.pose(), sim.body_velocity(), sim.time)
                t3 = time.perf_counter()
                for _ in range(steps):
                    sim.drive.command(step.linear, step.angular, sim.time)
                    sim.step()
                spent["simulation"] += (t1 - t0) + time.perf_counter() - t3
                spent["scan"] += t2 - t1
                spent["navigator"] += t3 - t2
                cycles += 1
        sim_s = sim.time
    finally:
        sim.close()
    figures = {name + "_ms": 1e3 * seconds / max(cycles, 1) for name, seconds in spent.items()}
    figures.update({"cycles": cycles, "sim_s": sim_s})
    return figures
