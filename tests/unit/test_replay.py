"""mi_replay: fuzzy-only CSV, time series CSV, rosbag, and bad input."""
import csv
import io

import pytest

from caa_mi import replay_cli
from caa_mi.controller import TickInput
from caa_mi.replay import SERIES_OUTPUT_COLUMNS, read_series_csv, write_series_csv


def run_cli(capsys, *argv):
    status = replay_cli.main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_fuzzy_only(tmp_path, capsys):
    path = write(tmp_path, "in.csv", "error,speed,current_loa,cognitive_availability\n"
                                     "0.02,0.3,1,40\n0.1,0.3,2,40\n0.0475,0.1,1,5\n")
    status, out, err = run_cli(capsys, "--rule-base", "caa_mi", "--fuzzy-only", path)
    assert status == 0 and err == ""
    rows = list(csv.DictReader(io.StringIO(out)))
    assert [r["rule"] for r in rows] == ["1", "2", "3"]
    assert [r["switch"] for r in rows] == ["1", "0", "0"]
    assert [float(r["output"]) for r in rows] == pytest.approx([0.995, -0.995, -0.505])
    assert rows[0]["cognitive_availability"] == "40"


def test_fuzzy_only_mi_and_no_rule_gives_nan(tmp_path, capsys):
    fll = open(replay_cli.load_rule_base("mi").path).read().replace(
        "rule: if error is very large", "rule: if error is very large and error is small")
    lab = write(tmp_path, "lab.fll", fll)
    path = write(tmp_path, "in.csv", "error,speed,current_loa,cognitive_availability\n"
                                     "0.1,0.3,1,\n")
    status, out, _ = run_cli(capsys, "--rule-base", lab, "--fuzzy-only", path)
    assert status == 0
    row = next(csv.DictReader(io.StringIO(out)))
    assert row["output"] == "nan" and row["rule"] == "0" and row["switch"] == "0"


def series_text(rows):
    return "t,v_expert,v_cmd,goal_active,loa,availability\n" + "".join(
        ",".join(str(v) for v in row) + "\n" for row in rows)


def test_a_written_series_reads_back_as_it_was(tmp_path):
    inputs = [TickInput(t=0.0, v_expert=0.5, v_cmd=0.25, goal_active=True, loa=2,
                        availability=12.5),
              TickInput(t=0.2, v_expert=0.123456789, v_cmd=-0.1, goal_active=False, loa=0,
                        availability=None)]
    path = str(tmp_path / "series.csv")
    write_series_csv(path, inputs)
    assert list(read_series_csv(path)) == inputs


def test_time_series(tmp_path, capsys):
    rows = [(round(k * 0.2, 1), 0.5, 0.0, 1, 1, 5.0) for k in range(70)]
    path = write(tmp_path, "series.csv", series_text(rows))
    status, out, err = run_cli(capsys, "--rule-base", "caa_mi", path)
    assert status == 0, err
    result = list(csv.DictReader(io.StringIO(out)))
    assert list(result[0]) == list(SERIES_OUTPUT_COLUMNS)
    assert len(result) == 70
    assert [r["switch"] for r in result].index("1") == 16
    assert result[16]["rule"] == "4" and float(result[16]["lockout"]) == 10.0
    assert float(result[17]["lockout"]) == pytest.approx(9.8)
    assert result[15]["output"] == "nan" and result[15]["rule"] == "0"
    assert float(result[15]["error_average"]) == pytest.approx(0.1)


def test_time_series_unknown_availability_and_params(tmp_path, capsys):
    rows = [(round(k * 0.2, 1), 0.5, 0.5, 1, 1, "") for k in range(8)]
    path = write(tmp_path, "series.csv", series_text(rows))
    status, out, _ = run_cli(capsys, "--param", "warmup_ticks=4", path)
    assert status == 0
    result = list(csv.DictReader(io.StringIO(out)))
    assert [r["rule"] for r in result] == ["0"] * 4 + ["1"] * 4  # mi's rule 1 (small error)


