cmake_minimum_required(VERSION 3.0.2)
project(caa_mi_msgs)

find_package(catkin REQUIRED COMPONENTS message_generation std_msgs)

add_message_files(
  FILES
  Availability.msg
  ControllerDiagnostics.msg
  HeadPose.msg
  LoaRequest.msg
  LoaState.msg
)

generate_messages(DEPENDENCIES std_msgs)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs)
