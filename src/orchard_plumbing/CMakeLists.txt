cmake_minimum_required(VERSION 3.10)
project(orchard_plumbing)
find_package(catkin REQUIRED COMPONENTS orchard_msgs roscpp rospy sensor_msgs geometry_msgs image_geometry tf2
  tf_conversions)
find_package(octomap REQUIRED)
catkin_python_setup()
# Header-only C++: packages that find orchard_plumbing get its include folder.
catkin_package(INCLUDE_DIRS include
  CATKIN_DEPENDS orchard_msgs roscpp rospy sensor_msgs geometry_msgs image_geometry tf2 tf_conversions
  DEPENDS OCTOMAP)
include_directories(include ${catkin_INCLUDE_DIRS})
include_directories(SYSTEM ${OCTOMAP_INCLUDE_DIRS})

if(CATKIN_ENABLE_TESTING)
  orchard_add_pytest(test/unit)
  # The C++ headers, master-free: cloud check, parameter reader, depth to points, rotations, octree I/O.
  catkin_add_gtest(test_plumbing_headers test/gtest/main.cpp test/gtest/test_cloud_check.cpp
    test/gtest/test_params.cpp test/gtest/test_depth_to_points.cpp test/gtest/test_rotation.cpp
    test/gtest/test_octree_io.cpp test/gtest/test_atomic_file.cpp)
  target_link_libraries(test_plumbing_headers ${catkin_LIBRARIES} ${OCTOMAP_LIBRARIES})
endif()

install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
