"""Laser noise as the original experiment injected it, to degrade the robot's autonomy.

Per beam: range += N(0, sigma_fraction x range); a result above range_max is clamped to
range_max; below range_min the beam keeps its original range. Beams without a return
(inf) and NaN beams pass unchanged. Noise is active for noise_period seconds after each
trigger.
"""
import math
from dataclasses import dataclass

import numpy as np


@dataclass
class LaserNoiseParameters:
    """The noise node's tunables (config/laser_noise.yaml)."""

    sigma_fraction: float = 0.3  # the noise's standard deviation, as a fraction of the range
    noise_period: float = 15.0   # s of noise per trigger
    seed: int = -1               # -1: a different noise each run

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        if not (self.sigma_fraction >= 0 and math.isfinite(self.sigma_fraction)):
            raise ValueError("parameter sigma_fraction = %r must be >= 0" % self.sigma_fraction)
        if not (self.noise_period > 0 and math.isfinite(self.noise_period)):
            raise ValueError("parameter noise_period = %r must be > 0" % self.noise_period)
        return self


class LaserNoise:
    """Triggers, times out and applies the noise."""

    def __init__(self, sigma_fraction=0.3, noise_period=15.0, seed=None):
        self.configure(sigma_fraction, noise_period)
        self._rng = np.random.default_rng(seed)
        self._until = -math.inf

    def configure(self, sigma_fraction, noise_period):
        """Set the noise's sigma fraction and period, at start or while running (a lab's
        dynamic_reconfigure: a new period applies from the next trigger). Raises ValueError
        when out of range."""
        LaserNoiseParameters(sigma_fraction, noise_period).validate()
        self.sigma_fraction = sigma_fraction
        self.noise_period = noise_period

    def trigger(self, now):
        """Start (or restart) noise for noise_period from ``now``."""
        self._until = now + self.noise_period

    def active(self, now):
        """True while noise is on."""
        return now < self._until

    def apply(self, ranges, range_min, range_max, now):
        """Return the ranges as the robot sees them at ``now``."""
        ranges = np.asarray(ranges, dtype=np.float64)
        if not self.active(now):
            return ranges
        finite = np.isfinite(ranges)
        noisy = ranges.copy()
        noisy[finite] += self._rng.normal(0.0, 1.0, finite.sum()) * (self.sigma_fraction
                                                                       * ranges[finite])
        noisy[finite & (noisy > range_max)] = range_max
        low = finite & (noisy < range_min)
        noisy[low] = ranges[low]
        return noisy
