"""cluster: runs an experiment's planned trials on a Dask cluster.

:class:`Experiment` submits one caa_mi_sim.trial_task per attempt, retries failed trials,
moves each attempt's files into its trial directory (:func:`install`), reports progress, and
stops cleanly on Ctrl-C or a full disk. :func:`make_local_cluster` makes the local worker
processes of ``run_experiment --jobs``.
"""
import errno
import inspect
import os
import shutil
import signal
import sys
import tempfile
import time
import uuid
from collections import OrderedDict

import dask
import distributed
from distributed import WorkerPlugin

from caa_mi_sim.experiment import BASELINE, COMPLETED, FAILED, NOT_RUN, TIMED_OUT
from caa_mi_sim.trial_task import STOP_GRACE_S, TRIAL_DIRECTORY, run_trial_task, task_result

#: Seconds the client waits, after Ctrl-C, for the running trials to stop and report.
CLIENT_STOP_WAIT_S = STOP_GRACE_S + 60.0
#: Where the attempts run before the client moves them into their trial directory.
STAGING = ".staging"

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
    runs, so one that dies takes no queued trial with it. No profiler and no GIL or system
    monitor: a worker only waits on its run_trial, and sampling its threads every 10 ms
    (and the GIL every 1 ms) cost about a third of a core beside two trials on two cores.
    """
    import logging
    with dask.config.set({"distributed.scheduler.allowed-failures": 0,
                          "distributed.scheduler.worker-saturation": 1.0,
                          "distributed.worker.profile.enabled": False,
                          "distributed.admin.system-monitor.gil.enabled": False,
                          "distributed.admin.system-monitor.interval": "5s"}):
        cluster = distributed.LocalCluster(
            n_workers=n_workers, threads_per_worker=1, processes=True,
            # Any free port: 8787 may be another user's cluster (the scheduler serves HTTP
            # even without a dashboard).
            dashboard_address=":0",
            memory_limit=0,  # the workers only supervise run_trial processes
            silence_logs=logging.CRITICAL if quiet else logging.WARNING)
    return cluster


#: How long to try to reach a scheduler before giving up.
CONNECT_TIMEOUT = "20s"


def connect(scheduler, jobs):
    """(client, local cluster or None): the Dask cluster at ``scheduler``, else ``jobs``
    local worker processes that leave the terminal's Ctrl-C to the client."""
    if scheduler:
        return distributed.Client(scheduler, timeout=CONNECT_TIMEOUT), None
    cluster = make_local_cluster(jobs)
    client = distributed.Client(cluster)
    register_worker_plugin(client, IgnoreTerminalInterrupt())
    return client, cluster


def close_quietly(*things):
    """Close each client or cluster given (None: skipped), best effort: the process ends."""
    for thing in things:
        if thing is None:
            continue
        try:
            thing.close()
        except Exception:  # closing is best effort: the process is ending
            pass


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
    wall_limit_s: the per-trial wall-clock limit given to the task; name: the command its
    messages begin with.
    """

    def __init__(self, client, out, task=run_trial_task, retries=1, return_files=False,
                 wall_limit_s=None, progress=True, log=None, name="run_experiment"):
        self.name = name
        self.client = client
        self.out = os.path.abspath(out)
        self.staging = os.path.join(self.out, STAGING)
        self.task = task
        self.retries = retries
        self.return_files = return_files
        self.wall_limit_s = wall_limit_s
        self.progress = progress
        self.log = log or (lambda text: print(text, file=sys.stderr, flush=True))
        self._emit = self.log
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
            self._emit = lambda text: tqdm.write(text, file=sys.stderr)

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
                    self._say("%s failed (attempt %d: %s); retrying"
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

    def _say(self, text):
        """A message, prefixed with the command's name, above the progress bar if any."""
        self._emit("%s: %s" % (self.name, text))

    def _collect(self, trial, future):
        try:
            result = future.result()
        except Exception as error:  # the worker died or the task raised: see _exception_result
            result = _exception_result(error)
        finally:
            future.release()
        result["reason"] = result.get("reason", "").replace(TRIAL_DIRECTORY, trial.out)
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
        self._say("the disk is full (%s): %d trials not started; waiting for "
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
        self._say("[%d/%d] %s %s%s in %.0f s on %s: %s; ETA %s"
                  % (finished, total, trial.key, result["status"], attempts, result["wall_s"],
                     result["host"], detail, clock(eta)))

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
        self._say("interrupted: %d trials cancelled before they started; "
                  "stopping the %d running (their bags are closed; up to %.0f s; Ctrl-C again "
                  "to stop waiting)" % (len(waiting), len(running), CLIENT_STOP_WAIT_S))
        try:
            for future in as_completed_within(list(running), CLIENT_STOP_WAIT_S):
                trial, _ = running[future]
                result = self._collect(trial, future)
                outcomes[trial.key].attempts.append(result)
                self._say("%s %s" % (trial.key, result["status"]))
        except (KeyboardInterrupt, distributed.TimeoutError, TimeoutError):
            self._say("no longer waiting; the workers' trials get SIGTERM "
                      "when the cluster closes")


def clock(seconds):
    """``seconds`` as H:MM:SS (an ETA, an elapsed time)."""
    seconds = int(round(seconds))
    return "%d:%02d:%02d" % (seconds // 3600, seconds // 60 % 60, seconds % 60)
