# One libFuzzer target per reader (docs/fuzzing.md). Two ways to build them:
#  * PSFM_BUILD_FUZZERS=ON with clang: <name>_fuzzer, linked with libFuzzer and
#    ASan + UBSan, over a copy of the readers compiled with coverage
#    instrumentation (scripts/fuzz runs them);
#  * in any build with tests: fuzz_<name>_replay, the same entry point under a
#    plain main that replays fuzz/corpus/<name> and fuzz/regressions/<name>, as
#    the ctest fuzz_<name>_replay.
set(PSFM_FUZZ_TARGETS matrix psfm blender bal colmap colmap_db oxford cameras json)

if(PSFM_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PSFM_BUILD_FUZZERS needs clang (libFuzzer): CXX=clang++-14")
  endif()
  set(psfm_reader_sources)
  foreach(f text_input number_format matrix_format psfm_format blender_format bal_format
            colmap_cameras colmap_format colmap_database oxford_format cameras_format json
            track_io)
    list(APPEND psfm_reader_sources ${PROJECT_SOURCE_DIR}/src/io/${f}.cc)
  endforeach()
  file(GLOB psfm_core_sources ${PROJECT_SOURCE_DIR}/src/core/*.cc)
  # The BAL reader undistorts with the file's starting lens.
  list(APPEND psfm_core_sources ${PROJECT_SOURCE_DIR}/src/geometry/radial_distortion.cc)
  set(psfm_fuzz_flags -fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_library(psfm_fuzz_readers STATIC ${psfm_reader_sources} ${psfm_core_sources})
  target_include_directories(psfm_fuzz_readers PUBLIC ${PROJECT_SOURCE_DIR}/include)
  target_link_libraries(psfm_fuzz_readers PUBLIC Eigen3::Eigen Threads::Threads PRIVATE BZip2::BZip2
                        SQLite::SQLite3)
  target_compile_options(psfm_fuzz_readers PUBLIC ${psfm_fuzz_flags} -fsanitize=fuzzer-no-link)
  add_custom_target(psfm_fuzzers)
  foreach(name ${PSFM_FUZZ_TARGETS})
    add_executable(${name}_fuzzer ${name}_fuzzer.cc)
    target_link_libraries(${name}_fuzzer PRIVATE psfm_fuzz_readers)
    target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
    add_dependencies(psfm_fuzzers ${name}_fuzzer)
  endforeach()
endif()

if(PSFM_BUILD_TESTS)
  foreach(name ${PSFM_FUZZ_TARGETS})
    add_executable(fuzz_${name}_replay ${name}_fuzzer.cc replay_main.cc)
    target_link_libraries(fuzz_${name}_replay PRIVATE psfm::psfm)
    psfm_target_warnings(fuzz_${name}_replay)
    add_test(NAME fuzz_${name}_replay
             COMMAND fuzz_${name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
                     ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  endforeach()
endif()
