cmake_minimum_required(VERSION 3.0.2)
project(caa_mi_experiment)

find_package(catkin REQUIRED COMPONENTS caa_mi_msgs)

catkin_python_setup()

catkin_package(CATKIN_DEPENDS caa_mi_msgs)

# Every program by name (catkin_lint reports an executable left out of this list).
catkin_install_python(PROGRAMS
  nodes/secondary_task
  nodes/secondary_task_presenter
  nodes/trial_director
  nodes/trial_recorder
  scripts/analyze
  scripts/experimenter_console
  scripts/make_stimuli
  scripts/trial_metrics
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# launch/: the protocol's own launch files, which need nothing of the simulation (the
# workspace's launch/ links to them).
install(DIRECTORY config launch
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# catkin_make run_tests: roslaunch-check over this package's own launch files, against the
# dependencies its package.xml declares.
if(CATKIN_ENABLE_TESTING)
  find_package(roslaunch REQUIRED)
  roslaunch_add_file_check(launch)
endif()
