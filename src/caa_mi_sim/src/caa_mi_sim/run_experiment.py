"""run_experiment: the whole simulated experiment, its trials spread over a Dask cluster.

Plans the within-subjects design (caa_mi_sim.experiment: per participant a
secondary-task-only baseline, then MI and CAA-MI in counterbalanced order, one seed per
participant), skips the trials a previous run finished, runs the rest as run_trial
processes on Dask workers (--jobs local worker processes, or the workers of --scheduler),
retries a failed trial --retries times, and writes trials.csv, summary.md, summary.json and
box plots (with --vary also sweep.md and sweep.png) into --out. When a trial finds its disk
full, no further trial is started (the finished ones are kept; run again to resume).

Exit status: 0 every trial finished, 1 some trials failed (listed at the end), the disk is
full, or the cluster could not be used, 2 bad arguments (an unwritable --out too),
130 interrupted.
"""
import argparse
import errno
import inspect
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import uuid
from collections import OrderedDict

import dask
import distributed
from distributed import WorkerPlugin

from caa_mi.folders import writable_folder
from caa_mi_experiment.director import DirectorParameters
from caa_mi_experiment.recorder import MIN_FREE_MB, DiskFull, check_free_space
from caa_mi_sim import trial_guard
from caa_mi_sim.experiment import (BASELINE, COMPLETED, EXIT_DISK_FULL, FAILED, INTERRUPTED,
                                   NOT_RUN, TIMED_OUT, VARIABLES, ExperimentError, check_settings,
                                   classify, design, format_value, parse_vary, read_metrics,
                                   split_finished, write_settings)
from caa_mi_sim.run_trial import REAL_TIME_FACTORS_HELP

#: Seconds between a running task's checks of the experiment's stop event.
STOP_POLL_S = 1.0
#: Seconds a task gives run_trial to stop after SIGTERM before killing it. run_trial itself
#: needs up to 45 s to stop its launch, then reads the bag for the metrics.
STOP_GRACE_S = 300.0
#: Seconds the client waits, after Ctrl-C, for the running trials to stop and report.
CLIENT_STOP_WAIT_S = STOP_GRACE_S + 60.0
#: Wall-clock limit of one trial: a guard against a hung simulation (sim time that stops),
#: generous enough for a heavily loaded machine (real-time factor 0.05).
WALL_LIMIT_BASE_S = 900.0
WALL_LIMIT_PER_SIM_S = 20.0
#: How long to try to reach --scheduler before giving up.
CONNECT_TIMEOUT = "20s"
#: Where the attempts run before the client moves them into their trial directory.
STAGING = ".staging"


# --------------------------------------------------------------------------- the task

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
                                         _runner_error(log_path))
    files = None
    if return_files:
        files = _collect_files(work)
        shutil.rmtree(work, ignore_errors=True)
    return task_result(status, retry, reason, process.returncode, metrics, files,
                       None if return_files else work, time.monotonic() - started,
                       disk_full=process.returncode == EXIT_DISK_FULL)


# --------------------------------------------------------------------------- the engine

class IgnoreTerminalInterrupt(WorkerPlugin):
    """Makes a local worker ignore the terminal's Ctrl-C.

    Local workers share the terminal's process group, so Ctrl-C would reach them too and
    end them mid-trial; the client stops the trials in order instead (stop event, then
    close). A Python handler, not SIG_IGN, so run_trial started from the worker gets the
    default handling back at exec.
    """
    name = "caa_mi_ignore_terminal_interrupt"

    def setup(self, worker):
        """Install the handler (the worker's event loop runs in its main thread)."""
        try:
            signal.signal(signal.SIGINT, lambda *_: None)
        except ValueError:  # not the main thread: nothing to protect against here
            pass


def register_worker_plugin(client, plugin):
    """Register ``plugin`` (a WorkerPlugin with a ``name``) on every worker of the client's
    cluster, present and future.

    Newer distributed has Client.register_plugin for every kind of plugin and deprecates
    register_worker_plugin; 2023.5, the newest for Python 3.8, has only the latter.
    """
    if hasattr(client, "register_plugin"):
        return client.register_plugin(plugin, name=plugin.name)
    return client.register_worker_plugin(plugin, name=plugin.name)


