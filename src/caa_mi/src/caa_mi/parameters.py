"""A component's parameter dataclass from named values, free of ROS.

A node reads its private parameters from the parameter server (caa_mi.ros.params); the
in-process lockstep trial (caa_mi_sim.lockstep) reads the values a launch file would put
there. Both build the dataclass here, so a value is typed, defaulted and validated the same
way whichever runs it.
"""
import dataclasses


def build_parameters(cls, lookup, prefix="", marker="", **overrides):
    """Build ``cls`` (a dataclass) from ``lookup(name, default)`` for each field's name
    ``<prefix><field>``, the field's default where the value is unset.

    A value is converted to the default's type (a bool must be a bool: bool("false") would
    be True); ``overrides`` (by field name) are taken as they are. Raises ValueError naming
    the parameter (as ``<marker><prefix><field>``, e.g. ``~laser_rate``) for a value of the
    wrong type, or the instance's own ``validate()`` error.
    """
    values = {}
    for f in dataclasses.fields(cls):
        if f.name in overrides:
            continue
        name = prefix + f.name
        value = lookup(name, f.default)
        if isinstance(f.default, bool):
            if not isinstance(value, bool):
                raise ValueError("parameter %s%s = %r: expected true or false"
                                 % (marker, name, value))
            values[f.name] = value
            continue
        try:
            values[f.name] = type(f.default)(value)
        except (TypeError, ValueError):
            raise ValueError("parameter %s%s = %r: expected a %s"
                             % (marker, name, value, type(f.default).__name__)) from None
    values.update(overrides)
    instance = cls(**values)
    validate = getattr(instance, "validate", None)
    if validate is not None:
        try:
            validate()
        except ValueError as error:
            raise ValueError(str(error).replace("parameter ", "parameter " + marker + prefix,
                                                1)) from None
    return instance
