"""caa_mi.bag_io: every way a bag can be unreadable is one line naming the file and the cure,
raised as the caller's own exception class, and the same from trial_metrics and mi_replay."""
import pytest

from caa_mi import bag_io


class Refused(ValueError):
    """A caller's own exception class."""


def good_bag(tmp_path):
    """A small valid bag of 50 messages."""
    rosbag = pytest.importorskip("rosbag")
    import rospy
    std_msgs = pytest.importorskip("std_msgs.msg")
    path = tmp_path / "good.bag"
    with rosbag.Bag(str(path), "w") as bag:
        for k in range(50):
            bag.write("/collisions", std_msgs.UInt32(k), rospy.Time.from_sec(1000.0 + k))
    return path


def unindexed(tmp_path):
    """What a recorder killed mid-trial leaves: the header says there is no index yet."""
    data = good_bag(tmp_path).read_bytes()
    start = data.index(b"index_pos=") + len(b"index_pos=")
    path = tmp_path / "killed.bag"
    path.write_bytes(data[:start] + b"\x00" * 8 + data[start + 8:])
    return path


def truncated(tmp_path):
    data = good_bag(tmp_path).read_bytes()
    path = tmp_path / "half.bag"
    path.write_bytes(data[:len(data) // 2])
    return path


def written(name, data):
    def make(tmp_path):
        pytest.importorskip("rosbag")
        path = tmp_path / name
        path.write_bytes(data)
        return path
    return make


def absent(tmp_path):
    pytest.importorskip("rosbag")
    return tmp_path / "absent.bag"


def still_recording(tmp_path):
    pytest.importorskip("rosbag")
    (tmp_path / "live.bag.active").write_bytes(bag_io.BAG_MAGIC)
    return tmp_path / "live.bag"


def a_directory(tmp_path):
    pytest.importorskip("rosbag")
    (tmp_path / "dir.bag").mkdir()
    return tmp_path / "dir.bag"


def test_is_bag(tmp_path):
    assert bag_io.is_bag(str(good_bag(tmp_path)))
    (tmp_path / "notes.txt").write_text("#ROSBAG V1.2\n")
    assert not bag_io.is_bag(str(tmp_path / "notes.txt"))
    assert not bag_io.is_bag(str(tmp_path / "absent.bag"))
    assert not bag_io.is_bag(str(tmp_path))


def test_a_good_bag_opens(tmp_path):
    with bag_io.open_bag(str(good_bag(tmp_path)), Refused) as bag:
        assert bag.get_message_count() == 50


@pytest.mark.parametrize("make, says", [
    (absent, "absent.bag: no such file$"),
    (still_recording, r"live.bag: no such file; .*live.bag.active exists: its recording was "
                      r"not closed .*run `rosbag reindex .*live.bag.active`, rename it"),
    (a_directory, "dir.bag: is a directory, not a bag file$"),
    (written("empty.bag", b""), "empty.bag: the file is empty, not a bag"),
    (written("notes.bag", b"hello\n" * 20), r"notes.bag: not a rosbag \(it does not start "
                                            r"with '#ROSBAG V2.0'\)"),
    (written("noise.bag", bag_io.BAG_MAGIC + b"\x00garbage" * 10),
     "noise.bag: its rosbag file header is unreadable, so it is not a valid bag"),
    (unindexed, r"killed.bag: the bag is unindexed: its recording was not closed .*; run "
                r"`rosbag reindex .*killed.bag` \(it keeps the original"),
    (truncated, r"half.bag: the bag is truncated: it ends at byte \d+ but its index starts at "
                r"byte \d+ .*; run `rosbag reindex .*half.bag`"),
])
def test_every_unreadable_bag_is_one_line_in_the_callers_class(tmp_path, make, says):
    path = str(make(tmp_path))
    with pytest.raises(Refused, match=says) as error:
        bag_io.open_bag(path, Refused)
    message = str(error.value)
    assert message.startswith(path + ": ") and "\n" not in message


def test_a_damaged_record_names_the_exception_and_the_cure():
    error = bag_io.damaged_bag("/t/x.bag", KeyError("op"), Refused)
    assert isinstance(error, Refused)
    assert str(error) == ("/t/x.bag: the bag is damaged (KeyError: 'op'); run `rosbag reindex "
                          "/t/x.bag` (it keeps the original as *.orig.bag) to recover the "
                          "messages of its complete chunks, then analyse it again")


@pytest.mark.parametrize("make", [unindexed, truncated, written("noise.bag", b"#ROSBAG V2.0\n")])
def test_trial_metrics_and_mi_replay_say_the_same(tmp_path, make):
    from caa_mi.replay import ReplayInputError, read_bag_series
    from caa_mi_experiment.trial_bag import TrialBagError, read_trial_bag
    path = str(make(tmp_path))
    with pytest.raises(TrialBagError) as metrics_error:
        read_trial_bag(path)
    with pytest.raises(ReplayInputError) as replay_error:
        list(read_bag_series(path))
    assert str(metrics_error.value) == str(replay_error.value)
