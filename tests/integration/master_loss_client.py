"""A node for test_master_loss: publishes cmd_vel_teleop (linear.x = argv[1]) at 20 Hz and
prints every cmd_vel it receives as "<wall time> <linear.x>", one line each."""
import sys
import time

import rospy
from geometry_msgs.msg import Twist

from caa_mi.ros.master_watch import init_node


def main():
    speed = float(sys.argv[1])
    init_node("master_loss_client", anonymous=True)
    rospy.Subscriber("cmd_vel", Twist,
                     lambda msg: print("%.3f %.3f" % (time.time(), msg.linear.x), flush=True))
    publisher = rospy.Publisher("cmd_vel_teleop", Twist, queue_size=10)
    command = Twist()
    command.linear.x = speed
    print("ready", flush=True)
    while not rospy.is_shutdown():
        publisher.publish(command)
        time.sleep(0.05)


if __name__ == "__main__":
    main()
