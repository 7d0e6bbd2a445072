cmake_minimum_required(VERSION 3.0.2)
project(caa_mi_tests)

find_package(catkin REQUIRED)

# Only a ROS package so that rostest finds the test nodes under rostest/; nothing to build.
catkin_package()
