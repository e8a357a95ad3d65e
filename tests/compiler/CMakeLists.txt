# compiler_tests: golden files (tests/golden/*.py), printing, extraction,
# the diagnostic registry and the builtin table. Every *_test.cc in this
# folder belongs to the binary, so new test files need no edit here.
file(GLOB COMPILER_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
rewardc_add_test(compiler_tests SOURCES ${COMPILER_TEST_SOURCES} LIBS rewardc_compiler rewardc_tasks)
