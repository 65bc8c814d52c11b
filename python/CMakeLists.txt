# psfm._psfm, the Python module (docs/python.md), built two ways:
#  * by `pip install .` (scikit-build-core, pyproject.toml), which installs it
#    beside python/psfm/*.py;
#  * in a normal build, into <build>/python/psfm/ with copies of those files,
#    so that the ctest python_tests runs pytest on it without installing.
# Its Python: Python_EXECUTABLE, or Python3_EXECUTABLE when only that is given
# (.ci/run passes the latter for the pycolmap test).
if(NOT Python_EXECUTABLE AND Python3_EXECUTABLE)
  set(Python_EXECUTABLE ${Python3_EXECUTABLE})
endif()
find_package(Python 3.8 COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG QUIET)
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  if(PSFM_BUILD_PYTHON STREQUAL "ON")
    message(FATAL_ERROR "PSFM_BUILD_PYTHON=ON needs Python's headers and pybind11 "
                        "(apt-get install python3-dev pybind11-dev, or pip install pybind11)")
  endif()
  message(STATUS "pybind11 or Python's headers not found: the Python module is not built")
  return()
endif()

pybind11_add_module(_psfm MODULE NO_EXTRAS src/psfm_module.cc)
target_link_libraries(_psfm PRIVATE psfm::psfm)
psfm_target_warnings(_psfm)
set(psfm_python_package ${CMAKE_CURRENT_BINARY_DIR}/psfm)
set_target_properties(_psfm PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${psfm_python_package})
add_custom_command(TARGET _psfm POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/psfm ${psfm_python_package}
  COMMENT "Copying the psfm Python package next to its module")

if(SKBUILD)
  install(TARGETS _psfm LIBRARY DESTINATION psfm)
endif()

if(PSFM_BUILD_TESTS)
  # Exit code 77 (skipped) when numpy or pytest is missing from that Python.
  add_test(NAME python_tests
           COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/run_tests.py
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set(psfm_python_test_env "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}"
      "PSFM_SOURCE_DIR=${PROJECT_SOURCE_DIR}" "PSFM_SHARED_DATA_DIR=${PSFM_SHARED_DATA_DIR}")
  if(TARGET psfm_app)  # the tests that compare with the command line need it
    list(APPEND psfm_python_test_env "PSFM_CLI=$<TARGET_FILE:psfm_app>")
  endif()
  set_tests_properties(python_tests PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600
                                               ENVIRONMENT "${psfm_python_test_env}")
endif()
