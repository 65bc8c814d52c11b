find_package(GTest 1.10 REQUIRED)
# gmock comes with the GTest package in Debian (GTest::gmock); ceres'
# manifold_test_utils.h needs it.

add_library(psfm_test_support STATIC support/test_main.cc support/test_support.cc)
target_include_directories(psfm_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(psfm_test_support PUBLIC psfm::psfm GTest::gmock GTest::gtest)
target_compile_definitions(psfm_test_support PUBLIC
  PSFM_SHARED_DATA_DIR="${PSFM_SHARED_DATA_DIR}"
  PSFM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
psfm_target_warnings(psfm_test_support)

# One executable and one ctest entry per test file: tests/<module>/<name>_test.cc
# becomes <module>_<name>_test.
file(GLOB_RECURSE PSFM_TEST_FILES CONFIGURE_DEPENDS
     RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
list(FILTER PSFM_TEST_FILES EXCLUDE REGEX "^consumer/")
foreach(test_file ${PSFM_TEST_FILES})
  string(REGEX REPLACE "\\.cc$" "" test_name ${test_file})
  string(REPLACE "/" "_" test_name ${test_name})
  add_executable(${test_name} ${test_file})
  target_link_libraries(${test_name} PRIVATE psfm_test_support)
  if(test_file MATCHES "^apps/" AND TARGET psfm_cli)
    target_link_libraries(${test_name} PRIVATE psfm_cli)
  endif()
  psfm_target_warnings(${test_name})
  add_test(NAME ${test_name} COMMAND ${test_name})
  set_tests_properties(${test_name} PROPERTIES TIMEOUT 600)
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
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
set_tests_properties(package_consumer PROPERTIES TIMEOUT 900)
