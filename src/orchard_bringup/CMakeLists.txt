cmake_minimum_required(VERSION 3.10)
project(orchard_bringup)

find_package(catkin REQUIRED COMPONENTS orchard_msgs rospy)
catkin_python_setup()
catkin_package(CATKIN_DEPENDS orchard_msgs orchard_sim rospy)

catkin_install_python(PROGRAMS nodes/make_report nodes/mission nodes/playback nodes/tree_fusion
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
