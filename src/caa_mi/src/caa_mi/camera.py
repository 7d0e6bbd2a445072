"""A camera: a V4L2 device (index or path) through OpenCV, or a video file.

Opening and reading never raise: a lost device is reported and retried with exponential
backoff by the caller, so an unplugged webcam never kills the node.
"""
from dataclasses import dataclass

import cv2

from caa_mi.validation import require_positive


@dataclass
class CameraParameters:
    """Which camera, and how it should deliver frames."""

    device: str = "0"          # V4L2 index ("0"), device path ("/dev/video0") or video file
    width: int = 640
    height: int = 480
    fps: float = 30.0          # requested from a device; the pace of a video file
    loop: bool = False         # restart a video file at its end
    retry_min: float = 0.5     # s, first wait before reopening a lost device
    retry_max: float = 8.0     # s, longest wait between attempts
    fov: float = 60.0          # deg, horizontal, for the approximate CameraInfo
    frame_id: str = "operator_camera"

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        require_positive(self, ("width", "height", "fps", "retry_min", "retry_max", "fov"))
        if self.retry_max < self.retry_min:
            raise ValueError("parameter retry_max must be >= retry_min")
        return self

    @property
    def is_file(self):
        """True when the source is a video file rather than a live device."""
        return not (self.device.isdigit() or self.device.startswith("/dev/"))


class Camera:
    """One OpenCV capture; :meth:`read` returns an RGB frame or None."""

    def __init__(self, parameters):
        self.p = parameters.validate()
        self.capture = None

    def open(self):
        """Try to open the source; True on success."""
        self.close()
        source = int(self.p.device) if self.p.device.isdigit() else self.p.device
        capture = cv2.VideoCapture(source)
        if not capture.isOpened():
            capture.release()
            return False
        if not self.p.is_file:
            capture.set(cv2.CAP_PROP_FRAME_WIDTH, self.p.width)
            capture.set(cv2.CAP_PROP_FRAME_HEIGHT, self.p.height)
            capture.set(cv2.CAP_PROP_FPS, self.p.fps)
        self.capture = capture
        return True

    def read(self):
        """The next frame as RGB uint8, or None when the source gave nothing."""
        if self.capture is None:
            return None
        ok, frame = self.capture.read()
        if not ok and self.p.is_file and self.p.loop:
            self.capture.set(cv2.CAP_PROP_POS_FRAMES, 0)
            ok, frame = self.capture.read()
        if not ok or frame is None:
            return None
        return cv2.cvtColor(frame, cv2.COLOR_BGR2RGB)

    def close(self):
        """Release the device; safe to call twice."""
        if self.capture is not None:
            self.capture.release()
            self.capture = None


def backoff(attempt, retry_min, retry_max):
    """Seconds to wait before attempt number ``attempt`` (0-based) to reopen a device."""
    return min(retry_max, retry_min * 2 ** attempt)
