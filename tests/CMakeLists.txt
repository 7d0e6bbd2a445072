cmake_minimum_required(VERSION 3.0.2)
project(caa_mi_tests)

find_package(catkin REQUIRED)

# A ROS package so that rostest finds the test nodes under rostest/; nothing to build.
catkin_package()

# catkin_make run_tests (or catkin run_tests caa_mi_tests): every rostest suite, each with
# its own master; tests/integration/test_rostest_suites.py runs the same suites from pytest.
# Listed by name, so a suite left out is a test failure there, not a silent skip here.
if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  foreach(suite controller mixer navigation operator reconfigure robot secondary_task sim
          teleop trial)
    add_rostest(rostest/${suite}.test)
  endforeach()
endif()
