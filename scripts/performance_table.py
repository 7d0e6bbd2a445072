#!/usr/bin/env python3
"""Regenerate docs/performance.md's table from the benchmarks' own figures.

Each row of the table is a template over the figures one benchmark wrote (its ``--json``
file, or the wall time of a timed command), recorded in docs/performance.json with the
machine, date and commit they were measured on. ``--run NAME...`` runs those benchmarks
and records what they wrote; every call then rewrites the table between the markers in
docs/performance.md, so that no figure there is typed by hand. ``--check`` only says
whether the table is what the recorded figures give (a unit test runs it).

Run it from a shell that sourced the workspace (``source devel/setup.bash``), on a machine
doing nothing else: the benchmarks compare against baselines in the same run, but their
absolute figures are this machine's.
"""
import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

from generated_section import replace_section, section_matches

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FIGURES = os.path.join(ROOT, "docs", "performance.json")
TABLE = os.path.join(ROOT, "docs", "performance.md")
BEGIN = ("<!-- The table below is written by scripts/performance_table.py from "
         "docs/performance.json: do not edit it by hand. -->")
END = "<!-- End of the generated table. -->"
FACE = os.path.join(os.path.dirname(ROOT), "shared", "testdata", "faces", "1.jpg")
HOUR_TICKS = 18000  # one hour at the controller's 5 Hz

#: name -> (command as the table shows it, argv, whether it takes --json). A command
#: without --json is timed whole (its figures: command_wall_s).
BENCHMARKS = {
    "replay": ("rosrun caa_mi bench_replay", ["rosrun", "caa_mi", "bench_replay"], True),
    "mi_replay_hour": ("time rosrun caa_mi mi_replay hour.csv",
                       ["rosrun", "caa_mi", "mi_replay", "{work}/hour.csv"], False),
    "sim": ("rosrun caa_mi_sim bench_sim", ["rosrun", "caa_mi_sim", "bench_sim"], True),
    "sim_ros": ("rosrun caa_mi_sim bench_sim --ros",
                ["rosrun", "caa_mi_sim", "bench_sim", "--ros"], True),
    "make_plan": ("rosrun caa_mi_sim bench_make_plan",
                  ["rosrun", "caa_mi_sim", "bench_make_plan"], True),
    "head_pose": ("rosrun caa_mi bench_head_pose ../shared/testdata/faces/1.jpg",
                  ["rosrun", "caa_mi", "bench_head_pose", FACE], True),
    "nav": ("rosrun caa_mi_sim bench_nav", ["rosrun", "caa_mi_sim", "bench_nav"], True),
    "trial": ("rosrun caa_mi_sim bench_trial --engines ros lockstep -- --participant 2 "
              "--controller caa_mi --seed 2",
              ["rosrun", "caa_mi_sim", "bench_trial", "--engines", "ros", "lockstep", "--",
               "--participant", "2", "--controller", "caa_mi", "--seed", "2"], True),
    "equivalence": ("rosrun caa_mi_sim bench_equivalence --participants 10 --jobs 2",
                    ["rosrun", "caa_mi_sim", "bench_equivalence", "--participants", "10",
                     "--jobs", "2", "--out", "{work}/equivalence"], True),
    "real_time_factor": ("rosrun caa_mi_sim bench_real_time_factor --participants 10 "
                         "--jobs 2", ["rosrun", "caa_mi_sim", "bench_real_time_factor",
                                      "--participants", "10", "--jobs", "2", "--out",
                                      "{work}/real_time_factor"], True),
    "experiment": ("time rosrun caa_mi_sim run_experiment --participants 8 --jobs 2",
                   ["rosrun", "caa_mi_sim", "run_experiment", "--participants", "8",
                    "--jobs", "2", "--out", "{work}/experiment"], False),
}

