# fuzz_tests: the libFuzzer harnesses of fuzz/ built without libFuzzer. Every
# input in tests/fuzz_regressions/ (what a campaign of scripts/fuzz found) is
# run through the harness that found it, and each harness runs on its seeds.
set(FUZZ_DIR ${PROJECT_SOURCE_DIR}/fuzz)
rewardc_add_test(fuzz_tests
  SOURCES fuzz_regressions_test.cc
          ${FUZZ_DIR}/check_fuzzer.cc ${FUZZ_DIR}/stl_fuzzer.cc ${FUZZ_DIR}/compile_fuzzer.cc ${FUZZ_DIR}/random_fuzzer.cc ${FUZZ_DIR}/task_fuzzer.cc ${FUZZ_DIR}/names_fuzzer.cc
          ${PROJECT_SOURCE_DIR}/tests/compiler/random_program.cc ${PROJECT_SOURCE_DIR}/tests/compiler/reference_eval.cc
          ${PROJECT_SOURCE_DIR}/tests/compiler/name_safety.cc
  LIBS rewardc_compiler rewardc_tasks rewardc_runtime rewardc_sim)
target_compile_definitions(fuzz_tests PRIVATE REWARDC_FUZZ_REPLAY)
