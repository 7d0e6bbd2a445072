"""The experiment's design (caa_mi_sim.experiment) and its Dask engine (run_experiment).

No ROS: the engine runs on a real LocalCluster with fake task functions, and the real
task (run_trial_task) against a fake `rosrun` that behaves as run_trial's exit statuses and
files say.
"""
import json
import os
import signal
import stat
import sys
import tempfile
import threading
import time
import types

import pytest
from cli_output import one_error_line

from caa_mi.own_master import free_port
from caa_mi_sim import experiment as ex
from caa_mi_sim import cluster as cl
from caa_mi_sim import run_experiment as rx
from caa_mi_sim import trial_guard
from caa_mi_sim import trial_task as tt

# Real Dask clusters and child processes: seconds a test.
pytestmark = pytest.mark.slow

# The fake tasks below travel to the workers by reference: LocalCluster's workers inherit
# this process's sys.path (multiprocessing's spawn), so they import this module.


# --------------------------------------------------------------------------- the design

def test_counterbalanced_design_every_participant_has_both_controllers_and_a_baseline():
    plan = ex.design(8, base_seed=3, out="/data/e")
    assert len(plan) == 8 * 3
    for participant in range(1, 9):
        sessions = [t for t in plan if t.participant == participant]
        assert [t.controller for t in sessions].count(ex.BASELINE) == 1
        assert sorted(t.controller for t in sessions) == ["baseline", "caa_mi", "mi"]
        # The baseline comes first (before the trials, as the paper's), without an order.
        assert sessions[0].controller == ex.BASELINE and sessions[0].order is None
        first = "mi" if participant % 2 else "caa_mi"
        assert [(t.controller, t.order) for t in sessions[1:]] == [
            (first, 1), ({"mi": "caa_mi", "caa_mi": "mi"}[first], 2)]
        # Paired: the same seed for every session of a participant.
        assert {t.seed for t in sessions} == {3000 + participant}
        assert {t.out for t in sessions} == {
            "/data/e/trials/p%02d_%s" % (participant, c) for c in ("baseline", "mi", "caa_mi")}
    # Orders alternate, so each order is run by half of an even number of participants.
    mi_first = [t.participant for t in plan if t.controller == ex.MI and t.order == 1]
    assert mi_first == [1, 3, 5, 7]
    assert len({t.seed for t in plan}) == 8


def test_design_without_baseline_and_the_run_trial_arguments():
    plan = ex.design(2, out="o", baseline=False,
                     trial_options=[("--timeout", "120"), ("--waypoints", "1")])
    assert [(t.participant, t.controller) for t in plan] == [
        (1, "mi"), (1, "caa_mi"), (2, "caa_mi"), (2, "mi")]
    assert plan[0].run_trial_args() == ["--controller", "mi", "--participant", "1", "--seed",
                                        "1001", "--timeout", "120", "--waypoints", "1"]
    baseline = ex.design(1, out="o", trial_options=[("--timeout", "120"),
                                                    ("--real-time-factor", "3")])[0]
    # No robot in a baseline session: the robot's options are not passed.
    assert baseline.run_trial_args() == ["--baseline", "--participant", "1", "--seed", "1001",
                                         "--real-time-factor", "3"]


def test_sweep_runs_the_whole_design_per_value_in_its_own_directory():
    sweep = ex.parse_vary("noise_period=5, 7.5,30")
    assert sweep == ex.Sweep("noise_period", (5.0, 7.5, 30.0))
    plan = ex.design(2, out="/e", sweep=sweep)
    assert len(plan) == 3 * 2 * 3
    for value, name in ((5.0, "5"), (7.5, "7.5"), (30.0, "30")):
        group = [t for t in plan if t.value == value]
        assert len(group) == 6
        assert all(t.out.startswith("/e/vary_noise_period_%s/trials/p0" % name) for t in group)
        trials = [t for t in group if t.controller != ex.BASELINE]
        assert all(t.run_trial_args()[-2:] == ["--noise-period", name] for t in trials)
        # Laser noise needs a robot: the baseline sessions run without the option.
        assert all("--noise-period" not in t.run_trial_args() for t in group
                   if t.controller == ex.BASELINE)
        assert len({t.key for t in group}) == 6
    assert len({t.key for t in plan}) == len(plan)


def test_protocol_variants_sweep_by_name_and_difficulty_reaches_the_baseline_too():
    overlap = ex.design(1, out="/e", sweep=ex.parse_vary("overlap=nested,independent"))
    assert {t.out.split("/")[2] for t in overlap} == {"vary_overlap_nested",
                                                      "vary_overlap_independent"}
    for t in overlap:
        args = t.run_trial_args()
        if t.controller == ex.BASELINE:
            assert "--overlap" not in args  # no robot, no laser noise
        else:
            assert args[-2:] == ["--overlap", t.value]
    windows = ex.parse_vary("noise_windows=1,3")
    assert windows.values == (1, 3) and ex.format_value(3) == "3"
    hard = ex.design(1, out="/e", sweep=ex.parse_vary("max_rotation=90,180"))
    assert all(t.run_trial_args()[-2:] == ["--max-rotation", ex.format_value(t.value)]
               for t in hard)  # the baseline's secondary task is as hard as the trials'


@pytest.mark.parametrize("text, message", [
    ("noise_period", "expected NAME=V1,V2,... with NAME one of secondary_duration, "
                     "noise_period, noise_windows, overlap, max_rotation"),
    ("laser_noise=1,2", "unknown parameter 'laser_noise'; accepted: secondary_duration, "
                        "noise_period"),
    ("secondary_duration=30,abc", "'abc' is not one of its values (seconds > 0"),
    ("secondary_duration=", "'' is not one of its values"),
    ("noise_period=0", "'0' is not one of its values (seconds > 0"),
    ("noise_period=-5", "'-5' is not one of its values"),
    ("noise_period=nan", "'nan' is not one of its values"),
    ("noise_period=5,5.0", "5.0 is given twice"),
    ("noise_windows=2,0", "'0' is not one of its values (whole numbers >= 1"),
    ("noise_windows=1.5", "'1.5' is not one of its values"),
    ("overlap=nested,sideways", "'sideways' is not one of its values (one of nested, "
                                "partial, independent, area"),
    ("max_rotation=90,400", "'400' is not one of its values (degrees in [0, 360]"),
])
def test_vary_errors_say_why(text, message):
    with pytest.raises(ex.ExperimentError) as error:
        ex.parse_vary(text)
    assert message in str(error.value)
    assert "\n" not in str(error.value)


