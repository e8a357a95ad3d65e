file(GLOB REPORT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
rewardc_add_test(report_tests SOURCES ${REPORT_TEST_SOURCES} LIBS rewardc_report)

# The reports of the fixture folders rendered by headless Chromium (Debian
# `chromium`): screenshots checked for content (read with Debian's Pillow,
# python3-pil, hence Debian's /usr/bin/python3 where there is one), the
# network log for requests. Skipped, with a message, without Chromium or Pillow.
if(EXISTS /usr/bin/python3)
  set(REPORT_BROWSER_PYTHON /usr/bin/python3)
else()
  find_package(Python3 COMPONENTS Interpreter)
  set(REPORT_BROWSER_PYTHON ${Python3_EXECUTABLE})
endif()
if(REPORT_BROWSER_PYTHON)
  add_test(NAME report_browser
           COMMAND ${REPORT_BROWSER_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.py
                   ${PROJECT_BINARY_DIR}/rewardc ${CMAKE_CURRENT_SOURCE_DIR}/data)
  set_tests_properties(report_browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS browser)
endif()