#: The table's rows: (what, benchmark, result template over its figures, target).
ROWS = [
    ("replay tick loop, one hour (18,000 ticks)", "replay",
     "{hour_compiled_s:.2f} s ({compiled_ticks_per_s:,.0f} ticks/s); the same results as "
     "pyfuzzylite's (checked in the run): {identical}", "< 2 s"),
    ("same with pyfuzzylite evaluating (baseline, same run)", "replay",
     "{hour_library_s:.1f} s ({library_ticks_per_s:,.0f} ticks/s)", ""),
    ("`mi_replay` on a one-hour 5 Hz CSV, whole command", "mi_replay_hour",
     "{command_wall_s:.2f} s", "< 2 s"),
    ("bridge real-time factor, camera on (in-process)", "sim",
     "{camera_on[real_time_factor]:.1f} (render {camera_on[percent][render]:.0f}%, rays "
     "{camera_on[percent][rays]:.0f}%, physics {camera_on[percent][physics]:.0f}%, messages "
     "{camera_on[percent][messages]:.0f}%)", ">= 3"),
    ("bridge real-time factor, camera off (in-process)", "sim",
     "{camera_off[real_time_factor]:.1f} (rays {camera_off[percent][rays]:.0f}%, physics "
     "{camera_off[percent][physics]:.0f}%, messages {camera_off[percent][messages]:.0f}%)",
     ">= 10"),
    ("bridge through ROS, `real_time_factor:=0`, subscribers on scan, odom and image",
     "sim_ros", "real-time factor {camera_on[real_time_factor]:.1f} camera on, "
     "{camera_off[real_time_factor]:.1f} camera off", ">= 3 camera on, >= 10 off"),
    ("`move_base/make_plan` through the service, start to the farthest waypoint",
     "make_plan", "median {real_time[median_ms]:.1f} ms (90th percentile "
     "{real_time[p90_ms]:.1f}) at real-time factor 1, {flat_out[median_ms]:.1f} ms "
     "({flat_out[p90_ms]:.1f}) with the sim flat out beside it; the planner alone in process "
     "{in_process_ms:.1f} ms, same run", "<= 50 ms at 1, <= 100 ms flat out"),
    ("head pose, 640x480, one thread, re-detect every frame, OpenCV (the CPU default)",
     "head_pose", "{pipeline[opencv][redetect][fps]:.0f} fps (decode "
     "{pipeline[opencv][redetect][ms][decode]:.1f}, detect "
     "{pipeline[opencv][redetect][ms][detect]:.1f}, landmarks "
     "{pipeline[opencv][redetect][ms][landmarks]:.1f}, pose "
     "{pipeline[opencv][redetect][ms][pose]:.1f} ms)", ">= 30 fps"),
    ("head pose, 640x480, one thread, tracking, OpenCV", "head_pose",
     "{pipeline[opencv][tracking][fps]:.0f} fps (landmarks "
     "{pipeline[opencv][tracking][ms][landmarks]:.1f} ms)", ">= 60 fps"),
    ("same two with torch (`executor:=torch`), same run", "head_pose",
     "{pipeline[torch][redetect][fps]:.0f} fps re-detecting, "
     "{pipeline[torch][tracking][fps]:.0f} fps tracking", ""),
    ("each network alone, OpenCV against torch, one thread, same run", "head_pose",
     "detector {executors[detector][opencv]:.2f} ms against "
     "{executors[detector][torch]:.2f} ms, face mesh {executors[face mesh][opencv]:.2f} ms "
     "against {executors[face mesh][torch]:.2f} ms", "OpenCV <= torch (why it is the default)"),
    ("global plan, 480 x 480 grid, corner to corner, median of 20", "nav",
     "{plan_ms:.0f} ms (coarse 3x3 plan, then a 1 m corridor searched on its bounding box "
     "only)", "<= 50 ms"),
    ("same, one search of the whole fine grid (baseline, same run)", "nav",
     "{plan_whole_grid_ms:.0f} ms", ""),
    ("global plan, each waypoint leg of a trial, median of 20", "nav",
     "{leg_plan_ms:.1f} ms", ""),
    ("local planner cycle (up to 189 samples x 20 rollout steps, footprint checked)", "nav",
     "{local_cycle_ms:.1f} ms", "<= 20 ms"),
    ("costmap update (scan, mark, clear, inflate only around the cells it changed)", "nav",
     "{costmap_update_ms:.1f} ms scanning from a new pose, {costmap_update_unchanged_ms:.1f} ms "
     "for a scan that changes nothing", ""),
    ("the robot's navigation driving three legs in process, a controller cycle", "nav",
     "scan {drive[scan_ms]:.1f} ms, navigator {drive[navigator_ms]:.1f} ms (plans "
     "{drive[plan_ms]:.1f}), against the simulation's {drive[simulation_ms]:.1f} ms for the "
     "same cycles", ""),
    ("one whole trial on the ROS engine, camera off, paper's length", "trial",
     "{wall_s:.0f} s wall for {sim_s:.0f} s of sim time (real-time factor "
     "{real_time_factor} over the trial); {cpu_s:.0f} CPU s ({cores_used:.2f} cores)",
     "<= 120 s wall"),
    ("the same trial on the lockstep engine (`--engine lockstep`), same run", "trial",
     "{lockstep[wall_s]:.0f} s wall, {lockstep[cpu_s]:.0f} CPU s for {lockstep[sim_s]:.0f} s "
     "of sim time: {lockstep_against_ros[cpu]:.2f} of the ROS engine's CPU, "
     "{lockstep_against_ros[wall]:.2f} of its wall time", "<= 0.25 of its CPU"),
    ("the ROS trial: each navigation's CPU against the bridge's, same run", "trial",
     "move_base {navigation_against_bridge[move_base]:.2f}, expert_move_base "
     "{navigation_against_bridge[expert_move_base]:.2f}", "<= 0.35 each"),
    ("the engines agree: one experiment on each (10 participants x MI and CAA-MI, no "
     "baselines, 2 jobs), per controller on completion time, LOA switches, AI switches, AI "
     "switches to teleop while away, time in autonomy, secondary-task correct answers",
     "equivalence", "{agreeing} of {compared} agree ({agreement}); smallest p {min_p:.2f}",
     "all: permutation p > 0.05, means within 10%"),
    ("the same two experiments' cost, lockstep against ros, same run", "equivalence",
     "wall {cost[ros][wall_s]:.0f} s on ros, {cost[lockstep][wall_s]:.0f} s on lockstep: "
     "{lockstep_against_ros[wall_s]:.2f} of the wall time, {lockstep_against_ros[cpu_s]:.2f} "
     "of the CPU", "<= 0.25 of the wall time"),
    ("results independent of the machine's speed: one experiment at real-time factors 1, 3 "
     "and 0 (10 participants x MI and CAA-MI, no baselines, 2 jobs), 3 and 0 against 1 per "
     "controller on AI switches, LOA switches and completion time (paired by participant)",
     "real_time_factor", "{agreeing} of {compared} agree ({agreement}); smallest p "
     "{min_p:.2f}, largest difference {max_relative:.0%}; left out: {left_out}; achieved "
     "factor {runs[rtf_3][achieved][median]:.2f} at 3, {runs[rtf_0][achieved][median]:.2f} "
     "flat out; trials starved {runs[rtf_1][starved]}, {runs[rtf_3][starved]}, "
     "{runs[rtf_0][starved]} of {runs[rtf_0][trials]} at each factor; starved attempts "
     "redone {runs[rtf_1][redone_starved]}, {runs[rtf_3][redone_starved]}, "
     "{runs[rtf_0][redone_starved]}",
     "all: permutation p > 0.05, means within 15%"),
    ("the whole experiment: 8 participants, 16 trials + 8 baselines, 2 jobs", "experiment",
     "{command_wall_s_clock}", "<= 15 min"),
]


