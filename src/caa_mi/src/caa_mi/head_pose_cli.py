"""Command-line tools of the head pose: offline estimation, attention calibration, benchmark."""
import argparse
import csv
import math
import os
import statistics
import sys
import time

import cv2
import numpy as np
import yaml

from caa_mi.availability import calibration_from_yaws
from caa_mi.bench_figures import add_json_option, write_figures
from caa_mi.csv_io import escaped
from caa_mi.head_pose import HeadPoseEstimator, ModelMissingError
from caa_mi.tflite_executors import EXECUTORS, TfliteError, load_model, resolve_executor

IMAGE_EXTENSIONS = (".jpg", ".jpeg", ".png", ".bmp", ".pgm", ".ppm", ".tif", ".tiff", ".webp")
CSV_COLUMNS = ("file", "frame", "face_found", "yaw", "pitch", "roll", "confidence",
               "x0", "y0", "x1", "y1")


def _estimator(tracking, executor="auto"):
    try:
        return HeadPoseEstimator(tracking=tracking, executor=executor)
    except (ModelMissingError, TfliteError) as error:
        print("error: %s" % error, file=sys.stderr)
        sys.exit(2)


def _add_executor_option(parser):
    parser.add_argument("--executor", choices=EXECUTORS, default="auto",
                        help="what runs the networks (default auto: OpenCV's DNN module on "
                             "the CPU)")


def frames_of(path):
    """Yield (frame index, RGB frame) of an image or video file; ValueError if unreadable."""
    if path.lower().endswith(IMAGE_EXTENSIONS):
        image = cv2.imread(path, cv2.IMREAD_COLOR)
        if image is None:
            raise ValueError("%s: cannot read the image" % path)
        yield 0, cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
        return
    capture = cv2.VideoCapture(path)
    if not capture.isOpened():
        raise ValueError("%s: cannot open the video (or the file does not exist)" % path)
    index = 0
    try:
        while True:
            ok, frame = capture.read()
            if not ok:
                break
            yield index, cv2.cvtColor(frame, cv2.COLOR_BGR2RGB)
            index += 1
    finally:
        capture.release()
    if index == 0:
        raise ValueError("%s: no frames could be decoded" % path)


def _fmt(value):
    return "nan" if value is None or (isinstance(value, float) and math.isnan(value)) \
        else "%.2f" % value


