cmake_minimum_required(VERSION 3.0.2)
project(caa_mi_sim)

find_package(catkin REQUIRED COMPONENTS caa_mi_msgs dynamic_reconfigure)

catkin_python_setup()

# What a lab tunes during a session (rqt_reconfigure): caa_mi_sim.cfg.LaserNoiseConfig.
generate_dynamic_reconfigure_options(cfg/LaserNoise.cfg)

catkin_package(CATKIN_DEPENDS caa_mi_msgs dynamic_reconfigure)

# Every program by name (catkin_lint reports an executable left out of this list).
catkin_install_python(PROGRAMS
  nodes/laser_noise
  nodes/map_server
  nodes/move_base
  nodes/sim_bridge
  nodes/sim_clock
  nodes/simulated_operator
  scripts/bench_equivalence
  scripts/bench_make_plan
  scripts/bench_nav
  scripts/bench_real_time_factor
  scripts/bench_sim
  scripts/bench_trial
  scripts/calibrate_population
  scripts/plan_study
  scripts/run_experiment
  scripts/run_trial
  scripts/world_maps
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# launch/: the simulation's and the trials' launch files (the workspace's launch/ links to
# them); they include caa_mi's by package.
install(DIRECTORY config launch worlds
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# catkin_make run_tests: roslaunch-check over this package's own launch files, against the
# dependencies its package.xml declares.
if(CATKIN_ENABLE_TESTING)
  find_package(roslaunch REQUIRED)
  roslaunch_add_file_check(launch)
endif()
