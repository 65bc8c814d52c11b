# Benchmarks: executables that print machine-readable results; never ctest entries.
file(GLOB PSFM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
foreach(source ${PSFM_BENCH_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(bench_${name} ${source})
  target_link_libraries(bench_${name} PRIVATE psfm::psfm psfm::synthetic)
  target_compile_definitions(bench_${name} PRIVATE PSFM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  psfm_target_warnings(bench_${name})
endforeach()
