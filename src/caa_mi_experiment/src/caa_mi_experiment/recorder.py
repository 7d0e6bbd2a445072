"""trial_recorder: records a trial's bag with rosbag, topics from config/record.yaml.

The list of recorded topics lives in one YAML file, so the launch file, the tests and the
README agree. It runs rosbag's recorder as its child and passes roslaunch's SIGINT (or
SIGTERM) on to it at the end of a trial, so the bag is closed cleanly.

A recording never stops unnoticed. rosbag record refuses to write, and closes its bag, when
its disk has less than its --min-space free (1 GB by default, checked only every 20 s), and
the `rosbag record` front end then exits 0; a write that finds the disk full aborts it,
leaving an unindexed .active bag. So this starts only with --min-free MB free on the bag's
disk, checks that space twice a second while recording, stops rosbag (its bag closed)
before the disk is full, and ends with an error line saying why (exit 3 for a full disk, 1
when rosbag stopped for another reason) whenever the recording stops before it was asked
to: protocol.launch, which every trial and baseline includes, makes this node required, so
the trial ends with it.
"""
import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time

import yaml

from caa_mi_experiment.paths import config_path

COMPRESSIONS = ("lz4", "bz2", "none")  # what rosbag record offers

MB = 1024 * 1024  # as rosbag's --min-space "M" and df -m count
#: MB the bag's disk must have free before a trial starts (--min-free). A 215 s trial
#: (participant 1, seed 1001, all six waypoints) wrote a 6.5 MB bag (lz4, no camera), about
#: 30 kB per simulated second, so one that runs to the 600 s timeout writes about 18 MB;
#: 100 MB holds five of those, for trials that run side by side on one disk, and their
#: logs. A bag with the robot's camera is many times larger: raise it then.
MIN_FREE_MB = 100
#: MB free below which a recording is stopped while rosbag can still close its bag (write
#: the open chunk, up to 768 kB, its index and what it has queued); rosbag's own --min-space
#: is set to it too.
STOP_FREE_MB = 10
#: Seconds between two checks of the free space while recording.
CHECK_PERIOD = 0.5
#: The recorder's exit status (and run_trial's) when the disk is full.
DISK_FULL_EXIT = 3
#: How the recorder's error lines start, and a full disk's reason: run_trial finds them in
#: its launch.log.
ERROR_PREFIX = "trial_recorder: error: "
DISK_FULL = "the disk is full"
#: What rosbag logs when it stops writing: below its --min-space (it then exits), after a
#: failed check of the space (it then drops every message), on a failed write. Never a
#: silent gap in a bag. (Its "Less than 5 x ... free" is a warning only.)
ROSBAG_STOPPED = ("Disabling recording", "logging disabled", "Problem writing data to disk")
ANSI_COLOUR = re.compile(r"\x1b\[[0-9;]*m")  # rosconsole colours its lines


class DiskFull(Exception):
    """Too little free space for a recording; the message says where and how much."""


def free_mb(path):
    """MB free, for this user, on the filesystem holding ``path``."""
    stat = os.statvfs(path)
    return stat.f_bavail * stat.f_frsize / MB


def mount_point(path):
    """The mount point of the filesystem holding ``path``."""
    path = os.path.realpath(path)
    while not os.path.ismount(path):
        path = os.path.dirname(path)
    return path


def _where(directory, free):
    return "%.1f MB free in %s (the disk mounted at %s)" % (free, directory,
                                                            mount_point(directory))


def check_free_space(directory, minimum_mb, option="--min-free"):
    """Raise :class:`DiskFull` when the filesystem of ``directory`` has less than
    ``minimum_mb`` MB free (``option`` names the setting in the message)."""
    free = free_mb(directory)
    if free < minimum_mb:
        raise DiskFull("%s: %s; a trial needs at least %g MB (%s): free space or record "
                       "elsewhere" % (DISK_FULL, _where(directory, free), minimum_mb, option))


def recorded_topics(path=None, camera=False):
    """The topics of the record file (config/record.yaml); the camera's only if asked."""
    path = path or config_path("record.yaml")
    try:
        with open(path, encoding="utf-8") as stream:
            data = yaml.safe_load(stream)
    except (OSError, yaml.YAMLError) as error:
        raise ValueError("%s: cannot read the topic list: %s" % (path, error)) from None
    if not isinstance(data, dict):
        raise ValueError("%s: expected a mapping with 'topics'" % path)

    def names(key, default):
        value = data.get(key, default)
        if not isinstance(value, list) or not all(isinstance(t, str) and t for t in value):
            raise ValueError("%s: '%s' must be a list of topic names" % (path, key))
        return value

    topics = names("topics", None)
    if not topics:
        raise ValueError("%s: 'topics' is empty: rosbag would record nothing" % path)
    extra = names("camera_topics", [])
    compression = data.get("compression", "lz4")
    if compression not in COMPRESSIONS:
        raise ValueError("%s: compression %r: use one of %s"
                         % (path, compression, ", ".join(COMPRESSIONS)))
    return list(topics) + (list(extra) if camera else []), compression


def record_command(bag, topics, compression="lz4", ros_args=(), min_space_mb=STOP_FREE_MB):
    """The command line of rosbag's recorder for ``bag`` and ``topics``: its executable
    itself (rosrun execs it), not the `rosbag record` front end, which offers no --min-space
    (its 1 GB default refuses many a laptop's disk) and exits 0 when recording fails."""
    command = ["rosrun", "rosbag", "record", "-O", bag, "--min-space", "%dM" % min_space_mb]
    if compression != "none":
        command.append("--%s" % compression)
    return command + list(topics) + list(ros_args)