def as_completed_within(futures, timeout):
    """Iterate over ``futures`` as they complete; TimeoutError (distributed's) once
    ``timeout`` seconds have passed since the call.

    distributed.as_completed takes that timeout in newer distributed, not in 2023.5 (the
    newest for Python 3.8), where :func:`_completed_by_waiting` does the same.
    """
    if "timeout" in inspect.signature(distributed.as_completed).parameters:
        return distributed.as_completed(futures, timeout=timeout)
    return _completed_by_waiting(futures, timeout)


def _completed_by_waiting(futures, timeout):
    deadline = time.monotonic() + timeout
    remaining = list(futures)
    while remaining:
        left = max(0.0, deadline - time.monotonic())
        done, not_done = distributed.wait(remaining, timeout=left, return_when="FIRST_COMPLETED")
        remaining = list(not_done)
        yield from done


def make_local_cluster(n_workers, quiet=True):
    """A LocalCluster of n single-thread worker processes, configured for long trials.

    allowed-failures 0: a worker that dies mid-trial gives KilledWorker at once, and the
    experiment's own retry (counted, in a fresh directory) runs it again, instead of the
    scheduler silently rerunning it. worker-saturation 1: a worker holds only the trial it
    runs, so one that dies takes no queued trial with it.
    """
    import logging
    with dask.config.set({"distributed.scheduler.allowed-failures": 0,
                          "distributed.scheduler.worker-saturation": 1.0}):
        cluster = distributed.LocalCluster(
            n_workers=n_workers, threads_per_worker=1, processes=True,
            # Any free port: 8787 may be another user's cluster (the scheduler serves HTTP
            # even without a dashboard).
            dashboard_address=":0",
            memory_limit=0,  # the workers only supervise run_trial processes
            silence_logs=logging.CRITICAL if quiet else logging.WARNING)
    return cluster


class TrialOutcome:
    """A planned trial and its attempts; ``final`` is the last attempt's result."""

    def __init__(self, trial):
        self.trial = trial
        self.attempts = []

    @property
    def final(self):
        """The last attempt's result, or None before any."""
        return self.attempts[-1] if self.attempts else None

    @property
    def status(self):
        """The final status (not_run when nothing reported)."""
        return self.final["status"] if self.final else NOT_RUN


def _exception_result(error):
    # Worker deaths and lost connections arrive as exceptions (KilledWorker, CommClosedError,
    # ...); a task may raise too. All of them may pass on another attempt.
    name = type(error).__name__
    if isinstance(error, distributed.KilledWorker):  # its own text is a paragraph
        return task_result(FAILED, retry=True,
                           reason="KilledWorker: the worker process died while running it")
    text = " ".join(str(error).split()) or name  # one line, however many it had
    return task_result(FAILED, retry=True, reason="%s: %s" % (
        name, text if len(text) <= 300 else text[:297] + "..."))


def _safe_join(root, relative):
    path = os.path.normpath(os.path.join(root, relative))
    if os.path.isabs(relative) or not path.startswith(os.path.normpath(root) + os.sep):
        raise ValueError("a returned file %r lies outside the trial directory" % relative)
    return path


def install(trial, result, staging_root):
    """Make the attempt's files the trial's directory (replacing an unfinished earlier run).

    The files are in ``result["files"]`` (bytes, written here) or in the shared directory
    ``result["staging"]`` (moved here). The old directory goes only once the new one is
    complete, so a crash here never leaves a half-written trial directory behind.
    """
    files, staging = result.get("files"), result.get("staging")
    if files is None and not (staging and os.path.isdir(staging)):
        return False
    if files is not None:
        os.makedirs(staging_root, exist_ok=True)
        staging = tempfile.mkdtemp(prefix=trial.name + ".", dir=staging_root)
        os.chmod(staging, 0o755)
        for relative, data in files.items():
            path = _safe_join(staging, relative)
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "wb") as stream:
                stream.write(data)
        result["files"] = None  # free the bytes: a bag can be hundreds of MB
    os.makedirs(os.path.dirname(trial.out), exist_ok=True)
    if os.path.exists(trial.out):
        old = tempfile.mkdtemp(prefix=trial.name + ".old.", dir=staging_root)
        os.replace(trial.out, os.path.join(old, "trial"))
        os.replace(staging, trial.out)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(staging, trial.out)
    return True


