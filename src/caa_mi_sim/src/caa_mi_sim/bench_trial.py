"""``rosrun caa_mi_sim bench_trial``: one whole trial's wall time, and which node uses the CPU.

Runs run_trial (every argument after ``--`` goes to it) and samples, once a second, the CPU
time of every process under it from /proc: each ROS node by its name, roslaunch, the
master, the recorder and the runner itself. Prints the trial's sim and wall time, the
real-time factor achieved, and a table of CPU seconds and share of one core per process.
With ``--engines ros lockstep`` it runs the same trial on both engines, one after the other,
and prints the lockstep engine's CPU and wall time against the ROS engine's.
"""
import argparse
import json
import os
import subprocess
import sys
import time

from caa_mi.bench_figures import add_json_option, write_figures
from caa_mi_sim.run_trial import ENGINES

CLOCK_TICKS = os.sysconf("SC_CLK_TCK")


#: The simulation's process, and the navigations measured against it.
BRIDGE = "sim_bridge"
NAVIGATIONS = ("move_base", "expert_move_base")


def _processes():
    """{pid: (ppid, cpu seconds, name)} for every process readable in /proc."""
    table = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open("/proc/%s/stat" % entry, "rb") as stream:
                stat = stream.read().decode("utf-8", "replace")
            with open("/proc/%s/cmdline" % entry, "rb") as stream:
                argv = stream.read().decode("utf-8", "replace").split("\0")
        except OSError:  # gone between listing and reading
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        cpu = (int(fields[11]) + int(fields[12])) / CLOCK_TICKS  # utime + stime
        table[int(entry)] = (int(fields[1]), cpu, _name(argv))
    return table


def _name(argv):
    for arg in argv:
        if arg.startswith("__name:="):
            return arg.split(":=", 1)[1]
    text = " ".join(a for a in argv if a)
    for known in ("rosmaster", "roslaunch", "run_trial", "record"):
        if known in text:
            return {"record": "trial_recorder (rosbag)"}.get(known, known)
    return os.path.basename(argv[0]) if argv and argv[0] else "?"


def _descendants(table, root):
    children = {}
    for pid, (ppid, _, _) in table.items():
        children.setdefault(ppid, []).append(pid)
    found, stack = set(), [root]
    while stack:
        pid = stack.pop()
        if pid in found:
            continue
        found.add(pid)
        stack.extend(children.get(pid, []))
    return found


def run_measured(command):
    """Run ``command`` (a run_trial command line), sampling the CPU of every process under
    it once a second: (exit status, wall s, {process name: CPU s})."""
    start = time.monotonic()
    process = subprocess.Popen(command)
    cpu = {}  # pid -> (name, last cpu seconds seen)
    try:
        while process.poll() is None:
            table = _processes()
            for pid in _descendants(table, process.pid):
                _, seconds, name = table[pid]
                # An exited process (a zombie) has no command line: keep the name it had.
                cpu[pid] = (cpu[pid][0] if pid in cpu and name == "?" else name, seconds)
            time.sleep(1.0)
    except KeyboardInterrupt:
        process.wait()
    by_name = {}
    for name, seconds in cpu.values():
        by_name[name] = by_name.get(name, 0.0) + seconds
    return process.returncode, time.monotonic() - start, by_name


def report(engine, out, wall, by_name):
    """Print one engine's trial and its CPU table; return its figures."""
    with open(os.path.join(out, "metrics.json"), encoding="utf-8") as stream:
        metrics = json.load(stream)
    total = sum(by_name.values())
    sim = metrics["completion_time_s"]
    print("%s engine: %s, %.1f s of sim time, %d/%d waypoints" % (
        engine, metrics["outcome"], sim, metrics["waypoints_visited"] or 0,
        metrics["waypoints_total"]))
    print("wall: %.1f s for the whole command (run_trial %.1f s; real-time factor %s over the "
          "trial)" % (wall, metrics["run"]["wall_time_s"],
                      metrics["run"]["real_time_factor_achieved"]))
    print("CPU: %.1f s in all = %.2f cores on average over the command (%d cores here)"
          % (total, total / wall, os.cpu_count()))
    print("%-28s %10s %8s" % ("process", "CPU s", "% core"))
    for name, seconds in sorted(by_name.items(), key=lambda item: -item[1]):
        print("%-28s %10.1f %8.1f" % (name, seconds, 100.0 * seconds / wall))
    return {"outcome": metrics["outcome"], "sim_s": sim, "wall_s": wall,
            "real_time_factor": metrics["run"]["real_time_factor_achieved"], "cpu_s": total,
            "cores_used": total / wall, "cpu_s_by_process": by_name}


def main(argv=None):
    """Run the benchmark; see --help."""
    argv = sys.argv[1:] if argv is None else argv
    own, trial_args = (argv[:argv.index("--")], argv[argv.index("--") + 1:]) \
        if "--" in argv else (argv, [])
    parser = argparse.ArgumentParser(prog="bench_trial", description=__doc__.split("\n\n")[0],
                                     epilog="Example: rosrun caa_mi_sim bench_trial "
                                            "--engines ros lockstep -- --controller mi --seed 2")
    parser.add_argument("--out", default="/tmp/caa_mi_bench_trial",
                        help="run_trial's output directory (default %(default)s; with two "
                             "engines, one subdirectory each)")
    parser.add_argument("--engines", nargs="+", choices=ENGINES, default=["ros"],
                        help="run the same trial on each of these engines, one after the "
                             "other (default: ros)")
    add_json_option(parser)
    args = parser.parse_args(own)
    if "--engine" in trial_args:
        parser.error("choose the engines with --engines, not run_trial's --engine")
    engines, figures = list(dict.fromkeys(args.engines)), {}
    for engine in engines:
        out = args.out if len(engines) == 1 else os.path.join(args.out, engine)
        status, wall, by_name = run_measured(
            ["rosrun", "caa_mi_sim", "run_trial", "--quiet", "--engine", engine, "--out", out]
            + trial_args)
        if status != 0:
            print("bench_trial: run_trial --engine %s exited with %d; see %s" % (
                engine, status, out), file=sys.stderr)
            return 1
        figures[engine] = report(engine, out, wall, by_name)
    if "ros" in figures:
        # Each navigation's CPU against the bridge's, the same trial: the ratio carries
        # across machines where seconds do not.
        by_name = figures["ros"]["cpu_s_by_process"]
        bridge = by_name.get(BRIDGE, 0.0)
        against = {name: by_name[name] / bridge for name in NAVIGATIONS
                   if name in by_name and bridge > 0}
        figures["ros"]["navigation_against_bridge"] = against
        if against:
            print("navigation CPU against %s's, same run: %s" % (BRIDGE, ", ".join(
                "%s %.2f" % item for item in against.items())))
    if len(figures) == 2:
        cpu, wall = (figures["lockstep"]["cpu_s"] / figures["ros"]["cpu_s"],
                     figures["lockstep"]["wall_s"] / figures["ros"]["wall_s"])
        figures["lockstep_against_ros"] = {"cpu": cpu, "wall": wall}
        print("lockstep against ros, the same trial in one run: CPU %.2f, wall %.2f" % (cpu, wall))
    # The ROS engine's figures stay at the top level, where the table's rows read them.
    write_figures(args.json, dict(figures.get("ros", {}), **{
        key: value for key, value in figures.items() if key != "ros"}))
    return 0
