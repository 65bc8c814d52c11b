# The tracking front end (psfm track): image sequences to point tracks with
# OpenCV. The library core (psfm) does not depend on OpenCV; this does.
file(GLOB PSFM_TRACKING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(psfm_tracking STATIC ${PSFM_TRACKING_SOURCES})
target_include_directories(psfm_tracking PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(psfm_tracking PUBLIC psfm::psfm ${PSFM_OPENCV_LIBS})
psfm_target_warnings(psfm_tracking)
