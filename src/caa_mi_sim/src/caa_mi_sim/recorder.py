"""trial_recorder: records a trial's bag with rosbag, topics from config/record.yaml.

The list of recorded topics lives in one YAML file, so the launch file, the tests and the
README agree. This replaces itself with `rosbag record` (exec), so roslaunch's SIGINT at
the end of a trial reaches rosbag directly and the bag is closed cleanly.
"""
import argparse
import os
import shutil
import sys

import yaml

from caa_mi_sim.paths import config_path


COMPRESSIONS = ("lz4", "bz2", "none")  # what rosbag record offers


def recorded_topics(path=None, camera=False):
    """The topics of the record file (config/record.yaml); the camera's only if asked."""
    path = path or config_path("record.yaml")
    try:
        with open(path, encoding="utf-8") as stream:
            data = yaml.safe_load(stream)
    except (OSError, yaml.YAMLError) as error:
        raise ValueError("%s: cannot read the topic list: %s" % (path, error)) from None
    if not isinstance(data, dict):
        raise ValueError("%s: expected a mapping with 'topics'" % path)

    def names(key, default):
        value = data.get(key, default)
        if not isinstance(value, list) or not all(isinstance(t, str) and t for t in value):
            raise ValueError("%s: '%s' must be a list of topic names" % (path, key))
        return value

    topics = names("topics", None)
    if not topics:
        raise ValueError("%s: 'topics' is empty: rosbag would record nothing" % path)
    extra = names("camera_topics", [])
    compression = data.get("compression", "lz4")
    if compression not in COMPRESSIONS:
        raise ValueError("%s: compression %r: use one of %s"
                         % (path, compression, ", ".join(COMPRESSIONS)))
    return list(topics) + (list(extra) if camera else []), compression


def record_command(bag, topics, compression="lz4", ros_args=()):
    """The `rosbag record` command line for ``bag`` and ``topics``."""
    command = ["rosbag", "record", "-O", bag, "--%s" % compression] if compression != "none" \
        else ["rosbag", "record", "-O", bag]
    return command + list(topics) + list(ros_args)


def main(argv=None):
    """Parse the arguments and exec `rosbag record`."""
    argv = sys.argv[1:] if argv is None else argv
    ros_args = [a for a in argv if ":=" in a]  # roslaunch's __name, __log and remappings
    parser = argparse.ArgumentParser(prog="trial_recorder", description=__doc__.split("\n\n")[0])
    parser.add_argument("--bag", required=True, help="bag file to write (.bag)")
    parser.add_argument("--camera", default="false", choices=("true", "false"),
                        help="also record the robot's camera (default false)")
    parser.add_argument("--topics", default=None,
                        help="topic list YAML (default: the package's config/record.yaml)")
    args = parser.parse_args([a for a in argv if ":=" not in a])
    try:
        topics, compression = recorded_topics(args.topics, args.camera == "true")
    except ValueError as error:
        print("trial_recorder: error: %s" % error, file=sys.stderr)
        return 2
    if shutil.which("rosbag") is None:
        print("trial_recorder: error: rosbag is not installed: run scripts/setup.sh",
              file=sys.stderr)
        return 2
    directory = os.path.dirname(os.path.abspath(args.bag))
    os.makedirs(directory, exist_ok=True)
    command = record_command(os.path.abspath(args.bag), topics, compression, ros_args)
    os.execvp(command[0], command)
    return 0  # not reached: exec replaced this process
