"""Checks shared by the parameter dataclasses of both packages."""
import math


def require_positive(instance, names):
    """Raise ValueError naming the first of ``names`` that is not a finite number > 0."""
    for name in names:
        value = getattr(instance, name)
        if not (value > 0 and math.isfinite(value)):
            raise ValueError("parameter %s = %r is out of range: it must be > 0" % (name, value))


def require_at_least(instance, names, minimum, note=""):
    """Raise ValueError naming the first of ``names`` that is not a finite number
    >= ``minimum`` (``note`` says what the bound means, e.g. "0 turns it off")."""
    for name in names:
        value = getattr(instance, name)
        if not (value >= minimum and math.isfinite(value)):
            raise ValueError("parameter %s = %r is out of range: it must be >= %g%s"
                             % (name, value, minimum, " (%s)" % note if note else ""))
