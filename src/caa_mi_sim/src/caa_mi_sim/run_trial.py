"""run_trial: one simulated trial of the experiment, headless, end to end.

Starts its own ROS master on a free port (so several trials can run at once), runs
launch/trial.launch with the simulated operator and the recorder, shows the trial's
progress, ends it when every waypoint is visited or at the timeout (reported as timed out,
not as a failure), stops everything it started, and leaves in --out:
trial.bag, metrics.json (computed from the bag), timeline.png, participant.yaml (the drawn
operator) and launch.log. Ctrl-C ends the trial cleanly: the bag is closed and readable,
and the metrics of what was run are written, marked incomplete. With --baseline it runs
the participant's secondary-task-only session instead (launch/sim_baseline.launch, no robot),
with the same outputs and controller "baseline".

The trial needs --min-free MB free on the disk of --out to start, and ends at once, the bag
closed, when the recorder stops (the disk fills up: see caa_mi_experiment.recorder). When the
launch fails, the failing node's FATAL line (or the required node that died) is printed.

With --engine lockstep the trial runs in this one process instead, on fixed steps of sim
time, without a master or transport, as fast as the machine allows (caa_mi_sim.lockstep:
the same nodes' cores on the same parameters, read from trial.launch, or sim_baseline.launch
with --baseline); it leaves the same files, lockstep.log in place of launch.log, and the
same seed gives the same bag and metrics.

Exit status: 0 completed or timed out, 1 the trial could not run (see launch.log),
2 bad arguments (those a node of the launch refuses with a FATAL line too), 3 the disk is
full, 130 interrupted.
"""
import argparse
import json
import os
import signal
import subprocess
import sys
import threading
import time

from caa_mi.loa import Level
from caa_mi.own_master import Grace, OwnMaster
from caa_mi.paths import package_path
from caa_mi_experiment.metric_registry import BY_NAME
from caa_mi_experiment.recorder import (DISK_FULL_EXIT, MIN_FREE_MB, STOP_FREE_MB, DiskFull,
                                        check_free_space)
from caa_mi_experiment.director import DirectorParameters
from caa_mi_experiment.trial import (BASELINE, CAA_MI, INTERRUPTED, OPERATOR_SIMULATED,
                                     OVERLAPS, ScheduleParameters)
from caa_mi_sim.experiment import schedule_error, starvation
from caa_mi_sim.launch_log import launch_failure
from caa_mi_sim.provenance import workspace_commit
from caa_mi_sim.operator_profile import (SHIPPED_POPULATIONS, PopulationError,
                                         describe_profile, draw_profile, load_population,
                                         population_path, profile_to_yaml)

# Wall seconds the trial may take to start (master, nodes, maps) before it counts as failed.
START_TIMEOUT = 180.0
# Wall seconds roslaunch gets to stop its nodes (and the recorder its bag) before SIGTERM,
# and then SIGTERM before SIGKILL.
STOP_TIMEOUT = 30.0
STOP_GRACE = Grace(STOP_TIMEOUT, terminate=10.0, kill=5.0)
# Sim s per wall s by default: headless, and in front of the display. A baseline runs at
# the headless trials' factor although it could go faster (no physics): its operator's
# answers then come under the same conditions as theirs (issue 19).
REAL_TIME_FACTOR, GUI_REAL_TIME_FACTOR = 3.0, 1.0
REAL_TIME_FACTORS_HELP = "%g headless (a --baseline too, as the trials), %g with --gui" % (
    REAL_TIME_FACTOR, GUI_REAL_TIME_FACTOR)
BRIDGE_NICE = 5  # niceness of the simulation bridge in a trial (see launch_arguments)
ENGINES = ("ros", "lockstep")


def launch_file(name):
    """The path of launch/NAME of the package that owns it: this one (trials, simulation,
    robot) or caa_mi (the controller side's)."""
    problems = []
    for package in ("caa_mi_sim", "caa_mi"):
        try:
            return package_path(package, "launch/" + name, __file__)
        except FileNotFoundError as error:
            problems.append(str(error))
    raise FileNotFoundError("; ".join(problems))