@pytest.mark.parametrize("argv, message", [
    (["--vary", "noise_windows=2,5"], "--vary noise_windows=5 cannot be laid out"),
    (["--vary", "overlap=partial", "--waypoints", "1"], None),
    (["--vary", "overlap=area", "--waypoints", "1"], "--vary overlap=area cannot be laid out"),
    (["--waypoints", "7"], "the default protocol cannot be laid out: --waypoints 7: the "
                           "arena has 6 waypoints")])
def test_a_protocol_no_trial_could_lay_out_is_refused_before_any_runs(argv, message, capsys):
    if message is None:
        assert rx.parse_args(argv).sweep.values == ("partial",)
        return
    with pytest.raises(SystemExit) as exit_:
        rx.parse_args(argv)
    assert exit_.value.code == 2 and message in capsys.readouterr().err


def test_command_line_vary_error_lists_the_accepted_names(capsys):
    with pytest.raises(SystemExit) as exit_:
        rx.parse_args(["--vary", "speed=1,2"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "unknown parameter 'speed'; accepted: secondary_duration, noise_period" in err


@pytest.mark.parametrize("argv", [["--jobs", "0"], ["--retries", "-1"], ["--timeout", "0"],
                                  ["--participants", "x"]])
def test_command_line_rejects_bad_values(argv, capsys):
    with pytest.raises(SystemExit) as exit_:
        rx.parse_args(argv)
    assert exit_.value.code == 2


def test_replicates_run_every_session_again_with_seeds_of_their_own():
    plan = ex.design(3, base_seed=3, out="/data/e", replicates=2)
    assert len(plan) == 2 * 3 * 3
    first, second = [t for t in plan if t.replicate == 1], [t for t in plan if t.replicate == 2]
    assert first == ex.design(3, base_seed=3, out="/data/e")  # replicate 1 as without any
    for a, b in zip(first, second):
        assert (a.participant, a.controller, a.order) == (b.participant, b.controller, b.order)
        assert b.seed == a.seed + ex.REPLICATE_SEED_STRIDE
        assert b.out == a.out + "_r2" and b.name == a.name + "_r2"
    # Both controllers of a replicate share its seed; no two participants' seeds meet.
    for participant in (1, 2, 3):
        assert len({t.seed for t in second if t.participant == participant}) == 1
    assert len({t.seed for t in plan}) == 2 * 3
    assert len({t.seed for base in (0, 1, ex.MAX_BASE_SEED) for r in (1, 2)
                for t in ex.design(999, base_seed=base, replicates=r)}) == 3 * 2 * 999
    with pytest.raises(ex.ExperimentError, match="--replicates must be 1 to 100"):
        ex.design(2, replicates=0)
    with pytest.raises(ex.ExperimentError, match="--seed must be an integer 0 to 999"):
        ex.design(2, base_seed=1000)
    assert rx.parse_args(["--replicates", "3"]).replicates == 3


def test_design_rejects_participants_the_seed_cannot_tell_apart():
    with pytest.raises(ex.ExperimentError, match="1 to 999"):
        ex.design(1000)
    with pytest.raises(ex.ExperimentError, match="1 to 999"):
        ex.design(0)


def test_files_default_to_shared_locally_and_return_with_a_scheduler():
    assert rx.parse_args([]).files == "shared"
    assert rx.parse_args(["--scheduler", "tcp://h:8786"]).files == "return"
    assert rx.parse_args(["--scheduler", "tcp://h:8786", "--files", "shared"]).files == "shared"


# --------------------------------------------------------------------------- resumption

def _metrics(trial, complete=True, timed_out=False, **extra):
    metrics = {"participant": str(trial.participant), "controller": trial.controller,
               "seed": trial.seed, "operator": "simulated",
               "outcome": "timed_out" if timed_out else ("completed" if complete
                                                        else "interrupted"),
               "complete": complete, "timed_out": timed_out, "completion_time_s": 100.0,
               "waypoints_visited": 3, "loa_switches": 2 + trial.participant % 3,
               "operator_switches": 1, "ai_switches": 1 + trial.participant % 2,
               "ai_switches_to_teleop_unavailable": 0, "time_teleop_s": 40.0,
               "time_autonomy_s": 60.0, "collisions": 0,
               "path_length_m": 30.0 + trial.participant,
               "secondary_answers": 10, "secondary_correct": 8 + trial.participant % 2,
               "secondary_accuracy": (8 + trial.participant % 2) / 10.0}
    metrics.update(extra)
    return metrics


def _write_metrics(trial, metrics):
    os.makedirs(trial.out, exist_ok=True)
    with open(os.path.join(trial.out, "metrics.json"), "w") as stream:
        if isinstance(metrics, str):
            stream.write(metrics)
        else:
            json.dump(metrics, stream)


def test_resumption_skips_finished_trials_and_redoes_the_rest(tmp_path):
    plan = ex.design(3, out=str(tmp_path))
    by_name = {t.name: t for t in plan}
    _write_metrics(by_name["p01_mi"], _metrics(by_name["p01_mi"]))               # completed
    _write_metrics(by_name["p01_caa_mi"], _metrics(by_name["p01_caa_mi"], complete=False))
    _write_metrics(by_name["p02_mi"], _metrics(by_name["p02_mi"], timed_out=True))  # ran out
    _write_metrics(by_name["p02_caa_mi"], "{not json")                         # unreadable
    os.makedirs(by_name["p03_mi"].out)                                         # no metrics
    _write_metrics(by_name["p03_baseline"], _metrics(by_name["p03_baseline"]))
    todo, finished = ex.split_finished(plan)
    assert sorted(t.name for t in finished) == ["p01_mi", "p02_mi", "p03_baseline"]
    assert sorted(t.name for t in todo) == sorted(set(by_name) - {"p01_mi", "p02_mi",
                                                                  "p03_baseline"})
    # The plan's order is kept for what is left.
    assert [t.name for t in todo] == [t.name for t in plan if t in todo]


def test_resumption_refuses_a_directory_of_another_design(tmp_path):
    trial = ex.design(1, base_seed=1, out=str(tmp_path))[1]
    _write_metrics(trial, _metrics(trial, seed=2001))
    with pytest.raises(ex.ExperimentError, match="seed 2001, not the planned participant 1, "
                                                 "controller mi, seed 1001"):
        ex.split_finished([trial])


def test_settings_must_match_to_resume(tmp_path):
    settings = {"seed": 1, "timeout": 600.0, "waypoints": 0}
    ex.check_settings(str(tmp_path), settings)  # nothing recorded yet
    ex.write_settings(str(tmp_path), settings, {"participants": 8})
    ex.check_settings(str(tmp_path), dict(settings))
    with pytest.raises(ex.ExperimentError, match="timeout = 600.0, now 120.0"):
        ex.check_settings(str(tmp_path), dict(settings, timeout=120.0))


@pytest.mark.parametrize("returncode, metrics, stop, expected", [
    (0, {"complete": True, "timed_out": False}, False, ("completed", False)),
    (0, {"complete": True, "timed_out": True}, False, ("timed_out", False)),
    (0, {"complete": False}, False, ("failed", True)),
    (0, None, False, ("failed", True)),
    (1, None, False, ("failed", True)),
    (2, None, False, ("failed", False)),
    (130, {"complete": False}, True, ("interrupted", False)),
    (-15, None, True, ("interrupted", False)),
    (130, {"complete": False}, False, ("failed", True)),
    (-9, None, False, ("failed", True)),
])
def test_classify_run_trial_outcomes(returncode, metrics, stop, expected):
    status, retry, reason = ex.classify(returncode, metrics, stop, "run_trial: error: boom")
    assert (status, retry) == expected
    assert (reason == "") == (status != "failed")
    if status == "failed":
        assert "boom" in reason


def test_a_starved_trial_is_a_failed_attempt_to_run_again_never_a_finished_one():
    metrics = {"complete": True, "timed_out": False, "starved": True,
               "controller_tick_rate_hz": 4.2, "availability_max_age_s": 0.05}
    status, retry, reason = ex.classify(0, metrics)
    assert (status, retry) == ("failed", True)
    assert "starved" in reason and "4.2 Hz" in reason and "0.05 s" in reason
    assert not ex.is_finished(metrics)  # a resumed experiment runs it again
    assert ex.is_finished(dict(metrics, starved=False))


# --------------------------------------------------------------------------- the engine

def _args_value(args, option):
    return args[args.index(option) + 1] if option in args else None


def _fake_metrics(spec, complete=True):
    args = spec["args"]
    controller = "baseline" if "--baseline" in args else _args_value(args, "--controller")
    trial = ex.PlannedTrial(int(_args_value(args, "--participant")), controller, None,
                            int(_args_value(args, "--seed")), spec["out"])
    return _metrics(trial, complete=complete)


def _done(spec, metrics=None):
    metrics = metrics or _fake_metrics(spec)
    return tt.task_result("completed", metrics=metrics, wall_s=0.01,
                          files={"metrics.json": json.dumps(metrics).encode(),
                                 "logs/runner.log": b"attempt %d\n" % spec["attempt"]})


def _first_attempt(spec):
    """True the first time a trial is tried (a marker file beside its directory)."""
    marker = spec["out"] + ".tried"
    os.makedirs(os.path.dirname(marker), exist_ok=True)
    if os.path.exists(marker):
        return False
    with open(marker, "w"):
        return True


def fake_task_ok(spec):
    """A trial that completes."""
    return _done(spec)


def fake_task_fails_once(spec):
    """A trial whose first attempt fails as run_trial's exit 1 does."""
    if _first_attempt(spec):
        return tt.task_result("failed", retry=True, reason="run_trial exited 1: boom")
    return _done(spec)


def fake_task_dies_once(spec):
    """A trial whose first attempt kills its worker process mid-task."""
    if _first_attempt(spec):
        time.sleep(0.2)
        os._exit(3)
    return _done(spec)


def fake_task_raises_once(spec):
    """A trial whose first attempt raises in the task."""
    if _first_attempt(spec):
        raise RuntimeError("the worker's disk is full")
    return _done(spec)


def fake_task_always_fails(spec):
    """A trial that never runs."""
    return tt.task_result("failed", retry=True, reason="run_trial exited 1: always")


def fake_task_bad_arguments(spec):
    """A trial whose arguments run_trial refuses: no retry can help."""
    return tt.task_result("failed", retry=False, reason="run_trial refused its arguments")


def fake_task_needs_lockstep(spec):
    """A trial that runs only when given run_trial's --engine lockstep."""
    if _args_value(spec["args"], "--engine") != "lockstep":
        return tt.task_result("failed", retry=False, reason="run_trial ran on the ros engine")
    return _done(spec)


def fake_task_shared(spec):
    """A trial writing into the shared staging directory, as run_trial_task does."""
    import tempfile
    os.makedirs(spec["work_root"], exist_ok=True)
    work = tempfile.mkdtemp(prefix=spec["name"] + ".", dir=spec["work_root"])
    metrics = _fake_metrics(spec)
    with open(os.path.join(work, "metrics.json"), "w") as stream:
        json.dump(metrics, stream)
    return tt.task_result("completed", metrics=metrics, staging=work)


@pytest.fixture(scope="module")
def client():
    import distributed
    cluster = cl.make_local_cluster(2)
    client = distributed.Client(cluster)
    cl.register_worker_plugin(client, cl.IgnoreTerminalInterrupt())
    yield client
    client.close()
    cluster.close()


class _Recorder:
    """A client of one plugin API: records what it registers."""

    def __init__(self, method):
        self.calls = []
        setattr(self, method, lambda plugin, name: self.calls.append((method, plugin, name)))


@pytest.mark.parametrize("method", ["register_plugin", "register_worker_plugin"])
def test_the_worker_plugin_registers_on_new_and_old_clients(method):
    # register_plugin (newer distributed), else register_worker_plugin (2023.5, Python 3.8).
    client, plugin = _Recorder(method), cl.IgnoreTerminalInterrupt()
    cl.register_worker_plugin(client, plugin)
    assert client.calls == [(method, plugin, cl.IgnoreTerminalInterrupt.name)]


def _wait_for_event(name):
    import distributed
    distributed.Event(name).wait(60)


@pytest.mark.parametrize("iterate", [cl.as_completed_within, cl._completed_by_waiting],
                         ids=["as_completed_within", "by_waiting"])
def test_completed_futures_come_until_the_timeout(client, iterate):
    # _completed_by_waiting is what distributed 2023.5 (Python 3.8) runs.
    import distributed
    release = distributed.Event("release-" + iterate.__name__, client=client)
    quick = client.submit(time.sleep, 0, pure=False)
    slow = client.submit(_wait_for_event, "release-" + iterate.__name__, pure=False)
    got, start = [], time.monotonic()
    try:
        with pytest.raises((distributed.TimeoutError, TimeoutError)):
            for future in iterate([quick, slow], 1.0):
                got.append(future)
    finally:
        release.set()
    assert got == [quick] and time.monotonic() - start < 10
    assert [f.key for f in iterate([slow], 30)] == [slow.key]


def _run(client, tmp_path, task, participants=1, retries=1, return_files=True):
    plan = ex.design(participants, out=str(tmp_path), baseline=False)
    experiment = cl.Experiment(client, str(tmp_path), task=task, retries=retries,
                               return_files=return_files, progress=False,
                               log=lambda text: None)
    return plan, experiment.run(plan)


def test_a_trial_that_fails_once_is_retried_and_its_files_installed(client, tmp_path):
    plan, outcomes = _run(client, tmp_path, fake_task_fails_once)
    for trial in plan:
        outcome = outcomes[trial.key]
        assert [a["status"] for a in outcome.attempts] == ["failed", "completed"]
        assert ex.read_metrics(trial.out)["controller"] == trial.controller
        with open(os.path.join(trial.out, "logs", "runner.log")) as stream:
            assert stream.read() == "attempt 2\n"
    assert ex.split_finished(plan) == ([], plan)


def test_a_worker_that_dies_mid_trial_is_retried(client, tmp_path):
    plan, outcomes = _run(client, tmp_path, fake_task_dies_once)
    for trial in plan:
        attempts = outcomes[trial.key].attempts
        assert [a["status"] for a in attempts] == ["failed", "completed"], attempts
        assert attempts[0]["reason"].startswith("KilledWorker")
        assert ex.read_metrics(trial.out)["complete"] is True


def test_a_task_that_raises_is_retried(client, tmp_path):
    plan, outcomes = _run(client, tmp_path, fake_task_raises_once)
    attempts = outcomes[plan[0].key].attempts
    assert attempts[0]["reason"] == "RuntimeError: the worker's disk is full"
    assert attempts[1]["status"] == "completed"


def test_failures_are_reported_after_the_retries(client, tmp_path):
    plan, outcomes = _run(client, tmp_path, fake_task_always_fails, retries=2)
    assert all(len(outcomes[t.key].attempts) == 3 for t in plan)
    assert all(outcomes[t.key].status == "failed" for t in plan)
    plan, outcomes = _run(client, tmp_path / "bad", fake_task_bad_arguments, retries=2)
    assert all(len(outcomes[t.key].attempts) == 1 for t in plan)


def test_shared_files_are_moved_into_place_over_an_unfinished_run(client, tmp_path):
    plan = ex.design(1, out=str(tmp_path), baseline=False)
    _write_metrics(plan[0], _metrics(plan[0], complete=False))
    with open(os.path.join(plan[0].out, "stale.txt"), "w") as stream:
        stream.write("from the interrupted run")
    _, outcomes = _run(client, tmp_path, fake_task_shared, return_files=False)
    assert all(o.status == "completed" for o in outcomes.values())
    assert ex.read_metrics(plan[0].out)["complete"] is True
    assert not os.path.exists(os.path.join(plan[0].out, "stale.txt"))
    assert os.listdir(os.path.join(str(tmp_path), cl.STAGING)) == []


def test_install_refuses_a_file_outside_the_trial_directory(tmp_path):
    trial = ex.design(1, out=str(tmp_path))[0]
    with pytest.raises(ValueError, match="outside the trial directory"):
        cl.install(trial, {"files": {"../../evil": b"x"}}, str(tmp_path / cl.STAGING))


# --------------------------------------------------------------------------- the real task

FAKE_ROSRUN = r'''#!{python}
"""A stand-in for `rosrun caa_mi_sim run_trial` (FAKE_RUN_TRIAL selects what it does)."""
import json, os, signal, sys, time
args = sys.argv[3:]
out = args[args.index("--out") + 1]
mode = os.environ.get("FAKE_RUN_TRIAL", "complete")
def value(option):
    return args[args.index(option) + 1]
def metrics(complete):
    with open(os.path.join(out, "metrics.json"), "w") as stream:
        json.dump({{"participant": value("--participant"), "seed": int(value("--seed")),
                   "controller": value("--controller"), "complete": complete,
                   "timed_out": False}}, stream)
if mode == "badargs":
    print("run_trial: error: --timeout must be > 0", file=sys.stderr)
    sys.exit(2)
if mode == "diskfull":
    print("run_trial: error: the disk is full: 2.0 MB free in /x", file=sys.stderr)
    sys.exit(3)
if mode == "faillog":
    print("run_trial: error: a node died; see %s" % os.path.join(out, "lockstep.log"),
          file=sys.stderr)
    sys.exit(1)
if mode == "fail":
    print("starting", flush=True)
    print("run_trial: error: the trial did not start within 180 s", file=sys.stderr)
    sys.exit(1)
stop = []
signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
with open(os.path.join(out, "trial.bag"), "wb") as stream:
    stream.write(b"bag")
if mode == "hang":
    open(out + ".started", "w").close()
    while not stop:
        time.sleep(0.05)
    metrics(False)
    sys.exit(130)
metrics(True)
'''


@pytest.fixture
def fake_rosrun(tmp_path, monkeypatch):
    directory = tmp_path / "bin"
    directory.mkdir()
    script = directory / "rosrun"
    script.write_text(FAKE_ROSRUN.format(python=sys.executable))
    script.chmod(script.stat().st_mode | stat.S_IXUSR)
    monkeypatch.setenv("PATH", "%s:%s" % (directory, os.environ["PATH"]))
    return directory


def _spec(tmp_path, work_root=None, **extra):
    trial = ex.design(1, out=str(tmp_path / "e"), baseline=False)[0]
    spec = {"key": trial.key, "name": trial.name, "attempt": 1,
            "args": trial.run_trial_args(), "out": trial.out, "work_root": work_root,
            "stop_event": None}
    spec.update(extra)
    return spec


def test_run_trial_task_returns_the_files_and_metrics(fake_rosrun, tmp_path):
    result = tt.run_trial_task(_spec(tmp_path))
    assert result["status"] == "completed" and result["returncode"] == 0
    assert result["metrics"]["complete"] is True
    assert set(result["files"]) == {"metrics.json", "trial.bag", "runner.log"}
    assert result["files"]["trial.bag"] == b"bag"


def test_run_trial_task_in_a_shared_directory(fake_rosrun, tmp_path):
    result = tt.run_trial_task(_spec(tmp_path, work_root=str(tmp_path / "staging")))
    assert result["files"] is None
    assert os.path.dirname(result["staging"]) == str(tmp_path / "staging")
    assert os.path.isfile(os.path.join(result["staging"], "trial.bag"))


@pytest.mark.parametrize("mode, retry, reason", [
    ("fail", True, "run_trial exited 1: run_trial: error: the trial did not start within "
                   "180 s"),
    ("badargs", False, "run_trial refused its arguments: run_trial: error: --timeout must "
                       "be > 0"),
])
def test_run_trial_task_failures(fake_rosrun, tmp_path, monkeypatch, mode, retry, reason):
    monkeypatch.setenv("FAKE_RUN_TRIAL", mode)
    result = tt.run_trial_task(_spec(tmp_path))
    assert (result["status"], result["retry"], result["reason"]) == ("failed", retry, reason)


def test_a_failed_trials_log_is_named_where_the_client_puts_the_trial(fake_rosrun, tmp_path,
                                                                      monkeypatch):
    # The attempt ran in a staging directory the client then moves to the trial's own.
    monkeypatch.setenv("FAKE_RUN_TRIAL", "faillog")
    spec = _spec(tmp_path, work_root=str(tmp_path / "e" / ".staging"))
    result = tt.run_trial_task(spec)
    assert result["reason"] == ("run_trial exited 1: run_trial: error: a node died; see "
                                "%s/lockstep.log" % tt.TRIAL_DIRECTORY)
    trial = ex.design(1, out=str(tmp_path / "e"), baseline=False)[0]
    done = types.SimpleNamespace(result=lambda: result, release=lambda: None)
    reported = cl.Experiment._collect(types.SimpleNamespace(staging=spec["work_root"]),
                                      trial, done)
    assert reported["reason"].endswith("see %s/lockstep.log" % trial.out)
    assert os.path.isdir(trial.out)


def test_run_trial_task_stops_a_hung_trial_at_the_wall_limit(fake_rosrun, tmp_path,
                                                             monkeypatch):
    monkeypatch.setenv("FAKE_RUN_TRIAL", "hang")
    # The attempt's directory, and the fake's marker beside it, go under tmp_path, not /tmp.
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    started = time.monotonic()
    result = tt.run_trial_task(_spec(tmp_path, wall_limit_s=1.5))
    assert time.monotonic() - started < 10
    assert (result["status"], result["retry"]) == ("failed", True)
    assert "wall-clock limit of 2 s" in result["reason"]
    assert json.loads(result["files"]["metrics.json"])["complete"] is False


def test_run_trial_task_without_rosrun_says_what_to_source(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    result = tt.run_trial_task(_spec(tmp_path))
    assert (result["status"], result["retry"]) == ("failed", False)
    assert "source" in result["reason"] and "devel/setup.bash" in result["reason"]


def _set_worker_env(name, value):
    os.environ[name] = value


def test_ctrl_c_cancels_pending_trials_and_stops_running_ones_cleanly(fake_rosrun, client,
                                                                      tmp_path):
    client.run(_set_worker_env, "PATH", os.environ["PATH"])
    client.run(_set_worker_env, "FAKE_RUN_TRIAL", "hang")
    # Python's own Ctrl-C handler, whatever an earlier test in this process left installed.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        plan = ex.design(2, out=str(tmp_path), baseline=False)[:3]
        experiment = cl.Experiment(client, str(tmp_path), retries=1, progress=False,
                                   log=lambda text: None)

        def interrupt_when_started():
            # Ctrl-C once both workers' trials are running.
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                if sum(os.path.exists(p) for p in _started(tmp_path)) >= 2:
                    break
                time.sleep(0.1)
            # A real SIGINT, as Ctrl-C sends: it also wakes a main thread blocked on a lock,
            # which _thread.interrupt_main() does not.
            os.kill(os.getpid(), signal.SIGINT)

        threading.Thread(target=interrupt_when_started, daemon=True).start()
        outcomes = experiment.run(plan)
    finally:
        signal.signal(signal.SIGINT, previous)
        client.run(_set_worker_env, "FAKE_RUN_TRIAL", "complete")
    assert experiment.interrupted
    statuses = sorted(outcomes[t.key].status for t in plan)
    assert statuses == ["interrupted", "interrupted", "not_run"]
    for trial in plan:
        if outcomes[trial.key].status == "interrupted":
            # The stopped trial's files are in place, marked incomplete: a rerun redoes it.
            assert ex.read_metrics(trial.out)["complete"] is False
            assert os.path.isfile(os.path.join(trial.out, "trial.bag"))
    todo, finished = ex.split_finished(plan)
    assert (len(todo), finished) == (3, [])


def _started(tmp_path):
    staging = os.path.join(str(tmp_path), cl.STAGING)
    if not os.path.isdir(staging):
        return []
    return [os.path.join(staging, n) for n in os.listdir(staging) if n.endswith(".started")]


# --------------------------------------------------------------------------- the command

def test_main_writes_the_summary_and_reports_failures(tmp_path, capsys):
    out = tmp_path / "e"
    status = rx.main(["--participants", "2", "--jobs", "2", "--out", str(out)],
                     task=fake_task_ok)
    printed = capsys.readouterr()
    assert status == 0, printed.err
    for name in ("trials.csv", "summary.md", "summary.json", "experiment.json",
                 "box_completion_time_s.png"):
        assert (out / name).is_file(), name
    from caa_mi_experiment.analysis.rows import read_trials_csv
    rows = read_trials_csv(str(out / "trials.csv"))
    assert sorted((r["participant"], r["controller"], r["order"]) for r in rows) == [
        ("1", "baseline", None), ("1", "caa_mi", 2), ("1", "mi", 1),
        ("2", "baseline", None), ("2", "caa_mi", 1), ("2", "mi", 2)]
    assert all(r["bag"].startswith("trials/p0") for r in rows)
    assert "| metric |" in printed.out and "wall time" in printed.out
    assert json.loads((out / "summary.json").read_text())["failed"] == []
    # Run again: everything is finished, nothing is run, the summary is written again.
    assert rx.main(["--participants", "2", "--out", str(out)], task=fake_task_always_fails) == 0
    assert "6 finished already (skipped), 0 to run" in capsys.readouterr().out


def test_the_engine_goes_to_every_session_and_an_experiment_resumes_on_its_own(tmp_path,
                                                                              capsys):
    out = tmp_path / "e"
    assert rx.main(["--participants", "1", "--jobs", "1", "--engine", "lockstep", "--retries",
                    "0", "--out", str(out)], task=fake_task_needs_lockstep) == 0, \
        capsys.readouterr().err
    recorded = json.loads((out / "experiment.json").read_text())["trial_settings"]
    assert recorded["engine"] == "lockstep"
    # The same directory on the other engine would mix results run two ways.
    assert rx.main(["--participants", "2", "--out", str(out)], task=fake_task_ok) == 2
    assert "engine = \"lockstep\", now \"ros\"" in capsys.readouterr().err


def fake_task_needs_population(spec):
    """A trial that runs only when given run_trial's --population, a readable file."""
    population = _args_value(spec["args"], "--population")
    if population is None or not os.path.isfile(population):
        return tt.task_result("failed", retry=False, reason="no --population file")
    return _done(spec)


def _population_file(path, fitted_to=None):
    from caa_mi_sim.operator_profile import population_path
    with open(population_path("uncalibrated"), encoding="utf-8") as stream:
        text = stream.read()
    if fitted_to:
        text += "provenance:\n  fitted_to: [%s]\n  objective: test\n" % ", ".join(fitted_to)
    path.write_text(text)
    return str(path)


def test_the_population_goes_to_every_session_and_labels_the_papers_rows(tmp_path, capsys):
    out = tmp_path / "e"
    fitted = _population_file(tmp_path / "fitted.yaml", ["mi", "baseline"])
    assert rx.main(["--participants", "1", "--jobs", "1", "--retries", "0", "--population",
                    fitted, "--out", str(out)], task=fake_task_needs_population) == 0, \
        capsys.readouterr().err
    assert (out / "population.yaml").read_text() == (tmp_path / "fitted.yaml").read_text()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["fitted_to"] == ["mi", "baseline"]
    assert {r["role"] for r in summary["beside_paper"]} == {"fitted", "predicted"}
    assert "fitted to the paper's MI and baseline columns only" in \
        (out / "summary.md").read_text()
    # Another population's trials would be mixed with these: refused, the file named.
    other = _population_file(tmp_path / "other.yaml")
    assert rx.main(["--participants", "1", "--population", other, "--out", str(out)],
                   task=fake_task_ok) == 2
    assert "population_sha256" in capsys.readouterr().err
    # The shipped uncalibrated ranges (fitted to none) label every row a comparison; the
    # default population is the fitted one.
    for population, roles in (("uncalibrated", {"compared"}), (None, {"fitted", "predicted"})):
        plain = tmp_path / ("plain_%s" % population)
        assert rx.main(["--participants", "1", "--jobs", "1", "--out", str(plain)]
                       + (["--population", population] if population else []),
                       task=fake_task_ok) == 0
        assert {r["role"] for r in json.loads((plain / "summary.json").read_text())[
            "beside_paper"]} == roles


@pytest.mark.parametrize("text, expected", [
    ("drive_speed: [0.7, 1.0]\n", "has no range"),
    ("provenance: [1, 2]\n", "provenance must be a mapping"),
])
def test_a_bad_population_is_refused_before_any_trial(tmp_path, capsys, text, expected):
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    assert rx.main(["--participants", "1", "--population", str(bad), "--out",
                    str(tmp_path / "e")], task=fake_task_always_fails) == 2
    err = capsys.readouterr().err
    assert "--population" in err and expected in err and not (tmp_path / "e").exists()


def test_lockstep_is_unpaced(capsys):
    with pytest.raises(SystemExit) as exit_:
        rx.parse_args(["--engine", "lockstep", "--real-time-factor", "1"])
    assert exit_.value.code == 2 and "no --real-time-factor" in capsys.readouterr().err


def test_a_trial_run_again_is_listed_with_why_its_first_attempt_failed(tmp_path, capsys):
    out = tmp_path / "e"
    assert rx.main(["--participants", "1", "--jobs", "1", "--no-baseline", "--out", str(out)],
                   task=fake_task_fails_once) == 0, capsys.readouterr().err
    assert "2 needed more than one attempt" in capsys.readouterr().out
    retried = json.loads((out / "summary.json").read_text())["retried"]
    assert sorted((r["trial"], r["attempts"]) for r in retried) == [("p01_caa_mi", 2),
                                                                    ("p01_mi", 2)]
    assert all(r["reasons"] == ["run_trial exited 1: boom"] for r in retried)


def test_main_lists_failed_trials_and_exits_1(tmp_path, capsys):
    out = tmp_path / "e"
    status = rx.main(["--participants", "1", "--jobs", "1", "--no-baseline", "--retries", "0",
                      "--out", str(out)], task=fake_task_always_fails)
    err = capsys.readouterr().err
    assert status == 1
    assert "2 trials failed" in err and "p01_mi: run_trial exited 1: always" in err
    failed = json.loads((out / "summary.json").read_text())["failed"]
    assert sorted(f["trial"] for f in failed) == ["p01_caa_mi", "p01_mi"]
    assert "## Failed trials" in (out / "summary.md").read_text()


def test_main_sweep_writes_per_value_summaries_and_the_sweep(tmp_path, capsys):
    out = tmp_path / "s"
    status = rx.main(["--participants", "2", "--jobs", "2", "--no-baseline", "--out", str(out),
                      "--vary", "secondary_duration=30,60"], task=fake_task_ok)
    assert status == 0, capsys.readouterr().err
    for name in ("sweep.md", "sweep.png", "trials.csv", "summary.md", "summary.json"):
        assert (out / name).is_file(), name
    for value in ("30", "60"):
        group = out / ("vary_secondary_duration_%s" % value)
        assert (group / "trials.csv").is_file() and (group / "summary.md").is_file()
        assert len(list((group / "trials").iterdir())) == 4
    assert "secondary_duration" in (out / "sweep.md").read_text()


def test_main_refuses_to_resume_with_other_settings(tmp_path, capsys):
    out = tmp_path / "e"
    ex.write_settings(str(out), {"seed": 1, "timeout": 600.0, "waypoints": 0})
    assert rx.main(["--out", str(out), "--timeout", "60"], task=fake_task_ok) == 2
    assert "timeout = 600.0, now 60.0" in capsys.readouterr().err


# --------------------------------------------------------------------------- the guard

COUNT_SIGTERM = r'''
import os, signal, sys, time

count = []
signal.signal(signal.SIGTERM, lambda *_: count.append(1))
open(sys.argv[1] + ".ready", "w").close()
deadline = time.monotonic() + 20
while not count and time.monotonic() < deadline:
    time.sleep(0.05)
time.sleep(1.5)  # more SIGTERMs would arrive here
with open(sys.argv[1] + ".tmp", "w") as stream:
    stream.write(str(len(count)))
os.replace(sys.argv[1] + ".tmp", sys.argv[1])
sys.exit(130 if count else 0)
'''


def _guard_command(tmp_path, worker_pid=None):
    script = tmp_path / "child.py"
    script.write_text(COUNT_SIGTERM)
    return trial_guard.command(os.getpid() if worker_pid is None else worker_pid,
                               [sys.executable, str(script), str(tmp_path / "n")])


def _wait_for(path, timeout=20):
    deadline = time.monotonic() + timeout
    while not os.path.exists(path):
        assert time.monotonic() < deadline, "%s never appeared" % path
        time.sleep(0.05)


def test_a_task_starts_run_trial_under_the_guard_of_its_worker():
    command = tt._command(["--seed", "3"], "/tmp/x")
    assert command[:4] == [sys.executable, "-m", "caa_mi_sim.trial_guard", str(os.getpid())]
    assert command[command.index("--") + 1:][:3] == ["rosrun", "caa_mi_sim", "run_trial"]


def test_the_guard_forwards_exactly_one_sigterm(tmp_path):
    import signal
    import subprocess
    guard = subprocess.Popen(_guard_command(tmp_path))
    _wait_for(str(tmp_path / "n.ready"))
    for _ in range(3):  # run_trial would kill its launch hard on a second one
        guard.send_signal(signal.SIGTERM)
        time.sleep(0.1)
    assert guard.wait(20) == 130
    assert (tmp_path / "n").read_text() == "1"


WORKER = r'''
import os, subprocess, sys, time
ready = sys.argv[1]
subprocess.Popen([a.replace("WORKER_PID", str(os.getpid())) for a in sys.argv[2:]])
deadline = time.monotonic() + 20
while not os.path.exists(ready) and time.monotonic() < deadline:
    time.sleep(0.05)
os._exit(9)
'''


def test_the_guard_stops_its_trial_when_the_worker_dies(tmp_path):
    import subprocess
    # A stand-in worker that starts the guard and, once its trial runs, dies without a word.
    command = ["WORKER_PID" if a == str(os.getpid()) else a for a in _guard_command(tmp_path)]
    worker = subprocess.Popen([sys.executable, "-c", WORKER, str(tmp_path / "n.ready")]
                              + command)
    assert worker.wait(30) == 9
    _wait_for(str(tmp_path / "n"))
    time.sleep(0.2)
    assert (tmp_path / "n").read_text() == "1"


def test_the_guard_stops_its_trial_when_the_worker_died_before_it_started(tmp_path):
    import subprocess
    # The worker's pid is not the guard's parent (this test is): as if the worker had died
    # before the guard was up, so that the guard's parent is already someone else.
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    guard = subprocess.Popen(_guard_command(tmp_path, worker_pid=gone.pid))
    # Left alone the child would end with 0 after 20 s; the guard's SIGTERM ends it by its
    # handler (130), or by the signal itself if it came before the handler was installed.
    returncode = guard.wait(30)
    assert returncode in (130, -signal.SIGTERM)
    if returncode == 130:
        assert (tmp_path / "n").read_text() == "1"


def test_the_guard_needs_a_command(capsys):
    with pytest.raises(SystemExit) as exit_info:
        trial_guard.main(["123"])
    assert exit_info.value.code == 2
    assert "no COMMAND" in capsys.readouterr().err


# --------------------------------------------------------------------------- a running cluster

def test_main_on_a_running_scheduler_gets_the_files_back(tmp_path, capsys):
    import subprocess
    here = os.path.dirname(os.path.abspath(rx.__file__))
    # The scheduler and worker import caa_mi_sim as a sourced workspace lets them, and this
    # module for the fake task.
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [os.path.dirname(here), os.path.dirname(os.path.abspath(__file__)),
         os.environ.get("PYTHONPATH", "")]))
    scheduler_file = tmp_path / "scheduler.json"
    scheduler = subprocess.Popen(
        [sys.executable, "-m", "dask", "scheduler", "--port", "0", "--no-dashboard",
         "--scheduler-file", str(scheduler_file)], env=env, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL, cwd=str(tmp_path))
    worker = None
    try:
        _wait_for(str(scheduler_file))
        time.sleep(0.5)  # the file is written as the scheduler starts listening
        worker = subprocess.Popen(
            [sys.executable, "-m", "dask", "worker", "--scheduler-file", str(scheduler_file),
             "--nthreads", "1", "--no-dashboard"], env=env, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL, cwd=str(tmp_path))
        address = json.loads(scheduler_file.read_text())["address"]
        out = tmp_path / "e"
        status = rx.main(["--participants", "1", "--scheduler", address, "--out", str(out)],
                         task=fake_task_ok)
        assert status == 0, capsys.readouterr().err
    finally:
        for process in (worker, scheduler):
            if process is not None:
                process.terminate()
                process.wait(30)
    # The files came back as bytes (--files return is the default with --scheduler).
    for name in ("p01_baseline", "p01_mi", "p01_caa_mi"):
        assert ex.read_metrics(str(out / "trials" / name))["complete"] is True
        assert (out / "trials" / name / "logs" / "runner.log").read_bytes() == b"attempt 1\n"
    assert len(json.loads((out / "summary.json").read_text())["participants"]) == 1


def test_main_says_when_the_scheduler_cannot_be_reached(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cl, "CONNECT_TIMEOUT", "2s")
    port = free_port()  # a port nothing listens on
    status = rx.main(["--participants", "1", "--scheduler", "tcp://127.0.0.1:%d" % port,
                      "--out", str(tmp_path / "e")], task=fake_task_ok)
    err = capsys.readouterr().err
    assert status == 1
    assert err.startswith("run_experiment: error: cannot use the cluster (tcp://127.0.0.1:")
    assert len(err.strip().splitlines()) == 1


# --------------------------------------------------------------------------- a full disk

def fake_task_disk_full_once(spec):
    """The first trial to start finds its disk full; the others take a while and complete."""
    os.makedirs(os.path.dirname(spec["out"]), exist_ok=True)
    try:
        os.close(os.open(os.path.join(os.path.dirname(spec["out"]), "full"),
                         os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:
        time.sleep(3)
        return _done(spec)
    return tt.task_result("failed", reason="run_trial: error: the disk is full: 2.0 MB free",
                          returncode=3, disk_full=True)


def test_classify_a_full_disk_is_not_retried():
    assert ex.classify(3, None, error="run_trial: error: the disk is full: 2.0 MB free") == (
        "failed", False, "run_trial: error: the disk is full: 2.0 MB free")


def test_run_trial_task_says_when_the_disk_is_full(fake_rosrun, tmp_path, monkeypatch):
    monkeypatch.setenv("FAKE_RUN_TRIAL", "diskfull")
    result = tt.run_trial_task(_spec(tmp_path))
    assert (result["status"], result["retry"], result["disk_full"]) == ("failed", False, True)
    assert result["reason"] == "run_trial: error: the disk is full: 2.0 MB free in /x"


def test_a_full_disk_stops_scheduling_and_the_finished_trials_stay(tmp_path, capsys):
    out = tmp_path / "e"
    status = rx.main(["--participants", "2", "--jobs", "2", "--out", str(out)],
                     task=fake_task_disk_full_once)
    err = capsys.readouterr().err
    assert status == 1
    import re
    import socket
    # The trials that no worker had started when the disk was found full are not run.
    not_started = int(re.search(r"the disk is full, so (\d+) trials", err).group(1))
    todo, finished = ex.split_finished(ex.design(2, out=str(out)))
    assert not_started >= 1 and len(finished) == 6 - 1 - not_started
    assert ("run_experiment: error: the disk is full, so %d trials were not started "
            "(on %s: run_trial: error: the disk is full: 2.0 MB free); the finished trials are "
            "kept: free space, then run the same command again to resume"
            % (not_started, socket.gethostname())) in err
    assert "retrying" not in err and not (out / "summary.md").exists()
    assert rx.main(["--participants", "2", "--jobs", "2", "--out", str(out)],
                   task=fake_task_ok) == 0
    assert "%d finished already (skipped), %d to run" % (len(finished), len(todo)) in \
        capsys.readouterr().out


def test_main_says_when_out_is_a_file(tmp_path, capsys):
    path = tmp_path / "results.txt"
    path.write_text("not a folder")
    assert rx.main(["--out", str(path)], task=fake_task_ok) == 2
    assert one_error_line(capsys) == (
        "run_experiment: error: --out %s is a file, not a folder: name a folder (it is "
        "created if missing)" % path)


def test_main_says_when_out_cannot_be_written(tmp_path, capsys):
    from mounts import tmpfs
    with tmpfs(tmp_path / "ro", "1m", read_only=True) as folder:
        assert rx.main(["--out", str(folder / "e")], task=fake_task_ok) == 2
        assert one_error_line(capsys) == (
            "run_experiment: error: --out %s: cannot write there (Read-only file system): "
            "choose a writable folder" % (folder / "e"))
        assert rx.main(["--out", str(folder)], task=fake_task_ok) == 2
        assert "Read-only file system" in one_error_line(capsys)


def test_main_does_not_start_on_a_full_disk(tmp_path, capsys):
    from mounts import tmpfs
    with tmpfs(tmp_path / "small", "3m") as folder:
        assert rx.main(["--out", str(folder / "e")], task=fake_task_ok) == 1
        line = one_error_line(capsys)
    assert line.startswith("run_experiment: error: the disk is full: ")
    assert "MB free in %s (the disk mounted at %s); a trial needs at least 100 MB" % (
        folder / "e", folder) in line
