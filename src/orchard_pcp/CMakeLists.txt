cmake_minimum_required(VERSION 3.10)
project(orchard_pcp)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

set(CATKIN_DEPS roscpp nodelet pluginlib sensor_msgs geometry_msgs visualization_msgs std_msgs
  tf2 tf2_ros orchard_msgs)
find_package(catkin REQUIRED COMPONENTS ${CATKIN_DEPS})
# PCL's io component pulls VTK, whose CMake config needs MPI found first on Debian 12.
find_package(MPI COMPONENTS C)
find_package(PCL 1.10 REQUIRED COMPONENTS common io filters search kdtree sample_consensus segmentation surface)
find_package(Eigen3 REQUIRED)
find_path(YAML_INCLUDE_DIR yaml.h)
find_library(YAML_LIBRARY yaml)

catkin_python_setup()

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES orchard_pcp orchard_pcp_ros
  CATKIN_DEPENDS ${CATKIN_DEPS}
  DEPENDS PCL EIGEN3)

include_directories(include ${catkin_INCLUDE_DIRS} ${PCL_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIR} ${YAML_INCLUDE_DIR})
add_definitions(${PCL_DEFINITIONS})

# ROS-free core: configuration, the stages (PCL and grid implementations), the pipeline.
add_library(orchard_pcp
  src/lib/config.cpp src/lib/pipeline.cpp src/lib/stages_pcl.cpp src/lib/stages_fast.cpp)
target_link_libraries(orchard_pcp ${PCL_COMMON_LIBRARIES} ${PCL_FILTERS_LIBRARIES} ${PCL_SEARCH_LIBRARIES}
  ${PCL_KDTREE_LIBRARIES} ${PCL_SAMPLE_CONSENSUS_LIBRARIES} ${PCL_SEGMENTATION_LIBRARIES}
  ${PCL_SURFACE_LIBRARIES} ${YAML_LIBRARY})

# Files in / JSON out for the tools (PCL io).
add_library(orchard_pcp_io src/lib/cloud_io.cpp)
target_link_libraries(orchard_pcp_io orchard_pcp ${PCL_IO_LIBRARIES})

add_executable(pcp_cli src/tools/pcp_cli.cpp)
target_link_libraries(pcp_cli orchard_pcp_io orchard_pcp)
