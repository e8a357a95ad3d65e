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
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    REWARDC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    REWARDC_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${REWARDC_TEST_TIMEOUT})
endfunction()

foreach(dir base runtime tasks grammar compiler sim rl eval cli llm tuner design fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# The include layering of docs/ARCHITECTURE.md.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME check_layers COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check-layers)
endif()

# rewardc_probe(VAR DOC [RUN] SOURCE text... COMMAND compiler flags...): unless
# VAR is set already, builds SOURCE with COMMAND (the file and -o appended),
# with RUN also runs it, and caches whether all of that succeeded in VAR.
function(rewardc_probe var doc)
  # PARSE_ARGV keeps the semicolons of the C++ text
  cmake_parse_arguments(PARSE_ARGV 2 P "RUN" "" "SOURCE;COMMAND")
  if(DEFINED ${var})
    return()
  endif()
  set(probe ${CMAKE_CURRENT_BINARY_DIR}/${var}_probe)
  string(CONCAT text ${P_SOURCE})
  file(WRITE ${probe}.cc "${text}")
  execute_process(COMMAND ${P_COMMAND} ${probe}.cc -o ${probe} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
  if(rc EQUAL 0 AND P_RUN)
    execute_process(COMMAND ${probe} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
  endif()
  if(rc EQUAL 0)
    set(${var} ON CACHE BOOL "${doc}")
  else()
    set(${var} OFF CACHE BOOL "${doc}")
  endif()
endfunction()

# fuzz_smoke: `scripts/fuzz 60`, every libFuzzer harness of fuzz/ for 60 s under
# ASan and UBSan in a build of its own (configured and built by the script on
# its first run, here under this build tree); fails on any finding or on a
# regression input of tests/fuzz_regressions/ failing again. Registered only
# when clang++ links libFuzzer (scripts/install-deps installs clang and
# libclang-rt-14-dev); `ctest -LE fuzz` leaves it out, -DREWARDC_FUZZ_SMOKE=OFF
# does not register it.
option(REWARDC_FUZZ_SMOKE "register the fuzz_smoke test when clang and libFuzzer are available" ON)
find_program(REWARDC_CLANGXX clang++)
if(REWARDC_FUZZ_SMOKE AND REWARDC_CLANGXX)
  rewardc_probe(REWARDC_HAVE_LIBFUZZER "clang++ links -fsanitize=fuzzer,address,undefined"
    SOURCE "#include <cstddef>\n#include <cstdint>\n"
           "extern \"C\" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }\n"
    COMMAND ${REWARDC_CLANGXX} -fsanitize=fuzzer,address,undefined)
  if(REWARDC_HAVE_LIBFUZZER)
    add_test(NAME fuzz_smoke
             COMMAND ${CMAKE_COMMAND} -E env FUZZ_BUILD_DIR=${PROJECT_BINARY_DIR}/fuzz-smoke
                     ${PROJECT_SOURCE_DIR}/scripts/fuzz 60)
    # the build (a few minutes from scratch) and 4 x 60 s of fuzzing
    set_tests_properties(fuzz_smoke PROPERTIES LABELS fuzz TIMEOUT 3600)
  else()
    message(STATUS "fuzz_smoke: clang++ cannot link libFuzzer; the test is not registered")
  endif()
endif()

# sanitize_suite: `scripts/sanitize-tests`, this whole test suite again in a gcc
# build with ASan (leaks included) and UBSan of its own, here under this build
# tree; fails on any failing test or sanitizer report. Its nested suite leaves
# out the `fuzz` and `sanitize` labels, and that build registers neither test,
# so it cannot recurse. Registered only in a build without the sanitizers and
# when g++ links -fsanitize=address,undefined (libasan and libubsan, installed
# with build-essential); `ctest -LE sanitize` leaves it out,
# -DREWARDC_SANITIZE_SUITE=OFF does not register it.
option(REWARDC_SANITIZE_SUITE "register the sanitize_suite test when g++'s ASan and UBSan runtimes are available" ON)
find_program(REWARDC_GXX g++)
if(REWARDC_SANITIZE_SUITE AND NOT REWARDC_SANITIZE AND REWARDC_GXX)
  rewardc_probe(REWARDC_HAVE_GCC_SANITIZERS "g++ links and runs -fsanitize=address,undefined" RUN
    SOURCE "#include <string>\n"
           "int main(int argc, char**) { return std::string(argc, 'x').size() == 1 ? 0 : 1; }\n"
    COMMAND ${REWARDC_GXX} -fsanitize=address,undefined)
  if(REWARDC_HAVE_GCC_SANITIZERS)
    add_test(NAME sanitize_suite
             COMMAND ${CMAKE_COMMAND} -E env SANITIZE_BUILD_DIR=${PROJECT_BINARY_DIR}/sanitize SANITIZE_CXX=${REWARDC_GXX}
                     ${PROJECT_SOURCE_DIR}/scripts/sanitize-tests)
    # the build (about 17 minutes from scratch on two cores) and 8 of testing;
    # a high COST starts it first, beside the rest of the suite
    set_tests_properties(sanitize_suite PROPERTIES LABELS sanitize TIMEOUT 4800 COST 100000)
  else()
    message(STATUS "sanitize_suite: g++ cannot link and run -fsanitize=address,undefined; the test is not registered")
  endif()
endif()
