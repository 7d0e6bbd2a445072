"""caa_mi.own_master without ROS: the free port, the environments, finding a master's
processes, and stopping a process group, on stand-in processes (sh and sleep) that name a
master nobody runs."""
import os
import signal
import socket
import subprocess
import sys
import time

import pytest

from caa_mi import own_master as om

# A shell that prints the PID of a child it leaves in its process group, then waits;
# a non-interactive shell's background child ignores SIGINT, so only SIGKILL ends it.
LEAVES_A_CHILD = "sleep 60 & echo $!; exec sleep 60"
# A Python that starts a child in a session of its own (as roslaunch starts its nodes),
# prints its PID and waits: stopping the group does not reach that child.
STARTS_A_NODE = ("import subprocess, sys, time; "
                 "print(subprocess.Popen(['sleep', '60'], start_new_session=True).pid, "
                 "flush=True); time.sleep(60)")


def alive(pid):
    """Whether ``pid`` runs (a zombie, ended but not yet reaped by its new parent, does not)."""
    try:
        with open("/proc/%d/stat" % pid) as stream:
            return stream.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except OSError:
        return False


def until(predicate, timeout=5.0):
    """Whether ``predicate()`` holds within ``timeout`` s (a signal takes a moment)."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def wait_gone(pid):
    return until(lambda: not alive(pid))


@pytest.fixture
def uri():
    """The URI of a master nobody runs (a free port): only this test's processes name it."""
    return om.master_uri(om.free_port())


def test_a_free_port_can_be_bound_on_the_loopback():
    port = om.free_port()
    assert 0 < port < 65536
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", port))


def test_an_isolated_environment_names_its_master_its_home_and_loopback(monkeypatch, tmp_path):
    monkeypatch.setenv("ROS_MASTER_URI", "http://robot:11311")
    monkeypatch.setenv("ROS_IP", "10.0.0.5")
    monkeypatch.setenv("ROS_HOSTNAME", "station")
    home = str(tmp_path)
    env = om.isolated_environment(40123, home)
    assert env["ROS_MASTER_URI"] == "http://127.0.0.1:40123"
    assert env["ROS_HOSTNAME"] == "127.0.0.1" and "ROS_IP" not in env
    assert env["ROS_HOME"] == home and env["ROS_LOG_DIR"] == os.path.join(home, "log")
    assert env["PATH"] == os.environ["PATH"]  # the rest is the caller's
    assert os.environ["ROS_MASTER_URI"] == "http://robot:11311"  # and left as it was


def test_a_ros_environment_for_another_machine_or_a_master_of_the_tools_own(monkeypatch):
    monkeypatch.setenv("ROS_MASTER_URI", "http://robot:11311")
    monkeypatch.setenv("ROS_HOSTNAME", "station")
    station = om.ros_environment("/h", "http://10.0.0.1:11311", ip="10.0.0.2")
    assert station["ROS_MASTER_URI"] == "http://10.0.0.1:11311"
    assert station["ROS_IP"] == "10.0.0.2" and "ROS_HOSTNAME" not in station
    rostest = om.ros_environment("/h")
    assert "ROS_MASTER_URI" not in rostest and rostest["ROS_HOSTNAME"] == "127.0.0.1"


def test_the_processes_of_a_master_are_found_by_either_spelling_and_killed(uri):
    # as its clients name it, as roslaunch names it to its nodes, and another master
    spellings = (uri, uri + "/", om.master_uri(om.free_port()))
    sleepers = [subprocess.Popen(["sleep", "60"], env=dict(os.environ, ROS_MASTER_URI=s))
                for s in spellings]
    try:
        found = om.processes_of_master(uri)
        assert sorted(found) == sorted(p.pid for p in sleepers[:2])
        assert om.processes_of_master(uri + "/") == found
        om.kill_processes_of_master(uri)
        assert [p.wait(5) for p in sleepers[:2]] == [-signal.SIGKILL] * 2
        assert sleepers[2].poll() is None
    finally:
        for process in sleepers:
            process.kill()
            process.wait()


def test_a_group_that_ends_on_sigint_gets_no_more_and_its_leftovers_are_killed():
    process = om.start_group(["sh", "-c", LEAVES_A_CHILD], stdout=subprocess.PIPE, text=True)
    child = int(process.stdout.readline())
    assert os.getpgid(child) == process.pid != os.getpgid(0)
    began = time.monotonic()
    assert om.stop_group(process, om.Grace(10.0, terminate=10.0)) == -signal.SIGINT
    assert time.monotonic() - began < 5.0
    assert wait_gone(child), "the child the leader left in its group still runs"
    process.stdout.close()