def _clock(seconds):
    minutes, rest = divmod(int(round(seconds)), 60)
    return "%d min %02d s" % (minutes, rest)


def render_result(template, figures):
    """One row's result: ``template`` formatted with the benchmark's figures (and the
    command's wall time as minutes and seconds, ``command_wall_s_clock``)."""
    values = dict(figures)
    if "command_wall_s" in values:
        values["command_wall_s_clock"] = _clock(values["command_wall_s"])
    return template.format(**values)


def render_table(recorded):
    """The markdown table for ``recorded`` ({benchmark: record}); a row whose benchmark has
    no record says so."""
    lines = ["| what | command | result | target | measured on |", "|---|---|---|---|---|"]
    for what, name, template, target in ROWS:
        command = BENCHMARKS[name][0]
        record = recorded.get(name)
        if record is None:
            result, where = "not measured yet: `scripts/performance_table.py --run %s`" % name, ""
        else:
            result = render_result(template, record["figures"])
            where = "%s, %s, %s" % (record["machine"], record["date"], record["commit"])
        lines.append("| %s | `%s` | %s | %s | %s |" % (what, command, result, target, where))
    return "\n".join(lines) + "\n"


def machine():
    """This machine in a few words: its CPU model and core count."""
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as stream:
            for line in stream:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return "%s, %d cores" % (" ".join(model.split()), os.cpu_count() or 1)


def commit():
    """HEAD's short hash, with -dirty when tracked files other than this script's own
    outputs (which each record rewrites) differ from it."""
    def git(*args):
        return subprocess.run(["git"] + list(args), cwd=ROOT, capture_output=True,
                              text=True).stdout.strip()
    head = git("rev-parse", "--short", "HEAD") or "unknown"
    own = [":(exclude)%s" % os.path.relpath(p, ROOT) for p in (FIGURES, TABLE)]
    changed = git("status", "--porcelain", "--untracked-files=no", "--", ".", *own)
    return head + ("-dirty" if changed else "")


