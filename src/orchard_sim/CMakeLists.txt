cmake_minimum_required(VERSION 3.10)
project(orchard_sim)

find_package(catkin REQUIRED COMPONENTS orchard_msgs rospy)
catkin_python_setup()
catkin_package(CATKIN_DEPENDS orchard_msgs rospy)

file(GLOB SIM_NODES LIST_DIRECTORIES false ${PROJECT_SOURCE_DIR}/nodes/[a-z]*)
catkin_install_python(PROGRAMS ${SIM_NODES} DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
