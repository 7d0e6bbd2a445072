"""Private parameters into the core's parameter dataclasses."""
import dataclasses
import os
import sys
import threading

import rospy

from caa_mi.parameters import build_parameters


def read_parameters(cls, prefix="", **overrides):
    """Build ``cls`` (a dataclass) from private parameters ``~<prefix><field>``.

    Each field's default is the dataclass default (equal to config/*.yaml). A value of the
    wrong type or out of range ends the node with a message naming the parameter: a robot
    must not run on a mistyped configuration. The effective values (``overrides``
    included) go back on the parameter server, so that ``rosparam`` shows what runs.
    Typing and validation are caa_mi.parameters.build_parameters', as the lockstep trial's.
    """
    try:
        instance = build_parameters(cls, lambda name, default: rospy.get_param("~" + name,
                                                                               default),
                                    prefix, "~", **overrides)
    except ValueError as error:
        fatal(str(error))
    for f in dataclasses.fields(cls):
        rospy.set_param("~" + prefix + f.name, getattr(instance, f.name))
    return instance


def private_param(name, default):
    """The private parameter ``~name`` (``default`` when unset), put back on the parameter
    server as the node uses it, so that ``rosparam`` shows every effective value."""
    value = rospy.get_param("~" + name, default)
    rospy.set_param("~" + name, value)
    return value


def fatal(message):
    """Log ``message`` as fatal and end the node with status 2 (a configuration error).

    From a subscriber or timer callback too: rospy swallows SystemExit raised in its
    threads, which would leave a half-alive node, so there the node is shut down (rospy's
    shutdown hooks run, it unregisters from the master) and the process ends at once.
    """
    rospy.logfatal("%s: %s", rospy.get_name(), message)
    if threading.current_thread() is threading.main_thread():
        sys.exit(2)
    rospy.signal_shutdown(message)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(2)


def exit_on_help(doc, argv=None):
    """Print ``doc`` and exit when the command line asks for --help (or -h).

    Nodes take ROS remappings (name:=value) rather than options, so this is all they parse.
    """
    args = rospy.myargv(argv if argv is not None else sys.argv)[1:]
    if "-h" in args or "--help" in args:
        print(doc.strip())
        print("\nROS remappings (topic:=new_topic) and private parameters (_name:=value) "
              "are accepted as for any node.")
        sys.exit(0)
