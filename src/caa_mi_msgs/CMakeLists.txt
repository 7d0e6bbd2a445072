cmake_minimum_required(VERSION 3.0.2)
project(caa_mi_msgs)

find_package(catkin REQUIRED COMPONENTS geometry_msgs message_generation std_msgs)

add_message_files(
  FILES
  Availability.msg
  ControllerDiagnostics.msg
  HeadPose.msg
  LoaRequest.msg
  LoaState.msg
  SecondaryTaskAnswer.msg
  SecondaryTaskEvent.msg
  SecondaryTaskQuestion.msg
  TrialEvent.msg
  TrialInfo.msg
  TrialStatus.msg
)

add_service_files(
  FILES
  SetRobotPose.srv
)

generate_messages(DEPENDENCIES geometry_msgs std_msgs)

catkin_package(CATKIN_DEPENDS geometry_msgs message_runtime std_msgs)
