"""Nodes for test_direct_publisher: "pub" publishes a 1 MB message 20 times a second with
caa_mi.ros.topics.direct_publisher; "sub" prints the wall time of every message received."""
import sys
import time

import rospy
from std_msgs.msg import UInt8MultiArray

from caa_mi.ros.topics import direct_publisher


def main():
    rospy.init_node("direct_" + sys.argv[1], anonymous=True)
    if sys.argv[1] == "sub":
        rospy.Subscriber("blob", UInt8MultiArray,
                         lambda _msg: print("%.3f 1" % time.time(), flush=True))
        rospy.spin()
        return
    publisher = direct_publisher("blob", UInt8MultiArray)
    message = UInt8MultiArray(data=bytes(1_000_000))
    while not rospy.is_shutdown():
        publisher.publish(message)
        time.sleep(0.05)


if __name__ == "__main__":
    main()
