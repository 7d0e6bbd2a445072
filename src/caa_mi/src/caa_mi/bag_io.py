"""Opening the bags the project records, with one message per way a bag can be unreadable.

Every reader of a bag (``trial_metrics`` and ``analyze`` through
:func:`caa_mi_experiment.trial_bag.read_trial_bag`, ``mi_replay``) opens it with
:func:`open_bag` and reports a record that fails part-way with :func:`damaged_bag`, so a
missing, empty, foreign, unindexed, truncated or damaged file reads the same everywhere: one
line naming the file and what to do. Each reader passes the exception class its command
reports. rosbag is imported only when a bag is opened (it imports rospy).
"""
import os
import struct

#: The first bytes of every rosbag 2.0 file.
BAG_MAGIC = b"#ROSBAG V2.0\n"

REINDEX_HINT = ("run `rosbag reindex %s` (it keeps the original as *.orig.bag) to recover "
                "the messages of its complete chunks, then analyse it again")


def is_bag(path):
    """True when ``path`` starts with the rosbag 2.0 magic."""
    try:
        with open(path, "rb") as stream:
            return stream.read(len(BAG_MAGIC)) == BAG_MAGIC
    except OSError:
        return False


def _file_header_index_pos(path):
    """The index_pos field of a rosbag 2.0 file header, or None when it is unreadable."""
    try:
        with open(path, "rb") as stream:
            data = stream.read(4096)
    except OSError:
        return None
    offset = len(BAG_MAGIC)
    if len(data) < offset + 4:
        return None
    (header_len,) = struct.unpack_from("<I", data, offset)
    header = data[offset + 4:offset + 4 + header_len]
    while len(header) >= 4:
        (field_len,) = struct.unpack_from("<I", header)
        name, _, value = header[4:4 + field_len].partition(b"=")
        if name == b"index_pos" and len(value) == 8:
            return struct.unpack("<Q", value)[0]
        header = header[4 + field_len:]
    return None


def _unindexed_error(path, error):
    """Why rosbag called ``path`` unindexed, told apart from the header, with the cure."""
    index_pos = _file_header_index_pos(path)
    size = os.path.getsize(path)
    if index_pos is None:
        why = "its rosbag file header is unreadable, so it is not a valid bag"
        return error("%s: %s; record the trial again or use another copy" % (path, why))
    if index_pos == 0:
        why = ("is unindexed: its recording was not closed (rosbag record was killed, or "
               "is still recording)")
    elif index_pos > size:
        why = ("is truncated: it ends at byte %d but its index starts at byte %d (an "
               "incomplete copy or a full disk)" % (size, index_pos))
    else:
        why = "has a damaged index"
    return error("%s: the bag %s; %s" % (path, why, REINDEX_HINT % path))


def open_bag(path, error=ValueError):
    """Open ``path`` for reading with rosbag, turning every failure into ``error``.

    ``error`` (an exception class) names the file and what to do: no such file (with the
    cure when the recording left ``path.active``), a directory, an empty file, a file that
    is not a rosbag, an unindexed or truncated bag (``rosbag reindex`` recovers it), or one
    rosbag cannot open. Returns the open rosbag.Bag.
    """
    import rosbag  # imports rospy, so only when a bag is actually read

    if not os.path.exists(path):
        hint = ""
        if os.path.exists(path + ".active"):
            hint = ("; %s.active exists: its recording was not closed (rosbag record is "
                    "still running or was killed); once it has stopped, run `rosbag reindex "
                    "%s.active`, rename it to %s and analyse that" % (path, path, path))
        raise error("%s: no such file%s" % (path, hint))
    if os.path.isdir(path):
        raise error("%s: is a directory, not a bag file" % path)
    try:
        with open(path, "rb") as stream:
            magic = stream.read(len(BAG_MAGIC))
    except OSError as problem:
        raise error("%s: cannot read: %s" % (path, problem.strerror)) from None
    if not magic:
        raise error("%s: the file is empty, not a bag; record the trial again" % path)
    if magic != BAG_MAGIC:
        raise error("%s: not a rosbag (it does not start with '#ROSBAG V2.0'); give the .bag "
                    "file that the trial recorded" % path)
    try:
        return rosbag.Bag(path)
    except rosbag.ROSBagUnindexedException:
        raise _unindexed_error(path, error) from None
    except (rosbag.ROSBagException, OSError, struct.error, ValueError) as problem:
        raise error("%s: cannot read the bag: %s; %s"
                    % (path, problem, REINDEX_HINT % path)) from None


def damaged_bag(path, problem, error=ValueError):
    """``error`` for the bag ``path`` whose records failed to read with ``problem``.

    A damaged chunk surfaces as whatever rosbag, lz4, bz2 or genpy raise on it
    (ROSBagException, DeserializationError, struct.error, ...): all mean the same to the
    user, so the message names the exception and the cure.
    """
    return error("%s: the bag is damaged (%s: %s); %s"
                 % (path, type(problem).__name__, problem, REINDEX_HINT % path))