@pytest.mark.parametrize("text,message", [
    ("", "is empty"),
    ("error,speed,current_loa\n0,0,1\n", "line 1: the header lacks column 'cognitive_availability'"),
    ("error,speed,current_loa,cognitive_availability\n", "no data rows"),
    ("error,speed,current_loa,cognitive_availability\n0,0,1,5\n0.1,fast,1,5\n",
     "line 3, column speed: 'fast' is not a number"),
    ("error,speed,current_loa,cognitive_availability\n0,0,1\n", "line 2, column 'cognitive_availability': missing"),
    ("error,speed,current_loa,cognitive_availability\nnan,0,1,5\n",
     "line 2, column error: 'nan' is not a finite number"),
    ("error,speed,current_loa,cognitive_availability\n0.05,inf,1,5\n",
     "line 2, column speed: 'inf' is not a finite number"),
    ("error,speed,current_loa,cognitive_availability\n0.05,0.3,7,40\n",
     "line 2, column current_loa: '7' must be 0 (stop), 1 (teleop) or 2 (autonomy)"),
    ("error,speed,current_loa,cognitive_availability\n0.05,0.3,1.5,40\n",
     "line 2, column current_loa: '1.5' must be 0"),
])
def test_fuzzy_only_bad_input(tmp_path, capsys, text, message):
    path = write(tmp_path, "bad.csv", text)
    status, out, err = run_cli(capsys, "--fuzzy-only", path)
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and message in err and "Traceback" not in err


@pytest.mark.parametrize("row,message", [
    ("0.2,0.5,0.5,2,1,5", "column goal_active: '2' must be 0 or 1"),
    ("0.2,0.5,0.5,1,3,5", "column loa: '3' must be 0"),
    ("0.0,0.5,0.5,1,1,5", "time goes backwards"),
    ("0.2,0.5,inf,1,1,5", "column v_cmd: 'inf' is not a finite number"),
])
def test_time_series_bad_input(tmp_path, capsys, row, message):
    path = write(tmp_path, "bad.csv", series_text([(0.1, 0.5, 0.5, 1, 1, 5)]) + row + "\n")
    status, out, err = run_cli(capsys, path)
    assert status == 2 and out == "" and message in err and "line 3" in err


def test_unknown_rule_base_and_missing_file(tmp_path, capsys):
    path = write(tmp_path, "in.csv", series_text([(0.0, 0.5, 0.5, 1, 1, 5)]))
    status, _, err = run_cli(capsys, "--rule-base", "fuzzy9", path)
    assert status == 2 and "unknown rule base 'fuzzy9'" in err
    status, _, err = run_cli(capsys, str(tmp_path / "absent.csv"))
    assert status == 2 and "cannot read" in err


def write_trial_bag(path, seconds=20.0, v_cmd=0.0):
    """A bag as the system records it: 10 Hz commands, 5 Hz goal status, latched LOA."""
    rosbag = pytest.importorskip("rosbag")
    msgs = pytest.importorskip("caa_mi_msgs.msg", reason="caa_mi_msgs is not built: "
                               "run scripts/setup.sh and source devel/setup.bash")
    import rospy
    from actionlib_msgs.msg import GoalStatus, GoalStatusArray
    from geometry_msgs.msg import Twist
    start = 1000.0
    with rosbag.Bag(path, "w") as bag:
        bag.write("/loa_state", msgs.LoaState(level=1), rospy.Time.from_sec(start))
        for k in range(int(seconds * 10)):
            t = rospy.Time.from_sec(start + 0.05 + k * 0.1)
            expert, robot = Twist(), Twist()
            expert.linear.x, robot.linear.x = 0.5, v_cmd
            bag.write("/cmd_vel_expert", expert, t)
            bag.write("/cmd_vel", robot, t)
            bag.write("/availability", msgs.Availability(state=1, cognitive_availability=4.0), t)
            if k % 2 == 0:
                bag.write("/expert_move_base/status",
                          GoalStatusArray(status_list=[GoalStatus(status=GoalStatus.ACTIVE)]), t)


def test_bag_replay(tmp_path, capsys):
    path = str(tmp_path / "trial.bag")
    write_trial_bag(path)
    status, out, err = run_cli(capsys, "--rule-base", "caa_mi", path)
    assert status == 0, err
    result = list(csv.DictReader(io.StringIO(out)))
    assert len(result) == pytest.approx(100, abs=2)  # 20 s at 5 Hz
    switches = [i for i, r in enumerate(result) if r["switch"] == "1"]
    # The first tick (t=0) precedes the expert's first status: no goal yet, so idle.
    assert switches[0] == 17 and result[17]["rule"] == "4"
    assert float(result[1]["error"]) == pytest.approx(0.1)


