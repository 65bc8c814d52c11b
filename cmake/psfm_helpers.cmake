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