def _watch_rosbag_errors(stream, seen):
    """Pass rosbag's stderr through, keeping each line that says it stopped writing."""
    for raw in iter(stream.readline, b""):
        text = raw.decode("utf-8", "replace")
        sys.stderr.write(text)
        sys.stderr.flush()
        line = ANSI_COLOUR.sub("", text).strip()
        if any(phrase in line for phrase in ROSBAG_STOPPED):
            seen.append(line)


def supervise(command, bag, stop_free_mb=STOP_FREE_MB, period=CHECK_PERIOD):
    """Run rosbag's recorder ``command`` writing ``bag``; return the exit status.

    SIGINT and SIGTERM are passed on to rosbag (it closes the bag): 0. Should the free space
    fall below ``stop_free_mb`` or rosbag say that it stopped writing, rosbag is stopped
    the same way while it can still close the bag; that, or rosbag ending on its own,
    prints why and returns DISK_FULL_EXIT (the disk is full) or 1.
    """
    directory = os.path.dirname(os.path.abspath(bag))
    started = time.monotonic()
    child = subprocess.Popen(command, stderr=subprocess.PIPE)
    asked, seen, problem = [], [], None

    def forward(signum, _frame):
        asked.append(signum)
        if child.poll() is None:
            child.send_signal(signum)

    previous = {sig: signal.signal(sig, forward) for sig in (signal.SIGINT, signal.SIGTERM)}
    reader = threading.Thread(target=_watch_rosbag_errors, args=(child.stderr, seen),
                              daemon=True)
    reader.start()
    while True:
        try:
            returncode = child.wait(period)
            break
        except subprocess.TimeoutExpired:
            pass
        if asked or problem is not None:
            continue
        free = free_mb(directory)
        if free < stop_free_mb or seen:
            problem = free
            child.send_signal(signal.SIGINT)
    reader.join(5.0)
    for sig, handler in previous.items():
        signal.signal(sig, handler)
    if asked and problem is None:
        return 0
    free = min(free_mb(directory), problem if problem is not None else float("inf"))
    # rosbag's own space check says so; "logging disabled" may be a failed check instead.
    full = free < stop_free_mb or any(ROSBAG_STOPPED[0] in line for line in seen)
    said = ": rosbag: %s" % seen[0] if seen else ""
    # rosbag renames the bag from .active once it has closed it.
    closed = "its bag is left unindexed (%s.active)" % bag if os.path.exists(
        bag + ".active") else "its bag is closed"
    if full:
        message = ("%s: %s; the recording stopped %.0f s in and %s: free space, or record "
                   "elsewhere, and run the trial again%s"
                   % (DISK_FULL, _where(directory, free), time.monotonic() - started, closed,
                      said))
    else:
        message = ("rosbag stopped recording %.0f s in (exit status %s) and %s%s"
                   % (time.monotonic() - started, returncode, closed, said))
    print(ERROR_PREFIX + message, file=sys.stderr, flush=True)
    return DISK_FULL_EXIT if full else 1


def main(argv=None):
    """Parse the arguments, check the free space and record until stopped (see the module's
    docstring); return the exit status."""
    argv = sys.argv[1:] if argv is None else argv
    ros_args = [a for a in argv if ":=" in a]  # roslaunch's __name, __log and remappings
    parser = argparse.ArgumentParser(prog="trial_recorder", description=__doc__.split("\n\n")[0])
    parser.add_argument("--bag", required=True, help="bag file to write (.bag)")
    parser.add_argument("--camera", default="false", choices=("true", "false"),
                        help="also record the robot's camera (default false)")
    parser.add_argument("--topics", default=None,
                        help="topic list YAML (default: the package's config/record.yaml)")
    parser.add_argument("--min-free", type=float, default=MIN_FREE_MB, metavar="MB",
                        help="MB the bag's disk must have free to start (default %d: five "
                             "trials without the camera); recording stops, with an error, "
                             "below %d MB" % (MIN_FREE_MB, STOP_FREE_MB))
    args = parser.parse_args([a for a in argv if ":=" not in a])
    if not args.min_free > STOP_FREE_MB:
        parser.error("--min-free must be > %d MB" % STOP_FREE_MB)
    try:
        topics, compression = recorded_topics(args.topics, args.camera == "true")
    except ValueError as error:
        print(ERROR_PREFIX + str(error), file=sys.stderr)
        return 2
    if shutil.which("rosbag") is None:
        print(ERROR_PREFIX + "rosbag is not installed: run scripts/setup.sh", file=sys.stderr)
        return 2
    directory = os.path.dirname(os.path.abspath(args.bag))
    try:
        os.makedirs(directory, exist_ok=True)
        check_free_space(directory, args.min_free)
    except DiskFull as error:
        print(ERROR_PREFIX + str(error), file=sys.stderr)
        return DISK_FULL_EXIT
    except OSError as error:
        print(ERROR_PREFIX + "cannot record into %s: %s" % (directory, error.strerror),
              file=sys.stderr)
        return 2
    bag = os.path.abspath(args.bag)
    return supervise(record_command(bag, topics, compression, ros_args), bag)
