"""dynamic_reconfigure over a node's parameter dataclass."""
import dataclasses

import rospy
from dynamic_reconfigure.server import Server


def serve_reconfigure(config_type, current, apply):
    """Serve ``config_type`` (a generated ``<pkg>.cfg.<Name>Config``) for the fields of the
    parameter dataclass that ``current()`` returns.

    A request is checked as a whole by the dataclass's ``validate`` (e.g. available_max <=
    unavailable_min, which the .cfg's own ranges cannot say). A valid change goes to
    ``apply(new)`` and is logged; an invalid one is refused with a warning naming the
    parameter, and the server goes on reporting the values in force. The server puts the
    values on the parameter server, as read_parameters did at start.
    """
    names = [p["name"] for p in config_type.config_description["parameters"]]

    def on_request(config, _level):
        old = current()
        try:
            new = dataclasses.replace(old, **{n: type(getattr(old, n))(config[n])
                                              for n in names})
            new.validate()
        except ValueError as error:
            rospy.logwarn("%s: reconfigure refused, values unchanged: %s", rospy.get_name(),
                          error)
            for name in names:
                config[name] = getattr(old, name)
            return config
        changed = ["%s %r -> %r" % (n, getattr(old, n), getattr(new, n)) for n in names
                   if getattr(old, n) != getattr(new, n)]
        if changed:
            apply(new)
            rospy.loginfo("%s: reconfigured %s", rospy.get_name(), ", ".join(changed))
        return config

    return Server(config_type, on_request)