class Experiment:
    """Runs planned trials on a Dask client, with retries, progress and a clean stop.

    client: a distributed.Client; out: the experiment's directory (its .staging holds the
    attempts); task: the task function (``spec -> task_result``), run_trial_task unless a
    test injects another; retries: further attempts of a failed trial; return_files: the
    workers send the files back (no shared filesystem) instead of writing under out;
    wall_limit_s: the per-trial wall-clock limit given to the task.
    """

    def __init__(self, client, out, task=run_trial_task, retries=1, return_files=False,
                 wall_limit_s=None, progress=True, log=None):
        self.client = client
        self.out = os.path.abspath(out)
        self.staging = os.path.join(self.out, STAGING)
        self.task = task
        self.retries = retries
        self.return_files = return_files
        self.wall_limit_s = wall_limit_s
        self.progress = progress
        self.log = log or (lambda text: print(text, file=sys.stderr, flush=True))
        self._say = self.log
        self.stop_name = "caa_mi_experiment_stop_%s" % uuid.uuid4().hex
        self.interrupted = False
        self.disk_full = None  # where and why, once a trial found its disk full

    def spec(self, trial, attempt):
        """The task's input for one attempt of ``trial``."""
        spec = {"key": trial.key, "name": trial.name, "attempt": attempt,
                "args": trial.run_trial_args(), "out": trial.out,
                "work_root": None if self.return_files else self.staging,
                "stop_event": self.stop_name}
        if self.wall_limit_s:
            spec["wall_limit_s"] = self.wall_limit_s
        return spec

    def run(self, trials):
        """Run every trial; return {key: TrialOutcome}. Sets ``interrupted`` on Ctrl-C, and
        ``disk_full`` when a trial found its disk full (the trials not started then are
        not run)."""
        from tqdm import tqdm
        outcomes = OrderedDict((t.key, TrialOutcome(t)) for t in trials)
        pending = {}
        completed = distributed.as_completed()
        start = time.monotonic()
        bar = tqdm(total=len(trials), unit="trial", file=sys.stderr, smoothing=0,
                   disable=None if self.progress else True, dynamic_ncols=True)
        if not bar.disable:
            self._say = lambda text: tqdm.write(text, file=sys.stderr)

        def submit(trial, attempt):
            future = self.client.submit(
                self.task, self.spec(trial, attempt), pure=False,
                key="trial-%s-a%d-%s" % (trial.key.replace("/", "-"), attempt,
                                         uuid.uuid4().hex[:8]),
                # Retries go ahead of trials not yet started, so a retried trial finishes
                # early rather than at the very end; the short baseline sessions go last,
                # filling the workers while the last long trials finish.
                priority=2 * attempt + (trial.controller != BASELINE))
            pending[future] = (trial, attempt)
            completed.add(future)

        finished = 0
        try:
            for trial in trials:
                submit(trial, 1)
            for future in completed:
                if future not in pending:  # cancelled when the disk was found full
                    continue
                trial, attempt = pending.pop(future)
                result = self._collect(trial, future)
                outcome = outcomes[trial.key]
                outcome.attempts.append(result)
                if result.get("disk_full") and self.disk_full is None:
                    self.disk_full = "on %s: %s" % (result["host"], result["reason"])
                    self._cancel_waiting(pending, outcomes)
                if (result["status"] == FAILED and result["retry"] and self.disk_full is None
                        and attempt <= self.retries):
                    self._say("run_experiment: %s failed (attempt %d: %s); retrying"
                              % (trial.key, attempt, result["reason"]))
                    submit(trial, attempt + 1)
                    continue
                finished += 1
                bar.update(1)
                self._report(outcome, finished, len(trials), time.monotonic() - start)
        except KeyboardInterrupt:
            self.interrupted = True
            self._stop(pending, outcomes)
        finally:
            bar.close()
        return outcomes

    def _collect(self, trial, future):
        try:
            result = future.result()
        except Exception as error:  # the worker died or the task raised: see _exception_result
            result = _exception_result(error)
        finally:
            future.release()
        try:
            install(trial, result, self.staging)
        except (OSError, ValueError) as error:
            full = getattr(error, "errno", None) in (errno.ENOSPC, errno.EDQUOT)
            result = task_result(FAILED, retry=not full, disk_full=full,
                                 reason="could not write %s: %s" % (trial.out, error))
        return result

    def _cancel_waiting(self, pending, outcomes):
        """The disk is full: cancel the trials no worker has started (they are not run);
        the running ones end as they will."""
        try:
            running = {key for keys in self.client.processing().values() for key in keys}
        except Exception:  # the scheduler is gone: nothing runs any more
            running = set()
        waiting = [f for f in pending if f.key not in running]
        for future in waiting:
            trial, _ = pending.pop(future)
            future.cancel()
            outcomes[trial.key].attempts.append(task_result(
                NOT_RUN, reason="not started: the disk is full"))
        self._say("run_experiment: the disk is full (%s): %d trials not started; waiting for "
                  "the %d running" % (self.disk_full, len(waiting), len(pending)))

    def _report(self, outcome, finished, total, elapsed):
        result, trial = outcome.final, outcome.trial
        metrics = result.get("metrics") or {}
        if result["status"] in (COMPLETED, TIMED_OUT):
            if trial.controller == BASELINE:
                detail = "%s secondary-task answers" % metrics.get("secondary_answers")
            else:
                detail = "sim %.0f s, waypoints %s/%s" % (
                    metrics.get("completion_time_s") or 0.0, metrics.get("waypoints_visited"),
                    metrics.get("waypoints_total"))
        else:
            detail = result["reason"]
        eta = elapsed / finished * (total - finished)
        attempts = " (attempt %d)" % len(outcome.attempts) if len(outcome.attempts) > 1 else ""
        self._say("run_experiment: [%d/%d] %s %s%s in %.0f s on %s: %s; ETA %s"
                  % (finished, total, trial.key, result["status"], attempts, result["wall_s"],
                     result["host"], detail, _clock(eta)))

    def _stop(self, pending, outcomes):
        """Ctrl-C: cancel what has not started, let the running trials stop cleanly."""
        try:
            distributed.Event(self.stop_name, client=self.client).set()
            processing = {key for keys in self.client.processing().values() for key in keys}
        except Exception:  # the scheduler is gone: nothing runs any more
            processing = set()
        running = {f: v for f, v in pending.items() if f.key in processing}
        waiting = [f for f in pending if f not in running]
        for future in waiting:
            future.cancel()
        self._say("run_experiment: interrupted: %d trials cancelled before they started; "
                  "stopping the %d running (their bags are closed; up to %.0f s; Ctrl-C again "
                  "to stop waiting)" % (len(waiting), len(running), CLIENT_STOP_WAIT_S))
        try:
            for future in as_completed_within(list(running), CLIENT_STOP_WAIT_S):
                trial, _ = running[future]
                result = self._collect(trial, future)
                outcomes[trial.key].attempts.append(result)
                self._say("run_experiment: %s %s" % (trial.key, result["status"]))
        except (KeyboardInterrupt, distributed.TimeoutError, TimeoutError):
            self._say("run_experiment: no longer waiting; the workers' trials get SIGTERM "
                      "when the cluster closes")


