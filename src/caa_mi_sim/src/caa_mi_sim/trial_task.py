"""trial_task: the Dask task of run_experiment, one run_trial process per attempt.

A worker runs :func:`run_trial_task` for each attempt of a trial: run_trial under
caa_mi_sim.trial_guard in a fresh directory, stopped on the experiment's stop event or its
wall-clock limit, and its outcome classified (caa_mi_sim.experiment.classify) into a
:func:`task_result`.
"""
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time

import distributed

from caa_mi_sim import trial_guard
from caa_mi_sim.experiment import EXIT_DISK_FULL, FAILED, NOT_RUN, classify, read_metrics

#: Seconds between a running task's checks of the experiment's stop event.
STOP_POLL_S = 1.0
#: Seconds a task gives run_trial to stop after SIGTERM before killing it. run_trial itself
#: needs up to 45 s to stop its launch, then reads the bag for the metrics.
STOP_GRACE_S = 300.0

#: Stands for the trial's own directory in a result's reason: the attempt ran in a directory
#: of its own, which the client moves into place (or which is gone, its files returned), so
#: a path in run_trial's error line names the trial's directory once the client has it.
TRIAL_DIRECTORY = "{trial directory}"


def task_result(status, retry=False, reason="", returncode=None, metrics=None, files=None,
                staging=None, wall_s=0.0, disk_full=False):
    """What a task returns to the client (a plain dict, so any task function can build it).

    status: completed, timed_out, interrupted, failed or not_run; retry: whether a failed
    trial may succeed on another attempt; metrics: the trial's metrics.json or None;
    files: {relative path: bytes} when the files travel back to the client, else None;
    staging: the attempt's directory on a filesystem the client shares, else None;
    disk_full: the trial found its disk full (no further trial is started).
    """
    return {"status": status, "retry": retry, "reason": reason, "returncode": returncode,
            "metrics": metrics, "files": files, "staging": staging,
            "host": socket.gethostname(), "wall_s": round(wall_s, 2), "disk_full": disk_full}


def stop_requested(event_name):
    """Whether the experiment's client asked the trials to stop (its Ctrl-C), or no longer
    wants this task's result (the client went away, or cancelled it).

    A failed check reads as "go on": a scheduler that is briefly unreachable must not stop
    a trial of many minutes; a worker that dies stops its trial anyway (see trial_guard).
    """
    try:
        worker = distributed.get_worker()
        task = worker.state.tasks.get(distributed.worker.thread_state.key)
        if task is not None and task.state == "cancelled":
            return True
    except Exception:  # not in a worker (a test calling the task directly), or internals moved
        pass
    if not event_name:
        return False
    try:
        return distributed.Event(event_name).is_set()
    except Exception:  # no client in this worker, or the scheduler unreachable: go on
        return False


def _runner_error(log_path):
    """run_trial's error line from its output, or its last line."""
    try:
        with open(log_path, encoding="utf-8", errors="replace") as stream:
            lines = [line.strip() for line in stream if line.strip()]
    except OSError:
        return ""
    errors = [line for line in lines if line.startswith("run_trial: error:")]
    return (errors or lines or [""])[-1]


def _collect_files(root):
    files = {}
    for directory, _, names in os.walk(root):
        for name in names:
            path = os.path.join(directory, name)
            relative = os.path.relpath(path, root)
            if not os.path.isfile(path):  # a socket or a dangling link
                continue
            with open(path, "rb") as stream:
                files[relative] = stream.read()
    return files


def _command(args, out):
    run_trial = ["rosrun", "caa_mi_sim", "run_trial"] + list(args) + ["--out", out, "--quiet"]
    return trial_guard.command(os.getpid(), run_trial)


def run_trial_task(spec):
    """Dask task: run one run_trial process for ``spec`` and return :func:`task_result`.

    spec (from :meth:`Experiment.spec`): args (run_trial's arguments), name, work_root (a
    directory on the client's filesystem for this attempt, or None: a temporary directory
    on the worker, whose files are returned as bytes), stop_event, wall_limit_s. The
    attempt runs in a fresh directory of its own, so an attempt of a dead worker that is
    still stopping never shares files with its retry.
    """
    started = time.monotonic()
    if stop_requested(spec.get("stop_event")):
        return task_result(NOT_RUN, reason="the experiment was stopped before it started")
    if shutil.which("rosrun") is None:
        return task_result(FAILED, retry=False, reason=(
            "rosrun is not on PATH on worker %s: start the worker from a shell that sourced "
            "the workspace's devel/setup.bash" % socket.gethostname()))
    return_files = spec.get("work_root") is None
    if return_files:
        work = tempfile.mkdtemp(prefix="caa_mi_%s." % spec["name"])
    else:
        os.makedirs(spec["work_root"], exist_ok=True)
        work = tempfile.mkdtemp(prefix=spec["name"] + ".", dir=spec["work_root"])
    os.chmod(work, 0o755)  # it becomes the trial's directory: mkdtemp's 0700 is too private
    log_path = os.path.join(work, "runner.log")
    stopping_since, limit_hit, stopped = None, False, False
    with open(log_path, "w", encoding="utf-8") as log:
        # A session of its own: the terminal's Ctrl-C reaches the client only, which stops
        # the trials through the stop event. The guard (trial_guard) gives run_trial exactly
        # one SIGTERM, from this task or when this worker dies.
        process = subprocess.Popen(_command(spec["args"], work), stdout=log,
                                   stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                   start_new_session=True)
        while True:
            try:
                process.wait(STOP_POLL_S)
                break
            except subprocess.TimeoutExpired:
                pass
            now = time.monotonic()
            if stopping_since is None:
                limit_hit = now - started > spec.get("wall_limit_s", float("inf"))
                stopped = not limit_hit and stop_requested(spec.get("stop_event"))
                if limit_hit or stopped:
                    process.send_signal(signal.SIGTERM)
                    stopping_since = now
            elif now - stopping_since > STOP_GRACE_S:
                try:
                    os.killpg(process.pid, signal.SIGKILL)  # the guard and run_trial
                except ProcessLookupError:
                    pass
    metrics = read_metrics(work)
    if limit_hit:
        status, retry, reason = FAILED, True, (
            "no end within the wall-clock limit of %.0f s (a hung simulation?); stopped"
            % spec["wall_limit_s"])
    else:
        status, retry, reason = classify(process.returncode, metrics, stopped,
                                         _runner_error(log_path).replace(work, TRIAL_DIRECTORY))
    files = None
    if return_files:
        files = _collect_files(work)
        shutil.rmtree(work, ignore_errors=True)
    return task_result(status, retry, reason, process.returncode, metrics, files,
                       None if return_files else work, time.monotonic() - started,
                       disk_full=process.returncode == EXIT_DISK_FULL)
