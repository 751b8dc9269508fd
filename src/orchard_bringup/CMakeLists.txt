cmake_minimum_required(VERSION 3.10)
project(orchard_bringup)

find_package(catkin REQUIRED COMPONENTS orchard_msgs orchard_plumbing rospy)
catkin_python_setup()
catkin_package(CATKIN_DEPENDS orchard_msgs orchard_plumbing rospy)

catkin_install_python(PROGRAMS nodes/bag_to_frames nodes/frames_to_bag nodes/launch_status nodes/make_report nodes/mission nodes/playback
  nodes/scout_and_map nodes/tree_fusion test/integration/check_localisation
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # pytest unit tests and rostests registered: `catkin_make run_tests` runs what `make test` runs.
  orchard_add_pytest(test/unit)
  find_package(rostest REQUIRED)
  add_rostest(test/integration/fusion.test)
  add_rostest(test/integration/mission.test)
  add_rostest(test/integration/mission_interrupt.test)
  add_rostest(test/integration/mission_faults.test)
  add_rostest(test/integration/mission_output_faults.test)
  add_rostest(test/integration/playback_realsense.test)
  add_rostest(test/integration/scout_and_map.test)
endif()
