"""A goal that reaches move_base while it starts up is answered, never lost.

rospy connects a node to its own topics a while after start-up. move_base used to hand a
simple goal (and the expert a followed goal) to its own action server by publishing it on
its own ~goal topic, so a goal that came before that connection (a latched one, or one sent
in the first second of a trial) was dropped without a status or a result, and the trial
waited for the robot until it timed out."""
import os
import subprocess

from processes import Process, own_master, wait_until

SIM = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "src", "caa_mi_sim")
WORLD = os.path.join(SIM, "worlds", "arena.yaml")
GOAL = "{header: {frame_id: map}, pose: {position: {x: -8, y: -5}, orientation: {w: 1}}}"


def _answered(node):
    """Whether the navigation ``node`` has logged taking up or aborting a goal (a goal its
    server never heard of leaves neither line)."""
    return any("new goal" in line or "aborted:" in line for line in node.lines)


def test_goals_latched_before_the_navigations_start_are_answered(tmp_path):
    from caa_mi.ros.master_watch import master_pid  # rospy: not in the Python 3.8 lane
    with own_master(str(tmp_path)) as (env, started):
        # rostopic pub gives up on a master that is not up yet.
        wait_until(lambda: master_pid(env["ROS_MASTER_URI"], "/test") is not None, 60,
                   "no ROS master")
        started.append(Process(["rosrun", "caa_mi_sim", "map_server", "_world:=" + WORLD], env))
        started.append(Process(["rosrun", "tf2_ros", "static_transform_publisher",
                                "-8", "-9", "0", "1.5708", "0", "0", "map", "base_link"], env))
        # Latched goals, there before either navigation subscribes: each gets one on connecting.
        started.append(Process(["rostopic", "pub", "-l", "/move_base_simple/goal",
                                "geometry_msgs/PoseStamped", GOAL], env))
        started.append(Process(["rostopic", "pub", "-l", "/leader/goal",
                                "move_base_msgs/MoveBaseActionGoal",
                                "{goal: {target_pose: %s}}" % GOAL], env))
        # Each latch holds its goal before the navigations start (rostopic pub itself may
        # lose a subscriber that connects while it starts up).
        for topic in ("/move_base_simple/goal", "/leader/goal"):
            echo = subprocess.run(["rostopic", "echo", "-n", "1", topic], env=env,
                                  capture_output=True, text=True, timeout=120)
            assert echo.returncode == 0 and "frame_id" in echo.stdout, echo.stderr
        navigation = Process(["rosrun", "caa_mi_sim", "move_base", "__name:=move_base"], env)
        follower = Process(["rosrun", "caa_mi_sim", "move_base", "__name:=expert",
                            "_follow:=leader", "_subscribe_simple_goal:=false",
                            "_obstacle_layer:=false", "_window_from_command:=true"], env)
        started += [navigation, follower]
        for node, what in ((navigation, "move_base's simple goal"),
                           (follower, "the expert's followed goal")):
            # Either will do (so early, the goal may abort for want of a transform, which
            # the node now logs): what must not happen is a goal the server never heard of.
            node.wait_for(lambda n=node: _answered(n), 60,
                          "%s never reached its server" % what)
