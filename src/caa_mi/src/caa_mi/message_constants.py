"""The constants of caa_mi_msgs' message definitions, read from the .msg files themselves.

ROS puts a message's vocabulary in its definition (``string TRIAL_START=trial_start``,
``uint8 ANSWER=3``); genpy turns it into class attributes. The ROS-free core reads the same
lines here, so that it needs neither genpy nor a built workspace (the Python 3.8 lane), and
every name is defined once, in caa_mi_msgs/msg.
"""
import functools
import re

from caa_mi.paths import package_path

#: "TYPE NAME=VALUE": a constant line of a message definition (ROS's msg format).
_CONSTANT = re.compile(r"^\s*([a-z0-9]+)\s+([A-Z][A-Z0-9_]*)\s*=\s*(.*)$")
_INTEGER_TYPES = {"bool", "byte", "char", "int8", "uint8", "int16", "uint16", "int32",
                  "uint32", "int64", "uint64"}


class MessageDefinitionError(RuntimeError):
    """A message definition that cannot be found or read."""


def _definition_path(message):
    """The path of caa_mi_msgs/msg/MESSAGE.msg in the source tree or an installed package."""
    try:
        return package_path("caa_mi_msgs", "msg/%s.msg" % message, __file__)
    except FileNotFoundError as error:
        raise MessageDefinitionError(str(error)) from None


@functools.lru_cache(maxsize=None)
def message_constants(message):
    """{NAME: value} of caa_mi_msgs/MESSAGE's constants, in the order defined: integers for
    the integer types, the text for strings (everything after "=", as ROS reads it)."""
    path = _definition_path(message)
    with open(path, encoding="utf-8") as stream:
        lines = stream.read().splitlines()
    constants = {}
    for number, line in enumerate(lines, 1):
        match = _CONSTANT.match(line)
        if not match:
            continue
        kind, name, value = match.groups()
        if kind == "string":
            constants[name] = value.strip()  # a string constant has no comment (ROS's rule)
        elif kind in _INTEGER_TYPES:
            try:
                constants[name] = int(value.split("#", 1)[0].strip())
            except ValueError:
                raise MessageDefinitionError("%s:%d: %s is not an integer"
                                             % (path, number, value)) from None
        else:
            raise MessageDefinitionError("%s:%d: constants of type %s are not read here"
                                         % (path, number, kind))
    return constants


def constants_with_prefix(message, prefix):
    """{NAME without the prefix: value} of the constants whose names start with ``prefix``."""
    return {name[len(prefix):]: value for name, value in message_constants(message).items()
            if name.startswith(prefix)}
