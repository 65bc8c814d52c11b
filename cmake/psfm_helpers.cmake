# Warnings for psfm's own code only: third-party headers come in as SYSTEM
# includes through their imported targets, so they do not count.
function(psfm_target_warnings target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra)
    if(PSFM_WERROR)
      target_compile_options(${target} PRIVATE -Werror)
    endif()
  endif()
endfunction()

# One library per module of src/ and include/psfm/ (docs/architecture.md):
#
#   psfm_add_module(NAME DEPENDS <modules below it> [PUBLIC_LIBS ...] [PRIVATE_LIBS ...])
#
# builds psfm_<NAME> (alias psfm::<NAME>) from src/<NAME>/*.cc and links the
# modules it DEPENDS on. Its files may include the headers of those modules
# and of the modules they depend on, nothing else: the build checks every
# `#include "psfm/<module>/..."` of src/<NAME> and include/psfm/<NAME> before
# compiling (cmake/check_module_includes.cmake), so an include upward, or
# sideways to a module not linked, is a build error that names the file.
# The modules defined so far: the global property PSFM_MODULES.
function(psfm_add_module name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "DEPENDS;PUBLIC_LIBS;PRIVATE_LIBS")
  set(target psfm_${name})
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cc)
  file(GLOB headers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/psfm/${name}/*.h
                                      ${PROJECT_SOURCE_DIR}/src/${name}/*.h)
  # What the module may include: itself and the closure of its DEPENDS.
  set(allowed ${name})
  foreach(dep ${arg_DEPENDS})
    if(NOT TARGET psfm_${dep})
      message(FATAL_ERROR "module ${name} depends on ${dep}, which is not defined before it")
    endif()
    get_property(dep_allowed GLOBAL PROPERTY PSFM_MODULE_ALLOWED_${dep})
    list(APPEND allowed ${dep_allowed})
  endforeach()
  list(REMOVE_DUPLICATES allowed)
  set_property(GLOBAL PROPERTY PSFM_MODULE_ALLOWED_${name} ${allowed})

  set(stamp ${PROJECT_BINARY_DIR}/module_layers/${name}.checked)
  add_custom_command(OUTPUT ${stamp}
    COMMAND ${CMAKE_COMMAND} -DMODULE=${name} "-DALLOWED=${allowed}"
            "-DFILES=${sources};${headers}" -DSTAMP=${stamp}
            -P ${PROJECT_SOURCE_DIR}/cmake/check_module_includes.cmake
    DEPENDS ${sources} ${headers} ${PROJECT_SOURCE_DIR}/cmake/check_module_includes.cmake
    COMMENT "Checking the includes of module ${name}" VERBATIM)
  add_custom_target(${target}_layers DEPENDS ${stamp})

  # A module of headers only (kernels/) is an INTERFACE library.
  set(scope PUBLIC)
  if(sources)
    add_library(${target} ${sources})
  else()
    add_library(${target} INTERFACE)
    set(scope INTERFACE)
  endif()
  add_library(psfm::${name} ALIAS ${target})
  add_dependencies(${target} ${target}_layers)
  target_include_directories(${target} ${scope}
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(${target} ${scope} cxx_std_17)
  foreach(dep ${arg_DEPENDS})
    target_link_libraries(${target} ${scope} psfm_${dep})
  endforeach()
  target_link_libraries(${target} ${scope} ${arg_PUBLIC_LIBS})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  if(sources)
    target_link_libraries(${target} PRIVATE ${arg_PRIVATE_LIBS})
    set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON
                                               VERSION ${PROJECT_VERSION} SOVERSION 0)
    psfm_target_warnings(${target})
  endif()
  set_property(GLOBAL APPEND PROPERTY PSFM_MODULES ${name})
endfunction()
