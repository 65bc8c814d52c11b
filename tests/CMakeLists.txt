find_package(GTest 1.10 REQUIRED)
# gmock comes with the GTest package in Debian (GTest::gmock); ceres'
# manifold_test_utils.h needs it.

add_library(psfm_test_support STATIC support/test_main.cc support/test_support.cc support/dense_reference.cc
            support/degenerate_scenes.cc)
# src/ for the tests of internal pieces (src/<module>/*.h).
target_include_directories(psfm_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
# SQLite: the COLMAP database tests break databases on purpose.
target_link_libraries(psfm_test_support PUBLIC psfm::psfm psfm::synthetic GTest::gmock GTest::gtest SQLite::SQLite3)
target_compile_definitions(psfm_test_support PUBLIC
  PSFM_SHARED_DATA_DIR="${PSFM_SHARED_DATA_DIR}"
  PSFM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  $<$<BOOL:${PSFM_SANITIZE}>:PSFM_TEST_SANITIZED>)
psfm_target_warnings(psfm_test_support)

# One executable and one ctest entry per test file: tests/<module>/<name>_test.cc
# becomes <module>_<name>_test.
file(GLOB_RECURSE PSFM_TEST_FILES CONFIGURE_DEPENDS
     RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
list(FILTER PSFM_TEST_FILES EXCLUDE REGEX "^consumer/")
# The tracking front end's tests need OpenCV, and the ray-cast sequences.
if(PSFM_HAVE_TRACKING)
  add_library(psfm_tracking_test_support STATIC tracking/support/rendered_sequence.cc)
  target_link_libraries(psfm_tracking_test_support PUBLIC psfm_test_support psfm_tracking)
  psfm_target_warnings(psfm_tracking_test_support)
else()
  list(FILTER PSFM_TEST_FILES EXCLUDE REGEX "^tracking/")
endif()
foreach(test_file ${PSFM_TEST_FILES})
  string(REGEX REPLACE "\\.cc$" "" test_name ${test_file})
  string(REPLACE "/" "_" test_name ${test_name})
  add_executable(${test_name} ${test_file})
  target_link_libraries(${test_name} PRIVATE psfm_test_support)
  if(test_file MATCHES "^tracking/")
    target_link_libraries(${test_name} PRIVATE psfm_tracking_test_support)
  endif()
  if(test_file MATCHES "^(apps|tracking)/" AND TARGET psfm_cli)
    target_link_libraries(${test_name} PRIVATE psfm_cli)
  endif()
  psfm_target_warnings(${test_name})
  add_test(NAME ${test_name} COMMAND ${test_name})
  # 77: some of the file's tests skipped, none failed (support/test_main.cc).
  set_tests_properties(${test_name} PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
endforeach()

# The installed package works for a project of someone else's: install this
# build into a scratch prefix, then configure, build and run tests/consumer
# against it.
add_test(NAME package_consumer
  COMMAND ${CMAKE_COMMAND}
    -DPSFM_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package_consumer
    -DCMAKE_GENERATOR=${CMAKE_GENERATOR}
    # A sanitized psfm needs the sanitizers' runtime in whatever links it.
    "-DCONSUMER_LINKER_FLAGS=$<$<BOOL:${PSFM_SANITIZE}>:-fsanitize=address,undefined>"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
set_tests_properties(package_consumer PROPERTIES TIMEOUT 900)

# The COLMAP text model of io/colmap_writer.h opened by pycolmap: the writer's
# test writes it (fixture), tests/io/pycolmap_open.py opens it and checks the
# counts and the projections; skipped (77) when pycolmap is not importable by
# the Python found (choose one with -DPython3_EXECUTABLE=...).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND AND TARGET io_colmap_writer_test)
  set(PSFM_PYCOLMAP_MODEL_DIR ${CMAKE_CURRENT_BINARY_DIR}/pycolmap_model)
  add_test(NAME io_colmap_writer_model
    COMMAND ${CMAKE_COMMAND} -E env PSFM_COLMAP_MODEL_DIR=${PSFM_PYCOLMAP_MODEL_DIR}
            $<TARGET_FILE:io_colmap_writer_test> --gtest_filter=ColmapWriter.WritesAModelForPycolmap)
  set_tests_properties(io_colmap_writer_model PROPERTIES FIXTURES_SETUP pycolmap_model)
  # 5 images and cameras, 38 points: the scene of tests/io/colmap_writer_test.cc.
  add_test(NAME io_pycolmap_open
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/io/pycolmap_open.py
            ${PSFM_PYCOLMAP_MODEL_DIR} --images 5 --cameras 5 --points 38)
  set_tests_properties(io_pycolmap_open PROPERTIES
    FIXTURES_REQUIRED pycolmap_model SKIP_RETURN_CODE 77 TIMEOUT 120)
else()
  message(STATUS "python3 not found: the pycolmap test (io_pycolmap_open) is not registered")
endif()

# The build's layer check (cmake/check_module_includes.cmake) refuses an
# include upward and accepts it once the dependency is declared.
foreach(case refused accepted)
  set(allowed core)
  if(case STREQUAL accepted)
    set(allowed "core;pipeline")
  endif()
  add_test(NAME module_layers_${case}
    COMMAND ${CMAKE_COMMAND} -DMODULE=core "-DALLOWED=${allowed}"
            -DFILES=${CMAKE_CURRENT_SOURCE_DIR}/support/upward_include.inc
            -DSTAMP=${CMAKE_CURRENT_BINARY_DIR}/module_layers_${case}.stamp
            -P ${PROJECT_SOURCE_DIR}/cmake/check_module_includes.cmake)
endforeach()
set_tests_properties(module_layers_refused PROPERTIES
  PASS_REGULAR_EXPRESSION "upward_include.inc: #include \"psfm/pipeline/reconstruct.h\"")

# README's command-line synopsis and `psfm <command> --help` name the same flags.
if(Python3_Interpreter_FOUND AND TARGET psfm_app)
  add_test(NAME readme_synopsis
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/apps/readme_synopsis.py
            $<TARGET_FILE:psfm_app> ${PROJECT_SOURCE_DIR}/README.md)
endif()
