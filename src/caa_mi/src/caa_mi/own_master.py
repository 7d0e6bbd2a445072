"""A ROS master of one's own: launch on a free port, then clean up.

Simulated trials (caa_mi_sim's run_trial), the benchmarks through ROS and the integration
tests each run ROS on a master of their own, so that several run at once, beside a user's
master on 11311, and none sees another's nodes:

- :func:`free_port` and :func:`isolated_environment`: a port, and the environment of a master
  there (loopback only) with ROS_HOME and the logs in a folder of the caller's;
- :class:`OwnMaster`: processes started on that master (roslaunch -p PORT, which starts the
  master, or rosmaster), each in a process group of its own, stopped the last first
  (:func:`stop_group`: SIGINT, then SIGTERM, then SIGKILL) when it is closed; then every
  process that still names the master is killed (:func:`kill_processes_of_master`), since
  roslaunch starts each node in a session of its own, out of reach of its group.

Only the standard library: importable, and its parts testable, without ROS.
"""
import os
import signal
import socket
import subprocess
from collections import namedtuple

#: The address of a master of one's own and of its clients: nothing outside this machine
#: reaches them, and a ROS_IP or ROS_HOSTNAME of the caller's (a lab's network) is not used.
LOOPBACK = "127.0.0.1"


def free_port():
    """A TCP port that is free on this machine now (the caller binds it within a moment)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind((LOOPBACK, 0))
        return sock.getsockname()[1]


def master_uri(port):
    """The ROS_MASTER_URI of a master of one's own on ``port``."""
    return "http://%s:%d" % (LOOPBACK, port)


def ros_environment(home, uri=None, ip=None):
    """os.environ for ROS processes with ROS_HOME ``home`` and their logs in home/log, and
    nothing of the caller's master or address: ROS_MASTER_URI ``uri`` (None: none, for a
    tool that starts a master of its own, as rostest does), and this machine's address
    ROS_IP ``ip``, or the loopback address by name (ROS_HOSTNAME) when ``ip`` is None."""
    env = dict(os.environ, ROS_HOME=home, ROS_LOG_DIR=os.path.join(home, "log"))
    for name in ("ROS_MASTER_URI", "ROS_IP", "ROS_HOSTNAME"):
        env.pop(name, None)
    if uri is not None:
        env["ROS_MASTER_URI"] = uri
    if ip is None:
        env["ROS_HOSTNAME"] = LOOPBACK
    else:
        env["ROS_IP"] = ip
    return env


def isolated_environment(port, home):
    """os.environ for a ROS master of its own on ``port`` (loopback only), with ROS_HOME
    ``home`` and its logs under it."""
    return ros_environment(home, master_uri(port))


def processes_of_master(uri):
    """PIDs of the processes (this one aside) whose environment names the ROS master ``uri``:
    its clients, and whatever they started.

    Both spellings of the URI count: roslaunch -p PORT gives the nodes it starts the master
    as ``http://HOST:PORT/``, with a slash at the end.
    """
    bare = uri.rstrip("/")
    wanted = {("ROS_MASTER_URI=%s" % spelling).encode() for spelling in (bare, bare + "/")}
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit() or int(entry) == os.getpid():
            continue
        try:
            with open("/proc/%s/environ" % entry, "rb") as stream:
                if wanted.intersection(stream.read().split(b"\0")):
                    found.append(int(entry))
        except OSError:  # gone, or not ours to read
            continue
    return found


