# Top-level CMakeLists.txt of the CAA-MI catkin workspace (catkin's toplevel.cmake, reduced
# to what a workspace built against an installed catkin needs). Build everything with
#   cmake -S . -B build -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCATKIN_DEVEL_PREFIX=$PWD/devel
#   cmake --build build
# or simply run scripts/setup.sh, which does that and installs what is missing.
cmake_minimum_required(VERSION 3.0.2)
project(caa_mi_workspace)

set(CATKIN_TOPLEVEL TRUE)
set(CATKIN_TOPLEVEL_FIND_PACKAGE TRUE)
find_package(catkin REQUIRED NO_POLICY_SCOPE)
unset(CATKIN_TOPLEVEL_FIND_PACKAGE)
catkin_workspace()