def _clock(seconds):
    seconds = int(round(seconds))
    return "%d:%02d:%02d" % (seconds // 3600, seconds // 60 % 60, seconds % 60)


# --------------------------------------------------------------------------- the outputs

def trial_rows(plan, relative_to):
    """analysis.rows.trial_row for every planned trial that has metrics (bags relative)."""
    from caa_mi_experiment.analysis.rows import trial_row
    rows = []
    for trial in plan:
        metrics = read_metrics(trial.out)
        if metrics is None:
            continue
        bag = os.path.relpath(os.path.join(trial.out, "trial.bag"), relative_to)
        rows.append(trial_row(metrics, order=trial.order, bag=bag))
    return rows


def _failure_lines(failures):
    return ["- %s: %s" % (f["trial"], f["reason"]) for f in failures]


def write_outputs(directory, plan, failures, extra=None):
    """trials.csv, summary.md, summary.json and box plots of ``plan`` into ``directory``.

    failures: [{"trial", "reason"}] listed in summary.md and summary.json, since a trial
    that never produced metrics has no row. Returns (rows, summary, markdown).
    """
    from caa_mi_experiment.analysis.report import summary_markdown, write_report
    from caa_mi_experiment.analysis.stats import summarize
    rows = trial_rows(plan, directory)
    summary = summarize(rows)
    markdown = summary_markdown(summary)
    if failures:
        markdown += "\n## Failed trials (no result)\n\n" + "\n".join(
            _failure_lines(failures)) + "\n"
    record = OrderedDict(summary)
    record["failed"] = failures
    record.update(extra or {})
    write_report(directory, rows, markdown, record)
    return rows, summary, markdown


def write_sweep_outputs(out, sweep, plan, failures):
    """Per value: the outputs of :func:`write_outputs` in its directory; in ``out``:
    sweep.md, sweep.png, and trials.csv, summary.md, summary.json over all values."""
    from caa_mi_experiment.analysis import sweeps
    from caa_mi_experiment.analysis.report import write_report
    results, sections, summaries = OrderedDict(), [], OrderedDict()
    for value in sweep.values:
        group = sweep.directory(value)
        trials = [t for t in plan if t.group == group]
        group_failures = [f for f in failures if f["trial"].startswith(group + "/")]
        rows, summary, markdown = write_outputs(
            os.path.join(out, group), trials, group_failures,
            {"vary": {sweep.name: value}})
        # 30 rather than 30.0 in the sweep's tables, as in the directory names.
        results[int(value) if float(value).is_integer() else value] = rows
        summaries[format_value(value)] = summary
        # Each value's summary under a heading of its own: its headings go two levels down.
        sections.append("## %s = %s (%s/)\n\n%s" % (
            sweep.name, format_value(value), group,
            re.sub(r"^(#+) ", r"\1## ", markdown, flags=re.MULTILINE)))
    sweep_summary = sweeps.sweep_summary(results)
    table = sweeps.sweep_markdown(sweep_summary, varied=sweep.name)
    with open(os.path.join(out, "sweep.md"), "w", encoding="utf-8") as stream:
        stream.write("# CAA-MI minus MI against %s\n\n%s" % (sweep.name, table))
    sweeps.sweep_plot(sweep_summary, os.path.join(out, "sweep.png"), varied=sweep.name)
    record = OrderedDict([("vary", sweep.name), ("sweep", sweep_summary),
                          ("by_value", summaries), ("failed", failures)])
    # No box plots over all values: each value's directory has its own.
    write_report(out, trial_rows(plan, out),
                 "# Sweep of %s\n\n%s\n%s" % (sweep.name, table, "\n".join(sections)), record,
                 plots=False)
    return table


# --------------------------------------------------------------------------- the command

def parse_args(argv):
    """The command line; see --help."""
    parser = argparse.ArgumentParser(
        prog="run_experiment", description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="""\
design: participants 1..N; each runs a secondary-task-only baseline (unless --no-baseline),
  then one trial per controller: odd participants MI first, even CAA-MI first. All
  sessions of participant i share the seed SEED*1000 + i (the same schedule for both
  controllers: a paired comparison). Directories: OUT/trials/p01_baseline, p01_mi,
  p01_caa_mi, ...; with --vary NAME=V1,V2 the whole design once per value, in
  OUT/vary_NAME_V1/...
resuming: run the same command again: trials whose metrics.json says complete (or timed
  out) are skipped; interrupted or failed ones run again.
clusters: --jobs N starts N local worker processes. --scheduler tcp://HOST:8786 uses a
  running cluster: its workers need the workspace built and sourced (source
  devel/setup.bash; PATH with .venv/bin) before `dask worker tcp://HOST:8786
  --nthreads 1` starts; by default they send each trial's files back to this client
  (--files return: no shared storage needed; a bag is tens to hundreds of MB). With OUT
  on a filesystem every worker mounts at the same path, --files shared writes there
  directly.
Ctrl-C: trials not started are cancelled, running ones stop cleanly (bag closed, metrics
  marked incomplete) and are rerun on the next run; exit status 130.

example: rosrun caa_mi_sim run_experiment --participants 8 --jobs 2 --out experiments/e1""")
    parser.add_argument("--participants", type=int, default=8, metavar="N",
                        help="participants N (default 8)")
    parser.add_argument("--jobs", type=int, default=2, metavar="N",
                        help="local worker processes, i.e. trials at once (default 2)")
    parser.add_argument("--scheduler", metavar="ADDR",
                        help="use the Dask cluster at ADDR (tcp://HOST:8786) instead of --jobs")
    parser.add_argument("--files", choices=("shared", "return"),
                        help="shared: workers write under --out; return: workers send the "
                             "files back (default: shared with --jobs, return with "
                             "--scheduler)")
    parser.add_argument("--out", default="experiments/latest", metavar="DIR",
                        help="output directory (default experiments/latest)")
    parser.add_argument("--seed", type=int, default=1, metavar="SEED",
                        help="base seed: participant i gets SEED*1000 + i (default 1)")
    parser.add_argument("--real-time-factor", type=float, default=None, metavar="X",
                        help="sim s per wall s, passed to every run_trial (default: "
                             "run_trial's: %s)" % REAL_TIME_FACTORS_HELP)
    parser.add_argument("--timeout", type=float, default=DirectorParameters.timeout,
                        metavar="SIM_S", help="sim s before a trial ends as timed out "
                        "(default %g)" % DirectorParameters.timeout)
    parser.add_argument("--waypoints", type=int, default=0, metavar="N",
                        help="visit only the first N waypoints (default 0: all)")
    parser.add_argument("--vary", metavar="NAME=V1,V2,...",
                        help="run the design once per value of NAME, one of: %s (seconds)"
                             % ", ".join(VARIABLES))
    parser.add_argument("--no-baseline", action="store_true",
                        help="no secondary-task-only baseline sessions")
    parser.add_argument("--retries", type=int, default=1, metavar="N",
                        help="further attempts of a failed trial (default 1)")
    args = parser.parse_args(argv)
    checks = [(args.jobs >= 1, "--jobs must be >= 1"),
              (args.retries >= 0, "--retries must be >= 0"),
              (args.timeout > 0, "--timeout must be > 0"),
              (args.waypoints >= 0, "--waypoints must be >= 0"),
              (args.real_time_factor is None or args.real_time_factor >= 0,
               "--real-time-factor must be >= 0")]
    for ok, message in checks:
        if not ok:
            parser.error(message)
    try:
        args.sweep = parse_vary(args.vary) if args.vary else None
    except ExperimentError as error:
        parser.error(str(error))
    if args.files is None:
        args.files = "return" if args.scheduler else "shared"
    return args


def _interrupt(_signum, _frame):
    raise KeyboardInterrupt


def _connect(args):
    """(client, cluster or None) for --jobs or --scheduler."""
    if args.scheduler:
        client = distributed.Client(args.scheduler, timeout=CONNECT_TIMEOUT)
        return client, None
    cluster = make_local_cluster(args.jobs)
    client = distributed.Client(cluster)
    register_worker_plugin(client, IgnoreTerminalInterrupt())
    return client, cluster


def _close(client, cluster):
    for thing in (client, cluster):
        if thing is None:
            continue
        try:
            thing.close()
        except Exception:  # closing is best effort: the process is ending
            pass


def main(argv=None, task=run_trial_task):
    """Run the experiment; see --help. task: the task function (tests inject a fake)."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    wall_start = time.monotonic()
    out = os.path.abspath(args.out)
    options = [("--timeout", format_value(args.timeout)), ("--waypoints", str(args.waypoints))]
    if args.real_time_factor is not None:
        options.append(("--real-time-factor", format_value(args.real_time_factor)))
    settings = OrderedDict([("seed", args.seed), ("timeout", args.timeout),
                            ("waypoints", args.waypoints)])
    try:
        writable_folder(out, "--out")
        plan = design(args.participants, args.seed, out, not args.no_baseline, options,
                      args.sweep)
        check_settings(out, settings)
        todo, done = split_finished(plan)
    except (ExperimentError, ValueError) as error:
        print("run_experiment: error: %s" % error, file=sys.stderr)
        return 2
    if todo:
        try:
            check_free_space(out, MIN_FREE_MB, "run_trial --min-free")
        except DiskFull as error:
            print("run_experiment: error: %s" % error, file=sys.stderr)
            return 1
    write_settings(out, settings, OrderedDict([
        ("participants", args.participants), ("baseline", not args.no_baseline),
        ("vary", args.vary), ("real_time_factor", args.real_time_factor),
        ("command", ["run_experiment"] + list(sys.argv[1:] if argv is None else argv))]))
    where = args.scheduler or "%d local workers" % args.jobs
    print("run_experiment: %d participants, %d sessions%s; %d finished already (skipped), "
          "%d to run on %s; output in %s" % (
              args.participants, len(plan),
              " (%s = %s)" % (args.sweep.name, ", ".join(format_value(v) for v in
                                                         args.sweep.values))
              if args.sweep else "", len(done), len(todo), where, out), flush=True)

    outcomes, interrupted, disk_full = {}, False, None
    previous = signal.signal(signal.SIGTERM, _interrupt)  # kill PID stops it like Ctrl-C
    client = cluster = None
    try:
        if todo:
            try:
                client, cluster = _connect(args)
            except Exception as error:  # any failure to connect or start: one line, exit 1
                print("run_experiment: error: cannot use the cluster (%s): %s: %s"
                      % (where, type(error).__name__, error), file=sys.stderr)
                return 1
            if args.scheduler and not client.nthreads():
                print("run_experiment: the scheduler has no workers yet; the trials wait "
                      "for them", file=sys.stderr)
            experiment = Experiment(
                client, out, task=task, retries=args.retries, return_files=args.files == "return",
                wall_limit_s=WALL_LIMIT_BASE_S + WALL_LIMIT_PER_SIM_S * args.timeout)
            outcomes = experiment.run(todo)
            interrupted, disk_full = experiment.interrupted, experiment.disk_full
    except KeyboardInterrupt:  # while the cluster was starting
        interrupted = True
    finally:
        _close(client, cluster)
        signal.signal(signal.SIGTERM, previous)
        shutil.rmtree(os.path.join(out, STAGING), ignore_errors=True)

    # Never silently dropped: without an interrupt, a trial that did not finish (it failed,
    # or a task reported it not run or interrupted) is a failure.
    failures = [{"trial": key, "attempts": len(o.attempts),
                 "reason": (o.final["reason"] or o.status) if o.final else "no result"}
                for key, o in outcomes.items() if o.status not in (COMPLETED, TIMED_OUT)]
    wall = time.monotonic() - wall_start
    if interrupted:
        stopped = sum(o.status in (INTERRUPTED, NOT_RUN) for o in outcomes.values())
        for line in _failure_lines([f for f in failures
                                    if outcomes[f["trial"]].status == FAILED]):
            print("run_experiment: failed before the interrupt: " + line[2:], file=sys.stderr)
        print("run_experiment: interrupted after %s: %d trials not finished; run the same "
              "command again to resume" % (_clock(wall), stopped), file=sys.stderr)
        return 130
    if disk_full:  # no summary either: nothing more is written to a full disk
        for line in _failure_lines([f for f in failures
                                    if outcomes[f["trial"]].status == FAILED]):
            print("run_experiment: failed: " + line[2:], file=sys.stderr)
        print("run_experiment: error: the disk is full, so %d trials were not started (%s); "
              "the finished trials are kept: free space, then run the same command again to "
              "resume" % (sum(o.status == NOT_RUN for o in outcomes.values()), disk_full),
              file=sys.stderr)
        return 1
    if args.sweep:
        table = write_sweep_outputs(out, args.sweep, plan, failures)
        print(table)
        print("files: %s/{summary.md, summary.json, trials.csv, sweep.md, sweep.png, "
              "vary_*/}" % out)
    else:
        _, _, markdown = write_outputs(out, plan, failures)
        print(markdown.split("## Tests")[0].rstrip() + "\n")
        print("files: %s/{trials.csv, summary.md, summary.json, box_*.png, trials/}" % out)
    ran = len(outcomes)
    print("wall time %s for %d trials run (%d skipped as finished)" % (_clock(wall), ran,
                                                                       len(done)))
    if failures:
        print("run_experiment: %d trials failed:" % len(failures), file=sys.stderr)
        for line in _failure_lines(failures):
            print("  " + line, file=sys.stderr)
        return 1
    return 0