def parse_args(argv):
    """The command line; see --help."""
    parser = argparse.ArgumentParser(
        prog="run_trial", description=__doc__.split("\n\n")[0],
        epilog="Example: rosrun caa_mi_sim run_trial --controller mi --participant 3 "
               "--seed 7 --out trials/p3_mi")
    parser.add_argument("--engine", choices=ENGINES, default=ENGINES[0],
                        help="ros: trial.launch on a master of its own (default); lockstep: "
                             "the same nodes' cores in this one process on fixed steps of sim "
                             "time, a message one physics step late, no master, as fast as "
                             "the machine allows: a seed gives the same bag and metrics")
    parser.add_argument("--baseline", action="store_true",
                        help="the secondary-task-only baseline session (no robot, no controller)")
    parser.add_argument("--controller", default=CAA_MI,
                        help="caa_mi, mi or the path of an FLL rule base (default caa_mi)")
    parser.add_argument("--participant", type=int, default=1,
                        help="simulated participant id (default 1)")
    parser.add_argument("--seed", type=int, default=1,
                        help="seed of the schedule and the operator's choices (default 1)")
    parser.add_argument("--out", default="trials/latest", help="output directory")
    parser.add_argument("--real-time-factor", type=float, default=None,
                        help="sim s per wall s; 0 runs as fast as the machine allows "
                             "(default: %s)" % REAL_TIME_FACTORS_HELP)
    parser.add_argument("--gui", action="store_true",
                        help="open the operator's rviz display on the running trial")
    parser.add_argument("--camera", action="store_true",
                        help="render the robot's camera and record it in the bag")
    parser.add_argument("--timeout", type=float, default=DirectorParameters.timeout,
                        help="s of sim time before the trial ends as timed out (default %g)"
                             % DirectorParameters.timeout)
    parser.add_argument("--waypoints", type=int, default=0,
                        help="visit only the first N waypoints (default 0: all)")
    schedule = ScheduleParameters()
    parser.add_argument("--secondary-duration", type=float, default=schedule.secondary_duration,
                        help="s of the secondary task (default %g)" % schedule.secondary_duration)
    parser.add_argument("--secondary-start", type=float, nargs=2,
                        default=(schedule.secondary_earliest, schedule.secondary_latest),
                        metavar=("EARLIEST", "LATEST"),
                        help="s after the start between which the secondary task begins "
                             "(default %g %g)" % (schedule.secondary_earliest,
                                                  schedule.secondary_latest))
    parser.add_argument("--noise-period", type=float, default=schedule.noise_period,
                        help="s of laser noise, each window (default %g)" % schedule.noise_period)
    parser.add_argument("--noise-windows", type=int, default=schedule.noise_windows,
                        metavar="N", help="laser-noise windows in the trial (default %d)"
                        % schedule.noise_windows)
    parser.add_argument("--overlap", choices=OVERLAPS, default=schedule.overlap,
                        help="how the noise windows lie against the secondary task: nested "
                             "(inside it), partial (half in: 1 or 2 windows), independent (at "
                             "random) or area (on entering a region of the route); default %s"
                             % schedule.overlap)
    parser.add_argument("--max-rotation", type=float, default=schedule.max_rotation,
                        metavar="DEG", help="the secondary task's largest rotation, its "
                        "difficulty (default %g; a --baseline too)" % schedule.max_rotation)
    parser.add_argument("--population", default="", metavar="FILE|NAME",
                        help="population ranges of the simulated operators: a file, or a "
                             "shipped population's name (%s; default: the package's "
                             "config/operator_population.yaml, fitted to the paper by "
                             "calibrate_population)" % ", ".join(SHIPPED_POPULATIONS))
    parser.add_argument("--population-seed", type=int, default=0,
                        help="which population participant N is drawn from (default 0)")
    parser.add_argument("--quiet", action="store_true",
                        help="no progress line and no metrics table (the files are written)")
    parser.add_argument("--min-free", type=float, default=MIN_FREE_MB, metavar="MB",
                        help="MB the disk of --out needs free to start (default %d: five "
                             "trials' bags without the camera); the trial stops when it "
                             "falls below %d MB" % (MIN_FREE_MB, STOP_FREE_MB))
    args = parser.parse_args(argv)
    checks = [(args.real_time_factor is None or args.real_time_factor >= 0,
               "--real-time-factor must be >= 0"),
              (args.timeout > 0, "--timeout must be > 0"),
              (args.waypoints >= 0, "--waypoints must be >= 0"),
              (args.secondary_duration > 0, "--secondary-duration must be > 0"),
              (args.noise_period > 0, "--noise-period must be > 0"),
              (args.noise_windows >= 1, "--noise-windows must be >= 1"),
              (0 <= args.max_rotation <= 360, "--max-rotation must be in [0, 360]"),
              (0 <= args.secondary_start[0] <= args.secondary_start[1],
               "--secondary-start needs 0 <= EARLIEST <= LATEST"),
              (args.participant >= 0, "--participant must be >= 0"),
              (args.min_free > STOP_FREE_MB, "--min-free must be > %d" % STOP_FREE_MB),
              (args.seed >= 0, "--seed must be >= 0")]
    for ok, message in checks:
        if not ok:
            parser.error(message)
    if not args.baseline:
        error = schedule_error(args.waypoints, secondary_duration=args.secondary_duration,
                               secondary_earliest=args.secondary_start[0],
                               secondary_latest=args.secondary_start[1],
                               noise_period=args.noise_period, noise_windows=args.noise_windows,
                               overlap=args.overlap, max_rotation=args.max_rotation)
        if error:
            parser.error("the protocol cannot be laid out: %s" % error)
    if args.baseline and args.gui:
        parser.error("--gui shows the robot: a --baseline session has none")
    if args.engine == "lockstep" and (args.gui or args.real_time_factor is not None):
        parser.error("--engine lockstep runs a session headless and unpaced: no --gui or "
                     "--real-time-factor")
    if args.real_time_factor is None:
        args.real_time_factor = GUI_REAL_TIME_FACTOR if args.gui else REAL_TIME_FACTOR
    return args