def _write_hour_csv(path):
    from caa_mi.bench import synthetic_trial
    from caa_mi.replay import write_series_csv
    write_series_csv(path, synthetic_trial(HOUR_TICKS))


def run_benchmark(name, work):
    """Run benchmark ``name`` in the folder ``work``; return its figures (what its --json
    wrote, and the whole command's wall time as command_wall_s)."""
    _, argv, takes_json = BENCHMARKS[name]
    argv = [a.replace("{work}", work) for a in argv]
    if name == "mi_replay_hour":
        _write_hour_csv(os.path.join(work, "hour.csv"))
    figures_path = os.path.join(work, "%s.json" % name)
    if takes_json:
        # bench_trial's own options come before its "--" and run_trial's after it.
        at = argv.index("--") if "--" in argv else len(argv)
        argv = argv[:at] + ["--json", figures_path] + argv[at:]
    print("performance_table: running %s" % " ".join(argv), file=sys.stderr, flush=True)
    began = time.monotonic()
    # What a benchmark prints goes to stderr, as it comes; a timed command's own output
    # (mi_replay's CSV) to a file, as a user would redirect it.
    with open(os.path.join(work, "stdout.txt"), "w", encoding="utf-8") as output:
        proc = subprocess.run(argv, cwd=work, stdout=sys.stderr if takes_json else output)
    wall = time.monotonic() - began
    if proc.returncode != 0:
        raise RuntimeError("%s exited with %d" % (" ".join(argv), proc.returncode))
    figures = {}
    if takes_json:
        with open(figures_path, encoding="utf-8") as stream:
            figures = json.load(stream)
    figures["command_wall_s"] = wall
    return figures


def read_recorded(path=FIGURES):
    """{benchmark: {"figures", "machine", "date", "commit"}} from ``path`` ({} if absent)."""
    if not os.path.exists(path):
        return {}
    with open(path, encoding="utf-8") as stream:
        return json.load(stream)


def write_table(recorded, path=TABLE):
    """Replace the table between the markers of ``path`` with :func:`render_table`'s;
    return whether the file changed."""
    return replace_section(path, BEGIN, END, render_table(recorded))


def check(recorded, path=TABLE):
    """Whether the table in ``path`` is the one the recorded figures give."""
    return section_matches(path, BEGIN, END, render_table(recorded))


def main(argv=None):
    """Command line; see --help."""
    parser = argparse.ArgumentParser(prog="scripts/performance_table.py",
                                     description=__doc__.split("\n\n")[0],
                                     epilog="Benchmarks: %s." % ", ".join(BENCHMARKS))
    parser.add_argument("--run", nargs="+", metavar="NAME", default=[],
                        help="run these benchmarks (or all) and record their figures")
    parser.add_argument("--check", action="store_true",
                        help="only check that the table matches the recorded figures (exit "
                             "1 if not)")
    args = parser.parse_args(argv)
    names = list(BENCHMARKS) if args.run == ["all"] else args.run
    unknown = [n for n in names if n not in BENCHMARKS]
    if unknown:
        parser.error("unknown benchmark %s (known: all, %s)"
                     % (unknown[0], ", ".join(BENCHMARKS)))
    if args.check and names:
        parser.error("--check runs nothing: leave out --run")
    recorded = read_recorded()
    if args.check:
        if check(recorded):
            return 0
        print("performance_table: docs/performance.md's table is not what "
              "docs/performance.json gives: run scripts/performance_table.py", file=sys.stderr)
        return 1
    for name in names:
        with tempfile.TemporaryDirectory(prefix="caa_mi_perf_%s." % name) as work:
            try:
                figures = run_benchmark(name, work)
            except (RuntimeError, OSError, ValueError) as error:
                print("performance_table: error: %s; nothing recorded for it" % error,
                      file=sys.stderr)
                return 1
        recorded[name] = {"figures": figures, "machine": machine(),
                          "date": datetime.date.today().isoformat(), "commit": commit()}
        from caa_mi.bench_figures import write_figures  # the benchmarks need the workspace too
        write_figures(FIGURES, recorded)
    changed = write_table(recorded)
    print("performance_table: %s %s" % (TABLE, "rewritten" if changed else "unchanged"),
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
