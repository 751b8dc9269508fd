cmake_minimum_required(VERSION 3.10)
project(orchard_sim)
find_package(catkin REQUIRED COMPONENTS orchard_msgs orchard_plumbing rospy)
catkin_python_setup()
catkin_package(CATKIN_DEPENDS orchard_msgs orchard_plumbing rospy LIBRARIES orchard_render)
include_directories(${catkin_INCLUDE_DIRS})

# The simulated D435i's rasteriser: ROS-free C++ (render/), loaded by orchard_sim/raster.py.
# Why -ffp-contract=off: no fused multiply-adds, so every build (x86 SSE2, AVX2, ARM) gives the
# same images. The per-pixel loops are built once per instruction set (render/include/
# orchard_render/dispatch.h) and picked at run time.
set(ORR_FLAGS -Wall -Wextra -ffp-contract=off -fno-math-errno -fno-trapping-math -fno-semantic-interposition)
set(ORR_ISAS baseline)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  list(APPEND ORR_ISAS avx2)
endif()
set(ORR_KERNEL_OBJECTS)
foreach(isa ${ORR_ISAS})
  add_library(orchard_render_${isa} OBJECT render/src/shading.cpp render/src/visibility.cpp render/src/depth.cpp)
  target_include_directories(orchard_render_${isa} PRIVATE render/include)
  target_compile_options(orchard_render_${isa} PRIVATE ${ORR_FLAGS})
  target_compile_definitions(orchard_render_${isa} PRIVATE ORR_ISA=${isa})
  if(isa STREQUAL "avx2")
    target_compile_definitions(orchard_render_${isa} PRIVATE ORR_ISA_AVX2)
  endif()
  set_target_properties(orchard_render_${isa} PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON
    POSITION_INDEPENDENT_CODE ON)
  list(APPEND ORR_KERNEL_OBJECTS $<TARGET_OBJECTS:orchard_render_${isa}>)
endforeach()
add_library(orchard_render SHARED
  render/src/scene.cpp render/src/camera.cpp render/src/shadow_map.cpp render/src/dispatch.cpp
  render/src/c_api.cpp ${ORR_KERNEL_OBJECTS})
target_include_directories(orchard_render PUBLIC render/include)
target_compile_options(orchard_render PRIVATE ${ORR_FLAGS})
set_target_properties(orchard_render PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
install(TARGETS orchard_render LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(orchard_render_test render/test/render_test.cpp)
  if(TARGET orchard_render_test)
    target_link_libraries(orchard_render_test orchard_render)
    set_target_properties(orchard_render_test PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
  endif()
  # pytest unit tests and rostests registered: `catkin_make run_tests` runs what `make test` runs.
  orchard_add_pytest(test/unit)
  find_package(rostest REQUIRED)
  add_rostest(test/integration/sim_topics.test)
endif()

catkin_install_python(PROGRAMS nodes/make_dataset nodes/preview_world nodes/sim_node
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
