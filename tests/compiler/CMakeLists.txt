# compiler_tests: golden files (tests/golden/*.py), printing, extraction,
# the diagnostic registry and the builtin table. Every *_test.cc in this
# folder belongs to the binary, so new test files need no edit here.
file(GLOB COMPILER_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
rewardc_add_test(compiler_tests SOURCES ${COMPILER_TEST_SOURCES} random_program.cc reference_eval.cc name_safety.cc
                 LIBS rewardc_compiler rewardc_tasks rewardc_runtime)

# The differential test needs a python3 that can import numpy (Debian's
# python3-numpy lives under /usr/bin/python3; a pyenv python3 earlier on PATH
# may lack it). Empty when none is found: the test then skips.
set(REWARDC_NUMPY_PYTHON "" CACHE FILEPATH "python3 with numpy, for the differential test")
if(NOT REWARDC_NUMPY_PYTHON)
  find_program(REWARDC_PATH_PYTHON3 python3)
  foreach(candidate /usr/bin/python3 ${REWARDC_PATH_PYTHON3})
    if(candidate AND EXISTS ${candidate})
      execute_process(COMMAND ${candidate} -c "import numpy" RESULT_VARIABLE numpy_rc OUTPUT_QUIET ERROR_QUIET)
      if(numpy_rc EQUAL 0)
        set(REWARDC_NUMPY_PYTHON ${candidate} CACHE FILEPATH "python3 with numpy, for the differential test" FORCE)
        break()
      endif()
    endif()
  endforeach()
endif()
target_compile_definitions(compiler_tests PRIVATE REWARDC_NUMPY_PYTHON="${REWARDC_NUMPY_PYTHON}")
