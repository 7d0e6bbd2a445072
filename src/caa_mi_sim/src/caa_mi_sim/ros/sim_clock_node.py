"""sim_clock: simulation time without a simulation, for sessions with no robot.

The secondary-task-only baseline session has no physics, but its nodes keep sim time like
a trial's, so it can run faster than real time. Publishes /clock (rosgraph_msgs/Clock) at
~rate Hz of sim time, paced at ~real_time_factor sim s per wall s (0: as fast as possible).
"""
import time

import rospy
from rosgraph_msgs.msg import Clock

from caa_mi.ros.master_watch import init_node
from caa_mi.ros.params import exit_on_help, read_parameters
from caa_mi_sim.sim_clock import SimClockParameters


def main():
    """Publish /clock until shutdown."""
    exit_on_help(__doc__)
    init_node("sim_clock")
    p = read_parameters(SimClockParameters)
    pub = rospy.Publisher("/clock", Clock, queue_size=10)
    step, sim, wall0 = 1.0 / p.rate, 0.0, time.monotonic()
    rospy.loginfo("%s: %.0f Hz, real-time factor %s", rospy.get_name(), p.rate,
                  p.real_time_factor or "unlimited")
    while not rospy.is_shutdown():
        sim += step
        pub.publish(Clock(clock=rospy.Time.from_sec(sim)))
        ahead = sim / p.real_time_factor - (time.monotonic() - wall0) if p.real_time_factor \
            else 0.0
        time.sleep(max(ahead, 0.0005))  # yield even when unpaced: the subscribers need the CPU
