"""The camera source: video files, missing devices, backoff."""
import cv2
import numpy as np
import pytest

from caa_mi.camera import Camera, CameraParameters, backoff


def write_video(path, frames, fps=10.0):
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (64, 48))
    for value in frames:
        writer.write(np.full((48, 64, 3), value, np.uint8))
    writer.release()


def test_reads_a_video_file_and_loops(tmp_path):
    path = tmp_path / "clip.avi"
    write_video(path, [20, 120, 220])
    camera = Camera(CameraParameters(device=str(path), loop=True))
    assert camera.open()
    means = [camera.read().mean() for _ in range(5)]
    assert means == pytest.approx([20, 120, 220, 20, 120], abs=6)
    camera.close()
    camera.close()
    once = Camera(CameraParameters(device=str(path)))
    assert once.open()
    assert [once.read() is None for _ in range(4)] == [False, False, False, True]


def test_missing_device_does_not_raise(tmp_path):
    camera = Camera(CameraParameters(device=str(tmp_path / "absent.avi")))
    assert not camera.open() and camera.read() is None
    assert CameraParameters(device="/dev/video7").is_file is False
    assert CameraParameters(device="3").is_file is False


def test_backoff_doubles_up_to_the_limit():
    assert [backoff(k, 0.5, 8.0) for k in range(7)] == [0.5, 1, 2, 4, 8, 8, 8]
    with pytest.raises(ValueError, match="retry_max"):
        CameraParameters(retry_min=4, retry_max=1).validate()


def test_frames_of_files(tmp_path):
    # head_pose_cli imports the torch networks.
    pytest.importorskip("torch", reason="no torch (the Python 3.8 lane has none)")
    from caa_mi.head_pose_cli import frames_of
    path = tmp_path / "clip.avi"
    write_video(path, [50, 60])
    assert [i for i, _ in frames_of(str(path))] == [0, 1]
    with pytest.raises(ValueError, match="cannot open"):
        list(frames_of(str(tmp_path / "absent.avi")))
