# -O1 in a Release build: see REWARDC_LIGHT_OPT in the top CMakeLists.txt.
add_compile_options(${REWARDC_LIGHT_OPT})
# One test binary per source folder; tests/<folder>/ mirrors <folder>/.
# A test fails after 300 s; under the sanitizers (scripts/sanitize-tests),
# where the slowest take 5-20x as long, after 900 s.
if(REWARDC_SANITIZE)
  set(REWARDC_TEST_TIMEOUT 900)
else()
  set(REWARDC_TEST_TIMEOUT 300)
endif()
# rewardc_add_test(NAME SOURCES ... LIBS ...)
function(rewardc_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  rewardc_target_defaults(${name})
  set_target_properties(${name} PROPERTIES UNITY_BUILD ${REWARDC_UNITY_BUILD})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    REWARDC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    REWARDC_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${REWARDC_TEST_TIMEOUT})
endfunction()

foreach(dir base dist runtime tasks grammar compiler sim rl eval cli llm tuner report design fuzz python)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# The include layering of docs/ARCHITECTURE.md.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME check_layers COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check-layers)
endif()

# The two slow suites are scripts, not ctest tests, so that the default test
# command stays within minutes: `scripts/sanitize-tests` (this whole suite in a
# gcc ASan + UBSan build of its own) and `scripts/fuzz 60` (every libFuzzer
# harness for 60 s in a clang build of its own). `.ci/run` runs both after the
# README's test command.
