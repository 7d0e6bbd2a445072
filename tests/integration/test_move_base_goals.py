"""A goal that reaches move_base while it starts up is answered, never lost.

rospy connects a node to its own topics a while after start-up. move_base used to hand a
simple goal (and the expert a followed goal) to its own action server by publishing it on
its own ~goal topic, so a goal that came before that connection (a latched one, or one sent
in the first second of a trial) was dropped without a status or a result, and the trial
waited for the robot until it timed out."""
import os

from processes import Process, own_master

SIM = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "src", "caa_mi_sim")
WORLD = os.path.join(SIM, "worlds", "arena.yaml")
GOAL = "{header: {frame_id: map}, pose: {position: {x: -8, y: -5}, orientation: {w: 1}}}"


def _status_printer(namespace, env):
    """A process printing a navigation's status list: a goal stays in it for seconds after
    it ends, so a printer that connects late still sees it."""
    return Process(["rostopic", "echo", namespace + "/status/status_list"], env)


def test_goals_latched_before_the_navigations_start_are_answered(tmp_path):
    with own_master(str(tmp_path)) as (env, started):
        started.append(Process(["rosrun", "caa_mi_sim", "map_server", "_world:=" + WORLD], env))
        started.append(Process(["rosrun", "tf2_ros", "static_transform_publisher",
                                "-8", "-9", "0", "1.5708", "0", "0", "map", "base_link"], env))
        # Latched goals, there before either navigation subscribes: each gets one on connecting.
        started.append(Process(["rostopic", "pub", "-l", "/move_base_simple/goal",
                                "geometry_msgs/PoseStamped", GOAL], env))
        started.append(Process(["rostopic", "pub", "-l", "/leader/goal",
                                "move_base_msgs/MoveBaseActionGoal",
                                "{goal: {target_pose: %s}}" % GOAL], env))
        navigation = Process(["rosrun", "caa_mi_sim", "move_base", "__name:=move_base"], env)
        follower = Process(["rosrun", "caa_mi_sim", "move_base", "__name:=expert",
                            "_follow:=leader", "_subscribe_simple_goal:=false",
                            "_obstacle_layer:=false", "_window_from_command:=true"], env)
        robot, expert = _status_printer("/move_base", env), _status_printer("/expert", env)
        started += [navigation, follower, robot, expert]
        for printer, node, what in ((robot, navigation, "move_base's simple goal"),
                                    (expert, follower, "the expert's followed goal")):
            # Any status will do (so early, the goal may abort for want of a transform):
            # what must not happen is a goal the server never heard of.
            printer.wait_for(lambda p=printer: any("status:" in line for line in p.lines),
                             60, "%s never reached its server; the node's output:\n%s"
                             % (what, node.text()[-2000:]))
