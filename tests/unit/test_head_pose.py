"""Head pose: the torch networks against OpenCV's, accuracy on real faces, robustness."""
import csv
import math
import os

import cv2
import numpy as np
import pytest

pytest.importorskip("torch", reason="no torch (the Python 3.8 lane has none)")

from caa_mi.head_pose import (DETECTOR_FILE, LANDMARK_FILE, HeadPoseEstimator,  # noqa: E402
                              ModelMissingError, model_dir, model_path, ssd_anchors)
from caa_mi.tflite_torch import TfliteError, TfliteModel  # noqa: E402

FACES = os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "testdata", "faces")
MODELS_PRESENT = all(os.path.isfile(os.path.join(model_dir(), f))
                     for f in (DETECTOR_FILE, LANDMARK_FILE))
needs_models = pytest.mark.skipif(not MODELS_PRESENT, reason="face models missing from %s: run "
                                  "bash scripts/setup.sh" % model_dir())
needs_faces = pytest.mark.skipif(not os.path.isfile(os.path.join(FACES, "reference.csv")),
                                 reason="../shared/testdata/faces is absent: the face accuracy "
                                        "tests need its real face images")


def references():
    if not os.path.isfile(os.path.join(FACES, "reference.csv")):
        return []
    with open(os.path.join(FACES, "reference.csv")) as stream:
        return [(r["image"], float(r["yaw_reference_deg"])) for r in csv.DictReader(stream)]


def load_rgb(name):
    return cv2.cvtColor(cv2.imread(os.path.join(FACES, name)), cv2.COLOR_BGR2RGB)


@pytest.fixture(scope="module")
def estimator():
    return HeadPoseEstimator(tracking=False)


@needs_models
@pytest.mark.parametrize("name,size", [(DETECTOR_FILE, 128), (LANDMARK_FILE, 192)])
def test_torch_matches_opencv(name, size):
    path = model_path(name)
    model = TfliteModel(path)
    net = cv2.dnn.readNetFromTFLite(path)
    rng = np.random.default_rng(5)
    for low, high in ((-1.0, 1.0), (0.0, 1.0)):
        x = rng.uniform(low, high, (1, size, size, 3)).astype(np.float32)
        ours = model(x)
        net.setInput(np.ascontiguousarray(np.transpose(x, (0, 3, 1, 2))))
        theirs = dict(zip(net.getUnconnectedOutLayersNames(),
                          net.forward(net.getUnconnectedOutLayersNames())))
        for output_name, value in zip(model.output_names, ours):
            reference = theirs[output_name].reshape(value.shape)
            assert np.abs(value - reference).max() < 1e-3, output_name


@needs_models
def test_the_frozen_graph_takes_any_batch():
    """The graph is traced on one image; a batch of tiles must give each tile's result."""
    model = TfliteModel(model_path(DETECTOR_FILE))
    rng = np.random.default_rng(6)
    batch = rng.uniform(-1.0, 1.0, (3, 128, 128, 3)).astype(np.float32)
    together = model(batch)
    for k in range(3):
        for joint, alone in zip(together, model(batch[k:k + 1])):
            assert np.abs(joint[k] - alone[0]).max() < 1e-4


def test_anchors():
    anchors = ssd_anchors()
    assert anchors.shape == (896, 2)
    assert anchors[0].tolist() == [1 / 32, 1 / 32] and anchors[512].tolist() == [1 / 16, 1 / 16]


@needs_models
@needs_faces
@pytest.mark.parametrize("name,reference", references())
def test_yaw_on_real_faces(estimator, name, reference):
    rgb = load_rgb(name)
    result = estimator.process(rgb)
    assert result.face_found
    assert abs(result.yaw - reference) <= 10.0, (result.yaw, reference)
    assert math.copysign(1, result.yaw) == math.copysign(1, reference)
    mirrored = estimator.process(np.ascontiguousarray(rgb[:, ::-1]))
    assert mirrored.face_found
    assert math.copysign(1, mirrored.yaw) == -math.copysign(1, reference)
    assert abs(result.yaw + mirrored.yaw) <= 5.0, (result.yaw, mirrored.yaw)


