"""Freshness, the one rule every command and reading follows: a value older than its
source's timeout reads as the default (zero velocity, unknown)."""
import math


class LatestValue:
    """The last value of one signal and when it came; stale after ``timeout`` seconds."""

    def __init__(self, timeout=math.inf):
        self.timeout = timeout
        self.value = None
        self.stamp = -math.inf

    def set(self, value, stamp):
        """Record ``value`` received at ``stamp`` (s)."""
        self.value = value
        self.stamp = stamp

    def clear(self):
        """Forget the value, as if nothing had ever come."""
        self.value = None
        self.stamp = -math.inf

    def fresh(self, now):
        """True when a value came at most ``timeout`` before ``now``."""
        return self.value is not None and now - self.stamp <= self.timeout

    def get(self, now, default=None):
        """The value if it is fresh at ``now``, else ``default``."""
        return self.value if self.fresh(now) else default
