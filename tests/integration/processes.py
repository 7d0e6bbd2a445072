"""Child processes for the integration tests, their output collected line by line."""
import os
import signal
import subprocess
import threading
import time


class Process:
    """A child process whose output lines are collected as they come."""

    def __init__(self, args, env):
        self.popen = subprocess.Popen(args, env=env, stdout=subprocess.PIPE,
                                      stderr=subprocess.STDOUT, text=True,
                                      start_new_session=True)
        self.lines = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.popen.stdout:
            self.lines.append(line.rstrip("\n"))

    def text(self):
        return "\n".join(self.lines)

    def received(self):
        """(wall time, value) of every line the process printed as two numbers."""
        samples = []
        for line in list(self.lines):
            parts = line.split()
            if len(parts) == 2:
                try:
                    samples.append((float(parts[0]), float(parts[1])))
                except ValueError:
                    pass
        return samples

    def wait_for(self, predicate, timeout, what):
        deadline = time.time() + timeout
        while time.time() < deadline:
            if predicate():
                return
            time.sleep(0.1)
        raise AssertionError("%s within %.0f s; output:\n%s" % (what, timeout,
                                                                self.text()[-3000:]))

    def stop(self):
        if self.popen.poll() is None:
            os.killpg(self.popen.pid, signal.SIGINT)
            try:
                self.popen.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(self.popen.pid, signal.SIGKILL)
