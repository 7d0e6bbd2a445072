#!/usr/bin/env python3
"""rostest: a face at the screen is AVAILABLE, turned 40 degrees away UNAVAILABLE, and when
the video ends the availability becomes UNKNOWN."""
import os
import unittest

import cv2
import numpy as np
import rospy
from caa_mi_msgs.msg import Availability, HeadPose

from ros_helpers import Recorder, run_suite

FACES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared",
                     "testdata", "faces")


def frame_with(name):
    face = cv2.imread(os.path.join(FACES, name))
    frame = np.full((480, 640, 3), 90, np.uint8)
    frame[120:360, 200:440] = cv2.resize(face, (240, 240))
    return frame


class OperatorTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not os.path.isdir(FACES):
            raise unittest.SkipTest("../shared/testdata/faces is absent: no face to film")
        rospy.init_node("test_operator")
        cls.availability = Recorder("availability", Availability)
        cls.poses = Recorder("head_pose", HeadPose)
        assert cls.availability.wait_for(lambda m: True, 60.0) is not None
        path = rospy.get_param("~video")
        tmp = path + ".part.avi"
        writer = cv2.VideoWriter(tmp, cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (640, 480))
        # 6 s looking at the screen (yaw about 14), then 6 s turned away (about 43).
        for name, seconds in (("1.jpg", 6), ("2.jpg", 6)):
            frame = frame_with(name)
            for _ in range(10 * seconds):
                writer.write(frame)
        writer.release()
        os.rename(tmp, path)  # the camera node sees the whole file at once

    def test_availability_follows_the_face(self):
        available = self.availability.wait_for(lambda m: m.state == Availability.AVAILABLE,
                                               60.0)
        self.assertIsNotNone(available, "never AVAILABLE while the face looked at the screen")
        self.assertAlmostEqual(available.cognitive_availability, 14.0, delta=6.0)
        away = self.availability.wait_for(
            lambda m: m.state == Availability.UNAVAILABLE and m.cognitive_availability > 30,
            60.0)
        self.assertIsNotNone(away, "never UNAVAILABLE after the face turned away")
        self.assertGreater(away.yaw, 30.0)  # turned toward the image's left edge
        unknown = self.availability.wait_for(lambda m: m.state == Availability.UNKNOWN
                                             and m.header.stamp > away.header.stamp, 30.0)
        self.assertIsNotNone(unknown, "still reporting availability after the video ended")
        found = [m for _, m in self.poses.messages if m.face_found]
        self.assertGreater(len(found), 20)


if __name__ == "__main__":
    run_suite("test_operator", OperatorTest)
