"""The operator's head pose from an ordinary webcam image.

Pipeline, as MediaPipe's face mesh runs it: BlazeFace (face_detection_short_range.tflite)
finds the face; the face-mesh network (face_landmark.tflite) gives 468 3-D landmarks in a
192 x 192 crop aligned with the eyes; the next frame's crop is tracked from those
landmarks, and the detector runs again only when the mesh loses the face. Both networks
run on OpenCV's DNN module or torch (:mod:`caa_mi.tflite_executors`: by default OpenCV on
the CPU, torch on CUDA). Head yaw, pitch and roll come from the plane fitted to the 3-D
landmarks and the eye line.

Angles are in degrees. Yaw is positive when the face turns toward the image's LEFT edge
(an operator facing an unmirrored webcam turning to their right), negative toward the
RIGHT edge; pitch is positive looking up; roll is positive when the head tilts so that
the face's line from its right eye to its left eye rises in the image.
"""
import math
import os
import time
from dataclasses import dataclass, field
from typing import Optional, Tuple

import cv2
import numpy as np

from caa_mi.tflite_executors import load_model, resolve_executor

DETECTOR_FILE = "face_detection_short_range.tflite"
LANDMARK_FILE = "face_landmark.tflite"
SETUP_COMMAND = "bash scripts/setup.sh"

# Face-mesh landmarks on the face's right side and their mirror images on its left:
# eye corners, mouth corners, cheeks, jaw line, brows, forehead.
MIRROR_PAIRS = np.array([
    (33, 263), (133, 362), (61, 291), (234, 454), (127, 356), (93, 323), (132, 361),
    (58, 288), (172, 397), (136, 365), (150, 379), (149, 378), (176, 400), (148, 377),
    (21, 251), (54, 284), (103, 332), (67, 297), (109, 338), (70, 300), (63, 293),
    (105, 334), (66, 296), (107, 336)])


class ModelMissingError(FileNotFoundError):
    """A face model is not in the model directory."""


def model_dir():
    """Where scripts/setup.sh puts the models: $CAA_MI_MODEL_DIR or ~/.cache/caa_mi/models."""
    return os.environ.get("CAA_MI_MODEL_DIR",
                          os.path.join(os.path.expanduser("~"), ".cache", "caa_mi", "models"))


def model_path(name, directory=None):
    """The path of model ``name``; ModelMissingError naming the setup command if absent."""
    path = os.path.join(directory or model_dir(), name)
    if not os.path.isfile(path):
        raise ModelMissingError("face model %s not found: run %s (it extracts MediaPipe's "
                                "models into %s)" % (path, SETUP_COMMAND,
                                                     directory or model_dir()))
    return path


def ssd_anchors(input_size=128, strides=(8, 16, 16, 16)):
    """BlazeFace's 896 anchor centres (x, y), normalised, as MediaPipe generates them."""
    anchors = []
    layer = 0
    while layer < len(strides):
        same = [i for i in range(layer, len(strides)) if strides[i] == strides[layer]]
        per_cell = 2 * len(same)  # aspect ratio 1 plus the interpolated scale, per layer
        cells = int(math.ceil(input_size / strides[layer]))
        for y in range(cells):
            for x in range(cells):
                anchors.extend([((x + 0.5) / cells, (y + 0.5) / cells)] * per_cell)
        layer = same[-1] + 1
    return np.array(anchors, dtype=np.float32)


@dataclass
class Detection:
    """A face found by the detector, in image pixels."""

    box: Tuple[float, float, float, float]  # x0, y0, x1, y1
    keypoints: np.ndarray                    # 6 x 2: right eye, left eye, nose, mouth, ears
    score: float


def _iou(a, b):
    w = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    h = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = w * h
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