@needs_models
@needs_faces
@pytest.mark.parametrize("name", [name for name, _ in references()])
def test_pasted_at_any_position_and_size(estimator, name):
    rgb = load_rgb(name)
    own = estimator.process(rgb).yaw
    for size, (x, y) in ((80, (0, 0)), (80, (560, 400)), (130, (300, 40)), (240, (0, 240)),
                         (400, (240, 80))):
        frame = np.full((480, 640, 3), 90, np.uint8)
        frame[y:y + size, x:x + size] = cv2.resize(rgb, (size, size), interpolation=cv2.INTER_AREA)
        result = estimator.process(frame)
        assert result.face_found, (size, x, y)
        assert abs(result.yaw - own) <= 7.0, (size, x, y, result.yaw, own)
        x0, y0, x1, y1 = result.box
        assert x - 0.2 * size < (x0 + x1) / 2 < x + 1.2 * size


@needs_models
def test_no_face(estimator):
    rng = np.random.default_rng(1)
    for frame in (np.full((480, 640, 3), 90, np.uint8),
                  rng.integers(0, 255, (480, 640, 3), dtype=np.uint8)):
        assert not estimator.process(frame).face_found


@needs_models
@needs_faces
def test_tracking_follows_the_face():
    tracker = HeadPoseEstimator(tracking=True)
    rgb = load_rgb("5.jpg")
    frame = np.full((480, 640, 3), 90, np.uint8)
    frame[100:340, 100:340] = cv2.resize(rgb, (240, 240))
    first, second = tracker.process(frame), tracker.process(frame)
    assert not first.tracked and second.tracked and "detect" not in second.timings
    assert abs(first.yaw - second.yaw) < 5.0
    moved = np.full((480, 640, 3), 90, np.uint8)
    moved[100:340, 380:620] = cv2.resize(rgb, (240, 240))
    third = tracker.process(moved)  # the tracked crop lost the face: detected again
    assert third.face_found and third.box[0] > 330


def test_missing_and_broken_models(tmp_path):
    with pytest.raises(ModelMissingError, match="run bash scripts/setup.sh"):
        model_path(DETECTOR_FILE, str(tmp_path))
    bad = tmp_path / "bad.tflite"
    bad.write_bytes(b"not a flatbuffer at all")
    with pytest.raises(TfliteError, match="cannot read"):
        TfliteModel(str(bad))


@needs_models
@needs_faces
def test_calibrate_attention_from_a_video(tmp_path, capsys):
    import yaml
    from caa_mi.head_pose_cli import calibrate_attention
    video = tmp_path / "pilot.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (640, 480))
    for name in ("1.jpg", "2.jpg", "6.jpg"):  # centre, left limit, right limit
        frame = np.full((480, 640, 3), 90, np.uint8)
        frame[120:360, 200:440] = cv2.resize(cv2.imread(os.path.join(FACES, name)), (240, 240))
        for _ in range(8):
            writer.write(frame)
    writer.release()
    out = tmp_path / "attention.yaml"
    assert calibrate_attention([str(out), "--video", str(video), "--frames", "8"]) == 0
    limits = yaml.safe_load(out.read_text())
    assert limits["yaw_offset"] == pytest.approx(14.0, abs=4.0)
    limit = min(limits["measured_left"] - limits["yaw_offset"],
                limits["yaw_offset"] - limits["measured_right"])
    assert limits["available_max"] == pytest.approx(limit - 2.0)
    assert limits["unavailable_min"] == pytest.approx(limit + 2.0)
    assert calibrate_attention([str(tmp_path / "x.yaml"), "--video",
                                str(tmp_path / "absent.avi")]) == 2
    assert "cannot open" in capsys.readouterr().err
