cmake_minimum_required(VERSION 3.10)
project(orchard_plumbing)
find_package(catkin REQUIRED COMPONENTS orchard_msgs roscpp rospy sensor_msgs geometry_msgs image_geometry tf2
  tf_conversions)
catkin_python_setup()
# Header-only C++: packages that find orchard_plumbing get its include folder.
catkin_package(INCLUDE_DIRS include
  CATKIN_DEPENDS orchard_msgs roscpp rospy sensor_msgs geometry_msgs image_geometry tf2 tf_conversions)
include_directories(include ${catkin_INCLUDE_DIRS})

if(CATKIN_ENABLE_TESTING)
  orchard_add_pytest(test/unit)
endif()

install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
