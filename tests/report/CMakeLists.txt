file(GLOB REPORT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
rewardc_add_test(report_tests SOURCES ${REPORT_TEST_SOURCES} LIBS rewardc_report)

# The reports of the fixture folders rendered by headless Chromium (Debian
# `chromium`): screenshots checked for content, the network log for requests.
# Skipped, with a message, where Chromium is not installed.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME report_browser
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.py
                   ${PROJECT_BINARY_DIR}/rewardc ${CMAKE_CURRENT_SOURCE_DIR}/data)
  set_tests_properties(report_browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS browser)
endif()
