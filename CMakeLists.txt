cmake_minimum_required(VERSION 3.16)
project(psfm VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PSFM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PSFM_BUILD_APPS "Build the psfm command line" ON)
option(PSFM_BUILD_BENCHMARKS "Build the benchmarks in bench/" ON)
option(PSFM_BUILD_TRACKING "Build the OpenCV tracking front end (psfm track) when OpenCV is found" ON)
option(PSFM_WERROR "Treat warnings in psfm's own code as errors" OFF)
option(PSFM_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
set(PSFM_BUILD_PYTHON AUTO CACHE STRING
    "Build the Python module psfm._psfm: ON, OFF, or AUTO (when pybind11 is found; never sanitized)")
option(PSFM_BUILD_FUZZERS "Build the readers' libFuzzer targets (clang; scripts/fuzz)" OFF)
# ccache, when installed: CI builds the same library twice with the same flags
# (ctest's build, then `pip install .`), and the second one is then a cache hit.
option(PSFM_CCACHE "Compile through ccache when it is installed" ON)
if(PSFM_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(PSFM_CCACHE_PROGRAM ccache)
  if(PSFM_CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${PSFM_CCACHE_PROGRAM})
  endif()
endif()
if(PSFM_SANITIZE)
  # Every target, tests and benchmarks included; UB is fatal so that ctest sees it.
  # -O1 (after the build type's -O3, so it wins): instrumented code compiles 3x
  # faster than at -O3 (24 s against 74 s for src/ba/bundle_adjustment.cc),
  # which keeps a sanitized build of the suite affordable in CI.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -O1 -g1)
  add_link_options(-fsanitize=address,undefined)
endif()
set(PSFM_SHARED_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder of the large real data sets (tests that need it skip when it is absent)")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(BZip2 REQUIRED)
find_package(SQLite3 REQUIRED)  # COLMAP databases (apt-get install libsqlite3-dev)
find_package(Threads REQUIRED)

include(GNUInstallDirs)
include(cmake/psfm_helpers.cmake)

# ---- library: one target per module, in layer order -------------------------
# A module may include and call only the modules below it that it names
# (psfm_add_module checks the includes at build time); psfm::psfm is all of
# them. The layers and the data flow: docs/architecture.md.
psfm_add_module(core PUBLIC_LIBS Eigen3::Eigen Threads::Threads)
psfm_add_module(linalg DEPENDS core)
psfm_add_module(geometry DEPENDS linalg)
# The papers' inner steps as header templates (Table III, Table IV).
psfm_add_module(kernels DEPENDS linalg)
psfm_add_module(io DEPENDS geometry PRIVATE_LIBS BZip2::BZip2 SQLite::SQLite3)
psfm_add_module(eval DEPENDS geometry)
psfm_add_module(factorization DEPENDS eval kernels)
psfm_add_module(bilinear DEPENDS factorization kernels)
psfm_add_module(ba DEPENDS eval PUBLIC_LIBS Ceres::ceres)
psfm_add_module(initialization DEPENDS ba factorization)
psfm_add_module(motion DEPENDS ba)
psfm_add_module(metric DEPENDS ba)
psfm_add_module(screening DEPENDS eval)
psfm_add_module(pipeline DEPENDS bilinear initialization motion metric screening)
psfm_add_module(presentation DEPENDS pipeline io)
add_library(psfm INTERFACE)
add_library(psfm::psfm ALIAS psfm)
get_property(psfm_library_modules GLOBAL PROPERTY PSFM_MODULES)
foreach(module ${psfm_library_modules})
  target_link_libraries(psfm INTERFACE psfm_${module})
endforeach()
# Synthetic scenes with known truth, for tests, benchmarks and users' own
# tests: installed, but not part of psfm::psfm.
psfm_add_module(synthetic DEPENDS geometry)

# ---- tracking front end (OpenCV) -------------------------------------------
set(PSFM_HAVE_TRACKING OFF)
if(PSFM_BUILD_TRACKING)
  find_package(OpenCV 4 QUIET COMPONENTS core imgproc imgcodecs videoio video features2d calib3d)
  if(OpenCV_FOUND)
    set(PSFM_OPENCV_LIBS opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio opencv_video
                         opencv_features2d opencv_calib3d)
    add_subdirectory(tracking)
    set(PSFM_HAVE_TRACKING ON)
  else()
    message(STATUS "OpenCV 4 not found: psfm track is not built (apt-get install libopencv-dev)")
  endif()
endif()

# ---- command line ----------------------------------------------------------
if(PSFM_BUILD_APPS)
  add_subdirectory(apps)
endif()

# ---- tests and benchmarks --------------------------------------------------
if(PSFM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PSFM_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(PSFM_BUILD_TESTS OR PSFM_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
# An ASan-instrumented module cannot be loaded by an uninstrumented Python.
if(NOT PSFM_BUILD_PYTHON STREQUAL "OFF" AND NOT PSFM_SANITIZE)
  add_subdirectory(python)
endif()

# ---- install and package ---------------------------------------------------
# A Python wheel (scikit-build-core sets SKBUILD) holds the module only.
if(NOT SKBUILD)
include(CMakePackageConfigHelpers)
set(psfm_module_targets "")
get_property(psfm_all_modules GLOBAL PROPERTY PSFM_MODULES)  # synthetic included
foreach(module ${psfm_all_modules})
  list(APPEND psfm_module_targets psfm_${module})
endforeach()
install(TARGETS psfm ${psfm_module_targets} EXPORT psfmTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/psfm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT psfmTargets NAMESPACE psfm:: FILE psfmTargets.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/psfm)
configure_package_config_file(cmake/psfmConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/psfmConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/psfm)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/psfmConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/psfmConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/psfmConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/psfm)
endif()
