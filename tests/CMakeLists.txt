# One test binary per source folder; tests/<folder>/ mirrors <folder>/.
# rewardc_add_test(NAME SOURCES ... LIBS ...)
function(rewardc_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  rewardc_target_defaults(${name})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    REWARDC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    REWARDC_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

foreach(dir runtime tasks grammar compiler sim rl eval cli llm tuner design fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# The include layering of docs/ARCHITECTURE.md.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME check_layers COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check-layers)
endif()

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
  if(NOT DEFINED REWARDC_HAVE_LIBFUZZER)
    set(probe ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer_probe)
    file(WRITE ${probe}.cc "#include <cstddef>\n#include <cstdint>\n"
                           "extern \"C\" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }\n")
    execute_process(COMMAND ${REWARDC_CLANGXX} -fsanitize=fuzzer,address,undefined ${probe}.cc -o ${probe}
                    RESULT_VARIABLE probe_rc OUTPUT_QUIET ERROR_QUIET)
    if(probe_rc EQUAL 0)
      set(have ON)
    else()
      set(have OFF)
    endif()
    set(REWARDC_HAVE_LIBFUZZER ${have} CACHE BOOL "clang++ links -fsanitize=fuzzer,address,undefined")
  endif()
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
