# Build step of psfm_add_module (cmake/psfm_helpers.cmake): fails when a file
# of MODULE includes a psfm header of a module outside ALLOWED, then writes
# STAMP. Run as: cmake -DMODULE= -DALLOWED= -DFILES= -DSTAMP= -P this file.
set(problems "")
foreach(file ${FILES})
  if(NOT file)
    continue()
  endif()
  file(STRINGS ${file} includes REGEX "^[ \t]*#[ \t]*include[ \t]+[\"<]psfm/[a-z_]+/")
  foreach(line ${includes})
    string(REGEX MATCH "psfm/([a-z_]+)/" _ "${line}")
    set(included ${CMAKE_MATCH_1})
    list(FIND ALLOWED ${included} found)
    if(found EQUAL -1)
      string(STRIP "${line}" line)
      string(APPEND problems "  ${file}: ${line}\n")
    endif()
  endforeach()
endforeach()
if(problems)
  string(REPLACE ";" ", " allowed "${ALLOWED}")
  message(FATAL_ERROR
    "module ${MODULE} includes a module it does not depend on (it may include ${allowed}):\n"
    "${problems}"
    "Move the code to the right layer, or add the module to DEPENDS of psfm_add_module(${MODULE} ...) "
    "in CMakeLists.txt if the dependency is meant (docs/architecture.md).")
endif()
file(WRITE ${STAMP} "")
