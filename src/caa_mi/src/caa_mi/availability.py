"""The operator's cognitive availability from the measured head yaw.

The original smoothed the yaw with an exponential moving average of alpha 0.03 per frame
after a 25-frame mean, at whatever rate the camera ran. Here the filter is defined by a time
constant, so it behaves the same at any frame rate: each frame moves the average by
1 - exp(-dt / time_constant); the default time constant, -(1/30) / ln(0.97) = 1.094 s, is
alpha 0.03 at 30 fps, and the initial mean spans 25/30 s. The controller's input is the
absolute smoothed yaw (degrees), relative to the calibrated straight-ahead yaw.

States: AVAILABLE, UNAVAILABLE (turned away, or no face in the frames for no_face_timeout:
the operator has turned away or left, and the input is then unavailable_value), UNKNOWN (no
frames for frame_timeout: the controller falls back to the MI rules).
"""
import enum
import math
from dataclasses import dataclass

import yaml

from caa_mi.message_constants import message_constants
from caa_mi.validation import require_positive

#: The operator's availability: caa_mi_msgs/Availability's states (UNKNOWN, AVAILABLE,
#: UNAVAILABLE).
AvailabilityState = enum.IntEnum("AvailabilityState", message_constants("Availability"),
                                 module=__name__)


@dataclass
class AvailabilityParameters:
    """The filter's parameters; the defaults reproduce the original at 30 fps."""

    time_constant: float = -(1.0 / 30.0) / math.log(0.97)  # 1.094 s: alpha 0.03 at 30 fps
    initial_window: float = 25.0 / 30.0   # s averaged before the exponential filter starts
    no_face_timeout: float = 1.5          # s of frames without a face: UNAVAILABLE
    frame_timeout: float = 1.0            # s without frames: UNKNOWN
    yaw_offset: float = 0.0               # deg, the operator's straight-ahead yaw (calibrated)
    available_max: float = 18.0           # deg, |yaw| up to which the operator is available
    unavailable_min: float = 22.0         # deg, |yaw| from which the operator is not
    unavailable_value: float = 50.0       # deg fed to the controller when no face is seen
    rate: float = 10.0                    # Hz at which the node publishes availability

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        require_positive(self, ("time_constant", "initial_window", "no_face_timeout",
                                "frame_timeout", "rate"))
        if not 0 <= self.available_max <= self.unavailable_min <= self.unavailable_value:
            raise ValueError("parameters must satisfy 0 <= available_max <= unavailable_min "
                             "<= unavailable_value")
        return self


@dataclass
class AvailabilityEstimate:
    """The filter's output at one instant."""

    state: int
    yaw: float                     # smoothed signed yaw (deg), NaN before any face
    cognitive_availability: float  # the controller's input (deg), NaN when UNKNOWN


class AvailabilityFilter:
    """Smooths head yaw over time and classifies the operator's availability."""

    def __init__(self, parameters=None):
        self.p = (parameters or AvailabilityParameters()).validate()
        self._last_frame = -math.inf
        self._face_seen = -math.inf  # last face, or the first frame when none came since
        self._restart()

    def _restart(self):
        self._smoothed = math.nan
        self._init_start = None
        self._init_sum = 0.0
        self._init_count = 0
        self._last_sample = None

    def update(self, now, face_found, yaw=math.nan):
        """Feed one frame's measurement taken at ``now`` (s)."""
        if now < self._last_frame:
            return  # out-of-order frame: ignore
        if self._last_frame == -math.inf:
            self._face_seen = now
        self._last_frame = now
        if not face_found or not math.isfinite(yaw):
            if now - self._face_seen > self.p.no_face_timeout:
                self._restart()  # the next face starts a fresh average
            return
        self._face_seen = now
        yaw -= self.p.yaw_offset
        if self._init_start is None:
            self._init_start = now
        if now - self._init_start < self.p.initial_window:
            self._init_sum += yaw
            self._init_count += 1
            self._smoothed = self._init_sum / self._init_count
        else:
            dt = now - self._last_sample if self._last_sample is not None else 0.0
            alpha = 1.0 - math.exp(-max(dt, 0.0) / self.p.time_constant)
            self._smoothed += alpha * (yaw - self._smoothed)
        self._last_sample = now

    def set_parameters(self, parameters):
        """Use ``parameters`` from now on (a lab's dynamic_reconfigure). A new yaw_offset
        shifts the running average with it, as if every frame had been measured against
        it; raises ValueError when out of range."""
        shift = self.p.yaw_offset - parameters.validate().yaw_offset
        self.p = parameters
        self._smoothed += shift
        self._init_sum += shift * self._init_count

    def inputs(self, now):
        """(frames arriving, face seen) at ``now``, as the state's timeouts judge them."""
        return (now - self._last_frame <= self.p.frame_timeout,
                now - self._face_seen <= self.p.no_face_timeout)

    def estimate(self, now):
        """The availability at ``now``."""
        if now - self._last_frame > self.p.frame_timeout:
            return AvailabilityEstimate(AvailabilityState.UNKNOWN, self._smoothed, math.nan)
        if now - self._face_seen > self.p.no_face_timeout:
            return AvailabilityEstimate(AvailabilityState.UNAVAILABLE, self._smoothed,
                                        self.p.unavailable_value)
        if math.isnan(self._smoothed):  # frames, but no face yet
            return AvailabilityEstimate(AvailabilityState.UNKNOWN, self._smoothed, math.nan)
        value = abs(self._smoothed)
        threshold = (self.p.available_max + self.p.unavailable_min) / 2
        state = (AvailabilityState.AVAILABLE if value < threshold
                 else AvailabilityState.UNAVAILABLE)
        return AvailabilityEstimate(state, self._smoothed, value)


def load_calibration(path):
    """Read the YAML written by calibrate_attention: yaw_offset, available_max,
    unavailable_min (degrees). Raises ValueError naming what is wrong."""
    try:
        with open(path, encoding="utf-8") as stream:
            data = yaml.safe_load(stream)
    except (OSError, yaml.YAMLError) as error:
        raise ValueError("cannot read attention calibration %s: %s" % (path, error)) from None
    keys = ("yaw_offset", "available_max", "unavailable_min")
    if not isinstance(data, dict) or any(k not in data for k in keys):
        raise ValueError("attention calibration %s must set %s" % (path, ", ".join(keys)))
    try:
        return {k: float(data[k]) for k in keys}
    except (TypeError, ValueError):
        raise ValueError("attention calibration %s: values must be numbers" % path) from None


def calibration_from_yaws(centre, left, right, margin=2.0):
    """Thresholds from the pilot procedure: straight-ahead, left and right limit yaws.

    The limit is the smaller turn from straight ahead at which the screen was no longer
    comfortably visible; the fuzzy crossover sits there, margin degrees either side.
    """
    limit = min(abs(left - centre), abs(right - centre))
    if limit <= margin:
        raise ValueError("the limit turns (%.1f and %.1f deg from straight ahead) are too small: "
                         "turn until the screen is no longer comfortably visible"
                         % (abs(left - centre), abs(right - centre)))
    return {"yaw_offset": float(centre), "available_max": float(limit - margin),
            "unavailable_min": float(limit + margin)}
