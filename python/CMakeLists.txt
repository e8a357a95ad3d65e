# python: the `rewardc` Python module (pybind11). May include every other
# folder, like cli/.
#
# Built by default when pybind11's CMake package and the Python headers are
# found; skipped with a message otherwise (REWARDC_PYTHON=OFF skips it too).
# The interpreter is Debian's /usr/bin/python3 unless -DPython_EXECUTABLE
# says otherwise: it has python3-numpy, which the module needs at run time
# (an interpreter earlier on PATH may not).
#
# Output: ${PROJECT_BINARY_DIR}/python/rewardc/ holds the package (the
# extension _rewardc and the Python files of python/rewardc/), so
#   PYTHONPATH=build/python /usr/bin/python3 -c 'import rewardc'
# works without installing anything.
#
# Sets REWARDC_PYTHON_MODULE (ON/OFF) and REWARDC_PYTHON_MODULE_STATUS (one
# line for `rewardc --version`) in the parent scope.
option(REWARDC_PYTHON "build the Python module when pybind11 and the Python headers are found" ON)

# rewardc_python_can_import(python module result): whether `python -c "import module"` works.
function(rewardc_python_can_import python module result)
  execute_process(COMMAND ${python} -c "import ${module}" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
  if(rc EQUAL 0)
    set(${result} TRUE PARENT_SCOPE)
  else()
    set(${result} FALSE PARENT_SCOPE)
  endif()
endfunction()

set(status "")
if(NOT REWARDC_PYTHON)
  set(status "not built (REWARDC_PYTHON=OFF)")
elseif(NOT CMAKE_POSITION_INDEPENDENT_CODE)
  set(status "not built (CMAKE_POSITION_INDEPENDENT_CODE is OFF: the module links the static libraries)")
elseif(REWARDC_SANITIZE)
  # An ASan-instrumented extension cannot load into an uninstrumented python3.
  set(status "not built (sanitizer build)")
else()
  if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python 3.8 COMPONENTS Interpreter Development.Module QUIET)
  if(NOT Python_FOUND)
    set(status "not built (no Python interpreter with development headers: install python3-dev)")
  else()
    find_package(pybind11 2.6 CONFIG QUIET)
    if(NOT pybind11_FOUND)
      set(status "not built (pybind11 not found: install pybind11-dev)")
    else()
      rewardc_python_can_import(${Python_EXECUTABLE} numpy has_numpy)
      if(NOT has_numpy)
        set(status "not built (${Python_EXECUTABLE} cannot import numpy: install python3-numpy)")
      endif()
    endif()
  endif()
endif()

if(NOT status STREQUAL "")
  message(STATUS "Python module: ${status}")
  set(REWARDC_PYTHON_MODULE OFF PARENT_SCOPE)
  set(REWARDC_PYTHON_MODULE_STATUS "${status}" PARENT_SCOPE)
  return()
endif()

set(package_dir ${PROJECT_BINARY_DIR}/python/rewardc)
pybind11_add_module(rewardc_python MODULE module.cc convert.cc tasks.cc check.cc reward.cc env.cc)
rewardc_target_defaults(rewardc_python)
target_link_libraries(rewardc_python PRIVATE rewardc_compiler rewardc_sim rewardc_tasks rewardc_runtime
                                             rewardc_tuner fmt::fmt nlohmann_json::nlohmann_json)
target_compile_definitions(rewardc_python PRIVATE REWARDC_VERSION="${PROJECT_VERSION}")
set_target_properties(rewardc_python PROPERTIES OUTPUT_NAME _rewardc LIBRARY_OUTPUT_DIRECTORY ${package_dir})
# The static libraries' symbols stay inside the module: another extension
# that links its own fmt or ANTLR cannot bind to ours, nor ours to theirs.
target_link_options(rewardc_python PRIVATE -Wl,--exclude-libs,ALL)

# The package's Python files, copied next to the extension when they change.
set(python_files __init__.py _spaces.py _vec_env.py)
set(copied "")
foreach(f ${python_files})
  add_custom_command(OUTPUT ${package_dir}/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/rewardc/${f} ${package_dir}/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/rewardc/${f}
                     COMMENT "Copying rewardc/${f}" VERBATIM)
  list(APPEND copied ${package_dir}/${f})
endforeach()
add_custom_target(rewardc_python_files ALL DEPENDS ${copied})
add_dependencies(rewardc_python rewardc_python_files)

set(REWARDC_PYTHON_MODULE ON PARENT_SCOPE)
set(REWARDC_PYTHON_EXECUTABLE ${Python_EXECUTABLE} PARENT_SCOPE)
set(REWARDC_PYTHON_MODULE_STATUS
    "built for Python ${Python_VERSION_MAJOR}.${Python_VERSION_MINOR} with pybind11 ${pybind11_VERSION} (PYTHONPATH=${PROJECT_BINARY_DIR}/python)"
    PARENT_SCOPE)
message(STATUS "Python module: built for ${Python_EXECUTABLE} (${Python_VERSION}), pybind11 ${pybind11_VERSION}")