def head_pose_image(argv=None):
    """``rosrun caa_mi head_pose_image FILE...``: head pose per image or video frame, CSV out."""
    parser = argparse.ArgumentParser(
        prog="head_pose_image",
        description="Estimate the head pose in image and video files; CSV on stdout with the "
                    "columns %s. Yaw is positive when the face turns toward the image's left "
                    "edge." % ",".join(CSV_COLUMNS))
    parser.add_argument("files", nargs="+", metavar="FILE", help="images or videos")
    parser.add_argument("--no-tracking", action="store_true",
                        help="detect the face anew on every video frame")
    _add_executor_option(parser)
    args = parser.parse_args(argv)
    estimator = _estimator(not args.no_tracking, args.executor)
    writer = csv.writer(sys.stdout, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    status = 0
    for path in args.files:
        estimator.reset()
        try:
            for index, rgb in frames_of(path):
                r = estimator.process(rgb)
                box = r.box or (None,) * 4
                writer.writerow(escaped([path, index, int(r.face_found), _fmt(r.yaw),
                                         _fmt(r.pitch), _fmt(r.roll), "%.3f" % r.confidence]
                                        + [_fmt(v) for v in box]))
        except ValueError as error:
            print("head_pose_image: error: %s" % error, file=sys.stderr)
            status = 2
    return status


CALIBRATION_STEPS = (
    ("centre", "Look at the centre of the screen"),
    ("left", "Turn your head LEFT until the screen is no longer comfortably visible"),
    ("right", "Turn your head RIGHT until the screen is no longer comfortably visible"),
)


def _measure(source, frames, estimator):
    yaws = []
    misses = 0
    while len(yaws) < frames and misses < 10 * frames:
        rgb = source()
        if rgb is None:
            break
        result = estimator.process(rgb)
        if result.face_found:
            yaws.append(result.yaw)
        else:
            misses += 1
    return yaws


def calibrate_attention(argv=None):
    """``rosrun caa_mi calibrate_attention``: the pilot procedure as a guided command."""
    parser = argparse.ArgumentParser(
        prog="calibrate_attention",
        description="Measure where the operator can still see the screen: look at its centre, "
                    "then turn left and right until it is no longer comfortably visible. "
                    "Writes yaw_offset, available_max and unavailable_min (degrees) to a YAML "
                    "that the controller (~attention_calibration) and the availability node "
                    "load.")
    parser.add_argument("output", help="YAML file to write, e.g. ~/attention.yaml")
    parser.add_argument("--camera", default="0", help="V4L2 index or device path (default 0)")
    parser.add_argument("--video", help="read the three steps from a video file in turn "
                                        "instead of a camera, without prompts")
    parser.add_argument("--frames", type=int, default=30, help="frames measured per step")
    _add_executor_option(parser)
    args = parser.parse_args(argv)
    if args.frames < 1:
        parser.error("--frames must be >= 1")
    source_path = args.video or (int(args.camera) if args.camera.isdigit() else args.camera)
    capture = cv2.VideoCapture(source_path)
    if not capture.isOpened():
        print("calibrate_attention: error: cannot open %s: check the camera is plugged in, "
              "or pass --camera / --video" % source_path, file=sys.stderr)
        return 2

    def source():
        ok, frame = capture.read()
        return cv2.cvtColor(frame, cv2.COLOR_BGR2RGB) if ok else None

    estimator = _estimator(True, args.executor)
    measured = {}
    try:
        for key, instruction in CALIBRATION_STEPS:
            if not args.video:
                input("%s, then press Enter (Ctrl-C aborts)... " % instruction)
            yaws = _measure(source, args.frames, estimator)
            if len(yaws) < max(1, args.frames // 3):
                print("calibrate_attention: error: no face seen in step '%s': sit in front of "
                      "the camera, in good light" % key, file=sys.stderr)
                return 2
            measured[key] = statistics.median(yaws)
            print("%s: %.1f deg (median of %d frames)" % (key, measured[key], len(yaws)))
    except (KeyboardInterrupt, EOFError):
        print("\ncalibrate_attention: aborted, nothing written", file=sys.stderr)
        return 1
    finally:
        capture.release()
    try:
        limits = calibration_from_yaws(measured["centre"], measured["left"], measured["right"])
    except ValueError as error:
        print("calibrate_attention: error: %s" % error, file=sys.stderr)
        return 2
    limits.update({"measured_centre": measured["centre"], "measured_left": measured["left"],
                   "measured_right": measured["right"]})
    with open(os.path.expanduser(args.output), "w", encoding="utf-8") as stream:
        yaml.safe_dump(limits, stream, sort_keys=False)
    print("wrote %s: available up to %.1f deg, unavailable from %.1f deg, straight ahead %.1f"
          % (args.output, limits["available_max"], limits["unavailable_min"],
             limits["yaw_offset"]))
    return 0


def bench_head_pose(argv=None):
    """``rosrun caa_mi bench_head_pose``: end-to-end fps at 640 x 480 on one CPU thread, with
    each executor; then each network alone on each, in the same run."""
    import torch
    parser = argparse.ArgumentParser(
        prog="bench_head_pose",
        description="Frames per second of decode + detect + landmarks + pose at 640x480 on "
                    "one thread, re-detecting every frame and with tracking, with OpenCV's "
                    "DNN module (the default on the CPU) and with torch; then each network "
                    "alone on each executor, same run.")
    parser.add_argument("image", help="a face image (pasted into a 640x480 frame)")
    parser.add_argument("--frames", type=int, default=100, help="frames per mode")
    add_json_option(parser)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    cv2.setNumThreads(1)
    face = cv2.imread(args.image)
    if face is None:
        print("bench_head_pose: error: cannot read %s" % args.image, file=sys.stderr)
        return 2
    frame = np.full((480, 640, 3), 90, np.uint8)
    side = 240
    frame[120:120 + side, 200:200 + side] = cv2.resize(face, (side, side))
    jpeg = cv2.imencode(".jpg", frame)[1]
    figures = {"frames": args.frames, "default": resolve_executor("auto", "cpu"),
               "pipeline": {}}
    for executor in ("opencv", "torch"):
        figures["pipeline"][executor] = modes = {}
        for tracking in (False, True):
            mode = "tracking" if tracking else "redetect"
            modes[mode] = _bench_pipeline(_estimator(tracking, executor), jpeg, args.frames)
            print("%-7s %-22s %6.1f fps; ms per frame: %s" % (
                executor + ":", "tracking:" if tracking else "re-detect every frame:",
                modes[mode]["fps"],
                ", ".join("%s %.2f" % item for item in modes[mode]["ms"].items())))
    figures["executors"] = _bench_executors(args.frames)
    write_figures(args.json, figures)
    return 0


def _bench_pipeline(estimator, jpeg, frames):
    """fps and mean ms per stage of ``frames`` decodes and estimates of one JPEG frame."""
    stages = {"decode": [], "detect": [], "landmarks": [], "pose": []}
    start = time.perf_counter()
    for _ in range(frames):
        t0 = time.perf_counter()
        rgb = cv2.cvtColor(cv2.imdecode(jpeg, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
        stages["decode"].append(time.perf_counter() - t0)
        result = estimator.process(rgb)
        for name in ("detect", "landmarks", "pose"):
            stages[name].append(result.timings.get(name, 0.0))
    elapsed = time.perf_counter() - start
    return {"fps": frames / elapsed,
            "ms": {k: 1e3 * statistics.mean(v) for k, v in stages.items()}}


def _bench_executors(runs):
    """Each network alone, one thread, on each executor with the same file and input, in the
    same run: the median ms of ``runs`` calls, returned as {network: {executor: ms}}."""
    from caa_mi.head_pose import DETECTOR_FILE, LANDMARK_FILE, model_path
    rng = np.random.default_rng(1)
    medians = {}
    for label, name, size in (("detector", DETECTOR_FILE, 128),
                              ("face mesh", LANDMARK_FILE, 192)):
        path = model_path(name)
        x = rng.uniform(-1.0, 1.0, (1, size, size, 3)).astype(np.float32)
        times = {}
        for executor in ("torch", "opencv"):
            model = load_model(path, executor)
            model(x)  # warm-up: first-call allocations and kernel choice
            samples = []
            for _ in range(runs):
                start = time.perf_counter()
                model(x)
                samples.append(time.perf_counter() - start)
            times[executor] = 1e3 * statistics.median(samples)
        print("%-10s one thread, median of %d: torch %.2f ms, opencv %.2f ms (torch / opencv "
              "%.2f)" % (label + ":", runs, times["torch"], times["opencv"],
                         times["torch"] / times["opencv"]))
        medians[label] = times
    return medians