def _level_name(level):
    """caa_mi.loa's name of an LOA number, "?" for one it does not know."""
    try:
        return Level(level).name.lower()
    except ValueError:
        return "?"


class Progress:
    """The trial's progress from trial/status, for the progress line and the end."""

    def __init__(self):
        self.status = None
        self.lock = threading.Lock()
        self.first = self.done = None  # (wall clock, sim elapsed) of the first, final status

    def on_status(self, msg):
        """trial/status callback."""
        with self.lock:
            self.status = msg
            mark = (time.monotonic(), msg.elapsed)
            if self.first is None:
                self.first = mark
            if msg.done and self.done is None:
                self.done = mark

    def real_time_factor(self):
        """Sim s per wall s between the first status and the final one; None if unknown."""
        with self.lock:
            if self.first is None or self.done is None or self.done[0] <= self.first[0]:
                return None
            return (self.done[1] - self.first[1]) / (self.done[0] - self.first[0])


def prepare_out(args, out):
    """Write participant.yaml into ``out`` and clear what an earlier run left there; return
    the drawn profile. DiskFull (before anything is cleared) when its disk has less than
    --min-free free."""
    os.makedirs(out, exist_ok=True)
    check_free_space(out, args.min_free)
    for name in ("trial.bag", "trial.bag.active", "metrics.json", "timeline.png"):
        path = os.path.join(out, name)
        if os.path.exists(path):
            os.remove(path)
    profile = draw_profile(load_population(population_path(args.population)),
                           args.participant, args.population_seed)
    with open(os.path.join(out, "participant.yaml"), "w", encoding="utf-8") as stream:
        stream.write(profile_to_yaml(profile))
    return profile