def kill_processes_of_master(uri):
    """SIGKILL every process :func:`processes_of_master` finds for ``uri``."""
    for pid in processes_of_master(uri):
        try:
            os.kill(pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass


def _die_with_parent():
    """In the child before exec: SIGTERM when the parent dies, however it dies (Linux)."""
    try:
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:  # not Linux: the parent's own clean-up still applies
        pass


def start_group(args, env=None, die_with_parent=False, **popen):
    """subprocess.Popen(args, env=env, **popen) in a session, and so a process group, of its
    own: a terminal's Ctrl-C reaches the caller only, which then stops the group in order
    (:func:`stop_group`). ``die_with_parent``: the child gets SIGTERM when the caller dies,
    even by SIGKILL (Linux sends it when the thread that started the child ends: start it
    from the main thread)."""
    return subprocess.Popen(args, env=env, start_new_session=True,
                            preexec_fn=_die_with_parent if die_with_parent else None, **popen)


class Grace(namedtuple("Grace", "interrupt terminate kill", defaults=(None, 5.0))):
    """Seconds :func:`stop_group` waits for a process after each signal: SIGINT (roslaunch
    then stops its nodes, a recorder closes its bag), SIGTERM and SIGKILL; None skips that
    signal. By default SIGTERM is skipped and SIGKILL gets 5 s."""


#: Stopping at once (a second Ctrl-C): SIGKILL, without waiting.
AT_ONCE = Grace(None, None, 0.0)


def stop_group(process, grace):
    """Stop the process group that ``process`` leads (a Popen of :func:`start_group`).

    SIGINT, SIGTERM, then SIGKILL to the whole group, each while ``process`` still runs,
    waiting for it the seconds ``grace`` gives after each; at the end SIGKILL to the group
    again, for anything the leader left in it. Return the process's exit status, None if it
    has not ended.
    """
    steps = ((signal.SIGINT, grace.interrupt), (signal.SIGTERM, grace.terminate),
             (signal.SIGKILL, grace.kill))
    for sig, seconds in steps:
        if seconds is None:
            continue
        if process.poll() is not None:
            break
        try:
            os.killpg(process.pid, sig)
        except ProcessLookupError:
            break
        try:
            process.wait(seconds)
        except subprocess.TimeoutExpired:
            continue
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    return process.poll()


class OwnMaster:
    """A ROS master of one's own on a free port, and the processes started on it.

    ``with OwnMaster(home) as master:`` then ``master.launch([launch file, "name:=value",
    ...])``, or ``start`` for any command; its clients use ``master.env``. On leaving (or
    :meth:`close`) each process started is stopped, the last first, and then every process
    that still names the master.
    """

    def __init__(self, home, port=None):
        """A master on ``port`` (None: a free one), ROS_HOME ``home``; nothing starts yet."""
        self.port = free_port() if port is None else port
        self.env = isolated_environment(self.port, home)
        self.uri = self.env["ROS_MASTER_URI"]
        self._started = []  # (Popen, Grace, log file or None) in the order started

    def launch_command(self, arguments, screen=False):
        """roslaunch on this master's port with ``arguments`` (a launch file, name:=value):
        it starts the master unless one is up. ``screen``: the nodes' output on roslaunch's."""
        return (["roslaunch", "-p", str(self.port)] + (["--screen"] if screen else [])
                + list(arguments))

    def core_command(self):
        """The master alone (rosmaster --core) on this master's port."""
        return ["rosmaster", "--core", "-p", str(self.port)]

    def start(self, args, grace=Grace(15.0), log=None, env=None, die_with_parent=False,
              **popen):
        """Start ``args`` with this master's environment (and the variables in ``env``), in a
        process group of its own (:func:`start_group`); return its Popen.

        ``grace``: how it is stopped on :meth:`close` (:func:`stop_group`). ``log``: the path
        of a file for its output, stdout and stderr, headed by the command line ("$ roslaunch
        -p PORT ..."), closed on :meth:`close`; else ``popen`` says where the output goes.
        """
        stream = None
        if log is not None:
            stream = open(log, "w", encoding="utf-8")
            stream.write("$ %s\n" % " ".join(args))
            stream.flush()  # before the child's lines, which go straight to the file
            popen.update(stdout=stream, stderr=subprocess.STDOUT)
        try:
            process = start_group(args, dict(self.env, **(env or {})), die_with_parent,
                                  **popen)
        except BaseException:  # a command that cannot start (not on PATH) leaves no open file
            if stream is not None:
                stream.close()
            raise
        self._started.append((process, grace, stream))
        return process

    def launch(self, arguments, screen=False, **start):
        """:meth:`start` :meth:`launch_command` (``arguments``, ``screen``)."""
        return self.start(self.launch_command(arguments, screen), **start)

    def close(self, hard=False):
        """Stop what was started here, the last first, each as its grace says (``hard``: at
        once, SIGKILL: a second Ctrl-C stops harder, but still stops everything), then kill
        every process that names this master: roslaunch starts each node in a session of its
        own, so a node it could not stop (or every node, if roslaunch itself was killed) is
        found by its master only. Closing again does no harm."""
        for entry in reversed(list(self._started)):
            process, grace, stream = entry
            stop_group(process, AT_ONCE if hard else grace)
            if stream is not None:
                stream.close()
            self._started.remove(entry)  # only once stopped: a Ctrl-C meanwhile leaves it
        kill_processes_of_master(self.uri)

    def __enter__(self):
        return self

    def __exit__(self, *exc_info):
        self.close()
