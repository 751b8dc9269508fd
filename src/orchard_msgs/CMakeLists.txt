cmake_minimum_required(VERSION 3.10)
project(orchard_msgs)

set(MSG_DEPS std_msgs geometry_msgs nav_msgs actionlib_msgs)
find_package(catkin REQUIRED COMPONENTS message_generation ${MSG_DEPS})

add_message_files(FILES
  Tree.msg TreeArray.msg TreeDetection.msg TreeDetectionArray.msg Octomap.msg
  TreeBox.msg FrameTruth.msg CollisionEvent.msg RecordingGate.msg)
add_service_files(FILES
  GetScoutingWaypoints.srv LocaliseTrees.srv PlanPath.srv SaveMap.srv ResetMap.srv)
add_action_files(FILES FlyTo.action)
generate_messages(DEPENDENCIES ${MSG_DEPS})

catkin_package(CATKIN_DEPENDS message_runtime ${MSG_DEPS} CFG_EXTRAS orchard_testing.cmake)