@pytest.mark.parametrize("ignored, terminate, status", [
    ("INT", 10.0, -signal.SIGTERM),  # SIGINT ignored: SIGTERM
    ("INT", None, -signal.SIGKILL),  # ... unless there is no SIGTERM step
    ("INT TERM", 0.3, -signal.SIGKILL),  # both ignored: SIGKILL
])
def test_a_group_that_ignores_a_signal_gets_the_next(ignored, terminate, status):
    process = om.start_group(["sh", "-c", "trap '' %s; echo ready; sleep 60" % ignored],
                             stdout=subprocess.PIPE, text=True)
    assert process.stdout.readline() == "ready\n"  # the trap is set
    began = time.monotonic()
    assert om.stop_group(process, om.Grace(0.3, terminate=terminate, kill=5.0)) == status
    assert time.monotonic() - began < 5.0
    process.stdout.close()


def test_stopping_an_ended_group_sends_nothing():
    process = om.start_group(["true"])
    process.wait(5)
    assert om.stop_group(process, om.Grace(10.0)) == 0


def test_a_child_can_die_with_its_parent():
    parent = subprocess.Popen(
        [sys.executable, "-c", "import sys; from caa_mi.own_master import start_group; "
         "print(start_group(['sleep', '60'], die_with_parent=True).pid, flush=True); "
         "sys.stdin.read()"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
        env=dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path)))
    child = int(parent.stdout.readline())
    assert alive(child)
    parent.kill()
    parent.wait(5)
    assert wait_gone(child), "the child outlived its parent"
    parent.stdout.close()
    parent.stdin.close()


def test_own_master_commands_name_its_port(tmp_path):
    master = om.OwnMaster(str(tmp_path), port=40321)
    assert master.uri == "http://127.0.0.1:40321" == master.env["ROS_MASTER_URI"]
    assert master.env["ROS_HOME"] == str(tmp_path)
    assert master.launch_command(["a.launch", "x:=1"], screen=True) == [
        "roslaunch", "-p", "40321", "--screen", "a.launch", "x:=1"]
    assert master.launch_command(["a.launch"]) == ["roslaunch", "-p", "40321", "a.launch"]
    assert master.core_command() == ["rosmaster", "--core", "-p", "40321"]


# Says it is up (with the master and EXTRA it was given), and writes NAME to the file ORDER
# when SIGINT reaches it, so the order of stopping shows; its background sleep stays in
# its group.
STOPS_IN_TURN = ("trap 'echo %(name)s >> %(order)s; exit 0' INT; "
                 "echo up $ROS_MASTER_URI $EXTRA; sleep 60 & wait")


def test_own_master_logs_stops_the_last_first_and_kills_what_names_it(tmp_path):
    log = tmp_path / "first.log"
    order = str(tmp_path / "order")
    first_script = STOPS_IN_TURN % {"name": "first", "order": order}
    with om.OwnMaster(str(tmp_path)) as master:
        first = master.start(["sh", "-c", first_script], log=str(log), env={"EXTRA": "1"})
        second = master.start(["sh", "-c", STOPS_IN_TURN % {"name": "second", "order": order}],
                              grace=om.Grace(5.0), stdout=subprocess.PIPE, text=True)
        node = master.start([sys.executable, "-c", STARTS_A_NODE], stdout=subprocess.PIPE,
                            text=True)
        assert second.stdout.readline().split() == ["up", master.uri]
        node_child = int(node.stdout.readline())
        assert until(lambda: len(log.read_text().splitlines()) == 2)
        assert set(om.processes_of_master(master.uri)) >= {first.pid, second.pid, node.pid,
                                                           node_child}
    assert log.read_text().splitlines() == ["$ sh -c " + first_script,
                                            "up %s 1" % master.uri]
    with open(order) as stream:
        assert stream.read().split() == ["second", "first"]
    assert first.returncode == second.returncode == 0 and node.returncode == -signal.SIGINT
    assert wait_gone(node_child), "a process in a session of its own outlived the master"
    assert until(lambda: om.processes_of_master(master.uri) == [])
    master.close()  # again: nothing left to do
    for process in (second, node):
        process.stdout.close()


def test_own_master_closed_hard_kills_at_once(tmp_path):
    master = om.OwnMaster(str(tmp_path))
    process = master.start(["sh", "-c", "trap '' INT TERM; echo ready; sleep 60"],
                           grace=om.Grace(30.0), stdout=subprocess.PIPE, text=True)
    assert process.stdout.readline() == "ready\n"
    began = time.monotonic()
    master.close(hard=True)  # SIGKILL, without waiting for it to take effect
    assert process.wait(5) == -signal.SIGKILL and time.monotonic() - began < 5.0
    process.stdout.close()
