cmake_minimum_required(VERSION 3.0.2)
project(caa_mi)

find_package(catkin REQUIRED COMPONENTS caa_mi_msgs dynamic_reconfigure)

catkin_python_setup()

# What a lab tunes during a session (rqt_reconfigure): caa_mi.cfg.*Config.
generate_dynamic_reconfigure_options(cfg/Availability.cfg cfg/Controller.cfg cfg/Mixer.cfg)

catkin_package(CATKIN_DEPENDS caa_mi_msgs dynamic_reconfigure)

file(GLOB _caa_mi_programs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/nodes/* ${CMAKE_CURRENT_SOURCE_DIR}/scripts/*)
catkin_install_python(PROGRAMS ${_caa_mi_programs}
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY config
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# The workspace's launch/ and rviz/ are the one source; launch and rviz here are links to
# them, so `roslaunch caa_mi FILE.launch` finds them in the devel space too.
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/../../launch/
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/launch)
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/../../rviz/
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/rviz)

# Nodes started by rosrun or roslaunch find the clone's pip packages (numpy, OpenCV, torch,
# pyfuzzylite) whichever Python their shebang names. The clone's root is two folders above
# this package: in a lab's workspace it is neither CMAKE_SOURCE_DIR (catkin_make: the
# workspace's src/) nor this folder (catkin build), and scripts/setup.sh makes .venv there.
get_filename_component(CAA_MI_REPOSITORY_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." REALPATH)
set(CAA_MI_PYTHON_VERSION "${PYTHON_VERSION_MAJOR}.${PYTHON_VERSION_MINOR}")
catkin_add_env_hooks(50.caa_mi_venv SHELLS sh DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/env-hooks)
