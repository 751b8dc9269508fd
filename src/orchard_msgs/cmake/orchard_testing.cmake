# orchard_add_pytest(FOLDER): a package's Python unit tests (pytest) registered with catkin, as
# catkin_add_nosetests does for nose: `catkin_make run_tests` runs them (target
# run_tests_<package>_pytest_unit) and `make test` checks that every test/unit folder is.
# Exported by orchard_msgs (CFG_EXTRAS), which every package of the workspace finds.
function(orchard_add_pytest folder)
  set(xml ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/pytest-unit.xml)
  catkin_run_tests_target(pytest unit pytest-unit.xml COMMAND
    "${PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider --junitxml=${xml} ${PROJECT_SOURCE_DIR}/${folder}")
endfunction()
