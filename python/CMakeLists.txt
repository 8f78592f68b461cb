# The Python module `ptpb` (python/ptpbmodule.c) -> ${CMAKE_BINARY_DIR}/python/ptpb*.so,
# and its pytest suite (tests/python) as the ctest entry test_python.
#
# The interpreter: PTPB_PYTHON if given (-DPTPB_PYTHON=/usr/bin/python3), else the first
# of `python3` on PATH and /usr/bin/python3 that imports numpy and has its C headers
# (Python.h). Debian's python3-numpy and python3-dev are for /usr/bin/python3, so with a
# pyenv python3 first on PATH that has no numpy, /usr/bin/python3 is chosen. Without
# such an interpreter the module and its test are skipped with a message.

set(PTPB_PYTHON "" CACHE FILEPATH "Python interpreter to build the ptpb module for (default: detected)")

set(probe "import sys, sysconfig, os, numpy; inc = sysconfig.get_paths()['include']; \
assert os.path.exists(os.path.join(inc, 'Python.h')); \
print(inc, numpy.get_include(), sysconfig.get_config_var('EXT_SUFFIX'), sep=';')")

set(candidates ${PTPB_PYTHON})
if(NOT PTPB_PYTHON)
  find_program(path_python3 NAMES python3 NO_CACHE)
  set(candidates ${path_python3} /usr/bin/python3)
endif()
set(py "")
foreach(c ${candidates})
  if(NOT py AND EXISTS "${c}")
    execute_process(COMMAND "${c}" -c "${probe}" RESULT_VARIABLE rc OUTPUT_VARIABLE out
                    ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(rc EQUAL 0)
      set(py "${c}")
      list(GET out 0 py_include)
      list(GET out 1 np_include)
      list(GET out 2 py_suffix)
    endif()
  endif()
endforeach()

file(REMOVE ${CMAKE_BINARY_DIR}/python/interpreter.txt)
if(NOT py)
  message(STATUS "ptpb: Python module skipped: no python3 with numpy and Python.h among '${candidates}' "
                 "(install python3-dev and python3-numpy, or pass -DPTPB_PYTHON=...)")
  return()
endif()
message(STATUS "ptpb: Python module for ${py} (headers ${py_include}, numpy ${np_include})")
file(WRITE ${CMAKE_BINARY_DIR}/python/interpreter.txt "${py}\n")

set_property(TARGET ptpb_lib PROPERTY POSITION_INDEPENDENT_CODE ON)
add_library(ptpb_python MODULE ${CMAKE_CURRENT_SOURCE_DIR}/ptpbmodule.c)
target_include_directories(ptpb_python SYSTEM PRIVATE ${py_include} ${np_include})
target_compile_definitions(ptpb_python PRIVATE PTPB_PYTHON_BUILT_FOR="${py}")
target_link_libraries(ptpb_python PRIVATE ptpb_lib)
target_link_options(ptpb_python PRIVATE -Wl,--exclude-libs,ALL)
set_target_properties(ptpb_python PROPERTIES OUTPUT_NAME ptpb PREFIX "" SUFFIX "${py_suffix}"
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python C_VISIBILITY_PRESET hidden)

execute_process(COMMAND "${py}" -c "import pytest" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
if(NOT rc EQUAL 0)
  message(STATUS "ptpb: test_python skipped: ${py} has no pytest (install python3-pytest)")
  return()
endif()
add_test(NAME test_python COMMAND "${py}" -m pytest -q -p no:cacheprovider ${CMAKE_SOURCE_DIR}/tests/python
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(test_python PROPERTIES TIMEOUT 300 ENVIRONMENT
                     "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PTPB_CLI=$<TARGET_FILE:ptpb>;PYTHONDONTWRITEBYTECODE=1")
