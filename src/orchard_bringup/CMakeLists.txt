cmake_minimum_required(VERSION 3.10)
project(orchard_bringup)

find_package(catkin REQUIRED COMPONENTS orchard_msgs rospy)
catkin_python_setup()
catkin_package(CATKIN_DEPENDS orchard_msgs orchard_sim rospy)

file(GLOB BRINGUP_NODES LIST_DIRECTORIES false ${PROJECT_SOURCE_DIR}/nodes/[a-z]*)
catkin_install_python(PROGRAMS ${BRINGUP_NODES} DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
