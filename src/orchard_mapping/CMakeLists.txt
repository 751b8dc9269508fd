cmake_minimum_required(VERSION 3.10)
project(orchard_mapping)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 14)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_compile_options(-Wall -Wextra)

# One dependency list for find_package and catkin_package (octomap_server's CMakeLists.txt).
set(PACKAGE_DEPENDENCIES
  geometry_msgs nav_msgs nodelet orchard_msgs orchard_plumbing pluginlib roscpp sensor_msgs std_msgs tf2 tf2_ros
  visualization_msgs)
find_package(catkin REQUIRED COMPONENTS ${PACKAGE_DEPENDENCIES})
find_package(octomap REQUIRED)

catkin_python_setup()

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES orchard_mapping_core orchard_mapping_ros
  CATKIN_DEPENDS ${PACKAGE_DEPENDENCIES}
  DEPENDS OCTOMAP)

include_directories(include ${catkin_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS})

# ROS-free core: scouting waypoints, scan insertion, map queries, the mapping node's cloud
# counters, tree and row localisation (its
# stages in src/localisation/, behind the private header src/localisation/stages.h).
add_library(orchard_mapping_core
  src/scouting.cpp src/scan_insertion.cpp src/map_queries.cpp src/cloud_tally.cpp src/tree_localisation.cpp
  src/localisation/columns.cpp src/localisation/clustering.cpp src/localisation/crown_split.cpp
  src/localisation/tree_centres.cpp src/localisation/rows.cpp src/localisation/waypoints.cpp)
target_include_directories(orchard_mapping_core PRIVATE src)
target_link_libraries(orchard_mapping_core ${OCTOMAP_LIBRARIES})

# ROS layer: cloud conversion and the OctomapServer class shared by node and nodelet.
add_library(orchard_mapping_ros src/ros/cloud_conversion.cpp src/ros/octomap_server.cpp)
target_link_libraries(orchard_mapping_ros orchard_mapping_core ${catkin_LIBRARIES})
add_dependencies(orchard_mapping_ros ${catkin_EXPORTED_TARGETS})

add_library(orchard_mapping_nodelets src/ros/octomap_server_nodelet.cpp)
target_link_libraries(orchard_mapping_nodelets orchard_mapping_ros ${catkin_LIBRARIES})

add_executable(octomap_server_node src/ros/octomap_server_node.cpp)
target_link_libraries(octomap_server_node orchard_mapping_ros ${catkin_LIBRARIES})

add_executable(scouting_node src/ros/scouting_node.cpp)
target_link_libraries(scouting_node orchard_mapping_core ${catkin_LIBRARIES})
add_dependencies(scouting_node ${catkin_EXPORTED_TARGETS})

add_executable(tree_localisation_node src/ros/tree_localisation_node.cpp)
target_link_libraries(tree_localisation_node orchard_mapping_ros ${catkin_LIBRARIES})
add_dependencies(tree_localisation_node ${catkin_EXPORTED_TARGETS})

# Command-line tool (no ROS).
add_executable(scouting_waypoints src/tools/scouting_waypoints.cpp)
target_link_libraries(scouting_waypoints orchard_mapping_core)
add_executable(localise_map src/tools/localise_map.cpp)
target_link_libraries(localise_map orchard_mapping_core)

# Benchmark run by `make bench` (devel/lib/orchard_mapping/bench_*).
add_executable(bench_insertion bench/bench_insertion.cpp)
target_link_libraries(bench_insertion orchard_mapping_ros)

install(TARGETS orchard_mapping_core orchard_mapping_ros orchard_mapping_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(TARGETS octomap_server_node scouting_node tree_localisation_node scouting_waypoints localise_map
  bench_insertion
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
catkin_install_python(PROGRAMS test/check_map_products
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(roslaunch REQUIRED)
  roslaunch_add_file_check(launch)
  catkin_add_gtest(test_scouting test/gtest/test_scouting.cpp)
  target_link_libraries(test_scouting orchard_mapping_core)
  catkin_add_gtest(test_scan_insertion test/gtest/test_scan_insertion.cpp)
  target_link_libraries(test_scan_insertion orchard_mapping_core)
  catkin_add_gtest(test_tree_localisation test/gtest/test_tree_localisation.cpp)
  target_link_libraries(test_tree_localisation orchard_mapping_core)
  catkin_add_gtest(test_localisation_stages test/gtest/test_localisation_stages.cpp)
  target_include_directories(test_localisation_stages PRIVATE src)
  target_link_libraries(test_localisation_stages orchard_mapping_core)
  catkin_add_gtest(test_cloud_conversion test/gtest/test_cloud_conversion.cpp)
  target_link_libraries(test_cloud_conversion orchard_mapping_ros)
  catkin_add_gtest(test_cloud_tally test/gtest/test_cloud_tally.cpp)
  target_link_libraries(test_cloud_tally orchard_mapping_core)
  # pytest unit tests and rostests registered: `catkin_make run_tests` runs what `make test` runs.
  orchard_add_pytest(test/unit)
  find_package(rostest REQUIRED)
  add_rostest(test/map_products.test)
endif()