def launch_arguments(args, out):
    """The launch file's arguments for a run of ``args`` writing into ``out``: both engines
    read trial.launch with these (the lockstep one reads its parameters from it)."""
    a, bag = args, os.path.join(out, "trial.bag")
    if a.baseline:
        values = {"operator": OPERATOR_SIMULATED, "participant": a.participant, "seed": a.seed,
                  "participant_file": os.path.join(out, "participant.yaml"),
                  "population_seed": a.population_seed,
                  "secondary_duration": a.secondary_duration,
                  "max_rotation": a.max_rotation, "record": "true",
                  "bag": bag, "record_min_free": a.min_free,
                  "real_time_factor": a.real_time_factor}
        return ["%s:=%s" % item for item in values.items()]
    values = {"operator": OPERATOR_SIMULATED, "controller": a.controller,
              "participant": a.participant, "seed": a.seed,
              "participant_file": os.path.join(out, "participant.yaml"),
              "population_seed": a.population_seed, "waypoints": a.waypoints,
              "timeout": a.timeout, "secondary_duration": a.secondary_duration,
              "secondary_earliest": a.secondary_start[0],
              "secondary_latest": a.secondary_start[1],
              "noise_period": a.noise_period, "noise_windows": a.noise_windows,
              "overlap": a.overlap, "max_rotation": a.max_rotation,
              "record": "true", "bag": bag,
              "record_min_free": a.min_free,
              "record_camera": str(a.camera).lower(), "camera": str(a.camera or a.gui).lower(),
              "real_time_factor": a.real_time_factor, "rviz": str(a.gui).lower(),
              "initial_level": "teleop",
              # Faster than real time, a node starved for a moment sees its inputs go
              # stale (CAA-MI would then fall back to MI): on a full machine the bridge
              # yields, and simulated time slows instead.
              "bridge_nice": BRIDGE_NICE}
    return ["%s:=%s" % item for item in values.items()]


def progress_line(status, wall):
    """The progress line of a trial/status (TrialStatus) ``wall`` s into the run."""
    return ("sim %6.1f s | waypoints %d/%d%s | LOA %-8s | wall %5.1f s"
            % (status.elapsed, status.waypoints_visited, status.waypoints_total,
               " (next %s)" % status.next_waypoint if status.next_waypoint else "",
               _level_name(status.level), wall))


