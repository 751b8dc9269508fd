cmake_minimum_required(VERSION 3.10)
project(orchard_yolo)

# One dependency list for find_package and catkin_package (STYLE.md point 11).
set(YOLO_DEPS orchard_msgs orchard_plumbing rospy sensor_msgs std_msgs geometry_msgs tf2_ros)
find_package(catkin REQUIRED COMPONENTS ${YOLO_DEPS})
catkin_python_setup()
catkin_package(CATKIN_DEPENDS ${YOLO_DEPS})

catkin_install_python(PROGRAMS nodes/evaluate nodes/export nodes/info nodes/train nodes/yolo_detector
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY cfg config launch weights DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(roslaunch REQUIRED)
  roslaunch_add_file_check(launch)
  # pytest unit tests and rostests registered: `catkin_make run_tests` runs what `make test` runs.
  orchard_add_pytest(test/unit)
  find_package(rostest REQUIRED)
  add_rostest(test/integration/yolo_node.test)
endif()
