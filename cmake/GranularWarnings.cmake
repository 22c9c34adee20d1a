# Compiler warnings for every target the project builds (the library, the
# extension module, the unit tests): one list, applied by granular_warnings.
function(granular_warnings target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  endif()
endfunction()