class TrialRun:
    """One trial's processes and files."""

    def __init__(self, args):
        self.args = args
        self.out = os.path.abspath(args.out)
        self.bag = os.path.join(self.out, "trial.bag")
        self.master = OwnMaster(os.path.join(self.out, "ros"))  # its own log directory too
        self.port = self.master.port
        self.process = None
        self.progress = Progress()
        self.wall_start = None

    def launch_file(self):
        """The launch file this run starts."""
        return launch_file("sim_baseline.launch" if self.args.baseline else "trial.launch")

    def start(self):
        """Start roslaunch (which starts the master on this trial's port), its output in
        launch.log after the command line; it gets SIGTERM if this runner dies."""
        arguments = [self.launch_file()] + launch_arguments(self.args, self.out)
        self.wall_start = time.monotonic()
        # A session of its own: Ctrl-C on the terminal reaches this runner only, which then
        # stops the launch in order (SIGINT to roslaunch, which stops its nodes).
        self.process = self.master.launch(arguments, screen=True, grace=STOP_GRACE,
                                          log=os.path.join(self.out, "launch.log"),
                                          die_with_parent=True)

    def connect(self):
        """Listen to trial/status as a ROS client of this trial's master."""
        env = self.master.env
        os.environ.update({k: env[k] for k in ("ROS_MASTER_URI", "ROS_HOSTNAME", "ROS_HOME",
                                               "ROS_LOG_DIR")})
        import rosgraph
        deadline = time.monotonic() + START_TIMEOUT
        while not rosgraph.is_master_online():
            if self.process.poll() is not None or time.monotonic() > deadline:
                return False
            time.sleep(0.2)
        import rospy

        from caa_mi_msgs.msg import TrialStatus
        rospy.init_node("run_trial", anonymous=True, disable_signals=True)
        rospy.Subscriber("trial/status", TrialStatus, self.progress.on_status)
        return True

    def wait(self):
        """Wait for the trial to end; return "ended", "failed: ..." or "interrupted"."""
        last_line = 0.0
        tty = sys.stdout.isatty() and not self.args.quiet
        try:
            while self.process.poll() is None:
                time.sleep(0.25)
                status = self.progress.status
                wall = time.monotonic() - self.wall_start
                if status is None and wall > START_TIMEOUT:
                    return "failed: the trial did not start within %.0f s" % START_TIMEOUT
                if status is not None and not self.args.quiet and (tty or wall - last_line >= 15):
                    last_line = wall
                    line = progress_line(status, wall)
                    print(("\r" + line) if tty else line, end="" if tty else "\n", flush=True)
            if tty:
                print()
            return "ended" if self.progress.status is not None else \
                "failed: the launch ended before the trial started"
        except KeyboardInterrupt:
            if tty:
                print()
            print("run_trial: interrupted: stopping the trial and closing the bag",
                  file=sys.stderr)
            return INTERRUPTED

    def stop(self):
        """Stop roslaunch and its nodes (SIGINT, then SIGTERM, then SIGKILL), and whatever is
        left on this trial's master (:meth:`caa_mi.own_master.OwnMaster.close`)."""
        if self.process is None:
            return
        self.master.close()
        try:
            import rospy
            rospy.signal_shutdown("trial over")
        except ImportError:
            pass

    def close_bag(self):
        """Make sure the bag is a closed, indexed file (reindex one left .active)."""
        active = self.bag + ".active"
        if os.path.exists(active) and not os.path.exists(self.bag):
            subprocess.run(["rosbag", "reindex", "--output-dir", self.out, active],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
            os.replace(active, self.bag)
        return os.path.exists(self.bag)


def write_results(out, outcome, wall_time, requested, achieved, engine="ros"):
    """metrics.json and timeline.png in ``out`` from its trial.bag; return the metrics.

    The run block says how it ran: ``wall_time`` s, the real-time factor ``requested``
    and the one ``achieved`` over the trial itself (not the start-up and shut-down around
    it; None if unknown), the runner's ``outcome``, the ``engine`` (ros or lockstep) and
    the workspace's ``commit``.
    """
    from caa_mi_experiment.metrics import compute_metrics
    from caa_mi_experiment.trial_bag import read_trial_bag
    from caa_mi_experiment.timeline import plot_timeline
    record = read_trial_bag(os.path.join(out, "trial.bag"))
    metrics = compute_metrics(record)
    metrics["run"] = {"wall_time_s": round(wall_time, 2),
                      "real_time_factor_requested": requested,
                      "real_time_factor_achieved": None if achieved is None
                      else round(achieved, 2),
                      "runner_outcome": outcome, "engine": engine,
                      "commit": workspace_commit()}
    with open(os.path.join(out, "metrics.json"), "w", encoding="utf-8") as stream:
        json.dump(metrics, stream, indent=2, sort_keys=False)
        stream.write("\n")
    plot_timeline(record, os.path.join(out, "timeline.png"), metrics)
    return metrics


#: The console summary's rows: (metric, its label here; indented where it details the row above).
#: Each value is shown as the registry says (:meth:`caa_mi_experiment.metric_registry.Metric.show`).
SUMMARY = [("outcome", "outcome"), ("completion_time_s", "completion time"),
           ("waypoints_visited", "waypoints visited"),
           ("loa_switches", "LOA switches"), ("operator_switches", "  by the operator"),
           ("ai_switches", "  by the AI"),
           ("ai_switches_to_teleop_unavailable", "AI switches to teleop, operator away"),
           ("time_teleop_s", "time in teleop"), ("time_autonomy_s", "time in autonomy"),
           ("collisions", "collisions"), ("path_length_m", "path length"),
           ("secondary_answers", "secondary-task answers"), ("secondary_correct", "  correct"),
           ("secondary_accuracy", "  accuracy")]


def print_summary(metrics, out, log="launch.log"):
    """The metrics as a small table, and the files in ``out`` (``log``: the run's log)."""
    print("trial: participant %s, controller %s, seed %s" % (
        metrics.get("participant"), metrics.get("controller"), metrics.get("seed")))
    for key, label in SUMMARY:
        value = metrics.get(key)
        print("  %-38s %s" % (label, "n/a" if value is None else BY_NAME[key].show(value)))
    run = metrics["run"]
    print("  %-38s %.1f s (real-time factor %s)" % ("wall time", run["wall_time_s"],
                                                     run["real_time_factor_achieved"]))
    if metrics.get("starved"):
        print("  warning: this trial starved: %s, and the trial does not show the "
              "controller; run_experiment and analyze leave it out (a lower "
              "--real-time-factor avoids it)" % starvation(metrics))
    print("files: %s/{trial.bag, metrics.json, timeline.png, participant.yaml, %s}"
          % (out, log))


def _interrupt(_signum, _frame):
    raise KeyboardInterrupt


def main(argv=None):
    """Run one trial; see --help."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    if args.engine == "lockstep":
        from caa_mi_sim.lockstep.runner import run_lockstep
        return run_lockstep(args)
    run = TrialRun(args)
    try:
        profile = prepare_out(args, run.out)
    except DiskFull as error:
        print("run_trial: error: %s" % error, file=sys.stderr)
        return DISK_FULL_EXIT
    except (PopulationError, ValueError, OSError) as error:
        print("run_trial: error: %s" % error, file=sys.stderr)
        return 2
    try:
        run.launch_file()
    except FileNotFoundError as error:
        print("run_trial: error: %s: run scripts/setup.sh and source devel/setup.bash" % error,
              file=sys.stderr)
        return 1
    if not args.quiet:
        print("run_trial: %s, controller %s, seed %d, real-time factor %s, master port %d"
              % (describe_profile(profile), BASELINE if args.baseline else args.controller,
                 args.seed, args.real_time_factor or "unlimited", run.port), flush=True)
    outcome = "failed: the master did not start"
    interrupted = False
    previous = signal.signal(signal.SIGTERM, _interrupt)  # kill PID ends a trial like Ctrl-C
    try:
        run.start()
        if run.connect():
            outcome = run.wait()
    except KeyboardInterrupt:
        outcome = INTERRUPTED
    finally:
        interrupted = outcome == INTERRUPTED
        wall_time = time.monotonic() - run.wall_start if run.wall_start else 0.0
        try:
            run.stop()
        except KeyboardInterrupt:  # a second Ctrl-C: stop harder, but still stop
            run.master.close(hard=True)
        signal.signal(signal.SIGTERM, previous)
    log = os.path.join(run.out, "launch.log")
    bag = run.close_bag()
    failure = None if interrupted else launch_failure(log)
    because = ": " + failure.reason if failure else ""
    if failure and failure.recorder:  # the bag stops where the recording did: no metrics
        print("run_trial: error: the trial was stopped%s; see %s" % (because, log),
              file=sys.stderr)
        return failure.status
    if not bag or outcome.startswith("failed"):
        print("run_trial: error: %s%s; see %s" % (
            outcome[len("failed: "):] if outcome.startswith("failed") else "no bag was written",
            because, log), file=sys.stderr)
        return failure.status if failure else 1
    try:
        metrics = write_results(run.out, outcome, wall_time, args.real_time_factor,
                                run.progress.real_time_factor())
    except Exception as error:  # a bag too damaged to analyse: say so, keep the bag
        print("run_trial: error: the trial ran but its bag could not be analysed: %s" % error,
              file=sys.stderr)
        return 1
    if not args.quiet:
        print_summary(metrics, run.out)
    if interrupted:
        return 130
    if not metrics["complete"]:  # the launch ended (a node died) before the trial did
        print("run_trial: error: the trial ended early without reaching its end%s; its "
              "metrics are marked incomplete; see %s" % (because, log), file=sys.stderr)
        return failure.status if failure else 1
    return 0
