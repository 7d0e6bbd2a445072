"""``rosrun caa_mi_sim bench_sim``: the bridge's real-time factor and where its time goes.

Runs the bridge's per-step work in-process, without a master: physics, laser rays,
rendering, and building and serialising every message the bridge publishes (clock each
step, odom, ground truth and tf at 50 Hz, scan at 20 Hz, image and camera info at 10 Hz).
"""
import argparse
import io
import json
import os
import time

from caa_mi.bench_figures import add_json_option, write_figures
from caa_mi_sim.bench_launch import launched, run_client
from caa_mi_sim.bridge import BridgeParameters
from caa_mi_sim.physics import Simulation
from caa_mi_sim.world import default_world_path, load_world


def _serialise(messages, sink):
    for msg in messages:
        sink.seek(0)
        msg.serialize(sink)


def run(world, sim_seconds, camera):
    """Simulate ``sim_seconds``; return (wall seconds, per-stage seconds)."""
    import rospy
    from rosgraph_msgs.msg import Clock
    from tf2_msgs.msg import TFMessage

    from caa_mi.ros.images import rgb_image_message
    from caa_mi_sim.ros.convert import camera_info_message, odometry_messages, scan_message
    sim = Simulation(world)
    sim.drive.command(0.5, 0.3, 0.0)
    frames = BridgeParameters()  # the bridge's default frame names
    sink = io.BytesIO()
    build = serialise = 0.0
    steps = int(round(sim_seconds / sim.timestep))
    odom_every = int(round(1 / (50 * sim.timestep)))
    scan_every = int(round(1 / (sim.laser.rate * sim.timestep)))
    camera_every = int(round(1 / (sim.camera.rate * sim.timestep)))
    start = time.perf_counter()
    for k in range(steps):
        if k % 20 == 0:
            sim.drive.command(0.5, 0.3, sim.time)
        sim.step()
        ranges = sim.scan() if k % scan_every == 0 else None       # timed by sim.timings
        image = sim.render() if camera and k % camera_every == 0 else None
        t0 = time.perf_counter()
        stamp = rospy.Time.from_sec(sim.time)
        messages = [Clock(clock=stamp)]
        if k % odom_every == 0:
            odom, truth, transforms = odometry_messages(sim, stamp, frames.map_frame,
                                                        frames.odom_frame, frames.base_frame)
            messages += [odom, truth, TFMessage(transforms)]
        if ranges is not None:
            messages.append(scan_message(ranges, sim.laser, stamp, frames.laser_frame))
        if image is not None:
            messages += [rgb_image_message(image, stamp, frames.camera_optical_frame),
                         camera_info_message(sim.camera, stamp, frames.camera_optical_frame)]
        t1 = time.perf_counter()
        _serialise(messages, sink)
        build += t1 - t0
        serialise += time.perf_counter() - t1
    wall = time.perf_counter() - start
    stages = {"physics": sim.timings["physics"], "rays": sim.timings["rays"],
              "render": sim.timings["render"], "messages": build, "serialisation": serialise}
    sim.close()
    return wall, stages


def measure_clock(seconds, camera, out):
    """In a process of its own on the bridge's master: subscribe as a robot's consumers do
    (scan, odom, and the image with the camera on) and time the clock's advance."""
    import rospy
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Image, LaserScan
    rospy.init_node("bench_sim", anonymous=True, disable_signals=True)
    latest = {}
    rospy.Subscriber("/clock", Clock, lambda m: latest.update(clock=m.clock.to_sec()))
    rospy.Subscriber("scan", LaserScan, lambda m: None, queue_size=1)
    rospy.Subscriber("odom", Odometry, lambda m: None, queue_size=1)
    if camera:
        rospy.Subscriber("camera/image_raw", Image, lambda m: None, queue_size=1,
                         buff_size=2 ** 24)
    rospy.wait_for_message("/clock", Clock, 120.0)
    time.sleep(3.0)  # every subscription connected, the bridge in its stride
    began, sim_began = time.monotonic(), latest["clock"]
    time.sleep(seconds)
    wall, sim = time.monotonic() - began, latest["clock"] - sim_began
    with open(out, "w", encoding="utf-8") as stream:
        json.dump({"wall": wall, "sim": sim}, stream)


def through_ros(seconds, camera, work):
    """sim.launch flat out (real_time_factor 0): (sim s, wall s) as a subscriber sees them."""
    with launched("sim.launch", ["real_time_factor:=0", "camera:=%s" % str(camera).lower()],
                  work) as env:
        result = run_client(env, "caa_mi_sim.bench:measure_clock", (seconds, camera),
                            os.path.join(work, "clock_%s.json" % camera), seconds + 200)
    return result["sim"], result["wall"]


def main(argv=None):
    """Entry point: print the real-time factor with the camera on and off."""
    parser = argparse.ArgumentParser(prog="bench_sim", description=__doc__.splitlines()[0])
    parser.add_argument("--world", default=default_world_path(), help="world YAML")
    parser.add_argument("--seconds", type=float, default=None,
                        help="simulated seconds per run (default 60); with --ros, wall "
                             "seconds of measurement (default 10)")
    parser.add_argument("--ros", action="store_true",
                        help="the bridge through ROS: sim.launch flat out on a master of its "
                             "own, the clock's advance as a subscriber to scan, odom and the "
                             "image sees it")
    parser.add_argument("--work", default="/tmp/caa_mi_bench_sim",
                        help="with --ros: ROS home and logs of the benchmark's masters")
    add_json_option(parser)
    args = parser.parse_args(argv)
    if args.seconds is None:
        args.seconds = 10.0 if args.ros else 60.0
    if not args.seconds > 0:
        parser.error("--seconds must be > 0")
    figures = {"ros": args.ros, "seconds": args.seconds}
    if args.ros:
        for camera in (True, False):
            sim, wall = through_ros(args.seconds, camera, args.work)
            print("through ROS, camera %-3s: %.1f sim s in %.1f wall s = real-time factor %.1f"
                  % ("on" if camera else "off", sim, wall, sim / wall))
            figures["camera_on" if camera else "camera_off"] = {"real_time_factor": sim / wall}
        write_figures(args.json, figures)
        return 0
    world = load_world(args.world)
    for camera in (True, False):
        wall, stages = run(world, args.seconds, camera)
        print("camera %-3s: %.0f sim s in %.2f wall s = real-time factor %.1f"
              % ("on" if camera else "off", args.seconds, wall, args.seconds / wall))
        stages["other"] = wall - sum(stages.values())
        print("  " + ", ".join("%s %.0f%%" % (name, 100 * value / wall)
                               for name, value in stages.items()))
        figures["camera_on" if camera else "camera_off"] = {
            "real_time_factor": args.seconds / wall,
            "percent": {name: 100 * value / wall for name, value in stages.items()}}
    write_figures(args.json, figures)
    return 0