def test_bag_missing_topic_and_corrupt_bag(tmp_path, capsys):
    path = str(tmp_path / "trial.bag")
    write_trial_bag(path, seconds=2.0)
    status, _, err = run_cli(capsys, "--topic", "v_cmd=/husky/cmd_vel", path)
    assert status == 2 and "no topic /husky/cmd_vel" in err
    corrupt = tmp_path / "corrupt.bag"
    corrupt.write_bytes(b"#ROSBAG V2.0\n" + b"\x00garbage" * 10)
    status, _, err = run_cli(capsys, str(corrupt))
    # Its header is garbage: the message says it is no valid bag (caa_mi.bag_io).
    assert status == 2 and "not a valid bag" in err and "Traceback" not in err


def test_fuzzy_only_locks_out_of_range_values_and_says_so_once(tmp_path, capsys):
    path = write(tmp_path, "in.csv", "error,speed,current_loa,cognitive_availability\n"
                                     "0.5,0.3,1,40\n0.1,0.3,1,40\n0.7,0.3,1,40\n")
    status, out, err = run_cli(capsys, "--fuzzy-only", path)
    assert status == 0
    assert err.count("\n") == 1 and "line 2, column error: 0.5 is outside" in err
    rows = list(csv.DictReader(io.StringIO(out)))
    assert rows[0]["output"] == rows[1]["output"] == rows[2]["output"]  # all read as 0.1


def test_binary_file_as_csv(tmp_path, capsys):
    path = tmp_path / "image.csv"
    path.write_bytes(b"t,v_expert,v_cmd,goal_active,loa,availability\n\xff\xd8\xff\xe0" * 200)
    status, out, err = run_cli(capsys, str(path))
    assert status == 2 and out == "" and "Traceback" not in err
    assert str(path) in err and "line 2" in err and "not UTF-8 text" in err


def test_bag_with_a_topic_of_the_wrong_type(tmp_path, capsys):
    rosbag = pytest.importorskip("rosbag")
    import rospy
    from geometry_msgs.msg import TwistStamped
    path = str(tmp_path / "trial.bag")
    write_trial_bag(path, seconds=2.0)
    wrong = str(tmp_path / "wrong.bag")
    with rosbag.Bag(path) as source, rosbag.Bag(wrong, "w") as bag:
        for topic, message, t in source.read_messages():
            if topic == "/cmd_vel":
                message = TwistStamped(twist=message)
            bag.write(topic, message, t)
    del rospy
    status, out, err = run_cli(capsys, wrong)
    assert status == 2 and out == "" and "Traceback" not in err
    assert "topic /cmd_vel holds geometry_msgs/TwistStamped; expected geometry_msgs/Twist" in err


def test_bag_with_overwritten_bytes(tmp_path, capsys):
    path = tmp_path / "trial.bag"
    write_trial_bag(str(path), seconds=5.0)
    data = bytearray(path.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 400] = b"\xff" * 400
    path.write_bytes(bytes(data))
    status, out, err = run_cli(capsys, str(path))
    assert status == 2 and out == "" and "Traceback" not in err
    assert err.count("\n") == 1 and str(path) in err


def test_unindexed_bag_suggests_reindex(tmp_path, capsys):
    path = tmp_path / "trial.bag"
    write_trial_bag(str(path), seconds=2.0)
    data = path.read_bytes()
    # What a recorder killed mid-trial leaves: the header says there is no index yet.
    start = data.index(b"index_pos=") + len(b"index_pos=")
    cut = tmp_path / "cut.bag"
    cut.write_bytes(data[:start] + b"\x00" * 8 + data[start + 8:])
    status, _, err = run_cli(capsys, str(cut))
    assert status == 2 and "Traceback" not in err
    assert "rosbag reindex %s" % cut in err


def test_nan_command_in_a_bag_reads_as_zero(tmp_path, capsys):
    """The node reads a NaN cmd_vel as zero; replay of the same bag must too."""
    path = str(tmp_path / "trial.bag")
    write_trial_bag(path, seconds=3.0, v_cmd=float("nan"))
    status, out, err = run_cli(capsys, path)
    assert status == 0, err
    rows = list(csv.DictReader(io.StringIO(out)))
    assert float(rows[5]["error"]) == pytest.approx(0.1)  # expert 0.5, robot 0: clipped
