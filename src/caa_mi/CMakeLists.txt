cmake_minimum_required(VERSION 3.0.2)
project(caa_mi)

# catkin_lint's literal_project_name notice matches the package name anywhere in an argument,
# here in the name of the package caa_mi_msgs, which ${PROJECT_NAME} must not spell.
#catkin_lint: ignore_once literal_project_name
find_package(catkin REQUIRED COMPONENTS caa_mi_msgs dynamic_reconfigure)

catkin_python_setup()

# What a lab tunes during a session (rqt_reconfigure): caa_mi.cfg.*Config.
generate_dynamic_reconfigure_options(cfg/Availability.cfg cfg/Controller.cfg cfg/Mixer.cfg)

#catkin_lint: ignore_once literal_project_name
catkin_package(CATKIN_DEPENDS caa_mi_msgs dynamic_reconfigure)

# Every program by name (catkin_lint reports an executable left out of this list).
catkin_install_python(PROGRAMS
  nodes/availability
  nodes/head_pose
  nodes/joystick
  nodes/mi_controller
  nodes/mixer
  nodes/operator_camera
  nodes/operator_display
  nodes/teleop
  scripts/bench_head_pose
  scripts/bench_replay
  scripts/calibrate_attention
  scripts/head_pose_image
  scripts/mi_replay
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# launch/: the controller side's own launch files (the workspace's launch/ links to them).
install(DIRECTORY config launch rviz
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# Nodes started by rosrun or roslaunch find the clone's pip packages (numpy, OpenCV, torch,
# pyfuzzylite) whichever Python their shebang names. The clone's root is two folders above
# this package: in a lab's workspace it is neither CMAKE_SOURCE_DIR (catkin_make: the
# workspace's src/) nor this folder (catkin build), and scripts/setup.sh makes .venv there.
get_filename_component(CAA_MI_REPOSITORY_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." REALPATH)
set(CAA_MI_PYTHON_VERSION "${PYTHON_VERSION_MAJOR}.${PYTHON_VERSION_MINOR}")
catkin_add_env_hooks(50.${PROJECT_NAME}_venv SHELLS sh
  DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/env-hooks)

# catkin_make run_tests: roslaunch-check over this package's own launch files, against the
# dependencies its package.xml declares.
if(CATKIN_ENABLE_TESTING)
  find_package(roslaunch REQUIRED)
  roslaunch_add_file_check(launch)
endif()
