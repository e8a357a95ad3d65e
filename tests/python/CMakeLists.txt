# Tests of the Python module (python/): pytest files run by the module's
# interpreter against build/python, one ctest per file (label `python`).
# Nothing is added when the module was not built, or the interpreter has no
# pytest (Debian's python3-pytest).
if(NOT REWARDC_PYTHON_MODULE)
  return()
endif()
rewardc_python_can_import(${REWARDC_PYTHON_EXECUTABLE} pytest has_pytest)  # python/CMakeLists.txt
if(NOT has_pytest)
  message(STATUS "Python module tests: skipped (${REWARDC_PYTHON_EXECUTABLE} cannot import pytest: install python3-pytest)")
  return()
endif()

# The reference rollout the VecEnv test compares with.
add_executable(rollout_helper rollout_helper.cc)
rewardc_target_defaults(rollout_helper)
target_link_libraries(rollout_helper PRIVATE rewardc_compiler rewardc_sim rewardc_tasks)

file(GLOB PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(test ${PYTHON_TESTS})
  get_filename_component(name ${test} NAME_WE)
  # -p no:cacheprovider: pytest writes nothing into the source tree
  add_test(NAME Python.${name}
           COMMAND ${REWARDC_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(Python.${name} PROPERTIES
    LABELS python
    TIMEOUT ${REWARDC_TEST_TIMEOUT}
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;REWARDC_BIN=$<TARGET_FILE:rewardc>;REWARDC_ROLLOUT_HELPER=$<TARGET_FILE:rollout_helper>;REWARDC_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()
