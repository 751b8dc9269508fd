cmake_minimum_required(VERSION 3.10)
project(orchard_integration_tests)
# Integration tests only: `scripts/run_tests.py` runs every test/*.test with rostest.
find_package(catkin REQUIRED)
catkin_package()
