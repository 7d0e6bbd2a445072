"""trial_guard: stands between a Dask worker and the run_trial it starts.

``python3 -m caa_mi_sim.trial_guard WORKER_PID COMMAND...`` runs COMMAND and forwards
exactly one SIGTERM to it. run_trial stops cleanly on its first SIGTERM but kills its launch
hard on a second one (a second Ctrl-C); the guard turns any number of SIGTERM, SIGINT or
SIGHUP, and the death of the worker WORKER_PID, into that one SIGTERM. It exits as COMMAND
exits.

Standard library only, so it is up within a fraction of a second: a worker that dies while
the guard is still starting is noticed all the same, because its pid comes on the command
line rather than from the guard's own parent at start-up.
"""
import argparse
import os
import signal
import subprocess
import sys

PARENT_POLL_S = 1.0


def command(worker_pid, argv):
    """The command line that runs ``argv`` under the guard, for the worker ``worker_pid``."""
    return [sys.executable, "-m", "caa_mi_sim.trial_guard", str(worker_pid), "--"] + list(argv)


def guard(worker_pid, argv, poll_s=PARENT_POLL_S):
    """Run ``argv``; forward one SIGTERM to it on any stop signal, or when the process
    ``worker_pid`` is no longer this process's parent (checked every ``poll_s``).

    Returns the child's exit status; a child ended by a signal ends this process by the same
    signal, so the worker sees run_trial's own status. (The kernel's parent-death signal
    cannot do this: it comes once per exiting thread of a multi-threaded parent, as a dying
    Dask worker is, and only for a parent still alive when it is set.)
    """
    child = subprocess.Popen(argv)
    forwarded = []

    def forward(*_):
        if not forwarded and child.poll() is None:
            forwarded.append(True)
            child.send_signal(signal.SIGTERM)

    for number in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        signal.signal(number, forward)
    while True:
        try:
            returncode = child.wait(poll_s)
            break
        except subprocess.TimeoutExpired:
            if os.getppid() != worker_pid:  # the worker died: no one waits for this trial
                forward()
    if returncode < 0:
        signal.signal(-returncode, signal.SIG_DFL)
        os.kill(os.getpid(), -returncode)
    return returncode


def main(argv=None):
    """Command line: ``WORKER_PID [--] COMMAND...``."""
    parser = argparse.ArgumentParser(
        prog="python3 -m caa_mi_sim.trial_guard",
        description="Run COMMAND and forward exactly one SIGTERM to it: on the first "
                    "SIGTERM, SIGINT or SIGHUP, or when WORKER_PID is no longer this "
                    "process's parent. Exits as COMMAND exits. run_experiment's workers "
                    "start each run_trial this way.")
    parser.add_argument("worker_pid", type=int, help="the pid of the process that waits "
                        "for COMMAND (the Dask worker)")
    parser.add_argument("command", nargs=argparse.REMAINDER,
                        help="the command to run, after --")
    args = parser.parse_args(argv)
    argv = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not argv:
        parser.error("no COMMAND given after WORKER_PID")
    return guard(args.worker_pid, argv)


if __name__ == "__main__":
    sys.exit(main())