class FaceDetector:
    """BlazeFace short range on a letterboxed 128 x 128 copy of the image."""

    def __init__(self, path=None, device="cpu", score_threshold=0.5, nms_threshold=0.3,
                 executor="auto"):
        self.model = load_model(path or model_path(DETECTOR_FILE), executor, device)
        self.anchors = ssd_anchors()
        self.score_threshold = score_threshold
        self.nms_threshold = nms_threshold

    def _letterbox(self, rgb):
        h, w = rgb.shape[:2]
        scale = 128.0 / max(h, w)
        resized = cv2.resize(rgb, (max(1, round(w * scale)), max(1, round(h * scale))),
                             interpolation=cv2.INTER_AREA)
        canvas = np.zeros((128, 128, 3), dtype=np.float32)
        top, left = (128 - resized.shape[0]) // 2, (128 - resized.shape[1]) // 2
        canvas[top:top + resized.shape[0], left:left + resized.shape[1]] = resized
        return canvas / 127.5 - 1.0, scale, top, left

    def _decode(self, raw, logits, scale, top, left, x_off, y_off):
        score = 1.0 / (1.0 + np.exp(-np.clip(logits, -80.0, 80.0)))
        found = []
        for i in np.flatnonzero(score >= self.score_threshold):
            centre = raw[i, 0:2] / 128 + self.anchors[i]
            half = raw[i, 2:4] / 128 / 2
            points = raw[i, 4:16].reshape(6, 2) / 128 + self.anchors[i]
            corners = np.array([centre - half, centre + half, *points])
            # normalised letterbox -> tile pixels -> image pixels
            xy = (corners * 128 - (left, top)) / scale + (x_off, y_off)
            found.append(Detection((float(xy[0, 0]), float(xy[0, 1]), float(xy[1, 0]),
                                    float(xy[1, 1])), xy[2:].astype(np.float32),
                                   float(score[i])))
        return found

    def _run(self, rgb, tiles):
        batch, meta = [], []
        for x0, y0, x1, y1 in tiles:
            tensor, scale, top, left = self._letterbox(rgb[y0:y1, x0:x1])
            batch.append(tensor)
            meta.append((scale, top, left, x0, y0))
        regressors, logits = self.model(np.stack(batch))
        found = []
        for k, m in enumerate(meta):
            found += self._decode(regressors[k], logits[k, :, 0], *m)
        found.sort(key=lambda d: -d.score)
        kept = []
        for d in found:
            if all(_iou(d.box, k.box) <= self.nms_threshold for k in kept):
                kept.append(d)
        return kept

    def detect(self, rgb):
        """Faces in an RGB uint8 image, best first.

        The whole image is searched first. BlazeFace short range does not see faces under
        about a sixth of the image, so when it finds none, overlapping half-size tiles are
        searched in one batch: an 80-pixel face in a 640 x 480 frame is found that way.
        """
        h, w = rgb.shape[:2]
        faces = self._run(rgb, [(0, 0, w, h)])
        if faces:
            return faces
        side = max(64, min(h, w) * 2 // 3)
        xs = sorted({*range(0, max(1, w - side + 1), side // 2), max(0, w - side)})
        ys = sorted({*range(0, max(1, h - side + 1), side // 2), max(0, h - side)})
        return self._run(rgb, [(x, y, min(w, x + side), min(h, y + side)) for y in ys for x in xs])


@dataclass
class Roi:
    """A square, rotated crop: centre (px), side (px), rotation (rad, counter-clockwise)."""

    cx: float
    cy: float
    size: float
    rotation: float

    def affine(self, out=192):
        """The 2 x 3 matrix taking image pixels to crop pixels."""
        c, s = math.cos(self.rotation), math.sin(self.rotation)
        k = out / self.size
        # Rotate the image by -rotation about the centre, scale, move the centre to the middle.
        return np.array([[k * c, k * s, out / 2 - k * (c * self.cx + s * self.cy)],
                         [-k * s, k * c, out / 2 - k * (-s * self.cx + c * self.cy)]],
                        dtype=np.float64)


def roi_from_detection(detection, scale=1.5):
    """The face-mesh crop for a detected face: the box squared and enlarged 1.5 x, upright.

    MediaPipe levels this crop with the detector's two eye keypoints; for a face turned
    far to the side those keypoints put the far eye in the wrong place and tilt the crop
    (by 30 degrees on a 45-degree face in the test images), which spoils the mesh. The
    tracked crops that follow are levelled with the mesh's own 3-D roll instead.
    """
    x0, y0, x1, y1 = detection.box
    return Roi((x0 + x1) / 2, (y0 + y1) / 2, max(x1 - x0, y1 - y0) * scale, 0.0)


def roi_from_landmarks(points, roll_degrees, scale=1.5):
    """The next frame's crop, tracked from this frame's landmarks (image pixels)."""
    rotation = math.radians(roll_degrees)
    c, s = math.cos(rotation), math.sin(rotation)
    # Bounding box in the face's own (levelled) frame.
    u = c * points[:, 0] - s * points[:, 1]
    v = s * points[:, 0] + c * points[:, 1]
    cu, cv_ = (u.min() + u.max()) / 2, (v.min() + v.max()) / 2
    size = max(u.max() - u.min(), v.max() - v.min()) * scale
    return Roi(c * cu + s * cv_, -s * cu + c * cv_, size, rotation)


class FaceLandmarker:
    """The face mesh: 468 landmarks (x, y, z in image pixels) and a face-presence score."""

    def __init__(self, path=None, device="cpu", executor="auto"):
        self.model = load_model(path or model_path(LANDMARK_FILE), executor, device)

    def landmarks(self, rgb, roi):
        """(points 468 x 3 in image pixels, presence score 0..1) for the face in ``roi``."""
        matrix = roi.affine(192)
        crop = cv2.warpAffine(rgb, matrix, (192, 192), flags=cv2.INTER_LINEAR,
                              borderMode=cv2.BORDER_CONSTANT)
        mesh, flag = self.model(crop[None].astype(np.float32) / 255.0)
        points = mesh.reshape(468, 3).astype(np.float64)
        inverse = cv2.invertAffineTransform(matrix)
        xy = points[:, :2] @ inverse[:, :2].T + inverse[:, 2]
        z = points[:, 2] * (roi.size / 192.0)
        presence = 1.0 / (1.0 + math.exp(-float(np.clip(flag.reshape(-1)[0], -100, 100))))
        return np.column_stack([xy, z]), presence


def pose_from_landmarks(points):
    """(yaw, pitch, roll) in degrees from 468 landmarks in image pixels (see module doc).

    The face's lateral axis is the mean direction from each right-side landmark to its
    mirror image on the left (eyes, brows, cheeks, mouth corners, jaw): yaw is its angle
    in depth, roll its rise in the image. Pitch comes from the normal of the plane fitted
    to the whole mesh.
    """
    lateral = points[MIRROR_PAIRS[:, 1]] - points[MIRROR_PAIRS[:, 0]]
    lateral = (lateral / np.linalg.norm(lateral, axis=1, keepdims=True)).mean(axis=0)
    yaw = -math.degrees(math.atan2(lateral[2], lateral[0]))
    roll = math.degrees(math.atan2(-lateral[1], math.hypot(lateral[0], lateral[2])))
    _, _, vt = np.linalg.svd(points - points.mean(axis=0), full_matrices=False)
    normal = vt[2] if vt[2][2] < 0 else -vt[2]  # out of the face, toward the camera (-z)
    pitch = math.degrees(math.atan2(-normal[1], math.hypot(normal[0], normal[2])))
    return yaw, pitch, roll


@dataclass
class HeadPoseResult:
    """The head pose measured on one frame."""

    face_found: bool
    yaw: float = math.nan
    pitch: float = math.nan
    roll: float = math.nan
    confidence: float = 0.0
    box: Optional[Tuple[float, float, float, float]] = None
    landmarks: Optional[np.ndarray] = None
    tracked: bool = False
    timings: dict = field(default_factory=dict)


class HeadPoseEstimator:
    """Detect or track, landmarks, pose: one call per frame. ``executor`` (auto, opencv or
    torch) runs both networks: :func:`caa_mi.tflite_executors.resolve_executor`."""

    def __init__(self, directory=None, device="cpu", presence_threshold=0.5, tracking=True,
                 executor="auto"):
        self.executor = resolve_executor(executor, device)
        self.detector = FaceDetector(model_path(DETECTOR_FILE, directory), device,
                                     executor=self.executor)
        self.landmarker = FaceLandmarker(model_path(LANDMARK_FILE, directory), device,
                                         self.executor)
        self.presence_threshold = presence_threshold
        self.tracking = tracking
        self._roi = None

    def reset(self):
        """Forget the tracked face (next frame is detected afresh)."""
        self._roi = None

    def process(self, rgb):
        """Estimate the head pose in an RGB uint8 image."""
        timings = {}
        roi = self._roi  # set only while tracking
        tracked = roi is not None
        if roi is None:
            start = time.perf_counter()
            faces = self.detector.detect(rgb)
            timings["detect"] = time.perf_counter() - start
            if not faces:
                self._roi = None
                return HeadPoseResult(False, timings=timings)
            roi = roi_from_detection(faces[0])
        start = time.perf_counter()
        points, presence = self.landmarker.landmarks(rgb, roi)
        timings["landmarks"] = time.perf_counter() - start
        if presence < self.presence_threshold:
            self._roi = None
            if tracked:  # the face moved away from the tracked crop: detect again now
                result = self.process(rgb)
                result.timings.update({"track_" + k: v for k, v in timings.items()})
                return result
            return HeadPoseResult(False, confidence=presence, timings=timings)
        start = time.perf_counter()
        yaw, pitch, roll = pose_from_landmarks(points)
        timings["pose"] = time.perf_counter() - start
        self._roi = roi_from_landmarks(points[:, :2], roll) if self.tracking else None
        x0, y0 = points[:, :2].min(axis=0)
        x1, y1 = points[:, :2].max(axis=0)
        return HeadPoseResult(True, yaw, pitch, roll, presence,
                              (float(x0), float(y0), float(x1), float(y1)), points, tracked,
                              timings)
