cmake_minimum_required(VERSION 3.10)
project(orchard_pcp)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

set(CATKIN_DEPS roscpp nodelet pluginlib sensor_msgs geometry_msgs visualization_msgs std_msgs
  tf2 tf2_ros orchard_msgs orchard_plumbing image_geometry)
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

# The fast stages (src/lib/fast/): their inner loops as portable C++ for every CPU and, on x86
# with ORCHARD_PCP_SIMD, as AVX2 + FMA intrinsics picked at run time (include/orchard_pcp/isa.h;
# ORCHARD_PCP_ISA=baseline forces the portable ones). OFF builds the portable loops alone, as an
# ARM build does.
option(ORCHARD_PCP_SIMD "build the fast stages' AVX2 kernels (x86 only)" ON)
set(PCP_FAST_SOURCES src/lib/fast/isa.cpp src/lib/fast/kernels_portable.cpp src/lib/fast/cell_grid.cpp
  src/lib/fast/select.cpp src/lib/fast/voxel.cpp src/lib/fast/outliers.cpp src/lib/fast/mls_solve.cpp
  src/lib/fast/mls.cpp src/lib/fast/ground.cpp src/lib/fast/clusters.cpp)
set(PCP_ISAS baseline)
if(ORCHARD_PCP_SIMD AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|i.86")
  list(APPEND PCP_FAST_SOURCES src/lib/fast/kernels_avx2.cpp)
  list(APPEND PCP_ISAS avx2)
endif()
message(STATUS "orchard_pcp: fast stages built for ${PCP_ISAS} (${CMAKE_SYSTEM_PROCESSOR})")

# ROS-free core: configuration, the stages (PCL and grid implementations), the pipeline.
add_library(orchard_pcp
  src/lib/config.cpp src/lib/image_extent.cpp src/lib/pipeline.cpp src/lib/cluster_analysis.cpp src/lib/stages_pcl.cpp src/lib/stacked_merge.cpp
  ${PCP_FAST_SOURCES})
# Why -ffp-contract=off: the compiler fuses no multiply-add on its own (GCC does on ARM and in
# AVX2 code), so the portable and the AVX2 kernels do the same operations: the same bits.
target_compile_options(orchard_pcp PRIVATE -ffp-contract=off)
if("avx2" IN_LIST PCP_ISAS)
  set_source_files_properties(src/lib/fast/isa.cpp PROPERTIES COMPILE_DEFINITIONS ORCHARD_PCP_HAVE_AVX2)
endif()

target_link_libraries(orchard_pcp ${PCL_COMMON_LIBRARIES} ${PCL_FILTERS_LIBRARIES} ${PCL_SEARCH_LIBRARIES}
  ${PCL_KDTREE_LIBRARIES} ${PCL_SAMPLE_CONSENSUS_LIBRARIES} ${PCL_SEGMENTATION_LIBRARIES}
  ${PCL_SURFACE_LIBRARIES} ${YAML_LIBRARY})

# Files in / JSON out for the tools (PCL io).
add_library(orchard_pcp_io src/lib/cloud_io.cpp src/lib/cloud_check.cpp)
target_link_libraries(orchard_pcp_io orchard_pcp ${PCL_IO_LIBRARIES})

# ROS side without a node handle: message validation and conversions, parameter reading.
add_library(orchard_pcp_ros src/ros/conversions.cpp src/ros/ros_params.cpp)
target_link_libraries(orchard_pcp_ros orchard_pcp ${catkin_LIBRARIES})
add_dependencies(orchard_pcp_ros ${catkin_EXPORTED_TARGETS})

# The nodelet (plugin orchard_pcp/PcpNodelet; run alone with `nodelet standalone`).
add_library(orchard_pcp_nodelet src/ros/pcp_nodelet.cpp)
target_link_libraries(orchard_pcp_nodelet orchard_pcp_ros orchard_pcp ${catkin_LIBRARIES})
add_dependencies(orchard_pcp_nodelet ${catkin_EXPORTED_TARGETS})

add_executable(pcp_cli src/tools/pcp_cli.cpp)
target_link_libraries(pcp_cli orchard_pcp_io orchard_pcp)

# `make bench` runs every devel/lib/*/bench_* executable.
add_executable(bench_pcp src/tools/bench_pcp.cpp)
target_link_libraries(bench_pcp orchard_pcp_io orchard_pcp_ros orchard_pcp ${catkin_LIBRARIES})
target_compile_definitions(bench_pcp PRIVATE
  ORCHARD_PCP_PYTHON="${PYTHON_EXECUTABLE}"
  ORCHARD_PCP_RENDER_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/render_frames")

catkin_install_python(PROGRAMS scripts/evaluate scripts/render_frames
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(TARGETS orchard_pcp orchard_pcp_io orchard_pcp_ros orchard_pcp_nodelet
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(TARGETS pcp_cli bench_pcp RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # One gtest binary for the core (stages, pipeline, configuration), one for the ROS converters
  # and the fuzz test (no master needed for either).
  catkin_add_gtest(test_pcp_core test/gtest/main.cpp test/gtest/test_stages.cpp test/gtest/test_pipeline.cpp
    test/gtest/test_config.cpp test/gtest/test_stacked_merge.cpp test/gtest/test_isa.cpp)
  target_link_libraries(test_pcp_core orchard_pcp)
  target_include_directories(test_pcp_core PRIVATE src/lib/fast)
  # The same tests once more on the portable kernels (the path of a CPU without AVX2, ARM's).
  if(TARGET test_pcp_core)
    get_target_property(_pcp_test_dir test_pcp_core RUNTIME_OUTPUT_DIRECTORY)
    catkin_run_tests_target(gtest test_pcp_core_portable gtest-test_pcp_core_portable.xml
      COMMAND "ORCHARD_PCP_ISA=baseline ${_pcp_test_dir}/test_pcp_core --gtest_output=xml:${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/gtest-test_pcp_core_portable.xml"
      DEPENDENCIES test_pcp_core)
  endif()
  # The .pcd / .ply pre-check on generated bad files.
  catkin_add_gtest(test_pcp_io test/gtest/main.cpp test/gtest/test_cloud_check.cpp)
  target_link_libraries(test_pcp_io orchard_pcp_io orchard_pcp)
  catkin_add_gtest(test_pcp_ros test/gtest/main.cpp test/gtest/test_conversions.cpp test/gtest/test_fuzz.cpp)
  target_link_libraries(test_pcp_ros orchard_pcp_ros orchard_pcp ${catkin_LIBRARIES})
  target_compile_definitions(test_pcp_core PRIVATE ORCHARD_PCP_CONFIG="${PROJECT_SOURCE_DIR}/config/pcp.yaml"
    ORCHARD_PCP_FAST_CONFIG="${PROJECT_SOURCE_DIR}/config/pcp_fast.yaml"
    ORCHARD_PCP_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
  # pytest unit tests and rostests registered: `catkin_make run_tests` runs what `make test` runs.
  orchard_add_pytest(test/unit)
  find_package(rostest REQUIRED)
  add_rostest(test/integration/pcp_bag.test)
  add_rostest(test/integration/pcp_depth.test)
  add_rostest(test/integration/pcp_fuzz.test)
endif()
