cmake_minimum_required(VERSION 3.10)
project(orchard_pcp)
# Placeholder until the package is built out (see README.md): a valid, empty catkin package.
find_package(catkin REQUIRED COMPONENTS orchard_msgs)
catkin_package(CATKIN_DEPENDS orchard_msgs)
