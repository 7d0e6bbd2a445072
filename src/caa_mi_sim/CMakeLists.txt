cmake_minimum_required(VERSION 3.0.2)
project(caa_mi_sim)

find_package(catkin REQUIRED)

catkin_package()
