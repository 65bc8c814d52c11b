# The subcommands live in a library so that tests can call them as functions.
file(GLOB PSFM_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM PSFM_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
add_library(psfm_cli STATIC ${PSFM_CLI_SOURCES})
target_include_directories(psfm_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(psfm_cli PUBLIC psfm::psfm)
target_compile_definitions(psfm_cli PRIVATE PSFM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                            PSFM_INSTALL_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}/psfm")
psfm_target_warnings(psfm_cli)

add_executable(psfm_app main.cc)
set_target_properties(psfm_app PROPERTIES OUTPUT_NAME psfm RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(psfm_app PRIVATE psfm_cli)
psfm_target_warnings(psfm_app)
install(TARGETS psfm_app RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/psfm)
