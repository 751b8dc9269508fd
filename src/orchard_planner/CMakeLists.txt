cmake_minimum_required(VERSION 3.10)
project(orchard_planner)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 14)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_compile_options(-Wall -Wextra)

# One dependency list for find_package and catkin_package (octomap_server's CMakeLists.txt).
set(PACKAGE_DEPENDENCIES geometry_msgs nav_msgs orchard_msgs orchard_plumbing roscpp tf2)
find_package(catkin REQUIRED COMPONENTS ${PACKAGE_DEPENDENCIES})
find_package(octomap REQUIRED)
find_package(ompl REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES orchard_planner_core orchard_planner_ros
  CATKIN_DEPENDS ${PACKAGE_DEPENDENCIES}
  DEPENDS OCTOMAP OMPL)

include_directories(include ${catkin_INCLUDE_DIRS})
include_directories(SYSTEM ${OCTOMAP_INCLUDE_DIRS} ${OMPL_INCLUDE_DIRS})

# ROS-free core: config, distance map, OMPL planner, tour ordering, map (de)serialisation,
# synthetic maps.
add_library(orchard_planner_core
  src/clearance_grid.cpp src/distance_map.cpp src/map_refresh.cpp src/planner.cpp src/planner_config.cpp src/synthetic_map.cpp
  src/tour.cpp)
target_link_libraries(orchard_planner_core ${OMPL_LIBRARIES} ${OCTOMAP_LIBRARIES})

# ROS layer: the PlannerNode class (message and parameter conversion).
add_library(orchard_planner_ros src/ros/planner_node.cpp)
target_link_libraries(orchard_planner_ros orchard_planner_core ${catkin_LIBRARIES})
add_dependencies(orchard_planner_ros ${catkin_EXPORTED_TARGETS})

add_executable(planner_node src/ros/planner_node_main.cpp)
target_link_libraries(planner_node orchard_planner_ros ${catkin_LIBRARIES})

add_executable(synthetic_map_publisher src/ros/synthetic_map_publisher.cpp)
target_link_libraries(synthetic_map_publisher orchard_planner_core ${catkin_LIBRARIES})
add_dependencies(synthetic_map_publisher ${catkin_EXPORTED_TARGETS})

# Benchmark run by `make bench` (devel/lib/orchard_planner/bench_*).
add_executable(bench_planner bench/bench_planner.cpp)
target_link_libraries(bench_planner orchard_planner_core)

install(TARGETS orchard_planner_core orchard_planner_ros
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(TARGETS bench_planner planner_node synthetic_map_publisher
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # One gtest binary for the core (no ROS master), one for the message converters.
  catkin_add_gtest(test_planner_core
    test/gtest/test_distance_map.cpp test/gtest/test_planner.cpp test/gtest/test_tour.cpp
    test/gtest/test_map_refresh.cpp test/gtest/main.cpp)
  target_link_libraries(test_planner_core orchard_planner_core)
  catkin_add_gtest(test_planner_conversions test/gtest/test_conversions.cpp)
  target_link_libraries(test_planner_conversions orchard_planner_ros)
  # rostests registered: `catkin_make run_tests` runs what `make test` runs.
  find_package(rostest REQUIRED)
  add_rostest(test/rostest/plan_path.test)
  find_package(roslaunch REQUIRED)
  roslaunch_add_file_check(launch)
endif()
