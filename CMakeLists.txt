# granular: one wheel built from this file (scikit-build-core drives it for
# `pip install .`); the same file builds the C++ unit tests with
# -DGRANULAR_BUILD_TESTS=ON -DGRANULAR_BUILD_PYTHON=OFF.
cmake_minimum_required(VERSION 3.25...4.5)
project(granular VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Link-time optimisation lets the pointwise laws inline into the loops that
# call them across translation units (measured in benchmarks/rheology).
option(GRANULAR_LTO "Build with link-time optimisation when supported" ON)
if(GRANULAR_LTO)
  include(CheckIPOSupported)
  check_ipo_supported(RESULT granular_ipo_ok OUTPUT granular_ipo_msg LANGUAGES CXX)
  if(granular_ipo_ok)
    set(CMAKE_INTERPROCEDURAL_OPTIMIZATION ON)
  else()
    message(STATUS "granular: link-time optimisation unavailable: ${granular_ipo_msg}")
  endif()
endif()

option(GRANULAR_BUILD_PYTHON "Build the granular._cpp Python extension" ON)
option(GRANULAR_BUILD_TESTS "Build the C++ unit tests (tests/cpp)" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GranularDependencies)
include(GranularWarnings)

add_subdirectory(cpp)

if(GRANULAR_BUILD_PYTHON)
  add_subdirectory(python/granular/wrappers)
endif()

if(GRANULAR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()
