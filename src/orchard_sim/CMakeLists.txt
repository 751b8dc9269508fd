cmake_minimum_required(VERSION 3.10)
project(orchard_sim)
find_package(catkin REQUIRED COMPONENTS orchard_msgs rospy)
catkin_python_setup()
catkin_package(CATKIN_DEPENDS orchard_msgs rospy LIBRARIES orchard_render)

# The simulated D435i's rasteriser: ROS-free C++ (render/), loaded by orchard_sim/raster.py.
# Why -ffp-contract=off: no fused multiply-adds, so x86 and ARM builds give the same images.
add_library(orchard_render SHARED
  render/src/scene.cpp render/src/camera.cpp render/src/visibility.cpp render/src/shadow_map.cpp
  render/src/shading.cpp render/src/c_api.cpp)
target_include_directories(orchard_render PUBLIC render/include)
target_compile_options(orchard_render PRIVATE -Wall -Wextra -ffp-contract=off -fno-semantic-interposition)
set_target_properties(orchard_render PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
install(TARGETS orchard_render LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(orchard_render_test render/test/render_test.cpp)
  if(TARGET orchard_render_test)
    target_link_libraries(orchard_render_test orchard_render)
    set_target_properties(orchard_render_test PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
  endif()
endif()

file(GLOB SIM_NODES LIST_DIRECTORIES false ${PROJECT_SOURCE_DIR}/nodes/[a-z]*)
catkin_install_python(PROGRAMS ${SIM_NODES} DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
