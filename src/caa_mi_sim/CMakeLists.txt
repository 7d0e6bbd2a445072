cmake_minimum_required(VERSION 3.0.2)
project(caa_mi_sim)

find_package(catkin REQUIRED COMPONENTS caa_mi_msgs dynamic_reconfigure)

catkin_python_setup()

# What a lab tunes during a session (rqt_reconfigure): caa_mi_sim.cfg.LaserNoiseConfig.
generate_dynamic_reconfigure_options(cfg/LaserNoise.cfg)

catkin_package(CATKIN_DEPENDS caa_mi_msgs dynamic_reconfigure)

file(GLOB _caa_mi_sim_programs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/nodes/* ${CMAKE_CURRENT_SOURCE_DIR}/scripts/*)
catkin_install_python(PROGRAMS ${_caa_mi_sim_programs}
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY config worlds
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# launch here is a link to the workspace's launch/, the one source (see caa_mi).
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/../../launch/
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/launch)
