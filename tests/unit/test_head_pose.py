"""Head pose: the two executors against each other, accuracy on real faces on each,
robustness."""
import csv
import importlib.util
import math
import os
import subprocess
import sys

import cv2
import numpy as np
import pytest

from caa_mi.head_pose import (DETECTOR_FILE, LANDMARK_FILE, HeadPoseEstimator,
                              ModelMissingError, model_dir, model_path, ssd_anchors)
from caa_mi.tflite_executors import TfliteError, load_model, resolve_executor

needs_torch = pytest.mark.skipif(importlib.util.find_spec("torch") is None,
                                 reason="no torch (the Python 3.8 lane has none)")
#: Each executor, torch only where it is installed.
EXECUTOR_PARAMS = ["opencv", pytest.param("torch", marks=needs_torch)]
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


@pytest.fixture(scope="module", params=EXECUTOR_PARAMS)
def estimator(request):
    return HeadPoseEstimator(tracking=False, executor=request.param)


def test_auto_is_opencv_on_the_cpu_and_torch_on_cuda():
    assert resolve_executor("auto", "cpu") == "opencv"
    assert resolve_executor("auto", "cuda:0") == "torch"
    assert resolve_executor("torch", "cpu") == "torch"
    with pytest.raises(ValueError, match="CPU only"):
        resolve_executor("opencv", "cuda")
    with pytest.raises(ValueError, match="use one of auto, opencv, torch"):
        resolve_executor("tflite", "cpu")


@needs_models
@needs_torch
@pytest.mark.parametrize("name,size", [(DETECTOR_FILE, 128), (LANDMARK_FILE, 192)])
def test_the_executors_agree(name, size):
    """Within 1e-4, beyond float32's rounding of the landmarks' pixel coordinates (< 192)."""
    path = model_path(name)
    torch_model, opencv_model = load_model(path, "torch"), load_model(path, "opencv")
    assert torch_model.output_names == opencv_model.output_names
    rng = np.random.default_rng(5)
    for low, high, batch in ((-1.0, 1.0, 1), (0.0, 1.0, 1), (-1.0, 1.0, 3)):
        x = rng.uniform(low, high, (batch, size, size, 3)).astype(np.float32)
        for ours, theirs, output in zip(torch_model(x), opencv_model(x),
                                        torch_model.output_names):
            assert ours.shape == theirs.shape, output
            np.testing.assert_allclose(ours, theirs, rtol=1e-6, atol=1e-4, err_msg=output)


@needs_models
@pytest.mark.parametrize("executor", EXECUTOR_PARAMS)
def test_a_batch_gives_each_images_result(executor):
    """The detector runs a batch of tiles; each must give the result it gives alone."""
    model = load_model(model_path(DETECTOR_FILE), executor)
    rng = np.random.default_rng(6)
    batch = rng.uniform(-1.0, 1.0, (3, 128, 128, 3)).astype(np.float32)
    together = model(batch)
    for k in range(3):
        for joint, alone in zip(together, model(batch[k:k + 1])):
            assert np.abs(joint[k] - alone[0]).max() < 1e-4


@needs_models
def test_the_opencv_executor_does_not_import_torch():
    code = ("import sys; from caa_mi.head_pose import HeadPoseEstimator; "
            "HeadPoseEstimator(executor='auto'); print('torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "False"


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


@pytest.mark.parametrize("executor", EXECUTOR_PARAMS)
def test_missing_and_broken_models(tmp_path, executor):
    with pytest.raises(ModelMissingError, match="run bash scripts/setup.sh"):
        model_path(DETECTOR_FILE, str(tmp_path))
    bad = tmp_path / "bad.tflite"
    bad.write_bytes(b"not a flatbuffer at all")
    with pytest.raises(TfliteError, match="cannot read"):
        load_model(str(bad), executor)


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
